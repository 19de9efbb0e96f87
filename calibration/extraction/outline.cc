#include "calibration/extraction/outline.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include <opencv2/imgproc.hpp>

#include "calibration/extraction/common.h"

namespace brushlab::extraction {
namespace {

// The hull is walked at least a pixel apart.
constexpr double kMinSpacingPx = 1.0;
// Below these the hull's direction or the gradient has none.
constexpr double kMinDirection = 1e-9;
constexpr double kMinGradient = 1e-6;
// The profile is re-centred until its edge lies within this fraction of
// the search from its middle.
constexpr double kCentredFraction = 0.5;
// A Gaussian-blurred step's 10-90 % width per sigma (2 x 1.2816).
constexpr double kEdgeWidthPerSigma = 2.563;
// A gap's turn is read on the outline's direction over this many points
// on either side.
constexpr std::size_t kGapDirectionPoints = 3;
// A bridge's cubic is fitted to the measured outline over half its chord
// before and after it (a side that departs tangentially from the body's
// is nearly a parabola over that span; longer, the front's turn enters),
// with at least this many points each side (two determine a direction,
// the others its noise).
constexpr double kBridgeReachChords = 0.5;
constexpr std::size_t kBridgeAnchorPoints = 4;
// A bridge spans a smooth side's turn (a side leaving the body's
// tangentially turns ~10 deg over the band's narrow stretch); a corner
// (a split tip's notch, two footprints meeting) turns more: not bridged.
constexpr double kBridgeMaxTurnDeg = 30.0;
// The paper's reflectance once the lighting is divided out.
constexpr double kPaper = 1.0;

}  // namespace

std::vector<HullSample> SampleHull(const Patch& p, const cv::Mat& region, const OutlineOptions& o,
                                   FlagCollector* flags) {
  std::vector<HullSample> sampled;
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(region, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  if (contours.empty()) {
    flags->Missing(0, "no footprint outline");
    return sampled;
  }
  const auto& contour = *std::max_element(contours.begin(), contours.end(),
                                          [](const auto& a, const auto& b) { return a.size() < b.size(); });
  std::vector<cv::Point> hull;
  cv::convexHull(contour, hull);
  const double spacing = std::max(kMinSpacingPx, o.spacing_mm * p.s);
  std::vector<cv::Point2d> walk;
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const cv::Point2d a = hull[i], b = hull[(i + 1) % hull.size()];
    const double length = cv::norm(b - a);
    const double start = walk.empty() ? 0.0 : spacing - cv::norm(a - walk.back());
    for (double t = std::max(0.0, start); t < length; t += spacing) walk.push_back(a + (b - a) * (t / length));
  }
  cv::Point2d centre(0, 0);
  for (const cv::Point2d& q : walk) centre += q;
  centre *= 1.0 / std::max<std::size_t>(1, walk.size());
  // The normal from the hull's direction over a short span either side,
  // so that a corner turns it over a few samples.
  const std::size_t n = walk.size();
  const std::size_t k = std::max<std::size_t>(1, static_cast<std::size_t>(std::lround(o.normal_span_mm * p.s / spacing)));
  for (std::size_t i = 0; i < n && n > 2 * k; ++i) {
    const cv::Point2d d = walk[(i + k) % n] - walk[(i + n - k) % n];
    double nx = d.y, ny = -d.x;
    const double g = std::hypot(nx, ny);
    if (g < kMinDirection) continue;
    if (nx * (walk[i].x - centre.x) + ny * (walk[i].y - centre.y) < 0) {
      nx = -nx;
      ny = -ny;
    }
    sampled.push_back({walk[i].x, walk[i].y, nx / g, ny / g});
  }
  return sampled;
}

EdgeLocator::EdgeLocator(const Patch& patch, const BodySides& sides, const Blur& blur, const Levels& levels,
                         const DwellPosition& dwell, const OutlineOptions& options)
    : p_(patch), sides_(sides), blur_(blur), levels_(levels), dwell_(dwell), o_(options) {
  reach_px_ = std::max(o_.profile_reach_mm * p_.s, o_.profile_reach_blurs * blur_.max_px);
  reach_ = static_cast<int>(std::ceil(reach_px_ / o_.profile_step_px));
}

LocatedEdge EdgeLocator::LocateAlong(const HullSample& q, double fixed_body) const {
  const Patch& p = p_;
  const double step = o_.profile_step_px;
  const int reach = reach_;
  const double reach_px = reach_px_;
  const double body_level = levels_.body, dwell_level = levels_.dwell;
  LocatedEdge l;
  const double nx = q.nx, ny = q.ny;
  l.nx = nx;
  l.ny = ny;
  const double blur_n = blur_.Along(p, nx, ny);
  l.blur = blur_n;
  const double x0 = -reach * step;
  // Ahead of its widest part the footprint meets the paper (the stroke
  // ends with it); behind, the body swept by the footprints before it
  // runs beside it, out to the body's straight sides: the outer step is
  // where this normal meets them (distance from q, px).
  double outer_q = kNaN;
  if (ny < 0) {
    for (const SideLine& line : {sides_.left, sides_.right}) {
      const double denom = nx - line.slope * ny;
      if (std::abs(denom) < kMinDirection) continue;
      const double t = (line.at0 + line.slope * q.y - q.x) / denom;
      if (t > -reach_px && (!std::isfinite(outer_q) || t < outer_q)) outer_q = t;
    }
  }
  l.outer = outer_q;
  // The region's boundary can lie a few pixels off the edge (next to a
  // strong edge the region stops short): the profile is re-centred on
  // the edge found until it sits in its middle.
  std::vector<double> prof(static_cast<std::size_t>(2 * reach + 1));
  const double search = std::min(o_.search_reach_fraction * reach_px, std::max(o_.search_px, o_.search_blurs * blur_n));
  double centre = 0.0;
  EdgeFit fit;
  for (int pass = 0; pass < o_.recentring_passes; ++pass) {
    bool ok = true;
    for (int k = -reach; k <= reach; ++k) {
      const double t = centre + k * step;
      const float x = Bilinear(p.r, q.x + t * nx, q.y + t * ny);
      if (!std::isfinite(x)) {
        ok = false;
        break;
      }
      prof[static_cast<std::size_t>(k + reach)] = x;
    }
    if (!ok) return l;
    fit = FitEdgeProfile(prof, x0, step, blur_n, outer_q - centre, -search, search, fixed_body);
    if (!fit.ok) return l;
    fit.edge += centre;
    if (std::abs(fit.edge - centre) < kCentredFraction * search) break;
    centre = fit.edge;
  }
  // The dark region stops short of the footprint's strong edges (up to
  // ~0.75 mm at the front): the edge may lie a little further from it.
  if (std::abs(fit.edge) > o_.max_edge_offset_mm * p.s) return l;
  // The fit must explain the profile to the noise (a bad model: another
  // ink, a leak into the body), and the step be the footprint's.
  if (fit.rms > o_.max_rms_noises * levels_.noise + o_.max_rms_extra) return l;
  if (!(fit.beyond - fit.inside > o_.min_step_fraction * (body_level - dwell_level))) return l;
  // Ahead of the widest part the step is to the paper (reflectance ~1
  // after the lighting is divided out), not a fold of uneven ink inside.
  if (ny >= 0 && !(fit.beyond > body_level + o_.paper_fraction * (kPaper - body_level))) return l;
  // Behind it, a band of body wide enough to show its level is body, not
  // paper (a step taken at the body's own side).
  if (std::isfinite(outer_q) && fit.band > o_.min_band_blurs * blur_n &&
      !(fit.beyond < body_level + o_.paper_fraction * (kPaper - body_level))) {
    return l;
  }
  l.fit = fit;
  l.at = {p.U(q.x + fit.edge * nx) - dwell_.u_origin_mm, p.V(q.y + fit.edge * ny) - dwell_.v_mm};
  l.ok = true;
  return l;
}

LocatedEdge EdgeLocator::Locate(const HullSample& q, double fixed_body) const {
  const LocatedEdge l = LocateAlong(q, fixed_body);
  if (!l.ok) return l;
  const double ex = q.x + l.fit.edge * q.nx, ey = q.y + l.fit.edge * q.ny;
  const double gxe = Bilinear(p_.gx, ex, ey), gye = Bilinear(p_.gy, ex, ey);
  const double g = std::hypot(gxe, gye);
  if (!(g > kMinGradient)) return l;
  const HullSample along_gradient{ex, ey, gxe / g, gye / g};
  const double turn = along_gradient.nx * q.nx + along_gradient.ny * q.ny;
  if (turn > std::cos(o_.refit_min_turn_deg * std::numbers::pi / 180) || turn < o_.refit_max_turn_cosine) return l;
  LocatedEdge again = LocateAlong(along_gradient, fixed_body);
  if (!again.ok) return l;
  const double moved = std::hypot(ex + again.fit.edge * along_gradient.nx - q.x,
                                  ey + again.fit.edge * along_gradient.ny - q.y);
  return moved <= o_.max_refit_move_mm * p_.s ? again : l;
}

std::vector<Point2> RemoveSpikes(std::vector<Point2> outline, const OutlineOptions& o) {
  const std::size_t m0 = outline.size();
  const auto gap = [&](std::size_t i, std::size_t j) {
    return std::hypot(outline[i % m0].u - outline[j % m0].u, outline[i % m0].v - outline[j % m0].v);
  };
  std::vector<double> spacing;
  for (std::size_t i = 0; i < m0; ++i) spacing.push_back(gap(i, i + 1));
  const double typical = UpperMedian(spacing);
  std::vector<Point2> kept;
  for (std::size_t i = 0; i < m0; ++i) {
    const double before = gap(i + m0 - 1, i), after = gap(i, i + 1), across = gap(i + m0 - 1, i + 1);
    const bool spike = before > o.spike_spacings * typical + o.spike_mm &&
                       after > o.spike_spacings * typical + o.spike_mm &&
                       across < o.spike_return_fraction * std::min(before, after);
    if (!spike) kept.push_back(outline[i]);
  }
  if (kept.size() >= static_cast<std::size_t>(o.min_points)) outline = std::move(kept);
  return outline;
}

std::vector<Point2> RemoveOffPoints(std::vector<Point2> outline, double tip_zone_v, const OutlineOptions& o) {
  const std::size_t min_points = static_cast<std::size_t>(o.min_points);
  for (int pass = 0; pass < o.off_point_passes && outline.size() >= min_points; ++pass) {
    const std::size_t m0 = outline.size();
    const std::vector<double> deviation = SecondNeighbourDeviations(outline);
    const double limit = std::max(o.off_point_min_mm, o.off_point_sigmas * kMadToSigma * UpperMedian(deviation));
    std::vector<Point2> kept;
    for (std::size_t i = 0; i < m0; ++i) {
      if (deviation[i] <= limit || outline[i].v < tip_zone_v) kept.push_back(outline[i]);
    }
    if (kept.size() == m0 || kept.size() < min_points) break;
    outline = std::move(kept);
  }
  return outline;
}

double DeepestConcavity(const std::vector<Point2>& outline) {
  std::vector<cv::Point2f> points;
  for (const Point2& q : outline) points.emplace_back(static_cast<float>(q.u), static_cast<float>(q.v));
  std::vector<cv::Point2f> hull;
  cv::convexHull(points, hull);
  double concave = 0;
  for (const cv::Point2f& q : points) concave = std::max(concave, std::abs(cv::pointPolygonTest(hull, q, true)));
  return concave;
}

Notches DeepestNotches(const std::vector<Point2>& outline, double max_tilt_deg) {
  Notches out;
  const std::size_t m = outline.size();
  if (m < 3) return out;
  std::vector<cv::Point2f> points;
  for (const Point2& q : outline) points.emplace_back(static_cast<float>(q.u), static_cast<float>(q.v));
  std::vector<int> hull;
  cv::convexHull(points, hull, false, false);
  const std::size_t h = hull.size();
  if (h < 3) return out;
  // The hull's vertices in the outline's own order (each pocket the
  // outline's points between two of them).
  std::size_t increasing = 0;
  for (std::size_t k = 0; k < h; ++k) increasing += hull[(k + 1) % h] > hull[k];
  if (2 * increasing < h) std::reverse(hull.begin(), hull.end());
  cv::Point2d centre(0, 0);
  for (int i : hull) centre += cv::Point2d(points[static_cast<std::size_t>(i)]) / static_cast<double>(h);
  const double v_middle = 0.5 * (Rearmost(outline)->v + Foremost(outline)->v);
  const double min_facing = std::cos(max_tilt_deg * std::numbers::pi / 180.0);
  for (std::size_t k = 0; k < h; ++k) {
    const std::size_t from = static_cast<std::size_t>(hull[k]), to = static_cast<std::size_t>(hull[(k + 1) % h]);
    const cv::Point2d a(points[from]), b(points[to]);
    const cv::Point2d ab = b - a;
    const double length = cv::norm(ab);
    if (!(length > 0)) continue;
    cv::Point2d normal(ab.y / length, -ab.x / length);
    if (normal.dot(a - centre) < 0) normal = -normal;
    // The pocket under this bridge: its deepest point.
    double depth = 0.0;
    cv::Point2d deepest = a;
    for (std::size_t i = (from + 1) % m; i != to; i = (i + 1) % m) {
      const cv::Point2d q(points[i]);
      const double d = (a - q).dot(normal);
      if (d > depth) {
        depth = d;
        deepest = q;
      }
    }
    const bool split_tip = deepest.y < v_middle && -normal.y >= min_facing;
    double& notch = split_tip ? out.split_tip_mm : out.other_mm;
    notch = std::max(notch, depth);
  }
  return out;
}

std::vector<Point2> BridgeUnresolved(const std::vector<Point2>& outline, const std::vector<bool>& unresolved,
                                     double spacing_mm, double reach_chords, std::size_t min_anchor_points) {
  const std::size_t m = outline.size();
  if (unresolved.size() != m || !(spacing_mm > 0) || !(reach_chords > 0)) return outline;
  std::vector<std::size_t> measured;
  for (std::size_t i = 0; i < m; ++i) {
    if (!unresolved[i]) measured.push_back(i);
  }
  const std::size_t r = measured.size();
  if (r == m || r < 2 * min_anchor_points + 2) return outline;
  std::vector<Point2> out;
  for (std::size_t j = 0; j < r; ++j) {
    const std::size_t ia = measured[j], ib = measured[(j + 1) % r];
    out.push_back(outline[ia]);
    const std::size_t run = (ib + m - ia) % m;  // outline steps from a to b
    if (run <= 1) continue;
    const Point2& a = outline[ia];
    const Point2& b = outline[ib];
    const auto keep = [&] {
      for (std::size_t k = 1; k < run; ++k) out.push_back(outline[(ia + k) % m]);
    };
    const double chord = std::hypot(b.u - a.u, b.v - a.v);
    if (!(chord > kMinDirection)) {
      keep();
      continue;
    }
    // The chord's frame: x along it from a, y to its left.
    const double cu = (b.u - a.u) / chord, cv = (b.v - a.v) / chord;
    const auto x_of = [&](const Point2& q) { return (q.u - a.u) * cu + (q.v - a.v) * cv; };
    const auto y_of = [&](const Point2& q) { return -(q.u - a.u) * cv + (q.v - a.v) * cu; };
    // The measured points along the outline within reach before a and
    // after b, each side's x going the chord's way (else the outline
    // turns too much for a curve over the chord).
    const double reach = reach_chords * chord;
    std::vector<std::size_t> used;
    std::size_t before = 0, after = 0, first = ia, last = ib;
    bool monotone = true;
    double last_x = kNaN;
    for (std::size_t k = 0; k < r / 2; ++k) {
      const Point2& q = outline[measured[(j + r - k) % r]];
      const double x = x_of(q);
      if (x < -reach) break;
      if (std::isfinite(last_x) && !(x < last_x)) monotone = false;
      last_x = x;
      used.push_back(measured[(j + r - k) % r]);
      first = measured[(j + r - k) % r];
      ++before;
    }
    last_x = kNaN;
    for (std::size_t k = 1; k <= r / 2; ++k) {
      const Point2& q = outline[measured[(j + k) % r]];
      const double x = x_of(q);
      if (x > chord + reach) break;
      if (std::isfinite(last_x) && !(x > last_x)) monotone = false;
      last_x = x;
      used.push_back(measured[(j + k) % r]);
      last = measured[(j + k) % r];
      ++after;
    }
    // y = c0 + c1 x + c2 x^2 + c3 x^3 by least squares (x over the chord).
    cv::Matx44d ata = cv::Matx44d::zeros();
    cv::Vec4d aty(0, 0, 0, 0);
    for (std::size_t i : used) {
      const double x = x_of(outline[i]) / chord, y = y_of(outline[i]);
      const cv::Vec4d row(1, x, x * x, x * x * x);
      ata += row * row.t();
      aty += row * y;
    }
    // The outline's turn from before a to after b: a smooth side's, not a
    // corner's.
    const double turn = std::abs(std::remainder(
        std::atan2(outline[last].v - b.v, outline[last].u - b.u) - std::atan2(a.v - outline[first].v, a.u - outline[first].u),
        2 * std::numbers::pi));
    cv::Vec4d c;
    if (!monotone || turn > kBridgeMaxTurnDeg * std::numbers::pi / 180 || before < min_anchor_points || after < min_anchor_points ||
        !cv::solve(ata, aty, c, cv::DECOMP_CHOLESKY)) {
      keep();
      continue;
    }
    const int pieces = std::max(1, static_cast<int>(std::lround(chord / spacing_mm)));
    for (int k = 1; k < pieces; ++k) {
      const double x = static_cast<double>(k) / pieces;
      const double y = c[0] + c[1] * x + c[2] * x * x + c[3] * x * x * x;
      out.push_back({a.u + x * chord * cu - y * cv, a.v + x * chord * cv + y * cu});
    }
  }
  return out;
}

std::vector<Point2> SmoothOutline(const std::vector<Point2>& outline) {
  std::vector<Point2> smoothed(outline.size());
  const std::size_t m = outline.size();
  for (std::size_t i = 0; i < m; ++i) {
    const Point2& a = outline[(i + m - 1) % m];
    const Point2& b = outline[i];
    const Point2& c = outline[(i + 1) % m];
    smoothed[i] = {(a.u + 2 * b.u + c.u) / 4, (a.v + 2 * b.v + c.v) / 4};
  }
  return smoothed;
}

Outline TraceOutline(const Patch& p, const BodySides& sides, const Blur& blur, const Levels& levels,
                     const DwellPosition& dwell, const FootprintRegion& region, const ExtractionOptions& options,
                     FlagCollector* flags) {
  const OutlineOptions& o = options.outline;
  Outline out;
  const std::vector<HullSample> sampled = SampleHull(p, region.region, o, flags);
  if (flags->missing()) return out;
  // Edges: along the normal of each hull point, the profile of the
  // unsmoothed reflectance fitted by the footprint-edge model.
  const EdgeLocator locator(p, sides, blur, levels, dwell, o);
  std::vector<LocatedEdge> located;
  for (const HullSample& q : sampled) located.push_back(locator.Locate(q, kNaN));
  // The body's level beside the footprint, per side, from the fits whose
  // band of body was wide enough to show it; then the narrow bands (near
  // the widest part, where footprint edge and body edge merge) again with
  // that level given: fitted there, two steps close together could stand
  // in for one.
  {
    std::vector<double> side_levels[2];
    for (const LocatedEdge& l : located) {
      if (l.ok && l.fit.band > o.min_band_blurs * l.blur) side_levels[l.nx > 0].push_back(l.fit.beyond);
    }
    for (std::size_t i = 0; i < located.size(); ++i) {
      LocatedEdge& l = located[i];
      if (!std::isfinite(l.outer) || (l.ok && l.fit.band > o.min_band_blurs * l.blur)) continue;
      const std::vector<double>& side = side_levels[l.nx > 0];
      if (side.size() < static_cast<std::size_t>(o.min_side_level_fits)) continue;
      l = locator.Locate(sampled[i], UpperMedian(side));
    }
  }
  std::vector<Point2> outline;
  std::vector<bool> unresolved;
  double width_sum = 0;
  int width_n = 0;
  for (const LocatedEdge& l : located) {
    if (!l.ok) continue;
    outline.push_back(l.at);
    // The edge within a few blurs of the body's side: a band too narrow
    // to show the footprint's step (or the two merged).
    unresolved.push_back(o.bridge_narrow_bands && std::isfinite(l.outer) &&
                         std::abs(l.outer - l.fit.edge) < o.min_band_blurs * l.blur);
    width_sum += kEdgeWidthPerSigma * l.blur / p.s;
    ++width_n;
  }
  out.edge_width_mm = width_n ? width_sum / width_n : kNaN;
  if (outline.size() < static_cast<std::size_t>(o.min_points)) {
    flags->Missing(kFlagIrregularOutline, "edges found at too few outline points");
    return out;
  }
  // The edges as measured (the refinement starts from them: its model of
  // the pixels measures the narrow bands itself) and bridged (the shape);
  // one and the same where no band was too narrow (or none is bridged).
  const bool bridging = std::find(unresolved.begin(), unresolved.end(), true) != unresolved.end();
  std::vector<Point2> measured;
  if (bridging) {
    measured = outline;
    outline = BridgeUnresolved(outline, unresolved, o.spacing_mm, kBridgeReachChords, kBridgeAnchorPoints);
  }
  // The tip's rounding (a blurred wedge, not a step: its profiles fail
  // the step fit) is the tip model's; the checks of the edges found leave
  // it out.
  const double tip_zone_mm = std::max(o.tip_zone_mm, o.tip_zone_blurs * blur.max_px / p.s);
  const double tip_zone_v = Rearmost(outline)->v + tip_zone_mm;
  {
    std::size_t counted = 0, ok = 0;
    for (std::size_t i = 0; i < located.size(); ++i) {
      const double v = located[i].ok ? located[i].at.v : p.V(sampled[i].y) - dwell.v_mm;
      if (v < tip_zone_v) continue;
      ++counted;
      if (located[i].ok) ++ok;
    }
    out.edge_fraction = counted ? static_cast<double>(ok) / counted : 0.0;
  }
  if (out.edge_fraction < options.min_edge_fraction) {
    flags->Raise(kFlagIrregularOutline, "edges found on " + Figure(100 * out.edge_fraction) + " % of the outline");
    flags->Doubt(out.edge_fraction < o.doubt_edge_fraction);
  }
  outline = RemoveSpikes(std::move(outline), o);
  const double off_point_zone_v = Rearmost(outline)->v + tip_zone_mm;
  outline = RemoveOffPoints(std::move(outline), off_point_zone_v, o);
  const std::vector<Point2> smoothed = SmoothOutline(outline);
  if (bridging) {
    measured = RemoveSpikes(std::move(measured), o);
    measured = RemoveOffPoints(std::move(measured), Rearmost(measured)->v + tip_zone_mm, o);
    out.measured_points = SmoothOutline(measured);
  } else {
    out.measured_points = smoothed;
  }
  // A ragged outline (edges taken from another step here and there, as
  // where the footprint barely stands out of the body): the distance of
  // each point from the midpoint of its second neighbours, robustly (a
  // median: a lone spike or the tip's corner does not count), against what
  // a smooth outline's curvature and the edges' own noise give.
  out.roughness_mm = kMadToSigma * UpperMedian(SecondNeighbourDeviations(smoothed));
  if (out.roughness_mm > options.max_outline_roughness_mm + levels.edge_se_mm) {
    flags->Raise(kFlagIrregularOutline, "ragged outline (" + Figure(out.roughness_mm) + " mm)");
  }
  // A gap in the outline (edges not found over a stretch): the
  // construction's crossings there fall on a chord. A gap matters by how
  // far its chord may lie from the outline: on an arc, g * (turn across
  // it) / 8; the turn from the outline's direction either side of the gap.
  {
    const std::size_t m3 = smoothed.size();
    const auto direction = [&](std::size_t from, std::size_t to) {
      const Point2& a = smoothed[from % m3];
      const Point2& b = smoothed[to % m3];
      return std::atan2(b.v - a.v, b.u - a.u);
    };
    double widest = 0, worst_sag = 0;
    for (std::size_t i = 0; i < m3; ++i) {
      const Point2& a = smoothed[i];
      const Point2& b = smoothed[(i + 1) % m3];
      if (a.v < tip_zone_v && b.v < tip_zone_v) continue;
      const double g = std::hypot(a.u - b.u, a.v - b.v);
      if (g <= options.max_outline_gap_mm) continue;
      double turn = std::abs(direction(i + m3 - kGapDirectionPoints, i) - direction(i + 1, i + 1 + kGapDirectionPoints));
      if (turn > std::numbers::pi) turn = 2 * std::numbers::pi - turn;
      widest = std::max(widest, g);
      worst_sag = std::max(worst_sag, g * turn / 8.0);
    }
    if (widest > o.max_gap_multiple * options.max_outline_gap_mm || worst_sag > options.max_gap_sag_mm) {
      flags->Raise(kFlagIrregularOutline, "no edge over " + Figure(widest) + " mm of the outline (chord up to " +
                                              Figure(worst_sag) + " mm off)");
      flags->Doubt(worst_sag > o.doubt_gap_sag_mm);
    }
  }
  // A footprint is convex; two overlapping ones (a stroke drawn twice,
  // stopping short the second time) make one dark region with a notch
  // where their outlines cross: the outline's deepest point inside its
  // convex hull. A split brush's tip leaves such a notch too (between its
  // prongs): the eight vertices of a convex outline cannot hold it either.
  // A split tip's notch is the brush's own shape, which the eight vertices
  // measure as they are (vertex 1 the longer prong's tip); only the other
  // notches are flagged here, a split tip's by the checks where the tip is
  // not placed.
  {
    const Notches notches = DeepestNotches(smoothed, o.split_notch_max_tilt_deg);
    if (notches.split_tip_mm > options.max_concavity_mm) out.split_notch_mm = notches.split_tip_mm;
    const double concave = notches.other_mm;
    if (concave > options.max_concavity_mm) {
      flags->Raise(kFlagMultipleFootprints, "the outline is concave (" + Figure(concave) +
                                                " mm deep): two footprints overlapping?");
    }
  }
  // The tip as the half-way contour has it, before any apex restoration
  // (compared later with the centre line's step, the same contour).
  out.v_tip_contour = Rearmost(smoothed)->v;
  out.points = smoothed;
  return out;
}

}  // namespace brushlab::extraction
