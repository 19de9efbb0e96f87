// The randomised benchmark families: a photo is a pure function of its
// name, the splits never share a photo, the draws stay in their ranges, and
// the same photo renders to the same pixels.

#include "calibration/benchmark_families.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "acquisition/grid_plan.h"
#include "acquisition/virtual/synthetic_ink.h"
#include "datasets/error.h"

namespace brushlab {
namespace {

TEST(BenchmarkFamilies, APhotoIsAPureFunctionOfItsName) {
  for (const std::string& family : BenchmarkFamilyNames()) {
    const DrawnPhoto a = DrawBenchmarkPhoto(family, BenchmarkSplit::kHeldOut, 3);
    const DrawnPhoto b = DrawBenchmarkPhoto(family, BenchmarkSplit::kHeldOut, 3);
    EXPECT_EQ(a.Describe(), b.Describe());
    EXPECT_EQ(a.seed, b.seed);
    EXPECT_EQ(a.photo.seed, a.seed);
    EXPECT_NE(a.Describe(), DrawBenchmarkPhoto(family, BenchmarkSplit::kHeldOut, 4).Describe()) << family;
    EXPECT_NE(a.Describe(), DrawBenchmarkPhoto(family, BenchmarkSplit::kTune, 3).Describe()) << family;
  }
}

TEST(BenchmarkFamilies, SplitsShareNoSeed) {
  for (const std::string& family : BenchmarkFamilyNames()) {
    std::set<std::uint64_t> tune, held_out;
    for (int i = 0; i < 2000; ++i) {
      tune.insert(BenchmarkPhotoSeed(family, BenchmarkSplit::kTune, i));
      held_out.insert(BenchmarkPhotoSeed(family, BenchmarkSplit::kHeldOut, i));
    }
    EXPECT_EQ(tune.size(), 2000u);
    EXPECT_EQ(held_out.size(), 2000u);
    for (std::uint64_t seed : tune) ASSERT_EQ(held_out.count(seed), 0u) << family;
  }
  // And the families do not share one either.
  EXPECT_NE(BenchmarkPhotoSeed("ink", BenchmarkSplit::kTune, 0),
            BenchmarkPhotoSeed("paper", BenchmarkSplit::kTune, 0));
}

// What each family draws stays in the ranges its description gives; the
// rest is the default look.
TEST(BenchmarkFamilies, DrawsStayInTheirRanges) {
  const PhotoOptions base;
  for (int i = 0; i < 40; ++i) {
    for (BenchmarkSplit split : {BenchmarkSplit::kTune, BenchmarkSplit::kHeldOut}) {
      const DrawnPhoto sharp = DrawBenchmarkPhoto("sharp", split, i);
      EXPECT_GE(sharp.photo.blur_sigma_px, 0.3);
      EXPECT_LE(sharp.photo.blur_sigma_px, 0.7);
      EXPECT_GE(sharp.photo.sensor_supersampling, 1);
      EXPECT_LE(sharp.photo.sensor_supersampling, 2);
      const double mp = sharp.photo.width_px * sharp.photo.height_px / 1e6;
      EXPECT_GE(mp, 11.9);
      EXPECT_LE(mp, 24.1);
      EXPECT_EQ(sharp.photo.tilt_deg, base.tilt_deg);

      const DrawnPhoto soft = DrawBenchmarkPhoto("soft", split, i);
      EXPECT_GE(soft.photo.blur_sigma_px, 1.5);
      EXPECT_LE(soft.photo.blur_sigma_px, 3.0);

      const DrawnPhoto camera = DrawBenchmarkPhoto("camera", split, i);
      EXPECT_LE(camera.photo.tilt_deg, 35.0);
      const double camera_mp = camera.photo.width_px * camera.photo.height_px / 1e6;
      EXPECT_GE(camera_mp, 11.9);
      EXPECT_LE(camera_mp, 45.1);
      EXPECT_EQ(camera.photo.blur_sigma_px, base.blur_sigma_px);
      EXPECT_EQ(camera.photo.k1, 0.0);

      // The corner's radial displacement, as a fraction of its radius, from
      // OpenCV's model at the corner's normalised radius.
      const DrawnPhoto lens = DrawBenchmarkPhoto("lens", split, i);
      const PhotoOptions& o = lens.photo;
      const double half_w = 0.5 * o.sensor_width_mm / o.focal_length_mm;
      const double r2 = half_w * half_w * (1.0 + std::pow(double(o.height_px) / o.width_px, 2));
      const double corner = o.k1 * r2 + o.k2 * r2 * r2 + o.k3 * r2 * r2 * r2;
      EXPECT_GE(corner, -0.025 - 1e-9);
      EXPECT_LE(corner, 0.01 + 1e-9);
      EXPECT_LE(std::abs(o.p1), 0.001);
      EXPECT_LE(std::abs(o.p2), 0.001);
      EXPECT_GE(o.focal_length_mm, 16.0);
      EXPECT_LE(o.focal_length_mm, 35.0);
      EXPECT_EQ(o.tilt_deg, base.tilt_deg);

      const DrawnPhoto paper = DrawBenchmarkPhoto("paper", split, i);
      EXPECT_GE(paper.photo.cockle_amplitude_mm, 0.0);
      EXPECT_LE(paper.photo.cockle_amplitude_mm, 0.6);
      EXPECT_EQ(paper.photo.k1, 0.0);

      const DrawnPhoto ink = DrawBenchmarkPhoto("ink", split, i);
      EXPECT_GE(ink.brush.ink.halo_mm, 0.1);
      EXPECT_LE(ink.brush.ink.halo_mm, 0.5);
      EXPECT_GT(ink.brush.ink.dwell_mottle, 0.0);
      EXPECT_EQ(ink.photo.width_px, base.width_px);

      const DrawnPhoto mixed = DrawBenchmarkPhoto("mixed", split, i);
      EXPECT_GT(mixed.brush.ink.halo_mm, 0.0);
      EXPECT_LE(mixed.photo.tilt_deg, 35.0);
      EXPECT_GE(mixed.sheet, 0);
      EXPECT_LE(mixed.sheet, 2);
    }
  }
  EXPECT_THROW(DrawBenchmarkPhoto("blurry", BenchmarkSplit::kTune, 0), Error);
  EXPECT_THROW(DrawBenchmarkPhoto("ink", BenchmarkSplit::kTune, -1), Error);
}

TEST(BenchmarkFamilies, BrushFamilySplitsAboutHalfItsTips) {
  int split = 0;
  for (int i = 0; i < 100; ++i) {
    if (DrawBenchmarkPhoto("brush", BenchmarkSplit::kTune, i).brush.geometry.split_depth > 0) ++split;
  }
  EXPECT_GT(split, 30);
  EXPECT_LT(split, 70);
}

// Leaving an effect out of a mixed photo puts that effect back at the
// default look and leaves every other drawn parameter as it was: the same
// photo, less one effect.
TEST(BenchmarkFamilies, LeavingAnEffectOutChangesThatEffectAlone) {
  const PhotoOptions base;
  const BrushProfile fresh = ShippedBrushProfile("fresh");
  for (int i = 0; i < 20; ++i) {
    const DrawnPhoto all = DrawBenchmarkPhoto("mixed", BenchmarkSplit::kTune, i);
    const DrawnPhoto no_brush = DrawBenchmarkPhoto("mixed", BenchmarkSplit::kTune, i, {"brush"});
    EXPECT_EQ(no_brush.brush.geometry.tip_exponent, fresh.geometry.tip_exponent);
    EXPECT_EQ(no_brush.brush.geometry.split_depth, fresh.geometry.split_depth);
    EXPECT_EQ(no_brush.brush.geometry.max_width_mm, fresh.geometry.max_width_mm);
    EXPECT_EQ(no_brush.brush.ink.halo_mm, all.brush.ink.halo_mm);
    EXPECT_EQ(no_brush.photo.tilt_deg, all.photo.tilt_deg);
    EXPECT_EQ(no_brush.photo.k1, all.photo.k1);
    EXPECT_EQ(no_brush.sheet, all.sheet);

    const DrawnPhoto flat = DrawBenchmarkPhoto("mixed", BenchmarkSplit::kTune, i, {"cockle", "lens", "camera"});
    EXPECT_EQ(flat.photo.cockle_amplitude_mm, 0.0);
    EXPECT_EQ(flat.photo.k1, 0.0);
    EXPECT_EQ(flat.photo.k2, 0.0);
    EXPECT_EQ(flat.photo.p1, 0.0);
    EXPECT_EQ(flat.photo.tilt_deg, base.tilt_deg);
    EXPECT_EQ(flat.photo.blur_sigma_px, all.photo.blur_sigma_px);
    EXPECT_EQ(flat.photo.noise_sigma, all.photo.noise_sigma);
    EXPECT_EQ(flat.photo.width_px, all.photo.width_px);
    EXPECT_EQ(flat.brush.geometry.tip_exponent, all.brush.geometry.tip_exponent);
  }
  EXPECT_THROW(DrawBenchmarkPhoto("mixed", BenchmarkSplit::kTune, 0, {"dust"}), Error);
  EXPECT_THROW(DrawBenchmarkPhoto("ink", BenchmarkSplit::kTune, 0, {"brush"}), Error);
  FamilyRunOptions options;
  options.without = {"dust"};
  EXPECT_THROW(options.Check(), Error);
}

// The same drawn photo, rendered twice (at a small size, to be quick),
// gives the same pixels; another index does not.
TEST(BenchmarkFamilies, TheSamePhotoRendersTheSamePixels) {
  const Plan plan = MakeGridPlan(GridOptions(), LayoutOptions());
  const auto render = [&](int index) {
    DrawnPhoto p = DrawBenchmarkPhoto("mixed", BenchmarkSplit::kHeldOut, index);
    p.photo.width_px = 900;
    p.photo.height_px = 600;
    p.photo.sensor_supersampling = 1;
    return RenderSheetPhoto(plan.sheets[p.sheet], SynthesizePlanInk(plan, p.sheet), p.brush, p.photo)
        .image.pixels;
  };
  const std::vector<std::uint8_t> a = render(1);
  EXPECT_EQ(a, render(1));
  EXPECT_NE(a, render(2));
}

TEST(BenchmarkFamilies, SplitNamesRoundTrip) {
  for (BenchmarkSplit s : {BenchmarkSplit::kTune, BenchmarkSplit::kHeldOut}) {
    EXPECT_EQ(StringToBenchmarkSplit(BenchmarkSplitToString(s)), s);
  }
  EXPECT_THROW(StringToBenchmarkSplit("test"), Error);
}

}  // namespace
}  // namespace brushlab
