#include "calibration/extraction/levels.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include <opencv2/imgproc.hpp>

#include "calibration/extraction/common.h"
#include "datasets/statistics.h"

namespace brushlab::extraction {
namespace {

// The footprint's first level is read on at least this many rows.
constexpr std::size_t kMinFrontRows = 2;
// The pixel noise is read on every other row (plenty of pixels).
constexpr int kNoiseRowStride = 2;
// Floors against a noiseless (rendered) photo: noise, contrast/noise.
constexpr double kMinNoise = 1e-4;
constexpr double kMinSnr = 1e-6;
// 2 sqrt(pi): a blurred step's edge position has variance
// noise^2 / height^2 * 2 sqrt(pi) sigma, sampled each pixel.
constexpr double kTwoSqrtPi = 3.5449077;

// The body's run along the centre line, from the frontmost row whose sides
// were found; its band means, clear of its ends. Missing if none.
CentreRun FindCentreRun(const Patch& p, const StrokeBody& stroke_body, const BodySides& sides, const Blur& blur,
                        const LevelOptions& o, FlagCollector* flags) {
  CentreRun run;
  const cv::Mat& body = stroke_body.body;
  const int erode = std::max(1, static_cast<int>(o.interior_erosion_mm * p.s));
  cv::erode(body, run.interior,
            cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * erode + 1, 2 * erode + 1)));
  const int cu = static_cast<int>(std::lround(p.Col(sides.u_path_mm)));
  const int band = std::max(
      1, static_cast<int>(std::lround(std::min(o.band_max_mm, o.band_fraction * sides.full_width_px / p.s) * p.s)));
  run.cu = cu;
  run.band = band;
  int r_start = -1;
  for (const auto& [row, left, right] : sides.edges) {
    if (cu >= 0 && cu < p.r.cols && body.at<std::uint8_t>(row, cu)) r_start = std::max(r_start, row);
  }
  if (r_start < 0) {
    flags->Missing(0, "the body's centre line not found");
    return run;
  }
  int r_front = r_start;
  while (r_front + 1 < p.r.rows && body.at<std::uint8_t>(r_front + 1, cu)) ++r_front;
  int r_back = r_start;
  while (r_back > 0 && body.at<std::uint8_t>(r_back - 1, cu)) --r_back;
  run.r_front = r_front;
  run.r_back = r_back;
  run.edge_rows = static_cast<int>(std::ceil(o.run_clearance_mm * p.s + o.run_clearance_blurs * blur.v_px));
  for (int r = r_back + run.edge_rows; r <= r_front - run.edge_rows; ++r) {
    double sum = 0;
    int count = 0;
    for (int c = std::max(0, cu - band); c <= std::min(p.r.cols - 1, cu + band); ++c) {
      if (run.interior.at<std::uint8_t>(r, c)) {
        sum += p.smooth.at<float>(r, c);
        ++count;
      }
    }
    if (count == 0) continue;
    run.along.push_back(sum / count);
    run.along_rows.push_back(r);
  }
  if (run.along.size() < static_cast<std::size_t>(o.min_run_rows)) {
    flags->Missing(0, "the body's centre line too short");
  }
  return run;
}

// The index in run.along of the tip's sharp step, 0 if none stands out.
// The footprint's level just behind the front end, the body's from the
// lighter part of the run; the tip, walking back from the front, the first
// row where the darkening gradient along v reaches half the strongest's.
std::size_t FindTipStep(const Patch& p, const StrokeBody& stroke_body, const Blur& blur, const CentreRun& run,
                        const ExtractionOptions& options) {
  const LevelOptions& o = options.levels;
  const BodyOptions& b = options.body;
  const std::vector<double>& along = run.along;
  const int cu = run.cu;
  std::size_t split = 0;
  const std::size_t n_all = along.size();
  const std::size_t front_rows = std::max<std::size_t>(kMinFrontRows, static_cast<std::size_t>(o.front_level_mm * p.s));
  std::vector<double> front(along.end() - static_cast<std::ptrdiff_t>(std::min(n_all, front_rows)), along.end());
  const double d_level = UpperMedian(front);
  const double b_level = PercentOrderStatistic(along, o.body_start_percent);
  // Only well inside the body: its paper edges are strong steps too.
  const double clear = std::max(b.clear_of_edges_mm * p.s,
                                b.clear_of_edges_blurs * std::hypot(blur.max_px, p.smoothing_px) + b.clear_of_edges_px);
  // On a narrow band: on a wide one the wedge's sides, which cross it
  // ahead of the apex, would be taken for the tip.
  const int narrow = std::max(1, static_cast<int>(std::lround(o.tip_band_half_mm * p.s)));
  std::vector<double> g(n_all, 0.0);
  for (std::size_t k = 0; k < n_all; ++k) {
    const int r = run.along_rows[k];
    for (int c = std::max(0, cu - narrow); c <= std::min(p.r.cols - 1, cu + narrow); ++c) {
      if (stroke_body.body_distance.at<float>(r, c) > clear) {
        g[k] = std::max(g[k], -static_cast<double>(p.gy.at<float>(r, c)));
      }
    }
  }
  const double g_max = *std::max_element(g.begin(), g.end());
  std::vector<double> g_abs;
  for (std::size_t k = 0; k < n_all; ++k) g_abs.push_back(std::abs(g[k]));
  const double g_noise = kMadToSigma * UpperMedian(g_abs);
  if (b_level > d_level && g_max > o.tip_step_min_snr * g_noise) {
    for (std::size_t k = n_all - 1; k-- > 1;) {
      if (g[k] >= o.tip_step_peak_fraction * g_max && g[k] >= g[k - 1] && g[k] >= g[k + 1]) {
        split = k;
        break;
      }
    }
    if (!(split > 0 && split < n_all)) split = 0;
  }
  return split;
}

// The pixels of the band on each side of a tip at `r_split`, away from it;
// false if too few.
bool TakeLevels(const Patch& p, const CentreRun& run, int r_split, const LevelOptions& o,
                std::vector<double>* body_values, std::vector<double>* dwell_values) {
  body_values->clear();
  dwell_values->clear();
  for (int r = run.r_back + run.edge_rows; r <= run.r_front - run.edge_rows; ++r) {
    const bool is_body = r < r_split - run.edge_rows;
    const bool is_dwell = r > r_split + run.edge_rows;
    if (!is_body && !is_dwell) continue;
    for (int c = std::max(0, run.cu - run.band); c <= std::min(p.r.cols - 1, run.cu + run.band); ++c) {
      if (run.interior.at<std::uint8_t>(r, c)) (is_body ? body_values : dwell_values)->push_back(p.smooth.at<float>(r, c));
    }
  }
  return body_values->size() >= static_cast<std::size_t>(o.min_body_pixels) &&
         dwell_values->size() >= static_cast<std::size_t>(o.min_dwell_pixels);
}

// The one breakpoint of two levels that fits the run best, darker ahead;
// 0 if none.
std::size_t BestBreakpoint(const Patch& p, const std::vector<double>& along, const LevelOptions& o) {
  const std::size_t n_all = along.size();
  const std::size_t min_rows =
      std::max<std::size_t>(static_cast<std::size_t>(o.breakpoint_min_rows), static_cast<std::size_t>(o.breakpoint_min_mm * p.s));
  std::vector<double> sum(n_all + 1, 0.0), sum2(n_all + 1, 0.0);
  for (std::size_t k = 0; k < n_all; ++k) {
    sum[k + 1] = sum[k] + along[k];
    sum2[k + 1] = sum2[k] + along[k] * along[k];
  }
  const auto sse = [&](std::size_t a, std::size_t b) {  // of [a, b) about its mean
    const double n = static_cast<double>(b - a), m = (sum[b] - sum[a]) / n;
    return (sum2[b] - sum2[a]) - n * m * m;
  };
  std::size_t best_k = 0;
  double best_sse = 0;
  for (std::size_t k = min_rows; k + min_rows <= n_all; ++k) {
    const double mean_behind = sum[k] / k, mean_ahead = (sum[n_all] - sum[k]) / (n_all - k);
    if (!(mean_behind > mean_ahead)) continue;
    const double e = sse(0, k) + sse(k, n_all);
    if (best_k == 0 || e < best_sse) {
      best_k = k;
      best_sse = e;
    }
  }
  return best_k;
}

}  // namespace

Levels MeasureLevels(const Patch& p, const StrokeBody& stroke_body, const BodySides& sides, const Blur& blur,
                     const ExtractionOptions& options, FlagCollector* flags) {
  const LevelOptions& o = options.levels;
  Levels out;
  out.run = FindCentreRun(p, stroke_body, sides, blur, o, flags);
  if (flags->missing()) return out;
  const CentreRun& run = out.run;
  const std::size_t split = FindTipStep(p, stroke_body, blur, run, options);
  // Levels: medians of the pixels on each side of the tip, away from it.
  std::vector<double> body_values, dwell_values;
  int r_tip = run.along_rows[split];
  if (!TakeLevels(p, run, r_tip, o, &body_values, &dwell_values)) {
    // No sharp step stands out of the gradient's noise (a blurred, noisy
    // photo; a footprint darkening gradually from its tip): the best
    // breakpoint. The tip itself comes from the outline; this only sets
    // the levels.
    const std::size_t best_k = BestBreakpoint(p, run.along, o);
    if (best_k == 0 || !TakeLevels(p, run, run.along_rows[best_k], o, &body_values, &dwell_values)) {
      flags->Missing(kFlagLowContrast, "no darker footprint on the centre line");
      return out;
    }
    r_tip = run.along_rows[best_k];
  }
  out.r_tip = r_tip;
  out.body = UpperMedian(body_values);
  out.dwell = UpperMedian(dwell_values);
  out.noise = std::max(kMinNoise, RobustSigma(body_values, out.body));
  // The pixel noise (what the edges' positions suffer from), apart from the
  // ink's slow unevenness: the body's pixels less their smoothed values.
  out.pixel_noise = out.noise;
  {
    std::vector<double> fine;
    for (int r = run.r_back + run.edge_rows; r < r_tip - run.edge_rows; r += kNoiseRowStride) {
      for (int c = std::max(0, run.cu - run.band); c <= std::min(p.r.cols - 1, run.cu + run.band); ++c) {
        if (run.interior.at<std::uint8_t>(r, c)) fine.push_back(std::abs(p.r.at<float>(r, c) - p.smooth.at<float>(r, c)));
      }
    }
    if (fine.size() >= static_cast<std::size_t>(o.min_noise_pixels)) {
      out.pixel_noise = std::max(kMinNoise, kMadToSigma * UpperMedian(fine));
    }
  }
  out.contrast_snr = (out.body - out.dwell) / out.pixel_noise;
  // Standard error of one edge point on the footprint/body step: for a
  // blurred step of height A in noise s sampled each pixel,
  // s / A sqrt(2 sqrt(pi) sigma) px.
  out.edge_se_mm = std::sqrt(kTwoSqrtPi * blur.max_px) / std::max(kMinSnr, out.contrast_snr) / p.s;
  if (out.edge_se_mm > options.max_edge_se_mm) {
    flags->Raise(kFlagLowContrast, "edge standard error " + Figure(out.edge_se_mm) + " mm (contrast/noise " +
                                       Figure(out.contrast_snr) + ")");
  }
  if (!(out.body > out.dwell)) flags->Missing(kFlagLowContrast, "the footprint is not darker than the body");
  return out;
}

}  // namespace brushlab::extraction
