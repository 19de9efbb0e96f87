#include "modeling/outlier_review.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "acquisition/grid_plan.h"
#include "datasets/brushlab_file.h"
#include "datasets/error.h"
#include "datasets/review_requests.h"
#include "datasets/session.h"
#include "tests/synthetic_brush.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;

class OutlierReview : public ::testing::Test {
 protected:
  void SetUp() override {
    GridOptions grid;
    grid.inclinations_deg = {5, 20};
    grid.pressures_mm = {1, 5, 9};
    plan_ = MakeGridPlan(grid, LayoutOptions());
    FootprintData data = test::PlanPoints(plan_);
    test::SynthesizeVirtualBrush("fresh", &data);
    for (const char* name : {"a.h5", "b.h5", "c.h5"}) {
      paths_.push_back(dir_.File(name));
      test::WriteSyntheticSession(paths_.back(), plan_, data);
    }
  }

  static Outlier Make(int session, int stroke, double rms, double e) {
    Outlier o;
    o.session = session;
    o.stroke = stroke;
    o.rms_residual_mm = rms;
    o.standardized = e;
    return o;
  }

  static std::string Hash(const std::string& path) {
    return OpenSessionFile(path).GetStringAttribute("content_sha256");
  }

  test::TempDir dir_;
  Plan plan_;
  std::vector<std::string> paths_;
};

// Outliers of sessions a and c become review requests there; b, with none,
// is not written; no footprint changes; asking again adds nothing.
TEST_F(OutlierReview, OutliersBecomeRequestsInTheirSessionsAndNothingElseChanges) {
  const std::string hash_b = Hash(paths_[1]);
  const std::optional<FinalFootprints> before = ReadFinalFootprints(OpenSessionFile(paths_[2]));
  const std::vector<Outlier> outliers = {Make(2, 4, 0.9, 7.5), Make(0, 1, 0.5, 5.0), Make(2, 0, 0.4, 4.1)};
  const std::vector<FlaggedSession> flagged = RequestReviewOfOutliers(paths_, outliers, "model-x");
  ASSERT_EQ(flagged.size(), 2u);
  EXPECT_EQ(flagged[0].path, paths_[0]);
  EXPECT_EQ(flagged[0].outliers, 1);
  EXPECT_EQ(flagged[0].added, 1);
  EXPECT_EQ(flagged[1].path, paths_[2]);
  EXPECT_EQ(flagged[1].outliers, 2);
  EXPECT_EQ(flagged[1].added, 2);
  EXPECT_EQ(Hash(paths_[1]), hash_b);
  EXPECT_TRUE(ReadReviewRequests(OpenSessionFile(paths_[1])).empty());

  const h5::File c = OpenSessionFile(paths_[2]);
  // The stored hash is the hash of the data as written.
  EXPECT_EQ(flagged[1].content_sha256, ComputeContentHash(c));
  EXPECT_EQ(flagged[1].content_sha256, c.GetStringAttribute("content_sha256"));
  const std::vector<ReviewRequest> requests = ReadReviewRequests(c);
  ASSERT_EQ(requests.size(), 2u);
  EXPECT_EQ(requests[0].stroke, 4);
  EXPECT_EQ(requests[0].reason, "model_outlier");
  EXPECT_EQ(requests[0].requested_by, "model-x");
  EXPECT_EQ(requests[0].rms_residual_mm, 0.9);
  EXPECT_EQ(requests[0].standardized, 7.5);
  EXPECT_FALSE(requests[0].time_utc.empty());
  EXPECT_EQ(requests[1].stroke, 0);
  const std::optional<FinalFootprints> after = ReadFinalFootprints(c);
  ASSERT_TRUE(before && after);
  EXPECT_EQ(after->vertices_mm, before->vertices_mm);
  EXPECT_EQ(after->source, before->source);

  const std::vector<FlaggedSession> again = RequestReviewOfOutliers(paths_, outliers, "model-x");
  ASSERT_EQ(again.size(), 2u);
  EXPECT_EQ(again[1].outliers, 2);
  EXPECT_EQ(again[1].added, 0);
  EXPECT_EQ(ReadReviewRequests(OpenSessionFile(paths_[2])).size(), 2u);
}

// The model then names the versions of its sessions that hold the requests.
TEST_F(OutlierReview, TheModelRecordsTheHashesOfTheSessionsAsWritten) {
  ModelFileData model;
  model.model_id = "model-y";
  for (const std::string& p : paths_) model.training.push_back({"id", Hash(p), p, 6});
  const std::string hash_b = model.training[1].content_sha256;
  FlagOutliersForReview(paths_, {Make(0, 3, 0.7, 6.0)}, &model);
  EXPECT_EQ(model.training[0].content_sha256, ComputeContentHash(OpenSessionFile(paths_[0])));
  EXPECT_NE(model.training[0].content_sha256, Hash(paths_[2]));
  EXPECT_EQ(model.training[1].content_sha256, hash_b);
  EXPECT_EQ(ReadReviewRequests(OpenSessionFile(paths_[0])).at(0).requested_by, "model-y");
}

TEST_F(OutlierReview, BadOutliersAndLockedSessionsAreRefused) {
  try {
    RequestReviewOfOutliers(paths_, {Make(3, 1, 0.5, 5.0)}, "m");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("names no session file and stroke"));
  }
  EXPECT_THROW(RequestReviewOfOutliers(paths_, {Make(0, -1, 0.5, 5.0)}, "m"), Error);
  // A stroke the plan does not have.
  EXPECT_THROW(RequestReviewOfOutliers(paths_, {Make(0, 99, 0.5, 5.0)}, "m"), Error);
  EXPECT_TRUE(ReadReviewRequests(OpenSessionFile(paths_[0])).empty());
  // Another writer holds session b.
  SessionWriter other(paths_[1]);
  try {
    RequestReviewOfOutliers(paths_, {Make(1, 1, 0.5, 5.0)}, "m");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("b.h5"));
  }
}

}  // namespace
}  // namespace brushlab
