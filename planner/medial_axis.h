#pragma once

// Medial axis samples and stroke widths (paper section IV.A: the stroke as
// medial axis and cross-section lines). Sheet frame, mm.

#include <vector>

#include "planner/character.h"

namespace brushlab {

struct MedialAxisOptions {
  // Distance between samples along the medial axis, mm, > 0.
  double step_mm = 0.5;
  // The direction of travel at a sample is the chord from the medial axis
  // half this far behind to half this far ahead (a smoothed tangent), mm,
  // >= 0 (0 = the polyline's own segment direction).
  double tangent_window_mm = 2.0;

  void Check() const;
};

struct MedialSample {
  // On the medial axis, mm.
  Vec2 point = Vec2::Zero();
  // Unit direction of travel (smoothed tangent).
  Vec2 tangent = Vec2::UnitX();
  // Arc length from the stroke's start, mm.
  double arc_mm = 0.0;
  // The chord of the outline through `point` across `tangent`: distances to
  // the outline on the left (+90° from the tangent) and on the right, mm
  // (0 when the ray finds no outline on that side).
  double left_mm = 0.0;
  double right_mm = 0.0;

  // SW of the paper: the chord's length.
  double width_mm() const { return left_mm + right_mm; }
  // The chord's midpoint.
  Vec2 chord_midpoint() const;
};

// Samples `median` (>= 2 points) evenly, about every options.step_mm, from
// its start to its end (both included) and measures the chord of `outline`
// at each sample; with `widths` (one per median point) the width is
// interpolated from them instead, centred on the medial axis. The chords
// end at the outline or at a hole's outline, whichever comes first.
std::vector<MedialSample> SampleMedialAxis(const Polyline2& median, const Polyline2& outline,
                                           const MedialAxisOptions& options = {},
                                           const std::vector<double>& widths = {},
                                           const std::vector<Polyline2>& holes = {});

// Distance along the ray p + t·dir (t > 0, dir unit) to the first crossing
// of the closed polygon's boundary; +infinity if none.
double RayToPolygon(const Vec2& p, const Vec2& dir, const Polyline2& polygon);
// The same for a region: the first crossing of its outline or of a hole's.
double RayToRegion(const Vec2& p, const Vec2& dir, const Polyline2& outline,
                   const std::vector<Polyline2>& holes);

}  // namespace brushlab
