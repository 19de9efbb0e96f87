// The origin across against the robot's true stops: footprints drawn by a
// brush whose offset is a smooth function of pressure and inclination, each
// stroke shifted across by a known random amount, their bodies measured
// with a small error; the origin moved towards each body must put the
// footprints where they are from the true tool point, a body far off must
// be left out, and too few bodies or no robot's scatter leave the
// registered path.

#include "calibration/across_origin.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "calibration/footprint_extraction.h"
#include "datasets/error.h"

namespace brushlab {
namespace {

// The brush's offset to the right of travel, mm (curved in pressure).
double TrueOffset(double d, double t) { return 0.2 + 0.01 * d + 0.003 * t + 0.0004 * d * d; }

struct Drawn {
  std::vector<PlannedStroke> strokes;
  std::vector<FootprintExtraction> extracted;
  // Per stroke: the robot's true shift across, mm.
  std::vector<double> shift_mm;
};

// One sheet of the default grid's pressures at three inclinations, strokes
// drawn along +y; each footprint a box 2 mm wide about the brush's offset,
// measured from the registered path (the robot's shift in it), its body's
// centre line measured with `measurement_mm` of error.
Drawn DrawSheet(std::uint64_t seed, double repeat_mm, double measurement_mm) {
  std::mt19937_64 random(seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  Drawn out;
  for (double t : {20.0, 25.0, 30.0}) {
    for (int d = 1; d <= 15; ++d) {
      PlannedStroke s;
      s.stroke = static_cast<std::int32_t>(out.strokes.size());
      s.pressure_mm = d;
      s.inclination_deg = t;
      s.x_mm = 20.0 * s.stroke;
      s.y_mm = 100.0;
      s.direction_deg = 90.0;
      s.role = StrokeRole::kGrid;
      const double shift = repeat_mm * unit(random);
      const double u = TrueOffset(d, t) + shift;
      FootprintExtraction e;
      e.stroke = s.stroke;
      e.found = true;
      for (int k = 0; k < 8; ++k) e.vertices[k] = {u + (k < 4 ? -1.0 : 1.0), -2.0 + 0.5 * k};
      e.outline = {{u - 1.0, 0.0}, {u + 1.0, 0.0}};
      e.dwell_x_mm = s.x_mm;
      e.dwell_y_mm = s.y_mm;
      e.body_centre_offset_mm = u + measurement_mm * unit(random);
      out.strokes.push_back(s);
      out.extracted.push_back(e);
      out.shift_mm.push_back(shift);
    }
  }
  return out;
}

// RMS over the footprints of the error of their centre across against the
// brush's true offset (from the true tool point), mm.
double CentreError(const Drawn& drawn) {
  double sum = 0.0;
  for (std::size_t i = 0; i < drawn.strokes.size(); ++i) {
    const FootprintExtraction& e = drawn.extracted[i];
    const double centre = 0.5 * (e.vertices[2].u + e.vertices[6].u);
    const double error = centre - TrueOffset(drawn.strokes[i].pressure_mm, drawn.strokes[i].inclination_deg);
    sum += error * error;
  }
  return std::sqrt(sum / static_cast<double>(drawn.strokes.size()));
}

TEST(AcrossOrigin, TakesTheRobotsScatterOut) {
  Drawn drawn = DrawSheet(1, 0.02, 0.005);
  const double before = CentreError(drawn);
  EXPECT_GT(before, 0.012);
  const AcrossOriginSummary s = PlaceOriginAcross(drawn.strokes, 0.02, {}, &drawn.extracted);
  ASSERT_TRUE(s.applied) << s.reason;
  EXPECT_EQ(s.strokes, 45);
  EXPECT_GT(s.weight, 0.8);
  // What is left: the bodies' measurement and the fit's share of the
  // shifts (six terms over 45 strokes: about 0.4 of them).
  EXPECT_LT(CentreError(drawn), 0.5 * before);
  EXPECT_LT(CentreError(drawn), 0.011);
  // The dwell moved across (+u = +x for +y travel) by the origin's move.
  for (std::size_t i = 0; i < drawn.strokes.size(); ++i) {
    const FootprintExtraction& e = drawn.extracted[i];
    EXPECT_NEAR(e.dwell_x_mm - drawn.strokes[i].x_mm, e.offset_across_mm, 1e-12);
    EXPECT_NEAR(e.dwell_y_mm, drawn.strokes[i].y_mm, 1e-12);
    // The move follows the robot's true shift.
    EXPECT_NEAR(e.offset_across_mm, drawn.shift_mm[i], 0.03) << "stroke " << i;
  }
}

TEST(AcrossOrigin, MovesLittleWhereTheBodiesScatterMoreThanTheRobot) {
  // The bodies measured to 0.04 mm, the robot at 0.01 mm: the registered
  // path is the better origin, and the weight says so.
  Drawn drawn = DrawSheet(2, 0.01, 0.04);
  const double before = CentreError(drawn);
  const AcrossOriginSummary s = PlaceOriginAcross(drawn.strokes, 0.01, {}, &drawn.extracted);
  ASSERT_TRUE(s.applied) << s.reason;
  EXPECT_LT(s.weight, 0.15);
  EXPECT_LT(CentreError(drawn), before + 0.002);
}

TEST(AcrossOrigin, LeavesAFarBodyOut) {
  Drawn drawn = DrawSheet(3, 0.02, 0.005);
  drawn.extracted[7].body_centre_offset_mm += 0.4;  // a neighbour's ink in the body
  const FootprintVertices kept = drawn.extracted[7].vertices;
  const AcrossOriginSummary s = PlaceOriginAcross(drawn.strokes, 0.02, {}, &drawn.extracted);
  ASSERT_TRUE(s.applied) << s.reason;
  EXPECT_EQ(s.rejected, 1);
  EXPECT_EQ(drawn.extracted[7].vertices[2].u, kept[2].u);
  EXPECT_EQ(drawn.extracted[7].offset_across_mm, 0.0);
}

TEST(AcrossOrigin, OnlyTheGridIsFittedAndMoved) {
  Drawn drawn = DrawSheet(4, 0.02, 0.005);
  drawn.strokes[0].role = StrokeRole::kRegistration;
  const FootprintVertices mark = drawn.extracted[0].vertices;
  const AcrossOriginSummary s = PlaceOriginAcross(drawn.strokes, 0.02, {}, &drawn.extracted);
  ASSERT_TRUE(s.applied) << s.reason;
  EXPECT_EQ(s.strokes, 44);
  EXPECT_EQ(drawn.extracted[0].vertices[2].u, mark[2].u);
}

TEST(AcrossOrigin, KeepsTheRegisteredPathWithoutWhatItNeeds) {
  Drawn drawn = DrawSheet(5, 0.02, 0.005);
  const std::vector<FootprintExtraction> before = drawn.extracted;
  const auto unchanged = [&] {
    for (std::size_t i = 0; i < before.size(); ++i) {
      if (drawn.extracted[i].vertices[2].u != before[i].vertices[2].u) return false;
    }
    return true;
  };
  AcrossOriginSummary s = PlaceOriginAcross(drawn.strokes, std::nan(""), {}, &drawn.extracted);
  EXPECT_FALSE(s.applied);
  EXPECT_NE(s.BriefReport().find("scatter across is not known"), std::string::npos);
  AcrossOriginOptions off;
  off.enabled = false;
  EXPECT_FALSE(PlaceOriginAcross(drawn.strokes, 0.02, off, &drawn.extracted).applied);
  // Six bodies for a quadratic's six terms.
  std::vector<PlannedStroke> few(drawn.strokes.begin(), drawn.strokes.begin() + 6);
  std::vector<FootprintExtraction> few_extracted(drawn.extracted.begin(), drawn.extracted.begin() + 6);
  s = PlaceOriginAcross(few, 0.02, {}, &few_extracted);
  EXPECT_FALSE(s.applied);
  EXPECT_NE(s.reason.find("too few"), std::string::npos);
  EXPECT_TRUE(unchanged());
  std::vector<FootprintExtraction> short_list(3);
  EXPECT_THROW(PlaceOriginAcross(drawn.strokes, 0.02, {}, &short_list), Error);
}

TEST(AcrossOrigin, OptionsCheckNamesTheConstraint) {
  AcrossOriginOptions o;
  o.degree = 4;
  try {
    o.Check();
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("degree"), std::string::npos);
  }
}

}  // namespace
}  // namespace brushlab
