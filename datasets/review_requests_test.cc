// The review-request log: appended to, never rewritten, read back with the
// HDF5 C API (no brushlab code).

#include "datasets/review_requests.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "datasets/error.h"
#include "datasets/h5.h"
#include "tests/hdf5_c_api.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;

// A file whose /plan/strokes has `strokes` rows (all AppendReviewRequests
// asks of a plan).
std::string MakePlanFile(const test::TempDir& dir, int strokes) {
  const std::string path = dir.File("s.h5");
  const hid_t file = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  const hid_t plan = H5Gcreate2(file, "plan", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const hsize_t size = static_cast<hsize_t>(strokes);
  const hid_t space = H5Screate_simple(1, &size, nullptr);
  const hid_t dataset = H5Dcreate2(plan, "strokes", H5T_STD_I32LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  const std::vector<std::int32_t> rows(size, 0);
  H5Dwrite(dataset, H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, rows.data());
  H5Dclose(dataset);
  H5Sclose(space);
  H5Gclose(plan);
  H5Fclose(file);
  return path;
}

struct LoggedRow {
  std::int32_t stroke;
  std::string requested_by;
  double rms_residual_mm;
  std::string time_utc;
};

// /footprints/review_requests as the HDF5 C API reads it (tests/hdf5_c_api.h).
std::vector<LoggedRow> ReadWithCApi(const std::string& path) {
  const std::string d = "/footprints/review_requests";
  const std::vector<std::int64_t> stroke = test::c_api::ReadIntField(path, d, "stroke");
  const std::vector<std::string> by = test::c_api::ReadStringField(path, d, "requested_by");
  const std::vector<double> rms = test::c_api::ReadDoubleField(path, d, "rms_residual_mm");
  const std::vector<std::string> time = test::c_api::ReadStringField(path, d, "time_utc");
  std::vector<LoggedRow> logged;
  for (std::size_t i = 0; i < stroke.size(); ++i) {
    logged.push_back({static_cast<std::int32_t>(stroke[i]), by[i], rms[i], time[i]});
  }
  return logged;
}

ReviewRequest Outlier(int stroke, const std::string& model, double rms_mm) {
  ReviewRequest r;
  r.stroke = stroke;
  r.reason = "model_outlier";
  r.requested_by = model;
  r.rms_residual_mm = rms_mm;
  r.standardized = std::nan("");
  return r;
}

TEST(ReviewRequests, AppendsOnlyNewRequestsAndStampsTheirTime) {
  test::TempDir dir;
  const std::string path = MakePlanFile(dir, 6);
  {
    h5::File file = h5::File::Open(path, h5::File::Access::kReadWrite);
    EXPECT_TRUE(ReadReviewRequests(file).empty());
    ReviewRequest stamped = Outlier(4, "model-a", 0.75);
    stamped.time_utc = "2026-01-02T03:04:05Z";
    EXPECT_EQ(AppendReviewRequests(file, {Outlier(2, "model-a", 0.5), stamped}), 2);
    // The same stroke asked again by the same model is not logged twice; by
    // another model it is.
    EXPECT_EQ(AppendReviewRequests(file, {Outlier(2, "model-a", 0.9), Outlier(2, "model-b", 0.6)}), 1);
    EXPECT_EQ(AppendReviewRequests(file, {Outlier(4, "model-a", 0.1)}), 0);
    file.Close();
  }
  const std::vector<LoggedRow> rows = ReadWithCApi(path);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].stroke, 2);
  EXPECT_EQ(rows[0].requested_by, "model-a");
  EXPECT_EQ(rows[0].rms_residual_mm, 0.5);
  EXPECT_THAT(rows[0].time_utc, ::testing::MatchesRegex("[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9:]{8}Z"));
  EXPECT_EQ(rows[1].stroke, 4);
  EXPECT_EQ(rows[1].time_utc, "2026-01-02T03:04:05Z");
  EXPECT_EQ(rows[2].stroke, 2);
  EXPECT_EQ(rows[2].requested_by, "model-b");
  EXPECT_EQ(rows[2].rms_residual_mm, 0.6);
}

TEST(ReviewRequests, AStrokeOutsideThePlanIsRefusedAndNothingWritten) {
  test::TempDir dir;
  const std::string path = MakePlanFile(dir, 6);
  h5::File file = h5::File::Open(path, h5::File::Access::kReadWrite);
  for (int stroke : {6, -1}) {
    try {
      AppendReviewRequests(file, {Outlier(1, "m", 0.5), Outlier(stroke, "m", 0.5)});
      ADD_FAILURE() << "stroke " << stroke << " accepted";
    } catch (const Error& e) {
      EXPECT_THAT(e.what(), HasSubstr("s.h5:/footprints/review_requests: stroke " + std::to_string(stroke) +
                                      " is not in the plan"));
    }
  }
  EXPECT_FALSE(file.Exists("/footprints/review_requests"));
}

}  // namespace
}  // namespace brushlab
