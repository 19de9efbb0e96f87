#include "acquisition/virtual/virtual_brush.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>
#include <sstream>

#include "datasets/error.h"

namespace brushlab {
namespace {

constexpr double kRad = std::numbers::pi / 180.0;

void CheckInputs(double pressure_mm, double inclination_deg) {
  if (!std::isfinite(pressure_mm) || !std::isfinite(inclination_deg)) {
    throw Error("brush footprint: pressure and inclination must be finite");
  }
  if (!(inclination_deg >= 0.0 && inclination_deg < 90.0)) {
    std::ostringstream out;
    out << "brush footprint: inclination " << inclination_deg << " deg is outside [0, 90)";
    throw Error(out.str());
  }
}

}  // namespace

FootprintSize TrueFootprintSize(const BrushProfile& profile, double pressure_mm,
                                double inclination_deg) {
  CheckInputs(pressure_mm, inclination_deg);
  const BrushGeometry& g = profile.geometry;
  const double d = std::max(pressure_mm, 0.0);
  const double sin_t = std::sin(inclination_deg * kRad);
  const double x_length = std::pow(
      d * (1.0 + g.length_inclination_gain * sin_t) / g.length_depth_scale_mm, g.depth_exponent);
  const double x_width = std::pow(
      d * (1.0 + g.width_inclination_gain * sin_t) / g.width_depth_scale_mm, g.depth_exponent);
  FootprintSize size;
  size.length_mm = g.touch_length_mm + g.max_length_mm * -std::expm1(-x_length);
  size.width_mm = g.touch_width_mm + g.max_width_mm * -std::expm1(-x_width);
  return size;
}

double SidewaysOffsetMm(const BrushProfile& profile, double pressure_mm, double inclination_deg) {
  const BrushGeometry& g = profile.geometry;
  return g.offset_u_mm + g.offset_u_per_pressure * pressure_mm +
         g.offset_u_per_inclination * inclination_deg;
}

std::vector<Point2> FootprintOutline(const BrushProfile& profile, double pressure_mm,
                                     double inclination_deg, int num_points) {
  CheckInputs(pressure_mm, inclination_deg);
  if (num_points < 8) throw Error("brush footprint: an outline needs at least 8 points");
  if (pressure_mm < 0.0) return {};
  const BrushGeometry& g = profile.geometry;
  const FootprintSize size = TrueFootprintSize(profile, pressure_mm, inclination_deg);
  const double length = size.length_mm;
  const double width = size.width_mm;

  // Along the centre line, s in [0, 1] from the tip to the front.
  const double v_tip =
      -g.brush_length_mm * std::sin(inclination_deg * kRad) - g.trail_fraction * length;
  const double p = g.tip_exponent;
  const double q = g.front_exponent;
  const double s_widest = p / (p + q);
  const double f_max = std::pow(s_widest, p) * std::pow(1.0 - s_widest, q);
  const double half_left = 0.5 * width * (1.0 - g.asymmetry) / f_max;
  const double half_right = 0.5 * width * (1.0 + g.asymmetry) / f_max;
  // A split tip: the two halves stand g(s) aside of the centre line, g
  // falling linearly from half the gap at the tip to 0 at the notch's apex;
  // the right prong is the shorter by `right_short` (v).
  const double s_split = g.split_depth;
  const double half_gap = 0.5 * g.split_gap * width;
  const bool split = s_split > 0.0 && half_gap > 0.0;
  const double right_short = 0.1 * s_split * length;
  const auto gap_at = [&](double s) { return split && s < s_split ? half_gap * (1.0 - s / s_split) : 0.0; };
  const auto shorten_at = [&](double s) { return split && s < s_split ? right_short * (1.0 - s / s_split) : 0.0; };
  const auto u_centre_at = [&](double s) { return g.tip_bend * width * (1.0 - s) * (1.0 - s); };
  const auto point_at = [&](double t, bool right) {
    // Cosine spacing: dense at the tip and at the front, where the outline
    // turns fastest.
    const double s = 0.5 * (1.0 - std::cos(std::numbers::pi * t));
    const double f = std::pow(s, p) * std::pow(1.0 - s, q);
    const double u_centre = u_centre_at(s);
    const double gap = gap_at(s);
    return right ? Point2{u_centre + gap + half_right * f, v_tip + length * s + shorten_at(s)}
                 : Point2{u_centre - gap - half_left * f, v_tip + length * s};
  };

  // Tip, the left side upwards, the front, the right side downwards:
  // clockwise seen from above; a split tip then runs from the right prong's
  // tip up the notch and down to the left prong's tip.
  const int notch = split ? std::max(2, num_points / 16) : 0;
  const int sides = num_points - 2 - (split ? 2 * notch + 2 : 0);
  const int left = (sides + 1) / 2;
  const int right = sides - left;
  std::vector<Point2> outline;
  outline.reserve(static_cast<std::size_t>(num_points));
  outline.push_back({u_centre_at(0.0) - gap_at(0.0), v_tip});
  for (int k = 1; k <= left; ++k) outline.push_back(point_at(static_cast<double>(k) / (left + 1), false));
  outline.push_back({0.0, v_tip + length});
  for (int k = 1; k <= right; ++k) {
    outline.push_back(point_at(1.0 - static_cast<double>(k) / (right + 1), true));
  }
  if (split) {
    // The right prong's tip, its inner edge up to the apex, the left
    // prong's inner edge down (the left tip closes the polygon).
    const auto inner = [&](double s, bool right_prong) {
      const double u = u_centre_at(s) + (right_prong ? gap_at(s) : -gap_at(s));
      return Point2{u, v_tip + length * s + (right_prong ? shorten_at(s) : 0.0)};
    };
    outline.push_back(inner(0.0, true));
    for (int k = 1; k <= notch; ++k) outline.push_back(inner(s_split * k / (notch + 1.0), true));
    outline.push_back(inner(s_split, true));
    for (int k = notch; k >= 1; --k) outline.push_back(inner(s_split * k / (notch + 1.0), false));
  }
  // The sideways offset moves the whole contact; a centred brush keeps its
  // outline bit for bit.
  const double offset_u = SidewaysOffsetMm(profile, pressure_mm, inclination_deg);
  if (offset_u != 0.0) {
    for (Point2& q : outline) q.u += offset_u;
  }
  return outline;
}

FootprintVertices TrueVertices(const BrushProfile& profile, double pressure_mm,
                               double inclination_deg) {
  if (pressure_mm < 0.0) {
    std::ostringstream out;
    out << "brush footprint: no contact at pressure " << pressure_mm << " mm (< 0)";
    throw Error(out.str());
  }
  const std::optional<FootprintVertices> vertices =
      ConstructVertices(FootprintOutline(profile, pressure_mm, inclination_deg));
  THROW_CHECK_MSG(vertices.has_value(), "the true outline is a droplet; its construction exists");
  return *vertices;
}

}  // namespace brushlab
