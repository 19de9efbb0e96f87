// The review page's state on a calibrated session, called directly (the
// HTTP routes are review_server_test.cc): previews and close-ups decode to
// the sizes it announces, an edit reaches the file as the HDF5 C API reads
// it, and bad edits, stale revisions and unknown strokes are refused with
// nothing written.

#include "calibration/review/review_session.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "datasets/error.h"
#include "datasets/h5.h"
#include "datasets/session.h"
#include "tests/calibrated_session.h"
#include "tests/hdf5_c_api.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;
using Json = nlohmann::json;

// The calibrated session (tests/calibrated_session.h), made once; each test
// reviews a copy.
std::string CopyOfCalibratedSession(const test::TempDir& dir) {
  const std::string copy = dir.File("s.h5");
  std::filesystem::copy_file(test::SharedCalibratedSession(), copy);
  return copy;
}

// A row of /footprints/corrections as the HDF5 C API reads it.
struct LoggedCorrection {
  std::int32_t stroke;
  std::int32_t vertex;
  double new_u_mm;
  double new_v_mm;
};

// The correction log as the HDF5 C API reads it (tests/hdf5_c_api.h); none
// before the first correction.
std::vector<LoggedCorrection> ReadLogWithCApi(const std::string& path) {
  const std::string d = "/footprints/corrections";
  if (!test::c_api::Exists(path, d)) return {};
  const std::vector<std::int64_t> stroke = test::c_api::ReadIntField(path, d, "stroke");
  const std::vector<std::int64_t> vertex = test::c_api::ReadIntField(path, d, "vertex");
  const std::vector<double> u = test::c_api::ReadDoubleField(path, d, "new_u_mm");
  const std::vector<double> v = test::c_api::ReadDoubleField(path, d, "new_v_mm");
  std::vector<LoggedCorrection> rows;
  for (std::size_t i = 0; i < stroke.size(); ++i) {
    rows.push_back({static_cast<std::int32_t>(stroke[i]), static_cast<std::int32_t>(vertex[i]), u[i], v[i]});
  }
  return rows;
}

std::vector<double> ReadFinalVerticesWithCApi(const std::string& path) {
  return test::c_api::ReadDoubles(path, "/footprints/final/vertices");
}

// A stroke whose automatic footprint was found.
int FoundStroke(const Json& session) {
  for (const Json& f : session["footprints"]) {
    if (f["auto_vertices"][0][0].is_number()) return f["stroke"].get<int>();
  }
  return -1;
}

TEST(ReviewSession, PreviewsAndCloseUpsAreTheSizesAnnounced) {
  test::TempDir dir;
  const std::string path = CopyOfCalibratedSession(dir);
  ReviewSessionOptions options;
  options.preview_max_px = 300;
  ReviewSession review(path, options);
  const Json session = Json::parse(review.SessionJson());
  const Plan plan = ReadPlan(OpenSessionFile(path));
  const std::size_t strokes = plan.strokes.size();
  EXPECT_EQ(session["strokes"].get<std::size_t>(), strokes);
  // One footprint per grid stroke: the registration marks are not reviewed.
  const auto grid = static_cast<std::size_t>(std::count_if(
      plan.strokes.begin(), plan.strokes.end(), [](const PlannedStroke& p) { return p.role == StrokeRole::kGrid; }));
  EXPECT_EQ(session["footprints"].size(), grid);
  EXPECT_TRUE(session["calibrated"].get<bool>());
  const Json& sheet = session["sheets"][0];
  ASSERT_TRUE(sheet["has_top_view"].get<bool>());
  const int width = sheet["preview_width"].get<int>(), height = sheet["preview_height"].get<int>();
  EXPECT_EQ(std::max(width, height), 300);
  // The sheet's aspect (its top view covers the sheet).
  EXPECT_NEAR(static_cast<double>(width) / height,
              sheet["width_mm"].get<double>() / sheet["height_mm"].get<double>(), 0.01);
  const std::vector<std::uint8_t> jpeg = review.SheetPreviewJpeg(0);
  const cv::Mat preview = cv::imdecode(jpeg, cv::IMREAD_UNCHANGED);
  EXPECT_EQ(preview.cols, width);
  EXPECT_EQ(preview.rows, height);

  const int stroke = FoundStroke(session);
  ASSERT_GE(stroke, 0);
  const Json footprint = Json::parse(review.FootprintJson(stroke));
  const cv::Mat crop = cv::imdecode(review.CropPng(stroke), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(crop.cols, footprint["crop"]["width"].get<int>());
  EXPECT_EQ(crop.rows, footprint["crop"]["height"].get<int>());
  EXPECT_FALSE(footprint["outline"].empty());
  EXPECT_TRUE(footprint["history"].empty());
}

TEST(ReviewSession, AMovedVertexReachesTheFileAsOtherReadersSeeIt) {
  test::TempDir dir;
  const std::string path = CopyOfCalibratedSession(dir);
  ReviewSessionOptions options;
  options.operator_name = "ann";
  int stroke = -1;
  double u = 0, v = 0;
  {
    ReviewSession review(path, options);
    stroke = FoundStroke(Json::parse(review.SessionJson()));
    ASSERT_GE(stroke, 0);
    const Json before = Json::parse(review.FootprintJson(stroke));
    u = before["auto_vertices"][2][0].get<double>() + 0.1;
    v = before["auto_vertices"][2][1].get<double>();
    const Json edit = {{"revision", before["revision"]}, {"action", "move"}, {"vertex", 3}, {"u_mm", u}, {"v_mm", v}};
    const Json after = Json::parse(review.Edit(stroke, edit.dump()));
    EXPECT_EQ(after["revision"].get<int>(), before["revision"].get<int>() + 1);
    EXPECT_EQ(after["vertices"][2][0].get<double>(), u);
    EXPECT_EQ(after["source"], "corrected");
    ASSERT_EQ(after["history"].size(), 1u);
    EXPECT_EQ(after["history"][0]["operator"], "ann");
    EXPECT_EQ(review.UnfoldedEdits(), 1u) << "saved in the journal";
    review.FoldJournal();
    EXPECT_EQ(review.UnfoldedEdits(), 0u);
  }
  const std::vector<LoggedCorrection> log = ReadLogWithCApi(path);
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log[0].stroke, stroke);
  EXPECT_EQ(log[0].vertex, 3);
  EXPECT_EQ(log[0].new_u_mm, u);
  EXPECT_EQ(log[0].new_v_mm, v);
  const std::vector<double> final_vertices = ReadFinalVerticesWithCApi(path);
  EXPECT_EQ(final_vertices[static_cast<std::size_t>((stroke * 8 + 2) * 2)], u);
  EXPECT_EQ(final_vertices[static_cast<std::size_t>((stroke * 8 + 2) * 2 + 1)], v);
}

TEST(ReviewSession, BadEditsAndUnknownStrokesAreRefusedAndNothingIsWritten) {
  test::TempDir dir;
  const std::string path = CopyOfCalibratedSession(dir);
  {
    ReviewSession review(path);
    const int stroke = FoundStroke(Json::parse(review.SessionJson()));
    ASSERT_GE(stroke, 0);
    const int revision = Json::parse(review.FootprintJson(stroke))["revision"].get<int>();
    EXPECT_THROW(review.Edit(stroke, Json({{"revision", revision + 1}, {"action", "accept"}}).dump()), ReviewConflict);
    const auto error = [&](const std::string& request) {
      try {
        review.Edit(stroke, request);
      } catch (const ReviewConflict&) {
        return std::string("conflict");
      } catch (const Error& e) {
        return std::string(e.what());
      }
      return std::string();
    };
    EXPECT_THAT(error("not json"), HasSubstr("malformed request"));
    EXPECT_THAT(error("[1, 2]"), HasSubstr("malformed request: expected a JSON object"));
    EXPECT_THAT(error(Json({{"revision", revision}, {"action", "fly"}}).dump()), HasSubstr("unknown action 'fly'"));
    EXPECT_THAT(error(Json({{"revision", revision}, {"action", "move"}, {"vertex", 9}, {"u_mm", 0}, {"v_mm", 0}}).dump()),
                HasSubstr("an integer 1..8"));
    EXPECT_THAT(error(Json({{"revision", revision}, {"action", "move"}, {"vertex", 3}, {"u_mm", 80}, {"v_mm", 0}}).dump()),
                HasSubstr("outside the stroke"));
    EXPECT_THAT(error(Json({{"revision", revision}, {"action", "flag"}, {"note", std::string(2001, 'x')}}).dump()),
                HasSubstr("longer than 2000 bytes"));
    EXPECT_THROW(review.FootprintJson(100000), ReviewNotFound);
    EXPECT_THROW(review.CropPng(-1), ReviewNotFound);
    EXPECT_THROW(review.SheetPreviewJpeg(7), ReviewNotFound);
    EXPECT_EQ(review.UnfoldedEdits(), 0u);
    // The session's write lock is held while it is reviewed.
    EXPECT_THROW(ReviewSession second(path), Error);
  }
  EXPECT_TRUE(ReadLogWithCApi(path).empty());
}

TEST(ReviewSessionOptions, CheckNamesTheViolatedConstraint) {
  const auto error = [](const std::function<void(ReviewSessionOptions&)>& change) {
    return test::ErrorOf([&] {
      ReviewSessionOptions o;
      change(o);
      o.Check();
    });
  };
  EXPECT_EQ(error([](ReviewSessionOptions&) {}), "");
  EXPECT_THAT(error([](ReviewSessionOptions& o) { o.preview_max_px = 15; }), HasSubstr("preview_max_px must be >= 16"));
  EXPECT_THAT(error([](ReviewSessionOptions& o) { o.crop_px_per_mm = 0; }), HasSubstr("crop_px_per_mm must be > 0"));
  EXPECT_THAT(error([](ReviewSessionOptions& o) { o.max_distance_mm = 0; }), HasSubstr("max_distance_mm must be > 0"));
  EXPECT_THAT(error([](ReviewSessionOptions& o) { o.fold_max_delay_s = 0.1; }),
              HasSubstr("fold_max_delay_s must be >= fold_idle_s"));
}

}  // namespace
}  // namespace brushlab
