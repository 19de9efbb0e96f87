#include "calibration/extraction/extraction_options.h"

#include <string>

#include <gtest/gtest.h>

#include "calibration/footprint_extraction.h"
#include "datasets/error.h"

namespace brushlab {
namespace {

// Every group's Check() refuses a value out of range and names the option.
TEST(ExtractionOptions, CheckNamesTheOptionItRefuses) {
  EXPECT_NO_THROW(ExtractionOptions().Check());
  const auto refused = [](auto change, const std::string& name) {
    ExtractionOptions o;
    change(o);
    try {
      o.Check();
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
      return;
    }
    ADD_FAILURE() << name << " not refused";
  };
  refused([](ExtractionOptions& o) { o.max_gap_sag_mm = 0; }, "max_gap_sag_mm");
  refused([](ExtractionOptions& o) { o.max_across_offset_mm = -1; }, "max_across_offset_mm");
  refused([](ExtractionOptions& o) { o.patch.lighting_start_percent = 100; }, "patch.lighting_start_percent");
  refused([](ExtractionOptions& o) { o.patch.lighting_inlier_band = 0; }, "patch.lighting_inlier_band");
  refused([](ExtractionOptions& o) { o.body.max_ink_threshold = 1.2; }, "body.max_ink_threshold");
  refused([](ExtractionOptions& o) { o.body.sides_row_step_px = 0; }, "body.sides_row_step_px");
  refused([](ExtractionOptions& o) { o.body.min_blur_fits = 0; }, "body.min_blur_fits");
  refused([](ExtractionOptions& o) { o.reference.end_skip = 0.5; }, "reference.end_skip");
  refused([](ExtractionOptions& o) { o.levels.body_start_percent = -1; }, "levels.body_start_percent");
  refused([](ExtractionOptions& o) { o.levels.tip_step_peak_fraction = 1.5; }, "levels.tip_step_peak_fraction");
  refused([](ExtractionOptions& o) { o.dark.other_step_far_mm = 0.1; }, "dark.other_step_far_mm");
  refused([](ExtractionOptions& o) { o.rays.count = 3; }, "rays.count");
  refused([](ExtractionOptions& o) { o.rays.region_margin_blurs = -1; }, "rays.region_margin_blurs");
  refused([](ExtractionOptions& o) { o.outline.min_points = 4; }, "outline.min_points");
  refused([](ExtractionOptions& o) { o.outline.refit_max_turn_cosine = 1.0; }, "outline.refit_max_turn_cosine");
  refused([](ExtractionOptions& o) { o.tip.row_step_px = 0; }, "tip.row_step_px");
  refused([](ExtractionOptions& o) { o.checks.doubt_bottom_mm = 0.1; }, "checks.doubt_bottom_mm");
  refused([](ExtractionOptions& o) { o.checks.quality_plan_weight = 2; }, "checks.quality_plan_weight");
}

}  // namespace
}  // namespace brushlab
