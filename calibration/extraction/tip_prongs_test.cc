#include "calibration/extraction/tip_prongs.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace brushlab::extraction {
namespace {

// A footprint-like closed outline (frame mm, tip at the smallest v): a
// half ellipse in front (v from 0 to `length`, `width` wide), a back that
// narrows to the tip. With `gap` > 0 the back is split into two prongs
// ending `gap` apart across, the right one `right_short` ahead of the
// left, with a V notch `depth` deep between them. Points about `step` mm
// apart, each moved along v by Gaussian noise of `noise` mm.
std::vector<Point2> Footprint(double width, double length, double gap, double depth, double right_short, double noise,
                              std::uint64_t seed, Point2* left_end = nullptr, Point2* right_end = nullptr) {
  const double half = 0.5 * width, v_wide = 0.6 * length, step = 0.02;
  std::vector<Point2> corners;
  // From the left prong's end, up the left side, round the front, down the
  // right side to the right prong's end, then the notch.
  const Point2 left{-0.5 * gap, 0.0}, right{0.5 * gap, right_short};
  const auto side = [&](double v, double sign, double start_u, double start_v) {
    const double x = std::clamp((v - start_v) / (v_wide - start_v), 0.0, 1.0);
    return Point2{start_u + (sign * half - start_u) * std::sqrt(x * (2.0 - x)), v};
  };
  std::vector<Point2> out;
  for (double v = left.v; v < v_wide; v += step) out.push_back(side(v, -1.0, left.u, left.v));
  const int n_front = static_cast<int>(std::numbers::pi * half / step);
  for (int i = 0; i <= n_front; ++i) {
    const double a = std::numbers::pi * (1.0 - static_cast<double>(i) / n_front);
    out.push_back({half * std::cos(a), v_wide + (length - v_wide) * std::sin(a)});
  }
  for (double v = v_wide; v > right.v; v -= step) out.push_back(side(v, 1.0, right.u, right.v));
  out.push_back(right);
  if (gap > 0) {
    const Point2 bottom{0.0, right_short + depth};
    const auto segment = [&](const Point2& a, const Point2& b) {
      const int n = std::max(1, static_cast<int>(std::hypot(b.u - a.u, b.v - a.v) / step));
      for (int i = 1; i < n; ++i) {
        const double t = static_cast<double>(i) / n;
        out.push_back({a.u + t * (b.u - a.u), a.v + t * (b.v - a.v)});
      }
    };
    segment(right, bottom);
    out.push_back(bottom);
    segment(bottom, left);
  }
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, noise);
  for (Point2& q : out) q.v += gauss(rng);
  if (left_end != nullptr) *left_end = left;
  if (right_end != nullptr) *right_end = right;
  return out;
}

TEST(TipProngs, FindsTheRearProngOfASplitTip) {
  Point2 left, right;
  const std::vector<Point2> outline = Footprint(4.0, 8.0, 0.8, 0.6, 0.06, 0.0, 1, &left, &right);
  const TipProngs prongs = FindTipProngs(outline, 0.1, 0.5);
  ASSERT_TRUE(prongs.split);
  EXPECT_NEAR(prongs.rear.u, left.u, 1e-9);
  EXPECT_NEAR(prongs.rear.v, left.v, 1e-9);
  EXPECT_NEAR(prongs.other.u, right.u, 0.03);
  EXPECT_NEAR(prongs.lead_mm, right.v - left.v, 0.01);
  EXPECT_NEAR(prongs.notch_mm, 0.6, 0.02);
}

TEST(TipProngs, AWholeTipHasNoProngsEvenWithNoise) {
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const std::vector<Point2> outline = Footprint(4.0, 8.0, 0.0, 0.0, 0.0, 0.01, seed);
    EXPECT_FALSE(FindTipProngs(outline, ProngNotchTolerance(0.01, 0.05, TipProngOptions()), 0.5).split) << seed;
  }
}

TEST(TipProngs, ANotchShallowerThanTheToleranceIsNoSplit) {
  const std::vector<Point2> outline = Footprint(4.0, 8.0, 0.5, 0.05, 0.0, 0.0, 1);
  EXPECT_FALSE(FindTipProngs(outline, 0.1, 0.5).split);
  EXPECT_TRUE(FindTipProngs(outline, 0.03, 0.5).split);
}

TEST(TipProngs, ProngsEndingLevelAreFlaggedAndOnesClearlyApartAreNot) {
  const TipProngOptions o;
  const double edge_se = 0.01, blur = 0.05;
  const double lead_tolerance = ProngLeadTolerance(edge_se, blur, o);
  const double notch_tolerance = ProngNotchTolerance(edge_se, blur, o);
  // Level prongs 0.6 mm apart: vertex 1 may be either.
  {
    const TipProngs prongs = FindTipProngs(Footprint(4.0, 8.0, 0.6, 0.4, 0.01, 0.0, 1), notch_tolerance, 0.5);
    ASSERT_TRUE(prongs.split);
    EXPECT_TRUE(ProngsAmbiguous(prongs, lead_tolerance, o));
    FlagCollector flags;
    FlagAmbiguousProngs(true, prongs, lead_tolerance, &flags);
    EXPECT_EQ(flags.bits(), kFlagIrregularOutline);
  }
  // The right prong well ahead: the left one's end is vertex 1.
  {
    const TipProngs prongs =
        FindTipProngs(Footprint(4.0, 8.0, 0.6, 0.6, 4.0 * lead_tolerance, 0.0, 1), notch_tolerance, 0.5);
    ASSERT_TRUE(prongs.split);
    EXPECT_FALSE(ProngsAmbiguous(prongs, lead_tolerance, o));
  }
  // Level prongs closer together than a vertex's tolerance: either will do.
  {
    const TipProngs prongs = FindTipProngs(Footprint(4.0, 8.0, 0.08, 0.3, 0.0, 0.0, 1), notch_tolerance, 0.5);
    ASSERT_TRUE(prongs.split);
    EXPECT_FALSE(ProngsAmbiguous(prongs, lead_tolerance, o));
  }
}

// Cut at the notch's top, the rear prong is the tip of an outline of its
// own, the other prong's points apart; put back, the outline is whole
// again. Both ways round (the notch after or before the rear end).
TEST(TipProngs, TheOtherProngCutOffAndPutBack) {
  for (const bool reversed : {false, true}) {
    Point2 left, right;
    std::vector<Point2> outline = Footprint(4.0, 8.0, 0.8, 0.6, 0.2, 0.0, 1, &left, &right);
    if (reversed) std::reverse(outline.begin(), outline.end());
    const TipProngs prongs = FindTipProngs(outline, 0.1, 0.5);
    ASSERT_TRUE(prongs.split) << reversed;
    const ProngCut cut = CutOffOtherProng(outline, prongs);
    ASSERT_TRUE(cut.ok) << reversed;
    EXPECT_NEAR(cut.notch_top_v, 0.2 + 0.6, 0.01) << reversed;
    EXPECT_EQ(cut.rear.size() + cut.other.size(), outline.size()) << reversed;
    // The rear outline holds the rear prong's end and none of the other's
    // points below the notch's top; the other holds the other's end.
    const auto holds = [](const std::vector<Point2>& points, const Point2& q) {
      return std::any_of(points.begin(), points.end(), [&](const Point2& p) { return std::hypot(p.u - q.u, p.v - q.v) < 0.03; });
    };
    EXPECT_TRUE(holds(cut.rear, left)) << reversed;
    EXPECT_FALSE(holds(cut.rear, right)) << reversed;
    EXPECT_TRUE(holds(cut.other, right)) << reversed;
    for (const Point2& q : cut.rear) {
      if (q.v < cut.notch_top_v - 0.01) {
        EXPECT_LT(q.u, 0.0) << reversed << " " << q.u << " " << q.v;
      }
    }
    // Put back into the rear outline as it was: the outline, as a cycle.
    const std::vector<Point2> whole = RejoinOtherProng(cut.rear, cut);
    ASSERT_EQ(whole.size(), outline.size()) << reversed;
    const auto start = std::find_if(outline.begin(), outline.end(), [&](const Point2& q) {
      return q.u == whole.front().u && q.v == whole.front().v;
    });
    ASSERT_NE(start, outline.end());
    const std::size_t offset = static_cast<std::size_t>(start - outline.begin());
    for (std::size_t i = 0; i < whole.size(); ++i) {
      EXPECT_EQ(whole[i].u, outline[(offset + i) % outline.size()].u) << reversed << " " << i;
      EXPECT_EQ(whole[i].v, outline[(offset + i) % outline.size()].v) << reversed << " " << i;
    }
    // Where the chord's end is gone, nothing is rejoined.
    std::vector<Point2> without_end = cut.rear;
    without_end.pop_back();
    EXPECT_TRUE(RejoinOtherProng(without_end, cut).empty());
  }
}

TEST(TipProngs, NoCutWithoutASplit) {
  const std::vector<Point2> outline = Footprint(4.0, 8.0, 0.0, 0.0, 0.0, 0.0, 1);
  EXPECT_FALSE(CutOffOtherProng(outline, FindTipProngs(outline, 0.1, 0.5)).ok);
}

TEST(TipProngs, TolerancesGrowWithTheNoiseAndTheBlur) {
  const TipProngOptions o;
  EXPECT_GT(ProngNotchTolerance(0.02, 0.05, o), ProngNotchTolerance(0.01, 0.05, o));
  EXPECT_GT(ProngNotchTolerance(0.01, 0.1, o), ProngNotchTolerance(0.01, 0.05, o));
  EXPECT_GT(ProngLeadTolerance(0.02, 0.05, o), ProngLeadTolerance(0.01, 0.05, o));
  EXPECT_GT(ProngLeadTolerance(0.01, 0.1, o), ProngLeadTolerance(0.01, 0.05, o));
}

}  // namespace
}  // namespace brushlab::extraction
