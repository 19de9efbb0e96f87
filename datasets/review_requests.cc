#include "datasets/review_requests.h"

#include <set>
#include <tuple>

#include "datasets/error.h"
#include "datasets/provenance.h"

namespace brushlab {
namespace {

constexpr const char* kPath = "/footprints/review_requests";

}  // namespace

const RecordTable<ReviewRequest>& ReviewRequestTable() {
  using R = ReviewRequest;
  static const RecordTable<R> table({
      MakeColumn("stroke", &R::stroke, "1", "Stroke number."),
      MakeColumn("reason", &R::reason, "", "Why: `model_outlier`."),
      MakeColumn("requested_by", &R::requested_by, "", "Who asks: the model's `model_id`."),
      MakeColumn("rms_residual_mm", &R::rms_residual_mm, "mm",
                 "RMS residual of the footprint over its 16 coordinates."),
      MakeColumn("standardized", &R::standardized, "1", "The same in robust sigmas."),
      MakeColumn("time_utc", &R::time_utc, "", "ISO 8601 UTC time of the request."),
  });
  return table;
}

std::vector<ReviewRequest> ReadReviewRequests(const h5::Group& root) {
  if (!root.IsDataset(kPath)) return {};
  return ReviewRequestTable().Read(root.OpenDataset(kPath));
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
  ReviewRequestTable().Write(root.OpenOrCreateGroup("/footprints"), "review_requests", log);
  return added;
}

}  // namespace brushlab
