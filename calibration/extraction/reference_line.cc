#include "calibration/extraction/reference_line.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <vector>

#include "calibration/extraction/common.h"

namespace brushlab::extraction {
namespace {

// The fewest pixels between an edge and the level read beside it.
constexpr int kMinLevelDepthPx = 2;
// A darkest-pixel search starts above any reflectance.
constexpr float kAboveAnyReflectance = 10;
// The paper's reflectance once the lighting is divided out.
constexpr double kPaper = 1.0;

}  // namespace

ReferenceLine FindReferenceLine(const Patch& p, const StrokeBody& stroke_body, double ref_offset,
                                double ref_length, const ReferenceOptions& o) {
  ReferenceLine out;
  const cv::Mat& body = stroke_body.body;
  const cv::Mat& ink = stroke_body.ink;
  std::vector<double> vs;
  const double half_cross = o.search_half_mm;
  for (double u = ref_offset + o.end_skip * ref_length; u <= ref_offset + (1.0 - o.end_skip) * ref_length;
       u += 1.0 / p.s) {
    const int c = static_cast<int>(std::lround(p.Col(u)));
    if (c < 0 || c >= p.r.cols) continue;
    const int ra = std::max(1, static_cast<int>(p.Row(-half_cross)));
    const int rb = std::min(p.r.rows - 2, static_cast<int>(p.Row(half_cross)));
    int best = -1;
    float darkest = kAboveAnyReflectance;
    for (int r = ra; r <= rb; ++r) {
      if (!body.at<std::uint8_t>(r, c) && ink.at<std::uint8_t>(r, c) && p.smooth.at<float>(r, c) < darkest) {
        darkest = p.smooth.at<float>(r, c);
        best = r;
      }
    }
    if (best < 0) continue;
    // Column profile of r.
    const double level_in = p.r.at<float>(best, c);
    const int k = std::max(kMinLevelDepthPx, static_cast<int>(o.level_depth_mm * p.s));
    int a = best, b = best;
    const double lev0 = 0.5 * (kPaper + level_in);
    while (a > ra && p.r.at<float>(a - 1, c) < lev0) --a;
    while (b < rb && p.r.at<float>(b + 1, c) < lev0) ++b;
    if (a <= ra || b >= rb || (b - a) > o.max_width_mm * p.s) continue;
    const double out_a = p.r.at<float>(std::max(0, a - k), c);
    const double out_b = p.r.at<float>(std::min(p.r.rows - 1, b + k), c);
    const double la = 0.5 * (level_in + out_a), lb = 0.5 * (level_in + out_b);
    int i = a;
    while (i > 0 && p.r.at<float>(i - 1, c) < la) --i;
    while (i < best && p.r.at<float>(i, c) >= la) ++i;
    int j = b;
    while (j < p.r.rows - 1 && p.r.at<float>(j + 1, c) < lb) ++j;
    while (j > best && p.r.at<float>(j, c) >= lb) --j;
    if (i <= 0 || j >= p.r.rows - 1) continue;
    const double lo = (i - 1) + Cross(p.r.at<float>(i - 1, c), p.r.at<float>(i, c), la);
    const double hi = j + Cross(p.r.at<float>(j, c), p.r.at<float>(j + 1, c), lb);
    vs.push_back(0.5 * (lo + hi));
  }
  // Columns in the middle part, one per patch pixel.
  const double expected = (1.0 - 2 * o.end_skip) * ref_length * p.s;
  if (vs.size() >= o.min_column_fraction * expected) {
    out.v_mm = p.V(UpperMedian(vs));
    // Near end: along the line's centre row, where it first reaches half
    // its darkness, searched from the stroke side.
    const double row = p.Row(out.v_mm);
    const double level_in = Bilinear(p.r, p.Col(ref_offset + 0.5 * ref_length), row);
    double u_end = kNaN;
    for (double u = ref_offset + 0.5 * ref_length; u > ref_offset - o.end_search_mm; u -= 1.0 / p.s) {
      const float a = Bilinear(p.r, p.Col(u), row);
      const float b = Bilinear(p.r, p.Col(u - 1.0 / p.s), row);
      const double lev = 0.5 * (level_in + kPaper);
      if (a < lev && b >= lev) {
        u_end = u - Cross(a, b, lev) / p.s;
        break;
      }
    }
    if (std::isfinite(u_end)) out.end_offset_across_mm = u_end - ref_offset;
  }
  return out;
}

namespace {

// The origin is the (registered) stroke's dwell position: the reference
// line and the body's centre line are checks.
DwellPosition PlaceRegisteredDwell(const PlannedStroke& stroke, const BodySides& sides, const ReferenceLine& line,
                                   const ExtractionOptions& o, FlagCollector* flags) {
  DwellPosition out;
  const double u_path = sides.u_path_mm;
  out.u_path_mm = u_path;
  out.reference_end_offset_across_mm = line.end_offset_across_mm;
  const double most = o.max_registered_across_mm + o.max_registered_across_widths * sides.full_width_mm;
  if (std::abs(u_path) > most) {
    flags->Raise(kFlagFarFromPlan, "the body's centre line is " + Figure(u_path) +
                                       " mm across from the registered tool path (a brush's offset, its "
                                       "asymmetry's included, is under " + Figure(most) + " mm)");
  }
  out.x_mm = stroke.x_mm;
  out.y_mm = stroke.y_mm;
  if (o.registered_along_from_reference) {
    if (!std::isfinite(line.v_mm)) return out;
    out.v_mm = line.v_mm;
    const double phi = stroke.direction_deg * std::numbers::pi / 180.0;
    out.x_mm += line.v_mm * std::cos(phi);
    out.y_mm += line.v_mm * std::sin(phi);
    return out;
  }
  if (std::isfinite(line.v_mm) && std::abs(line.v_mm) > o.max_reference_along_mm) {
    flags->Raise(kFlagReferenceDisagrees, "the reference line is " + Figure(line.v_mm) +
                                              " mm along from the registered dwell position");
  }
  return out;
}

}  // namespace

DwellPosition PlaceDwell(const PlannedStroke& stroke, const BodySides& sides, const ReferenceLine& line,
                         const ExtractionOptions& o, FlagCollector* flags) {
  DwellPosition out;
  const double u_path = sides.u_path_mm;
  out.u_path_mm = u_path;
  if (o.origin_from_stroke) return PlaceRegisteredDwell(stroke, sides, line, o, flags);
  // Across, the footprint frame's origin is the tool path: the body's
  // centre line follows the path the robot actually took (its deviations
  // across, a sheet placed off its frame), or on request the planned path
  // (a perfectly placed robot: an asymmetric brush keeps its offset from
  // the tool point, which the centre line takes out).
  out.u_origin_mm = o.across_from_plan ? 0.0 : u_path;
  out.reference_end_offset_across_mm = line.end_offset_across_mm;
  double v_ref = line.v_mm;
  if (!std::isfinite(v_ref)) {
    flags->Raise(kFlagReferenceNotFound,
                 "no reference line beside the stroke: the dwell position along it is the plan's");
    v_ref = 0.0;
  }
  out.v_mm = v_ref;
  if (std::isfinite(out.reference_end_offset_across_mm) &&
      std::abs(out.reference_end_offset_across_mm - u_path) > o.reference_tolerance_mm) {
    flags->Raise(kFlagReferenceDisagrees, "reference line end " + Figure(out.reference_end_offset_across_mm) +
                                              " mm across vs body centre " + Figure(u_path) + " mm");
  }
  // Across, the frame's origin is the body's centre line: a line well off
  // the planned path is an asymmetric brush (its offset then missing from
  // the footprint) or a misplaced stroke; the footprint is not to be
  // trusted across by that much.
  if (!o.across_from_plan && std::abs(u_path) > o.max_across_offset_mm) {
    flags->Raise(kFlagFarFromPlan, "the body's centre line is " + Figure(u_path) +
                                       " mm across from the planned path (an asymmetric brush or a misplaced stroke)");
  }
  if (std::hypot(u_path, v_ref) > o.max_plan_offset_mm) {
    flags->Raise(kFlagFarFromPlan, "dwell " + Figure(std::hypot(u_path, v_ref)) + " mm from the plan");
  }
  const double phi = stroke.direction_deg * std::numbers::pi / 180.0;
  out.x_mm = stroke.x_mm + out.u_origin_mm * std::sin(phi) + v_ref * std::cos(phi);
  out.y_mm = stroke.y_mm - out.u_origin_mm * std::cos(phi) + v_ref * std::sin(phi);
  return out;
}

}  // namespace brushlab::extraction
