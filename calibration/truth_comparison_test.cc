// The comparison of footprints with their truth, against figures worked out
// by hand.

#include "calibration/truth_comparison.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace brushlab {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A footprint of 8 vertices on a circle, and the same moved by (du, dv).
FootprintVertices Truth() {
  FootprintVertices v;
  for (int k = 0; k < 8; ++k) v[k] = {std::sin(k * 0.785), -std::cos(k * 0.785)};
  return v;
}

FootprintVertices Moved(const FootprintVertices& truth, double du, double dv) {
  FootprintVertices v = truth;
  for (Point2& p : v) p = {p.u + du, p.v + dv};
  return v;
}

TEST(CompareWithTruth, ErrorsPerVertex) {
  const FootprintVertices truth = Truth();
  FootprintVertices measured = Moved(truth, 0.03, -0.04);
  measured[4].v += 0.12;  // the bottom 0.08 mm ahead, 0.03 aside: |(0.03, 0.08)|
  const FootprintTruthError e = CompareWithTruth(7, measured, 0, truth);
  EXPECT_EQ(e.stroke, 7);
  EXPECT_TRUE(e.found);
  EXPECT_TRUE(e.Unflagged());
  EXPECT_NEAR(e.error_mm[0], 0.05, 1e-12);
  EXPECT_NEAR(e.delta_mm[0].u, 0.03, 1e-12);
  EXPECT_NEAR(e.delta_mm[0].v, -0.04, 1e-12);
  EXPECT_NEAR(e.error_mm[4], std::hypot(0.03, 0.08), 1e-12);
  EXPECT_NEAR(e.worst_mm, std::hypot(0.03, 0.08), 1e-12);
}

TEST(CompareWithTruth, NaNVerticesAreNotFound) {
  FootprintVertices missing;
  missing.fill({kNaN, kNaN});
  const FootprintTruthError e = CompareWithTruth(1, missing, 1, Truth());
  EXPECT_FALSE(e.found);
  EXPECT_FALSE(e.Unflagged());
  EXPECT_TRUE(std::isnan(e.worst_mm));
}

// Four strokes: one missing; one flagged 0.6 mm off; one unflagged 0.1 mm
// off; one unflagged 0.7 mm off (silent). Vertex errors of the found:
// 8 x 0.6, 8 x 0.1, 8 x 0.7.
TEST(TruthComparison, FiguresOfAHandMadeSet) {
  const FootprintVertices truth = Truth();
  FootprintVertices missing;
  missing.fill({kNaN, kNaN});
  TruthComparison comparison(0.5);
  comparison.Add(0, missing, 1, truth);
  comparison.Add(1, Moved(truth, 0.6, 0.0), 32, truth);
  comparison.Add(2, Moved(truth, 0.0, 0.1), 0, truth);
  comparison.Add(3, Moved(truth, 0.0, -0.7), 0, truth);
  const TruthComparisonSummary s = comparison.Summary();
  EXPECT_EQ(s.strokes, 4);
  EXPECT_EQ(s.found, 3);
  EXPECT_EQ(s.unflagged, 2);
  EXPECT_DOUBLE_EQ(s.FoundPercent(), 75.0);
  EXPECT_DOUBLE_EQ(s.UnflaggedPercent(), 50.0);
  ASSERT_EQ(s.vertex_errors_mm.size(), 24u);
  ASSERT_EQ(s.unflagged_vertex_errors_mm.size(), 16u);
  // Sorted: 8 x 0.1, 8 x 0.6, 8 x 0.7; the median at position 11.5 -> 12
  // is 0.6, p95 at 21.85 -> 22 is 0.7.
  EXPECT_NEAR(s.median_mm, 0.6, 1e-12);
  EXPECT_NEAR(s.p95_mm, 0.7, 1e-12);
  EXPECT_NEAR(s.max_mm, 0.7, 1e-12);
  // Unflagged: 8 x 0.1, 8 x 0.7; the median at 7.5 -> 8 is 0.7.
  EXPECT_NEAR(s.unflagged_median_mm, 0.7, 1e-12);
  EXPECT_NEAR(s.unflagged_p95_mm, 0.7, 1e-12);
  EXPECT_EQ(s.silent_bad, 1);
  ASSERT_EQ(s.silent_bad_strokes, std::vector<int>{3});
  // Per vertex the signed errors are (0.6, 0), (0, 0.1), (0, -0.7).
  for (int k = 0; k < 8; ++k) {
    EXPECT_NEAR(s.median_delta_mm[k].u, 0.0, 1e-12);
    EXPECT_NEAR(s.median_delta_mm[k].v, 0.0, 1e-12);
  }
  EXPECT_NE(s.BriefReport().find("3/4 found, 2 unflagged (50.0 %)"), std::string::npos) << s.BriefReport();
  EXPECT_NE(s.BriefReport().find("unflagged over 0.500 mm: 1 3"), std::string::npos) << s.BriefReport();
  EXPECT_EQ(s.SilentBadReport(), "unflagged footprints over 0.5 mm: 3\n");
}

TEST(TruthComparison, NothingAddedGivesNaNFigures) {
  const TruthComparisonSummary s = TruthComparison().Summary();
  EXPECT_EQ(s.strokes, 0);
  EXPECT_TRUE(std::isnan(s.median_mm));
  EXPECT_DOUBLE_EQ(s.UnflaggedPercent(), 0.0);
  EXPECT_EQ(s.SilentBadReport(), "");
}

}  // namespace
}  // namespace brushlab
