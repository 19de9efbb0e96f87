#include "calibration/extraction/dark_region.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include <opencv2/imgproc.hpp>

#include "calibration/extraction/common.h"
#include "datasets/statistics.h"

namespace brushlab::extraction {
namespace {

// The 3x3 Sobel's response to a unit slope per pixel.
constexpr double kSobelGain = 8.0;
// sqrt(2 pi): a blurred step of height A peaks at A / (sqrt(2 pi) sigma).
constexpr double kSqrt2Pi = 2.5066282746;
// Kernels, px: the edges widened by one pixel each way so that they close
// the region; the opening that takes single pixels off the region; the
// ring read around another region; the regrowth over the edge band.
constexpr int kEdgeDilatePx = 3;
constexpr int kOpenPx = 3;
constexpr int kRingPx = 5;
constexpr int kRegrowPx = 5;
// A region the noise's edges cut to under this fraction of what the edges
// over the noise bound has lost most of its inside to the noise: half.
constexpr double kNoiseCutFraction = 0.5;
// Around another region: the least zone width, px, and pixels to read.
constexpr int kMinZonePx = 2;
constexpr int kMinAroundPixels = 10;

cv::Mat Disc(int size) { return cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(size, size)); }

// The label under the centre line's dark run (rows r_tip..r_front, band
// columns about cu), nearest its middle; 0 if none.
int LabelUnderRun(const cv::Mat& labels, int r_tip, int r_front, int cu, int band) {
  const int r_mid = (r_tip + r_front) / 2;
  int best = 0;
  int best_distance = std::numeric_limits<int>::max();
  for (int r = r_tip; r <= r_front; ++r) {
    for (int c = std::max(0, cu - band); c <= std::min(labels.cols - 1, cu + band); ++c) {
      const int l = labels.at<int>(r, c);
      const int distance = std::abs(r - r_mid) + std::abs(c - cu);
      if (l > 0 && distance < best_distance) {
        best_distance = distance;
        best = l;
      }
    }
  }
  return best;
}

// The centre line's dark run: rows r_tip..r_front, band columns about cu.
struct Run {
  int r_tip, r_front, cu, band;
};

// The dark pixels (by level) bounded by the edges over a threshold: those
// behind the guard row apart, their components and the one under the run.
struct EdgeBound {
  double threshold = 0;
  cv::Mat edge;      // CV_8U, the edges over it, dilated
  Components dark;   // ahead of the guard row
  Components behind; // behind it
  int best = 0;      // the label under the run (0: none)
  int Area() const { return best > 0 ? dark.area[static_cast<std::size_t>(best)] : 0; }
};

EdgeBound BoundByEdges(const cv::Mat& magnitude, double threshold, const cv::Mat& by_level, int guard_row,
                       const Run& run) {
  EdgeBound out;
  out.threshold = threshold;
  out.edge = magnitude > threshold;
  cv::dilate(out.edge, out.edge, Disc(kEdgeDilatePx));
  cv::Mat dark = by_level & ~out.edge;
  cv::morphologyEx(dark, dark, cv::MORPH_OPEN, Disc(kOpenPx));
  cv::Mat behind_tip = dark.clone();
  behind_tip.rowRange(guard_row, behind_tip.rows).setTo(0);
  dark.rowRange(0, guard_row).setTo(0);
  out.dark = LabelComponents(dark);
  out.behind = LabelComponents(behind_tip);
  out.best = LabelUnderRun(out.dark.labels, run.r_tip, run.r_front, run.cu, run.band);
  return out;
}

}  // namespace

double GradientNoise(const cv::Mat& gx, const cv::Mat& gy, const cv::Mat& mask) {
  // sqrt(2 ln 2): the median of a Rayleigh distribution of unit sigma.
  constexpr double kRayleighMedian = 1.1774100225;
  std::vector<float> magnitudes;
  for (int r = 0; r < mask.rows; ++r) {
    const std::uint8_t* m = mask.ptr<std::uint8_t>(r);
    const float* x = gx.ptr<float>(r);
    const float* y = gy.ptr<float>(r);
    for (int c = 0; c < mask.cols; ++c) {
      if (m[c]) magnitudes.push_back(std::hypot(x[c], y[c]));
    }
  }
  return UpperMedianInPlace(magnitudes) / kRayleighMedian;  // NaN where none
}

FootprintRegion FindDarkRegion(const Patch& p, const StrokeBody& stroke_body, const Blur& blur, const Levels& levels,
                               const ExtractionOptions& options, FlagCollector* flags) {
  const DarkRegionOptions& o = options.dark;
  const BodyOptions& b = options.body;
  FootprintRegion out;
  const cv::Mat& body = stroke_body.body;
  const double body_level = levels.body, dwell_level = levels.dwell;
  const int r_tip = levels.r_tip, r_front = levels.run.r_front, cu = levels.run.cu, band = levels.run.band;
  const cv::Mat well_inside =
      stroke_body.body_distance >
      std::max(b.clear_of_edges_mm * p.s,
               b.clear_of_edges_blurs * std::hypot(blur.max_px, p.smoothing_px) + b.clear_of_edges_px);
  // The edges' thresholds: half a blurred step's peak as deep as the
  // footprint's, and the gradient's own noise.
  cv::Mat magnitude;
  cv::magnitude(p.gx, p.gy, magnitude);
  const double sigma_total = std::hypot(blur.v_px, p.smoothing_px);
  const double step_threshold =
      o.edge_gradient_fraction * kSobelGain * (body_level - dwell_level) / (sigma_total * kSqrt2Pi);
  out.gradient_noise = GradientNoise(p.gx, p.gy, well_inside);
  const double noise_threshold = std::isfinite(out.gradient_noise) ? o.edge_noise_sigmas * out.gradient_noise : 0.0;
  const double t_lenient = body_level - o.threshold_fraction * (body_level - dwell_level);
  const cv::Mat by_level = (p.smooth < t_lenient) & body;
  // A loose guard behind the tip: the edges bound the region.
  const int behind = static_cast<int>(std::ceil(o.behind_tip_mm * p.s + o.behind_tip_fraction * (r_front - r_tip)));
  const int guard_row = std::max(0, r_tip - behind);
  const double min_area_px = o.min_area_mm2 * p.s * p.s;
  const Run run{r_tip, r_front, cu, band};
  // The region bounded by the step's edges. Where the noise's edges are
  // stronger than the step's threshold, that threshold keeps the noise's
  // edges too; where they cut the region under the run to under half of
  // what the edges over the noise bound (or to none of a footprint's
  // size), the edges over the noise bound it instead.
  EdgeBound bound = BoundByEdges(magnitude, step_threshold, by_level, guard_row, run);
  if (noise_threshold > step_threshold) {
    EdgeBound over_noise = BoundByEdges(magnitude, noise_threshold, by_level, guard_row, run);
    if (over_noise.Area() >= min_area_px &&
        (bound.Area() < min_area_px || bound.Area() < kNoiseCutFraction * over_noise.Area())) {
      bound = std::move(over_noise);
    }
  }
  out.edge = bound.edge;
  out.edge_threshold = bound.threshold;
  const Components& dark_components = bound.dark;
  int best = bound.best;
  // The region's own components: the edge-bounded ones, or the level's.
  const Components* region_components = &dark_components;
  Components level_components;
  // Mottled drying: where the footprint's own darkening varies as steeply
  // as its edge, the edges cut its inside into pieces, and none under the
  // run is a footprint's size. The level alone then bounds the region (the
  // outline's edge fits, not the region, place the edges; a body patch it
  // takes in shows no step there). The other footprint-like regions stay
  // the edge-bounded ones: such a body patch is no other footprint.
  int other_skip = best;
  {
    cv::Mat level_only;
    cv::morphologyEx(by_level, level_only, cv::MORPH_OPEN, Disc(kOpenPx));
    level_only.rowRange(0, guard_row).setTo(0);
    level_components = LabelComponents(level_only);
    const int level_best = LabelUnderRun(level_components.labels, r_tip, r_front, cu, band);
    if (level_best > 0 && bound.Area() < min_area_px) {
      region_components = &level_components;
      best = level_best;
      other_skip = 0;
    }
  }
  // Another region's ring counts only edges that stand out of the noise:
  // a noisy body's own edges bound any patch of it.
  cv::Mat strong_edge = out.edge;
  if (noise_threshold > bound.threshold) {
    strong_edge = magnitude > noise_threshold;
    cv::dilate(strong_edge, strong_edge, Disc(kEdgeDilatePx));
  }
  const cv::Mat& dl = dark_components.labels;
  const int dn = dark_components.count();
  if (best == 0) {
    flags->Missing(0, "no dark region at the stroke's end");
    return out;
  }
  const int best_area = region_components->area[static_cast<std::size_t>(best)];
  if (best_area < min_area_px) {
    flags->Missing(0, "the dark region at the stroke's end is too small");
    return out;
  }
  // Dark regions on the stroke besides the footprint (drawn twice?); judged
  // against the footprint's final outline at the end.
  {
    // Another dark region as large elsewhere on the stroke, and bounded by
    // sharp edges as a footprint is (not a smooth patch of uneven ink):
    // drawn twice?
    const cv::Mat ring_kernel = Disc(kRingPx);
    const auto footprint_like = [&](const Components& components, int label) {
      const cv::Mat& labels = components.labels;
      const int area = components.area[static_cast<std::size_t>(label)];
      if (!(area > o.other_min_area_fraction * best_area && area > o.other_min_area_mm2 * p.s * p.s)) return false;
      const cv::Mat component = labels == label;
      // Solid and convex as a footprint is, not a mottled patch of ink
      // (holes and ragged sides): its area most of its convex hull's.
      {
        std::vector<cv::Point> hull;
        cv::convexHull(RowEnds(component), hull);
        const double solidity = area / std::max(1.0, cv::contourArea(hull));
        if (solidity < o.other_min_solidity) return false;
      }
      // As dark as a footprint, not a patch of uneven ink just below the
      // lenient level.
      if (!(cv::mean(p.smooth, component)[0] < body_level - o.other_min_darkness * (body_level - dwell_level))) {
        return false;
      }
      cv::Mat ring;
      cv::dilate(component, ring, ring_kernel);
      // Only inside the body: its paper edges bound everything on it.
      ring &= ~component & well_inside;
      const int ring_pixels = cv::countNonZero(ring);
      if (!(ring_pixels > 0 && cv::countNonZero(ring & strong_edge) > o.other_min_edge_ring * ring_pixels)) return false;
      // And a step as deep as the footprint's down from the body around
      // it, not a slope of uneven ink.
      const int near_px = std::max(kMinZonePx, static_cast<int>(std::lround(o.other_step_near_mm * p.s)));
      const int far_px = std::max(near_px + kMinZonePx, static_cast<int>(std::lround(o.other_step_far_mm * p.s)));
      cv::Mat near_zone, far_zone;
      cv::dilate(component, near_zone, Disc(2 * near_px + 1));
      cv::dilate(component, far_zone, Disc(2 * far_px + 1));
      const cv::Mat around = far_zone & ~near_zone & well_inside;
      if (cv::countNonZero(around) < kMinAroundPixels) return false;
      const double step_down = cv::mean(p.smooth, around)[0] - cv::mean(p.smooth, component)[0];
      return step_down > o.other_min_step * (body_level - dwell_level);
    };
    for (int l = 1; l < dn; ++l) {
      if (l != other_skip && footprint_like(dark_components, l)) {
        out.others.push_back({dl == l, "another edge-bounded dark region of " +
                                           Figure(dark_components.area[static_cast<std::size_t>(l)] / (p.s * p.s)) +
                                           " mm2 on the stroke"});
      }
    }
    const Components& behind_components = bound.behind;
    const cv::Mat& bl = behind_components.labels;
    for (int l = 1; l < behind_components.count(); ++l) {
      if (footprint_like(behind_components, l)) {
        out.others.push_back({bl == l, "an edge-bounded dark region of " +
                                           Figure(behind_components.area[static_cast<std::size_t>(l)] / (p.s * p.s)) +
                                           " mm2 behind the tip"});
      }
    }
  }
  out.region = region_components->labels == best;
  // Back over the edge band the barrier took away.
  cv::dilate(out.region, out.region, Disc(kRegrowPx));
  out.region &= body;
  return out;
}

}  // namespace brushlab::extraction
