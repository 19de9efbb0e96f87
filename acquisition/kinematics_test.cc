#include "acquisition/kinematics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "tests/test_support.h"

namespace brushlab {
namespace {


// The axis a stroke needs, written out independently of the A/B formulas:
// the handle leans by θ from the vertical towards the direction of travel.
Axis3 ExpectedAxis(double theta_deg, double phi_deg) {
  const double t = theta_deg * std::numbers::pi / 180, p = phi_deg * std::numbers::pi / 180;
  return {std::sin(t) * std::cos(p), std::sin(t) * std::sin(p), std::cos(t)};
}

TEST(Kinematics, RollPitchProduceTheStrokesBrushAxis) {
  std::uniform_real_distribution<double> theta(0.0, 60.0), phi(-180.0, 180.0);
  for (int i = 0; i < 1000; ++i) {
    const double t = theta(test::Rng()), p = phi(test::Rng());
    const Axis3 axis = BrushAxis(RollPitchFor(t, p));
    const Axis3 want = ExpectedAxis(t, p);
    EXPECT_NEAR(axis.x, want.x, 1e-12);
    EXPECT_NEAR(axis.y, want.y, 1e-12);
    EXPECT_NEAR(axis.z, want.z, 1e-12);
    EXPECT_NEAR(InclinationDeg(axis), t, 1e-9);
    if (t > 1e-3) {
      EXPECT_NEAR(std::remainder(LeanAzimuthDeg(axis) - p, 360.0), 0.0, 1e-9);
    }
  }
}

TEST(Kinematics, SignsOfTheAxesForTheGrid) {
  // Travel along +y (the grid's strokes): a pure roll, negative, the handle
  // leaning to +y; no pitch.
  RollPitch ab = RollPitchFor(30, 90);
  EXPECT_NEAR(ab.roll_deg, -30, 1e-12);
  EXPECT_NEAR(ab.pitch_deg, 0, 1e-12);
  EXPECT_GT(BrushAxis(ab).y, 0.0);
  // Travel along +x: a pure pitch, positive, the handle leaning to +x.
  ab = RollPitchFor(30, 0);
  EXPECT_NEAR(ab.roll_deg, 0, 1e-12);
  EXPECT_NEAR(ab.pitch_deg, 30, 1e-12);
  EXPECT_GT(BrushAxis(ab).x, 0.0);
  // Vertical brush.
  ab = RollPitchFor(0, 123);
  EXPECT_NEAR(ab.roll_deg, 0, 1e-12);
  EXPECT_NEAR(ab.pitch_deg, 0, 1e-12);
}

TEST(Kinematics, PressureLowersTheToolPointBelowTouch) {
  const double length = 40;
  for (double t : {5.0, 20.0, 50.0}) {
    const double touch = ToolPointZ(0, t, length);
    EXPECT_NEAR(touch, length * std::cos(t * std::numbers::pi / 180), 1e-12);
    EXPECT_NEAR(touch - ToolPointZ(7.5, t, length), 7.5, 1e-12);
    // The undeformed tip at touch lies exactly on the paper (z = 0).
    const Axis3 axis = BrushAxis(RollPitchFor(t, 90));
    EXPECT_NEAR(touch - length * axis.z, 0.0, 1e-12);
  }
}

}  // namespace
}  // namespace brushlab
