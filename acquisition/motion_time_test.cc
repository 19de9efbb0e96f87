#include "acquisition/motion_time.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <string>
#include <vector>

#include "datasets/error.h"

namespace brushlab {
namespace {

double Total(const std::vector<std::string>& lines, const MotionTimeOptions& options = {}) {
  const std::vector<double> seconds = EstimateLineSeconds(lines, options);
  return std::accumulate(seconds.begin(), seconds.end(), 0.0);
}

// From standstill to standstill at constant acceleration a: a long move
// takes L/v + v/a (v/a accelerating, v/a braking, minus the distance they
// cover at half speed), a short one 2 sqrt(L/a).
TEST(MotionTime, StraightMovesMatchTheKinematics) {
  MotionTimeOptions o;
  o.acceleration_mm_per_s2 = 500;
  EXPECT_NEAR(Total({"G0 X0 Y0 Z0", "G1 X100 F600"}, o), 100.0 / 10 + 10.0 / 500, 1e-9);
  EXPECT_NEAR(Total({"G0 X0 Y0 Z0", "G1 X0.1 F6000"}, o), 2 * std::sqrt(0.1 / 500), 1e-9);
  // Rapids at the rapid rate: 3000 mm/min = 50 mm/s.
  EXPECT_NEAR(Total({"G0 X0 Y0 Z0", "G0 X100"}, o), 100.0 / 50 + 50.0 / 500, 1e-9);
  // Inverse time: F30 is 1/30 min = 2 s at constant speed (5 mm/s here).
  EXPECT_NEAR(Total({"G0 X0 Y0 Z0", "G93 G1 X10 F30"}, o), 2.0 + 5.0 / 500, 1e-9);
  // Inches and relative moves.
  EXPECT_NEAR(Total({"G0 X0 Y0 Z0", "G20 G91 G1 X1 F60"}, o), 25.4 / 25.4 + 25.4 / 500, 1e-9);
  // Where the machine starts is unknown: the first move adds no travel.
  EXPECT_EQ(Total({"G0 X50 Y20"}, o), 0.0);
}

TEST(MotionTime, CollinearSegmentsRunAsOneMove) {
  std::vector<std::string> pieces = {"G0 X0 Y0 Z0", "F1200"};
  for (int i = 1; i <= 40; ++i) pieces.push_back("G1 X" + std::to_string(0.5 * i));
  EXPECT_NEAR(Total(pieces), Total({"G0 X0 Y0 Z0", "G1 X20 F1200"}), 1e-9);
}

// GRBL's junction deviation rule for a right angle: sin(θ/2) = 1/√2, so
// v² = a δ (1/√2) / (1 - 1/√2).
TEST(MotionTime, CornersSlowDownByJunctionDeviation) {
  const double x[3] = {1, 0, 0}, y[3] = {0, 1, 0}, back[3] = {-1, 0, 0};
  const double s = 1.0 / std::sqrt(2.0);
  EXPECT_NEAR(JunctionSpeed(x, y, 500, 0.01), std::sqrt(500 * 0.01 * s / (1 - s)), 1e-9);
  EXPECT_EQ(JunctionSpeed(x, back, 500, 0.01), 0.0);
  EXPECT_GT(JunctionSpeed(x, x, 500, 0.01), 1e6);
  // A zig-zag takes longer than the same length straight.
  std::vector<std::string> zigzag = {"G0 X0 Y0 Z0", "F3000"};
  for (int i = 1; i <= 20; ++i) {
    zigzag.push_back("G1 X" + std::to_string(i) + " Y" + std::to_string(i % 2));
  }
  const double length = 20 * std::sqrt(2.0);
  EXPECT_GT(Total(zigzag), length / 50.0 + 50.0 / 500);
}

TEST(MotionTime, DwellsAndPausesStopTheMachine) {
  const std::vector<double> seconds =
      EstimateLineSeconds({"G0 X0 Y0 Z0", "G1 X10 F600", "G4 P2.5", "G1 X20", "M0", "G1 X30",
                           "(a comment)", "M2"});
  ASSERT_EQ(seconds.size(), 8u);
  // Each move stops before the dwell or pause: it is a move on its own.
  const double one = 10.0 / 10 + 10.0 / 500;
  EXPECT_NEAR(seconds[1], one, 1e-9);
  EXPECT_NEAR(seconds[2], 2.5, 1e-12);
  EXPECT_NEAR(seconds[3], one, 1e-9);
  EXPECT_EQ(seconds[4], 0.0);
  EXPECT_NEAR(seconds[5], one, 1e-9);
  EXPECT_EQ(seconds[6], 0.0);
  EXPECT_EQ(seconds[7], 0.0);
}

TEST(MotionTime, TrapezoidWithEntryAndExitSpeeds) {
  // Enter at 10, leave at 0, nominal 10: only braking, 10/500 s over 0.1 mm.
  EXPECT_NEAR(TrapezoidSeconds(5.0, 10, 0, 10, 500), (5.0 - 0.1) / 10 + 10.0 / 500, 1e-12);
  EXPECT_EQ(TrapezoidSeconds(0.0, 0, 0, 10, 500), 0.0);
  MotionTimeOptions bad;
  bad.acceleration_mm_per_s2 = 0;
  EXPECT_THROW(bad.Check(), Error);
}

}  // namespace
}  // namespace brushlab
