#pragma once

// The ground-truth brush footprint of the virtual robot (paper section
// III.A): a water-droplet shape with a sharp tip, symmetric about its centre
// line (unless the brush is worn), enlarged with pressure and inclination,
// its centre shifting toward the tip as the inclination grows.
//
// Footprint frame (docs/design.md): (u, v) in mm, origin the vertical projection
// of the tool point, +v the direction of travel, +u to the right of travel.
// The tip trails at the most negative v: the undeformed tip lies L sin θ
// behind the origin (kinematics.h), and a part `trail_fraction` of the
// contact drags behind it.
//
// The size laws (brush_profile.h BrushGeometry) saturate exponentially in d
// and grow with sin θ: smooth in (d, θ) for d > 0 (at d = 0 the contact
// grows as d^depth_exponent, a round tip pressed into paper) but no
// polynomial, so that the polynomial footprint model has a real model error
// to report (a bivariate cubic fits the shipped brushes to ~0.02 mm RMS).

#include <vector>

#include "acquisition/virtual/brush_profile.h"
#include "datasets/footprint.h"

namespace brushlab {

// Contact length (tip to front) and largest width, mm, for pressure d >= 0
// and inclination θ in [0, 90) deg.
struct FootprintSize {
  double length_mm = 0.0;
  double width_mm = 0.0;
};
FootprintSize TrueFootprintSize(const BrushProfile& profile, double pressure_mm,
                                double inclination_deg);

// How far the brush's whole contact stands to the right of travel (+u) of
// the tool point's projection, mm: BrushGeometry's offset_u_mm +
// offset_u_per_pressure d + offset_u_per_inclination θ (0 for a centred
// brush). FootprintOutline and TrueVertices include it.
double SidewaysOffsetMm(const BrushProfile& profile, double pressure_mm, double inclination_deg);

// The true outline: a closed polygon of `num_points` (>= 8) points in the
// footprint frame, clockwise seen from above, starting at the tip (point 0,
// the unique most negative v); dense near the tip and the front. Empty for
// pressure_mm < 0 (the brush is above the paper). Throws brushlab::Error for
// an inclination outside [0, 90) or a non-finite input.
std::vector<Point2> FootprintOutline(const BrushProfile& profile, double pressure_mm,
                                     double inclination_deg, int num_points = 256);

// The true 8 vertices: ConstructVertices (datasets/footprint.h) of the true
// outline. Throws brushlab::Error for pressure_mm < 0.
FootprintVertices TrueVertices(const BrushProfile& profile, double pressure_mm,
                               double inclination_deg);

}  // namespace brushlab
