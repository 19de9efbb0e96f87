#include "calibration/extraction/checks.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <opencv2/imgproc.hpp>

namespace brushlab::extraction {
namespace {

// The body's front row in the column nearest `col` (patch px), walked from
// the centre line's front row: where the body ends in the bottom's own
// column. An asymmetric brush's front peaks aside of the body's centre
// line, and in the centre line's column the body ends short of its bottom.
// The centre line's front row where the column lies off the patch.
int BodyFrontRow(const cv::Mat& body, const CentreRun& run, double col) {
  const int c = static_cast<int>(std::lround(col));
  if (!(c >= 0 && c < body.cols)) return run.r_front;
  int r = run.r_front;
  if (body.at<std::uint8_t>(r, c)) {
    while (r + 1 < body.rows && body.at<std::uint8_t>(r + 1, c)) ++r;
    return r;
  }
  while (r > run.r_back && !body.at<std::uint8_t>(r, c)) --r;
  return body.at<std::uint8_t>(r, c) ? r : run.r_front;
}

}  // namespace

void CheckFootprint(const Patch& p, const StrokeBody& body, const BodySides& sides, const Levels& levels,
                    const DwellPosition& dwell, const FootprintRegion& region, const Outline& outline,
                    const FootprintShape& shape, const CheckOptions& o, FlagCollector* flags) {
  const FootprintVertices& vertices = shape.vertices;
  const double u_origin = dwell.u_origin_mm, v_ref = dwell.v_mm;
  // A brush's footprint narrows from its widest part to the tip: at the
  // 1/4 line it is not as wide as the body it swept. There, the outline
  // took the body's sides for the footprint's back.
  {
    const double width_mm = sides.full_width_px / p.s;
    const double quarter = std::abs(vertices[1].u - vertices[7].u);
    if (quarter > o.max_quarter_width * width_mm) {
      flags->Raise(kFlagIrregularOutline, "as wide at the 1/4 line as the body (" + Figure(quarter) + " of " +
                                              Figure(width_mm) + " mm): its back along the body's sides?");
      flags->Doubt(true);
    }
  }
  // A footprint's tip lies near its axis: one far to the side of the
  // bottom is the extreme point of a back too flat to locate it, unless
  // the tip's sides meet at it (a bent tip lies well aside of the bottom,
  // and the tip stage flags a back flat across the wedge itself).
  if (!shape.tip_is_point) {
    const double width = std::max({std::abs(vertices[1].u - vertices[7].u), std::abs(vertices[2].u - vertices[6].u),
                                   std::abs(vertices[3].u - vertices[5].u)});
    const double aside = std::abs(vertices[0].u - vertices[4].u);
    if (aside > o.max_tip_aside * width) {
      flags->Raise(kFlagIrregularOutline, "the tip " + Figure(aside) + " mm aside of the bottom, on a footprint " +
                                              Figure(width) + " mm wide");
    }
  }
  // A split tip whose prongs end level: vertex 1 may be either.
  FlagAmbiguousProngs(shape.prongs_ambiguous, shape.prongs, shape.prong_lead_tolerance_mm, flags);
  // A notch facing the tip is a split tip's only behind a tip its model
  // places; behind one it does not, it may be a blot or a second
  // footprint's back.
  if (outline.split_notch_mm > 0 && !(shape.tip_se_mm <= o.split_tip_max_se_mm)) {
    flags->Raise(kFlagMultipleFootprints, "the outline is concave (" + Figure(outline.split_notch_mm) +
                                              " mm deep, facing the tip) behind a tip placed to " +
                                              Figure(shape.tip_se_mm) + " mm: a split tip, or two footprints?");
  }
  // The other dark regions that are not part of the footprint found.
  {
    std::vector<cv::Point> polygon;
    for (const Point2& q : shape.outline) {
      polygon.emplace_back(static_cast<int>(std::lround(p.Col(q.u + u_origin))),
                           static_cast<int>(std::lround(p.Row(q.v + v_ref))));
    }
    cv::Mat footprint = cv::Mat::zeros(body.body.size(), CV_8U);
    if (polygon.size() >= 3) cv::fillPoly(footprint, std::vector<std::vector<cv::Point>>{polygon}, cv::Scalar(255));
    for (const OtherFootprint& other : region.others) {
      const int area = cv::countNonZero(other.mask);
      if (cv::countNonZero(other.mask & footprint) < o.other_max_overlap * area) {
        flags->Raise(kFlagMultipleFootprints, other.why);
      }
    }
  }
  // Cross-checks with the centre line: the tip where its sharp step is, the
  // front where the body ends (the stroke stops at the dwell; the front
  // row's far edge, half a row on).
  {
    const double v_tip_line = p.V(levels.r_tip) - v_ref;
    const double v_front_line = p.V(BodyFrontRow(body.body, levels.run, p.Col(vertices[4].u + u_origin)) + 0.5) - v_ref;
    const double v_tip_contour = outline.v_tip_contour, v_tip_rays = region.v_tip_rays;
    // Against the back the rays found, and against the centre line's
    // first sharp step. That step can be a fold of uneven ink on a long
    // footprint, or lost in a blurred photo's noise: the rays' agreement
    // (a whole back, not one line) outweighs it.
    const bool rays_agree = std::isfinite(v_tip_rays) && std::abs(v_tip_contour - v_tip_rays) <= o.tip_rays_tolerance_mm;
    if (std::isfinite(v_tip_rays) && !rays_agree) {
      flags->Raise(kFlagIrregularOutline, "tip " + Figure(v_tip_contour - v_tip_rays) + " mm from the back the rays found");
      flags->Doubt(std::abs(v_tip_contour - v_tip_rays) > o.doubt_tip_mm);
    }
    if (std::abs(v_tip_contour - v_tip_line) > o.tip_line_tolerance_mm && !rays_agree) {
      flags->Raise(kFlagIrregularOutline, "tip " + Figure(v_tip_contour - v_tip_line) +
                                              " mm from the centre line's darkening step");
    }
    if (std::abs(vertices[4].v - v_front_line) > o.bottom_tolerance_mm) {
      flags->Raise(kFlagIrregularOutline, "bottom " + Figure(vertices[4].v - v_front_line) +
                                              " mm from the body's front end");
      flags->Doubt(std::abs(vertices[4].v - v_front_line) > o.doubt_bottom_mm);
    }
  }
}

double FootprintQuality(const Levels& levels, const DwellPosition& dwell, const Outline& outline,
                        const ExtractionOptions& options) {
  const CheckOptions& o = options.checks;
  const double contrast_term = std::min(1.0, o.quality_contrast_fraction * options.max_edge_se_mm / levels.edge_se_mm);
  const double plan_term = std::exp(-std::hypot(dwell.u_path_mm, dwell.v_mm) / options.max_plan_offset_mm);
  return contrast_term * outline.edge_fraction * ((1.0 - o.quality_plan_weight) + o.quality_plan_weight * plan_term);
}

}  // namespace brushlab::extraction
