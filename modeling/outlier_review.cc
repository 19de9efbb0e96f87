#include "modeling/outlier_review.h"

#include <map>

#include "datasets/error.h"
#include "datasets/review_requests.h"
#include "datasets/session.h"

namespace brushlab {

std::vector<FlaggedSession> RequestReviewOfOutliers(const std::vector<std::string>& paths,
                                                    const std::vector<Outlier>& outliers,
                                                    const std::string& model_id,
                                                    const SessionWriterOptions& writer_options) {
  std::map<int, std::vector<ReviewRequest>> by_session;
  for (const Outlier& o : outliers) {
    if (o.session < 0 || static_cast<std::size_t>(o.session) >= paths.size() || o.stroke < 0) {
      throw Error("outlier " + std::to_string(o.index) + " names no session file and stroke");
    }
    ReviewRequest r;
    r.stroke = o.stroke;
    r.reason = "model_outlier";
    r.requested_by = model_id;
    r.rms_residual_mm = o.rms_residual_mm;
    r.standardized = o.standardized;
    by_session[o.session].push_back(r);
  }
  std::vector<FlaggedSession> out;
  for (const auto& [session, requests] : by_session) {
    FlaggedSession f;
    f.path = paths[static_cast<std::size_t>(session)];
    f.outliers = static_cast<int>(requests.size());
    SessionWriter writer(f.path, writer_options);
    writer.Commit([&](h5::File& file) { f.added = AppendReviewRequests(file, requests); });
    const h5::File file = OpenSessionFile(f.path);
    f.content_sha256 = file.GetStringAttribute("content_sha256");
    out.push_back(f);
  }
  return out;
}

std::vector<FlaggedSession> FlagOutliersForReview(const std::vector<std::string>& paths,
                                                  const std::vector<Outlier>& outliers,
                                                  ModelFileData* model,
                                                  const SessionWriterOptions& writer_options) {
  const std::vector<FlaggedSession> flagged =
      RequestReviewOfOutliers(paths, outliers, model->model_id, writer_options);
  for (const FlaggedSession& f : flagged) {
    for (std::size_t s = 0; s < paths.size() && s < model->training.size(); ++s) {
      if (paths[s] == f.path) model->training[s].content_sha256 = f.content_sha256;
    }
  }
  return flagged;
}

}  // namespace brushlab
