#pragma once

// The footprint frame's origin across a registered sheet's strokes: the
// registered tool path, moved towards what each stroke's own body shows.
//
// On a registered sheet (calibration/sheet_registration.h) the origin is
// the tool point through sheet_from_robot; the robot puts every stroke a
// little off it (its repeatability, random per stroke), and the footprint
// with it. The stroke's body, drawn in the same motion, is off by the same
// amount: its centre line across from the registered path is
//   c_i = b(d_i, θ_i) + r_i + m_i,
// b the brush's sideways offset of the body (smooth in pressure and
// inclination), r_i the robot's shift across, m_i the centre line's
// measurement error. A polynomial in (d, θ) fitted over the sheet's grid
// strokes gives b; the residual e_i = c_i - b(d_i, θ_i) is r_i + m_i, and
// the best estimate of r_i from it is w e_i with w = σ_r² / σ_e² (σ_r the
// robot's scatter across from the marks, σ_e the residuals' scatter). The
// origin across is moved by w e_i, so that a footprint's u is measured from
// where the robot truly stopped, and its offset (what the model carries)
// is the brush's, not the brush's plus the robot's scatter.

#include <limits>
#include <string>
#include <vector>

#include "datasets/session.h"

namespace brushlab {

struct FootprintExtraction;

struct AcrossOriginOptions {
  // Move the origin across towards the bodies' centre lines (false: the
  // registered tool path alone).
  bool enabled = true;
  // Total degree of the polynomial in pressure and inclination that the
  // bodies' offset follows over a sheet (a bent or worn brush's offset
  // changes smoothly over the grid; 2 follows a curved one).
  int degree = 2;
  // Least degrees of freedom of the fit (grid strokes with a body beyond
  // the polynomial's terms); fewer: the registered path alone.
  int min_dof = 8;
  // A body further from the fit than this many robust standard deviations
  // is left out of it, and its origin stays on the registered path (a
  // smudge, a neighbour's ink).
  double rejection_sigmas = 3.5;

  // Throws brushlab::Error naming the violated constraint.
  void Check() const;
};

struct AcrossOriginSummary {
  // The origins were moved (enough bodies, a robot's scatter known).
  bool applied = false;
  // Grid strokes fitted, and left out as far from the fit.
  int strokes = 0;
  int rejected = 0;
  // The bodies' robust scatter about the fitted offset, the robot's
  // scatter across given, mm, and the weight w (0..1).
  double residual_sigma_mm = std::numeric_limits<double>::quiet_NaN();
  double robot_scatter_mm = std::numeric_limits<double>::quiet_NaN();
  double weight = 0.0;
  // Why not applied ("" when applied).
  std::string reason;

  // "across, the registered path moved by 0.94 of each body's departure
  // from the fitted offset (57 strokes, 0 left out; the bodies scatter
  // 0.021 mm, the robot 0.020 mm)", or why not.
  std::string BriefReport() const;
};

// For the extractions of a registered sheet (ExtractionOptions::
// origin_from_stroke), in the order of `strokes` (the registered strokes,
// of any role: only the grid's are fitted and moved): fits the bodies'
// offset (FootprintExtraction::body_centre_offset_mm) and moves each found
// grid footprint's origin across by w e_i: its vertices and outline in u,
// its dwell position, offset_across_mm (the move). `robot_scatter_mm`: the
// robot's scatter across a stroke (SheetRegistration::robot_scatter_mm);
// not finite or <= 0: nothing moves. Throws brushlab::Error when the two
// lists differ in length.
AcrossOriginSummary PlaceOriginAcross(const std::vector<PlannedStroke>& strokes, double robot_scatter_mm,
                                      const AcrossOriginOptions& options,
                                      std::vector<FootprintExtraction>* extracted);

}  // namespace brushlab
