// The virtual robot's writing with a brush given as a profile: its ink is
// where that brush truly prints (here, beside its axis).

#include <gtest/gtest.h>

#include "acquisition/virtual/virtual_brush.h"
#include "planner/plan_program.h"

namespace brushlab {
namespace {

// The ink's mean x over the mask, sheet frame, mm.
double MeanX(const Mask& mask) {
  double sum = 0.0;
  std::int64_t n = 0;
  for (int r = 0; r < mask.frame.height_px; ++r) {
    for (int c = 0; c < mask.frame.width_px; ++c) {
      if (mask.pixels[static_cast<std::size_t>(r) * mask.frame.width_px + c] == 0) continue;
      sum += mask.frame.SheetFromPixel(c, r).x();
      ++n;
    }
  }
  return n > 0 ? sum / static_cast<double>(n) : 0.0;
}

TEST(WritingBrush, AGivenProfileIsTheBrushThatPrints) {
  // A straight stroke travelling +y: the brush's right is +x.
  VirtualInk ink;
  InkTrace trace;
  trace.stroke = 0;
  for (int k = 0; k <= 40; ++k) {
    ContactSample s;
    s.x_mm = 100.0;
    s.y_mm = 100.0 + k;
    s.pressure_mm = 3.0;
    s.inclination_deg = 10.0;
    s.heading_deg = 90.0;
    trace.samples.push_back(s);
  }
  ink.traces.push_back(trace);
  RasterFrame frame;
  frame.min_x_mm = 80.0;
  frame.max_y_mm = 160.0;
  frame.px_per_mm = 20.0;
  frame.width_px = 800;
  frame.height_px = 1400;

  VirtualWritingOptions centred;
  centred.brush = "fresh";
  VirtualWritingOptions offset = centred;
  BrushProfile profile = LoadBrushProfile("fresh");
  profile.geometry.offset_u_mm = 0.4;
  profile.geometry.offset_u_per_pressure = 0.02;
  offset.profile = profile;
  const double truth = SidewaysOffsetMm(profile, 3.0, 10.0);
  ASSERT_NEAR(truth, 0.46, 1e-12);

  EXPECT_EQ(WritingBrush(centred).geometry.offset_u_mm, 0.0);
  EXPECT_EQ(WritingBrush(offset).geometry.offset_u_mm, 0.4);
  const Mask a = InkOnRaster(ink, frame, centred).ink;
  const Mask b = InkOnRaster(ink, frame, offset).ink;
  ASSERT_GT(a.Count(), 1000);
  // The same contact moved sideways by the brush's true offset (to one
  // pixel's accuracy of the two masks' means).
  EXPECT_NEAR(MeanX(b) - MeanX(a), truth, 0.02);
  EXPECT_NEAR(b.AreaMm2(), a.AreaMm2(), 0.02 * a.AreaMm2());
}

}  // namespace
}  // namespace brushlab
