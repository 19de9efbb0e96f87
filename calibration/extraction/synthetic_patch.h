#pragma once

// Small drawn patches with known edges, levels and blur for the
// extraction's stage tests (not the sheet renderer): a stroke body of
// straight sides, a footprint (a sharp, curved wedge behind its widest
// part, a half-ellipse ahead) darker than it, a reference line beside it, other
// dark shapes, area-sampled, Gaussian-blurred and with Gaussian noise.

#include <cstdint>
#include <utility>
#include <vector>

#include "calibration/extraction/back_rays.h"
#include "calibration/extraction/dark_region.h"
#include "calibration/extraction/flags.h"
#include "calibration/extraction/levels.h"
#include "calibration/extraction/outline.h"
#include "calibration/extraction/patch.h"
#include "calibration/extraction/reference_line.h"
#include "calibration/extraction/stroke_body.h"
#include "calibration/extraction/tip.h"
#include "datasets/footprint.h"
#include "datasets/session.h"

namespace brushlab::extraction::testing {

struct SyntheticStroke {
  // The patch: px/mm and its extent, plan frame (origin at the planned
  // dwell point), mm.
  double s = 16.0;
  double u_min = -6.0, u_max = 14.0;
  double v_min = -24.0, v_max = 6.0;
  // Whether the body and footprint below are drawn (others may stand in).
  bool draw_stroke = true;
  // The body: |u - body_u_mm| <= body_width_mm / 2 from v_start_mm to the
  // footprint's widest part, reflectance body_level.
  double body_u_mm = 0.1;
  double body_width_mm = 3.2;
  double v_start_mm = -20.0;
  double body_level = 0.55;
  // The footprint: widest (the body's width) at v_wide_mm, its front a
  // half-ellipse front_mm ahead, its back a wedge of parabolic sides
  // (tangent to the body's sides at the widest part) to a sharp tip at
  // v_tip_mm on the body's centre line; reflectance dwell_level.
  double v_wide_mm = -1.5;
  double front_mm = 1.6;
  double v_tip_mm = -5.5;
  double dwell_level = 0.3;
  // A bent tip: the back's middle moves aside by tip_bend_mm (1 - x)^2,
  // x from 0 at the tip to 1 at the widest part (the tip this far aside of
  // the body's centre line, the sides still tangent to the body's), mm.
  double tip_bend_mm = 0.0;
  // A lopsided front: its points move aside by front_lean_mm sin^2 of
  // their angle on the half-ellipse (the front's extreme point this far
  // aside of the body's centre line, the sides still tangent to the
  // body's), mm.
  double front_lean_mm = 0.0;
  // The reference line: from reference_end_mm to reference_offset_mm +
  // reference_length_mm across, reference_width_mm wide about
  // reference_v_mm along (none if !reference).
  bool reference = true;
  double reference_offset_mm = 4.0;
  double reference_length_mm = 6.0;
  double reference_end_mm = 4.3;
  double reference_v_mm = 0.2;
  double reference_width_mm = 0.7;
  double reference_level = 0.3;
  // Other dark shapes (polygons in the plan frame, mm) and their levels,
  // drawn over the rest.
  std::vector<std::pair<std::vector<Point2>, double>> others;
  // Gaussian blur (patch px) and noise (reflectance) of the drawn patch.
  double blur_px = 1.2;
  double noise = 0.0;
  // The noise's grain: white noise smoothed by a Gaussian of this sigma
  // (patch px) and scaled back to `noise` (a photo's pixels coarser than
  // the patch's, its demosaicing and JPEG); 0 = white.
  double noise_grain_px = 0.0;
  std::uint64_t seed = 1;

  // The footprint's outline, plan frame, mm (`n` points on its front and
  // on each side of its back; the tip first).
  std::vector<Point2> Footprint(int n = 64) const;
  // The body's rectangle, plan frame, mm (to draw it as one of `others`).
  std::vector<Point2> Body() const;
  // The planned stroke that goes with it (length from the patch's start).
  PlannedStroke Stroke() const;
  // The blur as the patch shows it: the Gaussian with the area sampling's
  // box (variance 1/12 px^2).
  double EffectiveBlurPx() const;
};

// The patch (reflectance, smoothed and its gradients, options' smoothing)
// with an identity blur scale (photo px = patch px).
Patch DrawPatch(const SyntheticStroke& stroke, const ExtractionOptions& options = {});

// The stages of ExtractOne run on a drawn patch, in its order, up to and
// including `last` or the first that marks the footprint missing.
enum class Stage { kBody, kLevels, kRegion, kOutline, kShape };
struct StageRun {
  Patch patch;
  StrokeBody body;
  BodySides sides;
  ReferenceLine line;
  DwellPosition dwell;
  Blur blur;
  Levels levels;
  FootprintRegion region;
  BackRays rays;
  Outline outline;
  FootprintShape shape;
  FlagCollector flags;
};
StageRun RunStages(const SyntheticStroke& stroke, Stage last, const ExtractionOptions& options = {});

// The drawn footprint's outline in the footprint frame the stages found
// (less their dwell position).
std::vector<Point2> InFrame(const std::vector<Point2>& plan_outline, const DwellPosition& dwell);

// Distance of a point from a closed polygon's boundary, mm.
double DistanceToOutline(const std::vector<Point2>& polygon, const Point2& q);

}  // namespace brushlab::extraction::testing
