#pragma once

// Sending a robust fit's outliers back to review: each becomes a review
// request in its session (/footprints/review_requests, see
// datasets/review_requests.h), written through the session's crash-safe
// transaction. Nothing is deleted or changed in the footprints.

#include <string>
#include <vector>

#include "datasets/model_file.h"
#include "datasets/session.h"
#include "modeling/robust_fit.h"

namespace brushlab {

struct FlaggedSession {
  std::string path;
  // Outliers of this session, and how many of them were not requested yet.
  int outliers = 0;
  int added = 0;
  // The session's content hash after the write.
  std::string content_sha256;
};

// `paths[s]` is the file of session index s (Outlier::session). Only
// sessions with outliers are written. Throws brushlab::Error naming the
// file when a session cannot be written (locked, read-only); sessions
// written before it keep their requests.
std::vector<FlaggedSession> RequestReviewOfOutliers(const std::vector<std::string>& paths,
                                                    const std::vector<Outlier>& outliers,
                                                    const std::string& model_id,
                                                    const SessionWriterOptions& writer_options = {});

// The same for the outliers of `model` (a robust fit of the sessions at
// `paths`, in its training order), which then records the content hash of
// each session as written with its requests: the versions that hold them,
// whose footprints are the ones it was fitted on.
std::vector<FlaggedSession> FlagOutliersForReview(const std::vector<std::string>& paths,
                                                  const std::vector<Outlier>& outliers,
                                                  ModelFileData* model,
                                                  const SessionWriterOptions& writer_options = {});

}  // namespace brushlab
