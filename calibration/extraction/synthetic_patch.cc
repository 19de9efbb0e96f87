#include "calibration/extraction/synthetic_patch.h"

#include <cmath>
#include <numbers>

#include <opencv2/imgproc.hpp>

namespace brushlab::extraction::testing {
namespace {

// Area sampling: each patch pixel is the mean of kSuper x kSuper samples.
constexpr int kSuper = 8;
// fillPoly's fractional bits.
constexpr int kShift = 8;

// Coverage in [0, 1] of the union of `polygons` (plan frame, mm) per patch pixel.
cv::Mat Coverage(const SyntheticStroke& d, int rows, int cols, const std::vector<std::vector<Point2>>& polygons) {
  cv::Mat fine = cv::Mat::zeros(rows * kSuper, cols * kSuper, CV_8U);
  for (const std::vector<Point2>& polygon : polygons) {
    std::vector<cv::Point> points;
    for (const Point2& q : polygon) {
      // Patch pixel c covers [c - 0.5, c + 0.5]; fine pixel i's centre is
      // at patch x (i + 0.5) / kSuper - 0.5.
      const double x = ((q.u - d.u_min) * d.s + 0.5) * kSuper - 0.5;
      const double y = ((q.v - d.v_min) * d.s + 0.5) * kSuper - 0.5;
      points.emplace_back(static_cast<int>(std::lround(x * (1 << kShift))),
                          static_cast<int>(std::lround(y * (1 << kShift))));
    }
    cv::fillPoly(fine, std::vector<std::vector<cv::Point>>{points}, cv::Scalar(255), cv::LINE_8, kShift);
  }
  cv::Mat coarse;
  fine.convertTo(fine, CV_32F, 1.0 / 255.0);
  cv::resize(fine, coarse, cv::Size(cols, rows), 0, 0, cv::INTER_AREA);
  return coarse;
}

std::vector<Point2> Rectangle(double u0, double u1, double v0, double v1) {
  return {{u0, v0}, {u1, v0}, {u1, v1}, {u0, v1}};
}

}  // namespace

std::vector<Point2> SyntheticStroke::Footprint(int n) const {
  const double half = 0.5 * body_width_mm;
  const double back = v_wide_mm - v_tip_mm;
  // The back's sides: u = +-half x (2 - x), x = (v - v_tip) / back (a
  // sharp tip, tangent to the body's sides at the widest part).
  const auto side = [&](double x) { return half * x * (2.0 - x); };
  const auto bend = [&](double x) { return tip_bend_mm * (1.0 - x) * (1.0 - x); };
  std::vector<Point2> outline;
  for (int i = 0; i < n; ++i) {
    const double x = static_cast<double>(i) / n;
    outline.push_back({body_u_mm + bend(x) + side(x), v_tip_mm + x * back});
  }
  for (int i = 0; i <= n; ++i) {
    const double t = std::numbers::pi * i / n;  // from the right side over the front
    outline.push_back({body_u_mm + half * std::cos(t) + front_lean_mm * std::sin(t) * std::sin(t),
                       v_wide_mm + front_mm * std::sin(t)});
  }
  for (int i = n - 1; i > 0; --i) {
    const double x = static_cast<double>(i) / n;
    outline.push_back({body_u_mm + bend(x) - side(x), v_tip_mm + x * back});
  }
  return outline;
}

std::vector<Point2> SyntheticStroke::Body() const {
  const double half = 0.5 * body_width_mm;
  return Rectangle(body_u_mm - half, body_u_mm + half, v_start_mm, v_wide_mm);
}

PlannedStroke SyntheticStroke::Stroke() const {
  PlannedStroke stroke;
  stroke.stroke = 0;
  stroke.x_mm = 100.0;
  stroke.y_mm = 50.0;
  stroke.direction_deg = 90.0;
  stroke.length_mm = -v_start_mm;
  return stroke;
}

double SyntheticStroke::EffectiveBlurPx() const { return std::sqrt(blur_px * blur_px + 1.0 / 12.0); }

Patch DrawPatch(const SyntheticStroke& d, const ExtractionOptions& options) {
  const int cols = static_cast<int>(std::ceil((d.u_max - d.u_min) * d.s)) + 1;
  const int rows = static_cast<int>(std::ceil((d.v_max - d.v_min) * d.s)) + 1;
  const double half = 0.5 * d.body_width_mm;
  const std::vector<Point2> footprint = d.Footprint();
  cv::Mat r(rows, cols, CV_32F, cv::Scalar(1.0));
  if (d.draw_stroke) {
    const cv::Mat ink = Coverage(
        d, rows, cols, {Rectangle(d.body_u_mm - half, d.body_u_mm + half, d.v_start_mm, d.v_wide_mm), footprint});
    const cv::Mat dwell = Coverage(d, rows, cols, {footprint});
    r = r + (d.body_level - 1.0) * ink + (d.dwell_level - d.body_level) * dwell;
  }
  if (d.reference) {
    const cv::Mat line = Coverage(d, rows, cols, {Rectangle(d.reference_end_mm, d.reference_offset_mm + d.reference_length_mm,
                                                            d.reference_v_mm - 0.5 * d.reference_width_mm,
                                                            d.reference_v_mm + 0.5 * d.reference_width_mm)});
    r = r + line.mul(d.reference_level - r);
  }
  for (const auto& [polygon, level] : d.others) {
    const cv::Mat other = Coverage(d, rows, cols, {polygon});
    r = r + other.mul(level - r);
  }
  Patch p;
  cv::GaussianBlur(r, p.r, cv::Size(0, 0), d.blur_px, d.blur_px, cv::BORDER_REPLICATE);
  if (d.noise > 0) {
    cv::Mat noise(rows, cols, CV_32F);
    cv::RNG rng(d.seed);
    rng.fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
    if (d.noise_grain_px > 0) {
      cv::GaussianBlur(noise, noise, cv::Size(0, 0), d.noise_grain_px, d.noise_grain_px, cv::BORDER_REFLECT);
      cv::Scalar mean, sigma;
      cv::meanStdDev(noise, mean, sigma);
      noise = (noise - mean[0]) / sigma[0];
    }
    p.r += d.noise * noise;
  }
  p.s = d.s;
  p.u0 = d.u_min;
  p.v0 = d.v_min;
  SmoothPatch(options, &p);
  return p;
}

StageRun RunStages(const SyntheticStroke& d, Stage last, const ExtractionOptions& o) {
  StageRun run;
  FlagCollector& flags = run.flags;
  run.patch = DrawPatch(d, o);
  const PlannedStroke stroke = d.Stroke();
  run.body = SegmentStroke(run.patch, stroke, o.body, &flags);
  if (flags.missing()) return run;
  run.sides = FindBodySides(run.patch, run.body, stroke, o.body, &flags);
  if (flags.missing()) return run;
  run.line = FindReferenceLine(run.patch, run.body, d.reference_offset_mm, d.reference_length_mm, o.reference);
  run.dwell = PlaceDwell(stroke, run.sides, run.line, o, &flags);
  run.blur = MeasureBlur(run.patch, run.sides, o.body, &flags);
  if (flags.missing() || last == Stage::kBody) return run;
  run.levels = MeasureLevels(run.patch, run.body, run.sides, run.blur, o, &flags);
  if (flags.missing() || last == Stage::kLevels) return run;
  run.region = FindDarkRegion(run.patch, run.body, run.blur, run.levels, o, &flags);
  if (flags.missing()) return run;
  run.rays = FindBackAlongRays(run.patch, run.body, run.sides, run.blur, run.levels, run.dwell, o.rays);
  JoinBack(run.rays, run.body, &run.region);
  if (last == Stage::kRegion) return run;
  run.outline = TraceOutline(run.patch, run.sides, run.blur, run.levels, run.dwell, run.region, o, &flags);
  if (flags.missing() || last == Stage::kOutline) return run;
  run.shape = ShapeFootprint(run.patch, run.body, run.sides, run.blur, run.levels, run.dwell, run.outline.points, o, &flags);
  return run;
}

std::vector<Point2> InFrame(const std::vector<Point2>& plan_outline, const DwellPosition& dwell) {
  std::vector<Point2> out;
  for (const Point2& q : plan_outline) out.push_back({q.u - dwell.u_origin_mm, q.v - dwell.v_mm});
  return out;
}

double DistanceToOutline(const std::vector<Point2>& polygon, const Point2& q) {
  double best = 1e18;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Point2& a = polygon[i];
    const Point2& b = polygon[(i + 1) % polygon.size()];
    const double du = b.u - a.u, dv = b.v - a.v;
    const double t = std::clamp(((q.u - a.u) * du + (q.v - a.v) * dv) / (du * du + dv * dv), 0.0, 1.0);
    best = std::min(best, std::hypot(q.u - (a.u + t * du), q.v - (a.v + t * dv)));
  }
  return best;
}

}  // namespace brushlab::extraction::testing
