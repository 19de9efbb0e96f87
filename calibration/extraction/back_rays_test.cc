#include "calibration/extraction/back_rays.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>
#include <tuple>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include "calibration/extraction/synthetic_patch.h"

namespace brushlab::extraction {
namespace {

using testing::RunStages;
using testing::Stage;
using testing::SyntheticStroke;

TEST(FindBackAlongRays, TheWedgesBack) {
  for (const double blur : {0.6, 1.5, 2.5}) {
    SyntheticStroke d;
    d.blur_px = blur;
    d.noise = 0.01;
    const testing::StageRun run = RunStages(d, Stage::kRegion);
    ASSERT_FALSE(run.flags.missing()) << run.flags.why();
    // The widest part: walking back from the front, the first row as wide
    // as the body to within the tolerance (on the front's half-ellipse).
    const RayOptions o;
    const double width_px = d.body_width_mm * d.s;
    const double within = 1.0 - std::max(o.widest_tolerance_px, o.widest_tolerance * width_px) / width_px;
    const double v_wide = d.v_wide_mm + d.front_mm * std::sqrt(1.0 - within * within);
    EXPECT_NEAR(run.patch.V(run.rays.r_wide), v_wide, 0.25) << blur;
    ASSERT_FALSE(run.rays.back.empty()) << blur;
    EXPECT_NEAR(run.rays.v_tip_mm, d.v_tip_mm - run.dwell.v_mm, 0.3) << blur;
    EXPECT_EQ(run.region.v_tip_rays, run.rays.v_tip_mm);
  }
}

TEST(FindBackAlongRays, NoBackWithoutAStep) {
  // The levels of a footprint, on a patch whose footprint is no darker
  // than its body.
  SyntheticStroke d;
  d.noise = 0.01;
  const testing::StageRun stepped = RunStages(d, Stage::kLevels);
  ASSERT_FALSE(stepped.flags.missing()) << stepped.flags.why();
  d.dwell_level = d.body_level;
  const testing::StageRun flat = RunStages(d, Stage::kBody);
  ASSERT_FALSE(flat.flags.missing()) << flat.flags.why();
  const BackRays rays =
      FindBackAlongRays(flat.patch, flat.body, flat.sides, flat.blur, stepped.levels, flat.dwell, RayOptions());
  EXPECT_GT(rays.r_wide, 0);
  EXPECT_TRUE(rays.back.empty());
  EXPECT_TRUE(std::isnan(rays.v_tip_mm));
}

// The best predecessors as the path's definition reads, one radius after
// another, one comparison after another (an independent reference).
void ReferencePredecessors(const std::vector<double>& previous, const std::vector<double>& penalty, int max_jump,
                           std::vector<double>* best, std::vector<int>* best_i) {
  const int n = static_cast<int>(previous.size());
  best->assign(previous.size(), -1e18);
  best_i->assign(previous.size(), -1);
  for (int j = 0; j < n; ++j) {
    for (int i = std::max(0, j - max_jump); i <= std::min(n - 1, j + max_jump); ++i) {
      if (previous[i] <= -1e17) continue;
      const double v = previous[i] - penalty[i - j + max_jump];
      if (v > (*best)[j]) {
        (*best)[j] = v;
        (*best_i)[j] = i;
      }
    }
  }
}

TEST(BestPredecessors, AsOneComparisonAfterAnother) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::uniform_int_distribution<int> kind(0, 9);
  int ties = 0, unreached = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 1 + trial % 37;
    const int max_jump = trial % 11;
    const double lambda = trial % 3 == 0 ? 0.0 : 0.01 * (trial % 5);
    std::vector<double> penalty;
    for (int d = -max_jump; d <= max_jump; ++d) penalty.push_back(lambda * std::abs(d));
    std::vector<double> previous(static_cast<std::size_t>(n));
    for (double& v : previous) {
      const int k = kind(rng);
      // Unreached radii, NaN scores, and few distinct values (ties).
      v = k == 0 ? -1e18 : k == 1 ? std::numeric_limits<double>::quiet_NaN() : k < 5 ? 0.25 * (k - 3) : uniform(rng);
    }
    std::vector<double> want, got;
    std::vector<int> want_i, got_i;
    ReferencePredecessors(previous, penalty, max_jump, &want, &want_i);
    BestPredecessors(previous, penalty, max_jump, &got, &got_i);
    ASSERT_EQ(got_i, want_i) << trial;
    for (int j = 0; j < n; ++j) {
      EXPECT_EQ(got[j], want[j]) << trial << " " << j;  // bit for bit
      unreached += want_i[j] < 0;
    }
    for (int j = 0; j + 1 < n; ++j) ties += previous[j] == previous[j + 1];
  }
  // The draws held what the comparison order decides on.
  EXPECT_GT(ties, 50);
  EXPECT_GT(unreached, 5);
}

// The region's rearmost point, frame v (mm; the stages' dwell position).
double RegionBack(const testing::StageRun& run) {
  for (int r = 0; r < run.region.region.rows; ++r) {
    if (cv::countNonZero(run.region.region.row(r)) > 0) return run.patch.V(r) - run.dwell.v_mm;
  }
  return kNaN;
}

TEST(CutAtBack, CutsDarkBodyBehindTheBack) {
  // The ink's slow unevenness behind the tip: the body darkening towards
  // it in shallow steps (none an edge: each under half the footprint's),
  // darker than the region's level, and the footprint drawn over it. The
  // region by level runs on into it through the tip; the rays find the
  // wedge's back.
  for (const double blur : {0.8, 2.0}) {
    SyntheticStroke d;
    d.blur_px = blur;
    d.noise = 0.005;
    const double step = d.body_level - d.dwell_level;
    const double front = d.v_tip_mm + 0.3;
    for (const auto& [half_width, length, darkening] :
         {std::tuple{1.3, 2.6, 0.3}, std::tuple{1.0, 2.3, 0.45}, std::tuple{0.7, 2.0, 0.6}}) {
      d.others.push_back({{{d.body_u_mm - half_width, d.v_tip_mm - length},
                           {d.body_u_mm + half_width, d.v_tip_mm - length},
                           {d.body_u_mm + half_width, front},
                           {d.body_u_mm - half_width, front}},
                          d.body_level - darkening * step});
    }
    d.others.push_back({d.Footprint(), d.dwell_level});
    const testing::StageRun run = RunStages(d, Stage::kRegion);
    ASSERT_FALSE(run.flags.missing()) << run.flags.why();
    const double v_tip = d.v_tip_mm - run.dwell.v_mm;
    // The drawn patch does leak into the region by level...
    ASSERT_LT(RegionBack(run), v_tip - 1.0) << blur;
    ASSERT_FALSE(run.rays.back.empty()) << blur;
    EXPECT_NEAR(run.rays.v_tip_mm, v_tip, 0.3) << blur;
    // ...and the back the rays found cuts it, flagged: nothing independent
    // of the rays says their back is right.
    FlagCollector flags;
    FootprintRegion region = FindDarkRegion(run.patch, run.body, run.blur, run.levels, ExtractionOptions(), &flags);
    ASSERT_TRUE(CutAtBack(run.rays, run.body, run.patch, "refused", &region, &flags));
    testing::StageRun cut = run;
    cut.region = region;
    EXPECT_GT(RegionBack(cut), v_tip - 0.5) << blur;
    EXPECT_EQ(flags.bits(), kFlagIrregularOutline) << flags.why();
  }
}

}  // namespace
}  // namespace brushlab::extraction
