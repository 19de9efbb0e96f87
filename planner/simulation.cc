#include "planner/simulation.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <iomanip>
#include <limits>
#include <numbers>
#include <sstream>

#include "datasets/error.h"

namespace brushlab {
namespace {

// Fixed-point polygon vertices for cv::fillPoly (subpixel: 8 bits).
constexpr int kShift = 8;

std::vector<cv::Point> ToPixels(const RasterFrame& f, const std::vector<Vec2>& points) {
  std::vector<cv::Point> out;
  out.reserve(points.size());
  for (const Vec2& p : points) {
    // fillPoly treats integer coordinates as pixel centres.
    const Vec2 q = f.PixelFromSheet(p);
    out.emplace_back(static_cast<int>(std::lround(q.x() * (1 << kShift))),
                     static_cast<int>(std::lround(q.y() * (1 << kShift))));
  }
  return out;
}

// The stroke's region as polygons for cv::fillPoly, which fills by the
// even-odd rule: the holes inside the outline stay empty.
std::vector<std::vector<cv::Point>> RegionPixels(const RasterFrame& f, const StrokeTrajectory& s) {
  std::vector<std::vector<cv::Point>> polygons{ToPixels(f, s.outline)};
  for (const Polyline2& hole : s.holes) polygons.push_back(ToPixels(f, hole));
  return polygons;
}

cv::Mat View(Mask& m) {
  return cv::Mat(m.frame.height_px, m.frame.width_px, CV_8U, m.pixels.data());
}

Mask Empty(const RasterFrame& frame) {
  Mask m;
  m.frame = frame;
  m.pixels.assign(static_cast<std::size_t>(frame.width_px) * frame.height_px, 0);
  return m;
}

// Convex hull of two footprints as pixel polygon.
std::vector<cv::Point> SweptHull(const RasterFrame& f, const PlannedSample& a,
                                 const PlannedSample* b, int curve_points) {
  std::vector<Vec2> points = FootprintCurve(a.footprint, curve_points);
  if (b != nullptr) {
    const std::vector<Vec2> next = FootprintCurve(b->footprint, curve_points);
    points.insert(points.end(), next.begin(), next.end());
  }
  std::vector<cv::Point> pixels = ToPixels(f, points);
  std::vector<cv::Point> hull;
  cv::convexHull(pixels, hull);
  return hull;
}

template <typename Draw>
void ForEachSweep(const std::vector<StrokeTrajectory>& strokes, const RasterFrame& f,
                  int curve_points, Draw draw) {
  for (std::size_t k = 0; k < strokes.size(); ++k) {
    const auto& samples = strokes[k].samples;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      const PlannedSample* next = i + 1 < samples.size() ? &samples[i + 1] : nullptr;
      draw(k, i, SweptHull(f, samples[i], next, curve_points));
    }
  }
}

}  // namespace

Vec2 RasterFrame::SheetFromPixel(double column, double row) const {
  return Vec2(min_x_mm + (column + 0.5) / px_per_mm, max_y_mm - (row + 0.5) / px_per_mm);
}

Vec2 RasterFrame::PixelFromSheet(const Vec2& p) const {
  return Vec2((p.x() - min_x_mm) * px_per_mm - 0.5, (max_y_mm - p.y()) * px_per_mm - 0.5);
}

std::int64_t Mask::Count() const {
  return std::count_if(pixels.begin(), pixels.end(), [](std::uint8_t v) { return v != 0; });
}

double Mask::AreaMm2() const {
  return static_cast<double>(Count()) / (frame.px_per_mm * frame.px_per_mm);
}

void SimulationOptions::Check() const {
  if (!(px_per_mm > 0.0) || px_per_mm > 200.0) {
    throw Error("simulation resolution must be in (0, 200] px/mm, got " + std::to_string(px_per_mm));
  }
  if (!(margin_mm >= 0.0)) throw Error("simulation margin must be >= 0 mm");
  if (footprint_curve_points < 1 || footprint_curve_points > 64) {
    throw Error("simulation footprint_curve_points must be in [1, 64], got " +
                std::to_string(footprint_curve_points));
  }
}

RasterFrame FrameFor(const std::vector<StrokeTrajectory>& strokes,
                     const SimulationOptions& options) {
  options.Check();
  double min_x = std::numeric_limits<double>::infinity(), max_x = -min_x;
  double min_y = min_x, max_y = -min_x;
  for (const StrokeTrajectory& s : strokes) {
    for (const Vec2& p : s.outline) {
      min_x = std::min(min_x, p.x());
      max_x = std::max(max_x, p.x());
      min_y = std::min(min_y, p.y());
      max_y = std::max(max_y, p.y());
    }
  }
  if (!std::isfinite(min_x)) throw Error("nothing to simulate: no stroke outlines");
  RasterFrame f;
  f.px_per_mm = options.px_per_mm;
  f.min_x_mm = std::floor(min_x - options.margin_mm);
  f.max_y_mm = std::ceil(max_y + options.margin_mm);
  f.width_px = static_cast<int>(std::ceil((max_x + options.margin_mm - f.min_x_mm) * f.px_per_mm));
  f.height_px = static_cast<int>(std::ceil((f.max_y_mm - (min_y - options.margin_mm)) * f.px_per_mm));
  return f;
}

Mask RasteriseTarget(const std::vector<StrokeTrajectory>& strokes, const RasterFrame& frame) {
  Mask m = Empty(frame);
  cv::Mat view = View(m);
  cv::Mat one;
  for (const StrokeTrajectory& s : strokes) {
    if (s.holes.empty()) {
      cv::fillPoly(view, RegionPixels(frame, s), cv::Scalar(1), cv::LINE_8, kShift);
      continue;
    }
    // One stroke at a time: its holes must not cut into the other strokes.
    one.create(frame.height_px, frame.width_px, CV_8U);
    one.setTo(0);
    cv::fillPoly(one, RegionPixels(frame, s), cv::Scalar(1), cv::LINE_8, kShift);
    view |= one;
  }
  return m;
}

Mask RasteriseSweep(const std::vector<StrokeTrajectory>& strokes, const RasterFrame& frame,
                    int footprint_curve_points) {
  Mask m = Empty(frame);
  cv::Mat view = View(m);
  ForEachSweep(strokes, frame, footprint_curve_points, [&](std::size_t, std::size_t, const std::vector<cv::Point>& hull) {
    cv::fillConvexPoly(view, hull, cv::Scalar(1), cv::LINE_8, kShift);
  });
  return m;
}

double CoverageMetrics::coverage() const { return target_mm2 > 0 ? covered_mm2 / target_mm2 : 0.0; }
double CoverageMetrics::outlying() const { return target_mm2 > 0 ? outlying_mm2 / target_mm2 : 0.0; }
double CoverageMetrics::iou() const {
  const double u = target_mm2 + outlying_mm2;
  return u > 0 ? covered_mm2 / u : 0.0;
}

std::string CoverageMetrics::BriefReport() const {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << "coverage " << coverage() << ", outlying "
      << outlying() << ", IoU " << iou();
  return out.str();
}

CoverageMetrics CompareMasks(const Mask& target, const Mask& ink) {
  if (target.frame.width_px != ink.frame.width_px || target.frame.height_px != ink.frame.height_px ||
      target.frame.px_per_mm != ink.frame.px_per_mm) {
    throw Error("masks to compare are on different rasters");
  }
  std::int64_t t = 0, i = 0, both = 0;
  for (std::size_t k = 0; k < target.pixels.size(); ++k) {
    const bool a = target.pixels[k] != 0, b = ink.pixels[k] != 0;
    t += a;
    i += b;
    both += a && b;
  }
  const double px2 = target.frame.px_per_mm * target.frame.px_per_mm;
  CoverageMetrics m;
  m.target_mm2 = t / px2;
  m.ink_mm2 = i / px2;
  m.covered_mm2 = both / px2;
  m.outlying_mm2 = (i - both) / px2;
  m.missed_mm2 = (t - both) / px2;
  return m;
}

std::string StrokePartToString(StrokePart part) {
  switch (part) {
    case StrokePart::kStart: return "start";
    case StrokePart::kBody: return "body";
    case StrokePart::kEnd: return "end";
    case StrokePart::kTurn: return "turn";
    case StrokePart::kHook: return "hook";
  }
  return "?";
}

std::vector<std::vector<StrokePart>> ClassifySamples(const std::vector<StrokeTrajectory>& strokes,
                                                     const PartCostOptions& options) {
  std::vector<std::vector<StrokePart>> parts(strokes.size());
  for (std::size_t k = 0; k < strokes.size(); ++k) {
    const StrokeTrajectory& s = strokes[k];
    if (s.samples.empty()) continue;
    const double length = s.samples.back().medial.arc_mm;
    const bool last_part = k + 1 == strokes.size() || strokes[k + 1].character != s.character ||
                           strokes[k + 1].stroke != s.stroke;
    const bool short_flick = s.part > 0 && last_part && length <= options.hook_length_mm;
    for (std::size_t i = 0; i < s.samples.size(); ++i) {
      StrokePart p = ClassifySample(s, i, options);
      const bool near_end = s.samples[i].medial.arc_mm > length - options.hook_length_mm;
      if (short_flick || (p == StrokePart::kTurn && near_end && last_part)) p = StrokePart::kHook;
      parts[k].push_back(p);
    }
  }
  return parts;
}

StrokePart ClassifySample(const StrokeTrajectory& stroke, std::size_t i,
                          const PartCostOptions& options) {
  const auto& s = stroke.samples;
  const double arc = s[i].medial.arc_mm;
  const double length = s.back().medial.arc_mm;
  // The median's own corners: compare the segment directions before and after.
  const auto direction_at = [&](double a) {
    const Polyline2& m = stroke.median;
    double run = 0.0;
    for (std::size_t k = 1; k < m.size(); ++k) {
      const double l = (m[k] - m[k - 1]).norm();
      if (run + l >= a || k + 1 == m.size()) return Vec2((m[k] - m[k - 1]) / std::max(l, 1e-12));
      run += l;
    }
    return Vec2::UnitX().eval();
  };
  const Vec2 before = direction_at(std::max(0.0, arc - options.turn_window_mm));
  const Vec2 after = direction_at(std::min(length, arc + options.turn_window_mm));
  const double turn = std::acos(std::clamp(before.dot(after), -1.0, 1.0)) * 180.0 / std::numbers::pi;
  if (turn > options.turn_angle_deg) return StrokePart::kTurn;
  if (arc < options.end_length_mm) return StrokePart::kStart;
  if (arc > length - options.end_length_mm) return StrokePart::kEnd;
  return StrokePart::kBody;
}

PartCosts AttributeCosts(const std::vector<StrokeTrajectory>& strokes, const Mask& target,
                         const Mask& ink, const PartCostOptions& options) {
  const RasterFrame& f = target.frame;
  PartCosts costs;
  costs.outlying_mm2.assign(strokes.size(), {});
  costs.missed_mm2.assign(strokes.size(), {});
  costs.missed_crossing_mm2.assign(strokes.size(), 0.0);
  // Label per sample: 1 + index into a flat list.
  std::vector<std::pair<int, StrokePart>> labels;
  std::vector<std::size_t> first(strokes.size(), 0);
  const std::vector<std::vector<StrokePart>> parts = ClassifySamples(strokes, options);
  for (std::size_t k = 0; k < strokes.size(); ++k) {
    first[k] = labels.size();
    for (std::size_t i = 0; i < strokes[k].samples.size(); ++i) {
      labels.emplace_back(static_cast<int>(k), parts[k][i]);
    }
  }
  cv::Mat drawn(f.height_px, f.width_px, CV_32S, cv::Scalar(0));
  ForEachSweep(strokes, f, options.footprint_curve_points,
               [&](std::size_t k, std::size_t i, const std::vector<cv::Point>& hull) {
    cv::fillConvexPoly(drawn, hull, cv::Scalar(static_cast<int>(first[k] + i + 1)), cv::LINE_8,
                       kShift);
  });
  // Missed target: nearest medial sample (a distance transform labelled by
  // the sample pixels), and the number of outlines over each pixel.
  cv::Mat seeds(f.height_px, f.width_px, CV_8U, cv::Scalar(1));
  cv::Mat seed_label(f.height_px, f.width_px, CV_32S, cv::Scalar(0));
  cv::Mat overlap(f.height_px, f.width_px, CV_8U, cv::Scalar(0));
  for (std::size_t k = 0; k < strokes.size(); ++k) {
    // The parts of a split stroke share its outline: count it once.
    const bool same_stroke = k > 0 && strokes[k - 1].character == strokes[k].character &&
                             strokes[k - 1].stroke == strokes[k].stroke;
    if (!same_stroke) {
      cv::Mat one(f.height_px, f.width_px, CV_8U, cv::Scalar(0));
      cv::fillPoly(one, RegionPixels(f, strokes[k]), cv::Scalar(1), cv::LINE_8, kShift);
      overlap += one;
    }
    for (std::size_t i = 0; i < strokes[k].samples.size(); ++i) {
      const Vec2 q = f.PixelFromSheet(strokes[k].samples[i].centre);
      const int c = std::clamp(static_cast<int>(std::lround(q.x())), 0, f.width_px - 1);
      const int r = std::clamp(static_cast<int>(std::lround(q.y())), 0, f.height_px - 1);
      seeds.at<std::uint8_t>(r, c) = 0;
      seed_label.at<int>(r, c) = static_cast<int>(first[k] + i + 1);
    }
  }
  cv::Mat distance, nearest;
  cv::distanceTransform(seeds, distance, nearest, cv::DIST_L2, cv::DIST_MASK_5,
                        cv::DIST_LABEL_PIXEL);
  // DIST_LABEL_PIXEL numbers the zero pixels in scan order from 1.
  std::vector<int> label_of_seed(1, 0);
  for (int r = 0; r < f.height_px; ++r) {
    for (int c = 0; c < f.width_px; ++c) {
      if (seeds.at<std::uint8_t>(r, c) == 0) label_of_seed.push_back(seed_label.at<int>(r, c));
    }
  }
  const double px2 = 1.0 / (f.px_per_mm * f.px_per_mm);
  for (int r = 0; r < f.height_px; ++r) {
    for (int c = 0; c < f.width_px; ++c) {
      const std::size_t idx = static_cast<std::size_t>(r) * f.width_px + c;
      const bool t = target.pixels[idx] != 0, i = ink.pixels[idx] != 0;
      if (i && !t) {
        const int l = drawn.at<int>(r, c);
        if (l > 0) {
          const auto& [k, part] = labels[static_cast<std::size_t>(l - 1)];
          costs.outlying_mm2[k][static_cast<int>(part)] += px2;
          costs.outlying_total_mm2[static_cast<int>(part)] += px2;
        }
      } else if (t && !i) {
        const int n = nearest.at<int>(r, c);
        const int l = n > 0 && n < static_cast<int>(label_of_seed.size()) ? label_of_seed[n] : 0;
        if (l <= 0) continue;
        const auto& [k, part] = labels[static_cast<std::size_t>(l - 1)];
        if (overlap.at<std::uint8_t>(r, c) >= 2) {
          costs.missed_crossing_mm2[k] += px2;
          costs.missed_crossing_total_mm2 += px2;
        } else {
          costs.missed_mm2[k][static_cast<int>(part)] += px2;
          costs.missed_total_mm2[static_cast<int>(part)] += px2;
        }
      }
    }
  }
  return costs;
}

Mask MaskFromGrey(const RasterFrame& frame, const std::vector<std::uint8_t>& grey,
                  double threshold) {
  THROW_CHECK(grey.size() == static_cast<std::size_t>(frame.width_px) * frame.height_px);
  Mask m = Empty(frame);
  const cv::Mat in(frame.height_px, frame.width_px, CV_8U, const_cast<std::uint8_t*>(grey.data()));
  cv::Mat out = View(m);
  if (threshold < 0) {
    cv::threshold(in, out, 0, 1, cv::THRESH_BINARY_INV | cv::THRESH_OTSU);
  } else {
    cv::threshold(in, out, threshold, 1, cv::THRESH_BINARY_INV);
  }
  return m;
}

std::vector<std::uint8_t> OverlayImage(const Mask& target, const Mask& ink) {
  std::vector<std::uint8_t> rgb(target.pixels.size() * 3, 255);
  for (std::size_t k = 0; k < target.pixels.size(); ++k) {
    const bool t = target.pixels[k] != 0, i = ink.pixels[k] != 0;
    std::uint8_t* p = &rgb[3 * k];
    if (t && i) {
      p[0] = p[1] = p[2] = 90;
    } else if (i) {
      p[0] = 220; p[1] = 40; p[2] = 40;
    } else if (t) {
      p[0] = 60; p[1] = 110; p[2] = 230;
    }
  }
  return rgb;
}

}  // namespace brushlab
