#include "datasets/review_requests.h"

#include <set>
#include <tuple>

#include "datasets/error.h"
#include "datasets/provenance.h"

namespace brushlab {
namespace {

constexpr const char* kPath = "/footprints/review_requests";

}  // namespace

std::vector<ReviewRequest> ReadReviewRequests(const h5::Group& root) {
  std::vector<ReviewRequest> out;
  if (!root.IsDataset(kPath)) return out;
  const h5::Dataset d = root.OpenDataset(kPath);
  const auto stroke = d.ReadIntField("stroke");
  const auto reason = d.ReadStringField("reason");
  const auto by = d.ReadStringField("requested_by");
  const auto rms = d.ReadDoubleField("rms_residual_mm");
  const auto standardized = d.ReadDoubleField("standardized");
  const auto time = d.ReadStringField("time_utc");
  for (std::size_t i = 0; i < stroke.size(); ++i) {
    out.push_back({static_cast<std::int32_t>(stroke[i]), reason[i], by[i], rms[i], standardized[i],
                   time[i]});
  }
  return out;
}

int AppendReviewRequests(const h5::Group& root, const std::vector<ReviewRequest>& requests) {
  std::vector<ReviewRequest> log = ReadReviewRequests(root);
  std::set<std::tuple<std::int32_t, std::string, std::string>> known;
  for (const ReviewRequest& r : log) known.emplace(r.stroke, r.reason, r.requested_by);
  const std::int64_t strokes =
      root.IsDataset("/plan/strokes")
          ? static_cast<std::int64_t>(root.OpenDataset("/plan/strokes").num_elements())
          : -1;
  const std::string now = UtcNowIso8601();
  int added = 0;
  for (ReviewRequest r : requests) {
    if (r.stroke < 0 || (strokes >= 0 && r.stroke >= strokes)) {
      throw Error(root.file_name() + ":" + kPath + ": stroke " + std::to_string(r.stroke) +
                  " is not in the plan");
    }
    if (!known.emplace(r.stroke, r.reason, r.requested_by).second) continue;
    if (r.time_utc.empty()) r.time_utc = now;
    log.push_back(r);
    ++added;
  }
  if (added == 0) return 0;
  std::vector<std::int32_t> stroke;
  std::vector<std::string> reason, by, time;
  std::vector<double> rms, standardized;
  for (const ReviewRequest& r : log) {
    stroke.push_back(r.stroke);
    reason.push_back(r.reason);
    by.push_back(r.requested_by);
    rms.push_back(r.rms_residual_mm);
    standardized.push_back(r.standardized);
    time.push_back(r.time_utc);
  }
  h5::Table table;
  table.Add("stroke", stroke, "1")
      .Add("reason", reason)
      .Add("requested_by", by)
      .Add("rms_residual_mm", rms, "mm")
      .Add("standardized", standardized, "1")
      .Add("time_utc", time);
  root.OpenOrCreateGroup("/footprints").WriteTable("review_requests", table);
  return added;
}

}  // namespace brushlab
