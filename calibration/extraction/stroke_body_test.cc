#include "calibration/extraction/stroke_body.h"

#include <cmath>
#include <cstdint>

#include <gtest/gtest.h>

#include "calibration/extraction/synthetic_patch.h"

namespace brushlab::extraction {
namespace {

using testing::DrawPatch;
using testing::SyntheticStroke;

std::uint8_t At(const cv::Mat& mask, const Patch& p, double u, double v) {
  return mask.at<std::uint8_t>(static_cast<int>(std::lround(p.Row(v))), static_cast<int>(std::lround(p.Col(u))));
}

TEST(SegmentStroke, TheStrokesInkWithoutItsReferenceLine) {
  const SyntheticStroke d;
  const Patch p = DrawPatch(d);
  FlagCollector flags;
  const StrokeBody body = SegmentStroke(p, d.Stroke(), BodyOptions(), &flags);
  ASSERT_FALSE(flags.missing()) << flags.why();
  EXPECT_EQ(flags.bits(), 0u) << flags.why();
  EXPECT_TRUE(At(body.body, p, d.body_u_mm, -10.0));
  EXPECT_TRUE(At(body.body, p, d.body_u_mm, d.v_wide_mm + 0.5 * d.front_mm));
  EXPECT_FALSE(At(body.body, p, d.body_u_mm + 0.5 * d.body_width_mm + 0.3, -10.0));
  // The reference line is ink, not the stroke's.
  EXPECT_TRUE(At(body.ink, p, 7.0, d.reference_v_mm));
  EXPECT_FALSE(At(body.body, p, 7.0, d.reference_v_mm));
  // Distance from the body's edge: on the centre line, half its width
  // (less the blurred edge Otsu's threshold, darker than half-way, cuts
  // off).
  const float centre = body.body_distance.at<float>(static_cast<int>(std::lround(p.Row(-10.0))),
                                                    static_cast<int>(std::lround(p.Col(d.body_u_mm))));
  EXPECT_LT(centre, 0.5 * d.body_width_mm * d.s + 0.5);
  EXPECT_GT(centre, 0.5 * d.body_width_mm * d.s - 3.0);
}

TEST(SegmentStroke, CutsAnotherStrokesInkRunningOnFromTheFront) {
  SyntheticStroke d;
  // The next row's stroke, 1 mm wide, touching the footprint's front.
  const double front = d.v_wide_mm + d.front_mm;
  d.others.push_back({{{-0.4, front - 0.2}, {0.6, front - 0.2}, {0.6, 5.5}, {-0.4, 5.5}}, d.body_level});
  const Patch p = DrawPatch(d);
  FlagCollector flags;
  const StrokeBody body = SegmentStroke(p, d.Stroke(), BodyOptions(), &flags);
  ASSERT_FALSE(flags.missing());
  EXPECT_EQ(flags.bits(), kFlagTouchesOtherInk);
  EXPECT_NE(flags.why().find("cut at a neck"), std::string::npos) << flags.why();
  EXPECT_TRUE(At(body.ink, p, 0.1, front + 2.0));
  EXPECT_FALSE(At(body.body, p, 0.1, front + 2.0));
  EXPECT_TRUE(At(body.body, p, d.body_u_mm, d.v_wide_mm + 0.5 * d.front_mm));
}

TEST(SegmentStroke, MissingWithoutInkOnTheCorridor) {
  SyntheticStroke d;
  d.body_u_mm = 4.5;  // off the planned path by more than the corridor
  d.body_width_mm = 1.0;
  d.reference = false;
  const Patch p = DrawPatch(d);
  FlagCollector flags;
  SegmentStroke(p, d.Stroke(), BodyOptions(), &flags);
  EXPECT_TRUE(flags.missing());
  EXPECT_EQ(flags.why(), "no ink on the planned stroke");
}

TEST(FindBodySides, CentreLineWidthAndStraightSides) {
  for (const double blur : {0.5, 1.2, 2.5}) {
    SyntheticStroke d;
    d.blur_px = blur;
    d.noise = 0.01;
    const Patch p = DrawPatch(d);
    FlagCollector flags;
    const StrokeBody body = SegmentStroke(p, d.Stroke(), BodyOptions(), &flags);
    const BodySides sides = FindBodySides(p, body, d.Stroke(), BodyOptions(), &flags);
    ASSERT_FALSE(flags.missing()) << flags.why();
    EXPECT_NEAR(sides.u_path_mm, d.body_u_mm, 0.01) << blur;
    EXPECT_NEAR(sides.full_width_px, d.body_width_mm * d.s, 0.3) << blur;
    // The sides (where the footprint's outer step is put) to 0.02 mm.
    const double row = p.Row(-8.0);
    EXPECT_NEAR(sides.left.at0 + sides.left.slope * row, p.Col(d.body_u_mm - 0.5 * d.body_width_mm), 0.3) << blur;
    EXPECT_NEAR(sides.right.at0 + sides.right.slope * row, p.Col(d.body_u_mm + 0.5 * d.body_width_mm), 0.3) << blur;
    EXPECT_NEAR(sides.left.slope, 0.0, 0.01);
    EXPECT_NEAR(sides.right.slope, 0.0, 0.01);
    EXPECT_GE(sides.edges.size(), 40u);
  }
}

TEST(FindBodySides, SlantedSidesOfAStrokeOffItsPath) {
  SyntheticStroke d;
  d.reference = false;
  d.draw_stroke = false;  // only the slanted body
  d.others.push_back({{{-1.2, -20}, {0.8, -20}, {2.2, -2}, {0.2, -2}}, d.body_level});
  const Patch p = DrawPatch(d);
  FlagCollector flags;
  const StrokeBody body = SegmentStroke(p, d.Stroke(), BodyOptions(), &flags);
  const BodySides sides = FindBodySides(p, body, d.Stroke(), BodyOptions(), &flags);
  ASSERT_FALSE(flags.missing()) << flags.why();
  // Sides u = -1.2 + (v + 20) / 18 * 1.4 and 2 mm to the right: slope
  // 1.4 / 18 column per row.
  EXPECT_NEAR(sides.left.slope, 1.4 / 18.0, 2e-3);
  EXPECT_NEAR(sides.right.slope, 1.4 / 18.0, 2e-3);
  EXPECT_NEAR(sides.full_width_px, 2.0 * d.s, 0.3);
}

TEST(MeasureBlur, TheDrawnBlur) {
  for (const double blur : {0.6, 1.2, 2.0, 3.0}) {
    SyntheticStroke d;
    d.blur_px = blur;
    d.noise = 0.005;
    const Patch p = DrawPatch(d);
    FlagCollector flags;
    const StrokeBody body = SegmentStroke(p, d.Stroke(), BodyOptions(), &flags);
    const BodySides sides = FindBodySides(p, body, d.Stroke(), BodyOptions(), &flags);
    const Blur measured = MeasureBlur(p, sides, BodyOptions(), &flags);
    ASSERT_FALSE(flags.missing()) << flags.why();
    EXPECT_NEAR(measured.photo_px, d.EffectiveBlurPx(), 0.05 + 0.03 * d.EffectiveBlurPx()) << blur;
    EXPECT_EQ(measured.u_px, measured.photo_px);  // the identity blur scale
    EXPECT_EQ(measured.max_px, std::max(measured.u_px, measured.v_px));
  }
}

}  // namespace
}  // namespace brushlab::extraction
