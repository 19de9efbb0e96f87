#include "planner/plan_file.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <hdf5.h>
#include <hdf5_hl.h>

#include <algorithm>
#include <fstream>

#include "datasets/error.h"
#include "datasets/h5.h"
#include "tests/hdf5_c_api.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

namespace c_api = test::c_api;

using ::testing::HasSubstr;

constexpr double kOriginX = 40.0, kOriginY = 50.0;

// A plan of two strokes (the second with a hole), with figures, an image,
// a program and the sheet; every value distinct, so that a value read from
// the wrong place shows.
PlanFileData SmallPlan() {
  PlanFileData plan;
  plan.text = "永";
  plan.character_source = "json file yong.json";
  plan.placements = {{150.0, 120.0, 90.0}};
  plan.model_file = "fresh.h5";
  plan.model_id = "model-1";
  plan.model_sha256 = std::string(64, 'c');
  plan.model_brush = "fresh";
  plan.method = "inside";
  plan.model_pressure_range_mm = {1.0, 15.0};
  plan.model_inclination_range_deg = {5.0, 50.0};
  plan.range_policy = "bound";
  plan.options = {{"step_mm", 0.5}, {"lambda_distance", 1.0}};
  for (int k = 0; k < 2; ++k) {
    StrokeTrajectory s;
    s.character = 0;
    s.stroke = k;
    s.part = k;
    s.outline = {Vec2(100 + k, 100), Vec2(140, 101 + k), Vec2(141, 120), Vec2(99, 119 - k)};
    if (k == 1) s.holes = {{Vec2(110, 105), Vec2(120, 105), Vec2(115, 112)}};
    s.median = {Vec2(102, 110 + k), Vec2(138, 111)};
    std::vector<std::array<double, 5>> poses;
    for (int i = 0; i < 3 + k; ++i) {
      PlannedSample p;
      p.medial.point = Vec2(103 + i, 110 + 0.1 * k);
      p.medial.arc_mm = 0.5 * i;
      p.medial.left_mm = 2.0 + 0.01 * i;
      p.medial.right_mm = 2.5;
      p.centre = Vec2(103.2 + i, 110.3);
      p.tool = Vec2(104.0 + i, 110.4 + k);
      p.heading_deg = 10.0 * i - 5.0 * k;
      p.matched_pressure_mm = 3.0 + 0.1 * i;
      p.matched_inclination_deg = 6.0 + i;
      p.pressure_mm = 2.5 + 0.1 * i;
      p.inclination_deg = 5.5 + i;
      p.outside_mm = 0.01 * i;
      p.out_of_range = i == 1;
      for (int v = 0; v < 8; ++v) p.footprint[static_cast<std::size_t>(v)] = Vec2(100 + 10 * k + i + 0.1 * v, 200 + v);
      s.samples.push_back(p);
      poses.push_back({p.tool.x() + kOriginX, p.tool.y() + kOriginY, 37.0 - p.pressure_mm, 1.5 * i, -2.0 * k});
    }
    plan.strokes.push_back(s);
    plan.poses.push_back(poses);
  }
  PlanFigures simulated;
  simulated.kind = "simulated";
  simulated.brush = "fresh";
  simulated.method = "inside";
  simulated.metrics.target_mm2 = 800.0;
  simulated.metrics.covered_mm2 = 760.0;
  simulated.metrics.outlying_mm2 = 40.0;
  plan.figures = {simulated};
  PlanImage image;
  image.name = "simulated";
  image.width_px = 4;
  image.height_px = 2;
  for (int i = 0; i < 24; ++i) image.rgb.push_back(static_cast<std::uint8_t>(10 * i));
  plan.images = {image};
  plan.gcode = "G21\nG90\n";
  plan.program = {{"G21", -1, false}, {"G1 X1", 0, false}, {"G4 P0.01", 0, true}, {"G4 P0.01", 1, true}};
  plan.has_sheet = true;
  plan.sheet_origin_x_mm = kOriginX;
  plan.sheet_origin_y_mm = kOriginY;
  plan.sheet_width_mm = 420.0;
  plan.sheet_height_mm = 297.0;
  return plan;
}

// What the file holds, through the HDF5 C API alone, at the names and
// shapes docs/schema.md documents.
TEST(PlanFile, HoldsTheDocumentedDatasetsThroughTheHdf5CApi) {
  test::TempDir dir;
  const std::string path = dir.File("plan.h5");
  const PlanFileData plan = SmallPlan();
  WritePlanFile(path, plan);
  const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  EXPECT_EQ(c_api::StringAttribute(path, "/", "schema"), "brushlab.plan");
  EXPECT_EQ(c_api::IntAttribute(path, "/", "schema_version"), 2);
  EXPECT_EQ(c_api::StringAttribute(path, "/", "text"), "永");
  EXPECT_EQ(c_api::StringAttribute(path, "/", "model_id"), "model-1");
  EXPECT_EQ(c_api::StringAttribute(path, "/", "method"), "inside");
  EXPECT_EQ(c_api::IntAttribute(path, "/strokes", "count"), 2);
  EXPECT_EQ(c_api::IntAttribute(path, "/strokes/1", "stroke"), 1);
  EXPECT_EQ(c_api::IntAttribute(path, "/strokes/1", "part"), 1);
  EXPECT_EQ(c_api::IntAttribute(path, "/", "samples_out_of_range"), 2);

  std::vector<std::uint64_t> shape;
  const std::vector<double> footprints = c_api::ReadDoubles(path, "/strokes/1/footprints", &shape);
  EXPECT_EQ(shape, (std::vector<std::uint64_t>{4, 8, 2}));
  for (std::size_t i = 0; i < 4; ++i) {
    for (std::size_t v = 0; v < 8; ++v) {
      EXPECT_EQ(footprints[16 * i + 2 * v], plan.strokes[1].samples[i].footprint[v].x());
      EXPECT_EQ(footprints[16 * i + 2 * v + 1], plan.strokes[1].samples[i].footprint[v].y());
    }
  }
  const std::vector<double> width = c_api::ReadDoubles(path, "/strokes/0/stroke_width_mm", &shape);
  EXPECT_EQ(shape, (std::vector<std::uint64_t>{3}));
  EXPECT_NEAR(width[2], 2.02 + 2.5, 1e-12);
  const std::vector<double> pressure = c_api::ReadDoubles(path, "/strokes/0/pressure_mm", &shape);
  EXPECT_EQ(pressure[1], 2.6);
  const std::vector<double> matched = c_api::ReadDoubles(path, "/strokes/0/matched_inclination_deg", &shape);
  EXPECT_EQ(matched[2], 8.0);
  const std::vector<double> poses = c_api::ReadDoubles(path, "/strokes/1/poses", &shape);
  EXPECT_EQ(shape, (std::vector<std::uint64_t>{4, 5}));
  EXPECT_EQ(poses[5 * 3 + 0], 107.0 + kOriginX);
  EXPECT_EQ(poses[5 * 3 + 4], -2.0);
  const std::vector<double> hole = c_api::ReadDoubles(path, "/strokes/1/holes/0", &shape);
  EXPECT_EQ(shape, (std::vector<std::uint64_t>{3, 2}));
  EXPECT_EQ(hole[5], 112.0);
  EXPECT_FALSE(c_api::Exists(path, "/strokes/0/holes"));
  const std::vector<double> outline = c_api::ReadDoubles(path, "/strokes/0/outline", &shape);
  EXPECT_EQ(shape, (std::vector<std::uint64_t>{4, 2}));
  EXPECT_EQ(outline[2], 140.0);
  EXPECT_EQ(c_api::StringAttribute(path, "/strokes/0/pressure_mm", "units"), "mm");
  EXPECT_EQ(c_api::StringAttribute(path, "/strokes/0/heading_deg", "units"), "deg");

  // The figures: a compound table, its coverage read by name.
  EXPECT_NEAR(c_api::ReadDoubleField(path, "/figures", "coverage")[0], 760.0 / 800.0, 1e-12);

  // The image: an HDF5 image (CLASS=IMAGE) of (H, W, 3) bytes.
  EXPECT_EQ(H5IMis_image(file, "/images/simulated"), 1);
  const std::vector<double> rgb = c_api::ReadDoubles(path, "/images/simulated", &shape);
  EXPECT_EQ(shape.size(), 3u);
  EXPECT_EQ(shape.back(), 3u);
  EXPECT_EQ(rgb[23], 230);
  EXPECT_EQ(rgb[3], 30);
  EXPECT_TRUE(c_api::Exists(path, "/gcode"));
  H5Fclose(file);
}

TEST(PlanFile, ReadsBackWhatWasWrittenWithTheToolPointsFromThePoses) {
  test::TempDir dir;
  const std::string path = dir.File("plan.h5");
  const PlanFileData plan = SmallPlan();
  WritePlanFile(path, plan);
  const PlanFileData back = ReadPlanFile(path);
  EXPECT_EQ(back.plan_id.size(), 36u);
  EXPECT_EQ(back.text, plan.text);
  EXPECT_EQ(back.character_source, plan.character_source);
  ASSERT_EQ(back.placements.size(), 1u);
  EXPECT_EQ(back.placements[0].size_mm, 90.0);
  EXPECT_EQ(back.model_sha256, plan.model_sha256);
  EXPECT_EQ(back.range_policy, "bound");
  EXPECT_EQ(back.model_pressure_range_mm.max, 15.0);
  ASSERT_EQ(back.strokes.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const StrokeTrajectory& a = plan.strokes[k];
    const StrokeTrajectory& b = back.strokes[k];
    EXPECT_EQ(b.stroke, a.stroke);
    EXPECT_EQ(b.part, a.part);
    EXPECT_EQ(b.outline, a.outline);
    EXPECT_EQ(b.holes, a.holes);
    EXPECT_EQ(b.median, a.median);
    ASSERT_EQ(b.samples.size(), a.samples.size());
    for (std::size_t i = 0; i < a.samples.size(); ++i) {
      const PlannedSample& p = a.samples[i];
      const PlannedSample& q = b.samples[i];
      EXPECT_EQ(q.centre, p.centre);
      EXPECT_NEAR((q.tool - p.tool).norm(), 0.0, 1e-12) << "the poses less the sheet's origin";
      EXPECT_EQ(q.pressure_mm, p.pressure_mm);
      EXPECT_EQ(q.inclination_deg, p.inclination_deg);
      EXPECT_EQ(q.heading_deg, p.heading_deg);
      EXPECT_NEAR(q.medial.width_mm(), p.medial.width_mm(), 1e-12);
      EXPECT_EQ(q.out_of_range, p.out_of_range);
      EXPECT_EQ(q.footprint, p.footprint);
    }
  }
  EXPECT_EQ(back.poses, plan.poses);
  // The planner's options (/options), whatever order the file lists them in:
  // a refined plan, read from its parent's file, keeps them.
  auto sorted = [](std::vector<std::pair<std::string, double>> v) {
    std::sort(v.begin(), v.end());
    return v;
  };
  EXPECT_EQ(sorted(back.options), sorted(plan.options));
  ASSERT_EQ(back.figures.size(), 1u);
  EXPECT_NEAR(back.figures[0].metrics.coverage(), 0.95, 1e-12);
  ASSERT_EQ(back.program.size(), 4u);
  EXPECT_TRUE(back.program[3].ends_stroke);
  EXPECT_EQ(back.program[3].stroke, 1);
  // The G-code is kept for other tools (read through the HDF5 C API
  // above); ReadPlanFile does not read it back.
  ASSERT_EQ(back.images.size(), 1u);
  EXPECT_EQ(back.images[0].rgb, plan.images[0].rgb);
  EXPECT_TRUE(back.has_sheet);
  EXPECT_EQ(back.sheet_width_mm, 420.0);
  EXPECT_FALSE(back.writing.has_value());
}

// The corner pause: each sample's dwell in /strokes/<k>/dwell_s (seconds),
// read by the HDF5 C API; a file another tool wrote without it (as files
// before it were) reads as no pause, and one whose dwell it set reads as set.
TEST(PlanFile, TheCornerPauseRoundTripsThroughTheHdf5CApi) {
  test::TempDir dir;
  const std::string path = dir.File("plan.h5");
  PlanFileData plan = SmallPlan();
  plan.strokes[1].samples[2].dwell_s = 0.75;
  WritePlanFile(path, plan);
  std::vector<std::uint64_t> shape;
  EXPECT_EQ(c_api::ReadDoubles(path, "/strokes/1/dwell_s", &shape),
            (std::vector<double>{0.0, 0.0, 0.75, 0.0}));
  EXPECT_EQ(shape, (std::vector<std::uint64_t>{4}));
  EXPECT_EQ(c_api::ReadDoubles(path, "/strokes/0/dwell_s"), (std::vector<double>{0.0, 0.0, 0.0}));
  EXPECT_EQ(c_api::StringAttribute(path, "/strokes/1/dwell_s", "units"), "s");
  EXPECT_EQ(ReadPlanFile(path).strokes[1].samples[2].dwell_s, 0.75);

  const auto rewrite_dwell = [&](const std::vector<double>* dwell) {
    const hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    if (H5Lexists(file, "/strokes/1/dwell_s", H5P_DEFAULT) > 0) {
      EXPECT_GE(H5Ldelete(file, "/strokes/1/dwell_s", H5P_DEFAULT), 0);
    }
    if (dwell != nullptr) {
      const hsize_t n = dwell->size();
      EXPECT_GE(H5LTmake_dataset_double(file, "/strokes/1/dwell_s", 1, &n, dwell->data()), 0);
    }
    H5Fclose(file);
  };
  rewrite_dwell(nullptr);
  const PlanFileData old = ReadPlanFile(path);
  for (const PlannedSample& p : old.strokes[1].samples) EXPECT_EQ(p.dwell_s, 0.0);
  const std::vector<double> set = {0.0, 1.25, 0.0, 0.0};
  rewrite_dwell(&set);
  const PlanFileData back = ReadPlanFile(path);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_EQ(back.strokes[1].samples[i].dwell_s, set[i]);
  const std::vector<double> negative = {0.0, -1.0, 0.0, 0.0};
  rewrite_dwell(&negative);
  try {
    ReadPlanFile(path);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("plan.h5: /strokes/1/dwell_s: sample 1 has a negative"));
  }
  const std::vector<double> short_dwell = {0.0, 1.0};
  rewrite_dwell(&short_dwell);
  try {
    ReadPlanFile(path);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("plan.h5: /strokes/1: datasets of different lengths"));
  }
}

TEST(PlanFile, BadFilesAreRefusedNamingTheFile) {
  test::TempDir dir;
  const std::string path = dir.File("plan.h5");
  WritePlanFile(path, SmallPlan());
  try {
    WritePlanFile(path, SmallPlan());
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("plan.h5: exists"));
  }
  EXPECT_NO_THROW(WritePlanFile(path, SmallPlan(), /*replace=*/true));
  std::ofstream(dir.File("text.h5")) << "not HDF5";
  try {
    ReadPlanFile(dir.File("text.h5"));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("text.h5: not an HDF5 file"));
  }
  EXPECT_THROW(ReadPlanFile(dir.File("none.h5")), Error);
  {
    h5::File file = h5::File::Open(path, h5::File::Access::kReadWrite);
    file.SetAttribute("schema_version", static_cast<std::int64_t>(99));
  }
  try {
    ReadPlanFile(path);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("newer brushlab"));
  }
  {
    h5::File file = h5::File::Open(path, h5::File::Access::kReadWrite);
    file.SetAttribute("schema", "brushlab.session");
  }
  try {
    ReadPlanFile(path);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("not a brushlab plan file"));
  }
  // --force replaces only a plan file.
  try {
    WritePlanFile(path, SmallPlan(), true);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("is a brushlab.session file"));
  }
  // Poses of another length than the samples.
  const std::string short_poses = dir.File("short_poses.h5");
  WritePlanFile(short_poses, SmallPlan());
  {
    h5::File file = h5::File::Open(short_poses, h5::File::Access::kReadWrite);
    file.OpenGroup("/strokes/1").Remove("poses");
    file.OpenGroup("/strokes/1").Write<double>("poses", {2, 5}, std::vector<double>(10, 0.0), "mm");
  }
  try {
    ReadPlanFile(short_poses);
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("short_poses.h5: /strokes/1/poses: 2 poses for 4 samples"));
  }
}

}  // namespace
}  // namespace brushlab
