#pragma once

// Simulation and metrics (issue: the planner's check): the target outline,
// the footprints swept along the trajectory (the model's prediction) and
// the ink a robot wrote, as masks on one raster of the sheet, and how they
// compare.
//
// Raster: `px_per_mm` pixels per mm over a box of the sheet frame; pixel
// (column c, row r) covers x in [min_x + c/s, min_x + (c+1)/s), y in
// (max_y - (r+1)/s, max_y - r/s]: row 0 at the top, as images are. Masks
// are 0 or 1 per pixel, row-major.
//
// The sweep of a trajectory: between consecutive samples the convex hull
// of both footprints (exact for a convex footprint that translates), each
// footprint the curve through the model's 8 vertices (footprint_curve.h).

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "planner/footprint_curve.h"
#include "planner/trajectory.h"

namespace brushlab {

struct RasterFrame {
  double min_x_mm = 0.0;
  double max_y_mm = 0.0;
  double px_per_mm = 10.0;
  int width_px = 0;
  int height_px = 0;

  // Pixel centre in the sheet frame.
  Vec2 SheetFromPixel(double column, double row) const;
  Vec2 PixelFromSheet(const Vec2& p_in_sheet) const;
};

struct Mask {
  RasterFrame frame;
  std::vector<std::uint8_t> pixels;

  std::int64_t Count() const;
  double AreaMm2() const;
};

struct SimulationOptions {
  // Resolution, px/mm, > 0.
  double px_per_mm = 10.0;
  // Room around the target outlines' bounding box, mm, >= 0.
  double margin_mm = 15.0;
  // Points per side segment of each footprint in the sweep (footprint_curve.h):
  // 1 = the model's 8-vertex polygon; more = the curve through the vertices
  // that a brush paints (the polygon falls about a tenth short of its area),
  // in [1, 64].
  int footprint_curve_points = kDefaultCurvePointsPerSegment;

  void Check() const;
};

// The box of every outline plus the margin.
RasterFrame FrameFor(const std::vector<StrokeTrajectory>& strokes, const SimulationOptions& options);

// The union of the target outlines.
Mask RasteriseTarget(const std::vector<StrokeTrajectory>& strokes, const RasterFrame& frame);
// The union of the swept model footprints, each the curve of
// `footprint_curve_points` per side segment (SimulationOptions).
Mask RasteriseSweep(const std::vector<StrokeTrajectory>& strokes, const RasterFrame& frame,
                    int footprint_curve_points = kDefaultCurvePointsPerSegment);

// Ink versus target, areas in mm^2.
struct CoverageMetrics {
  double target_mm2 = 0.0;
  double ink_mm2 = 0.0;
  double covered_mm2 = 0.0;   // target and ink
  double outlying_mm2 = 0.0;  // ink outside the target
  double missed_mm2 = 0.0;    // target without ink

  // covered / target, outlying / target, covered / (target ∪ ink).
  double coverage() const;
  double outlying() const;
  double iou() const;
  // "coverage 0.97, outlying 0.06, IoU 0.91".
  std::string BriefReport() const;
};

// Throws brushlab::Error if the masks are on different frames.
CoverageMetrics CompareMasks(const Mask& target, const Mask& ink);

// Where along a stroke a sample lies, for saying what costs the figures.
// kHook: a turn near a stroke's end, or the short last part of a stroke
// split at a sharp turn (the flick of 竖钩).
enum class StrokePart { kStart, kBody, kEnd, kTurn, kHook };
inline constexpr int kStrokeParts = 5;
std::string StrokePartToString(StrokePart part);

struct PartCostOptions {
  // The first and last this much of a stroke's medial axis are its start
  // and end, mm.
  double end_length_mm = 4.0;
  // A sample where the medial direction turns more than this within
  // `turn_window_mm` (both sides) is at a turn (or a hook), deg / mm.
  double turn_angle_deg = 35.0;
  double turn_window_mm = 3.0;
  // A turn this close to a stroke's end, or the last part of a split stroke
  // when it is this short, is a hook, mm.
  double hook_length_mm = 8.0;
  // The footprints whose ink is attributed, as RasteriseSweep draws them
  // (SimulationOptions::footprint_curve_points).
  int footprint_curve_points = kDefaultCurvePointsPerSegment;
};

// Start, body, end or turn of one stroke part alone (never kHook).
StrokePart ClassifySample(const StrokeTrajectory& stroke, std::size_t sample,
                          const PartCostOptions& options = {});
// Every sample of the plan's strokes, [stroke][sample], with hooks: a
// hook needs to know whether a part is its stroke's last.
std::vector<std::vector<StrokePart>> ClassifySamples(const std::vector<StrokeTrajectory>& strokes,
                                                     const PartCostOptions& options = {});

// Outlying and missed area attributed to strokes and parts: outlying ink
// to the stroke segment whose footprints drew it (the last one drawn there),
// missed target to the nearest medial sample; missed target inside two or
// more outlines counts as a crossing.
struct PartCosts {
  // [stroke][part] in mm^2; part = StrokePart, crossings separately.
  std::vector<std::array<double, kStrokeParts>> outlying_mm2;
  std::vector<std::array<double, kStrokeParts>> missed_mm2;
  std::vector<double> missed_crossing_mm2;
  // Totals per part over the strokes (index StrokePart), and crossings.
  std::array<double, kStrokeParts> outlying_total_mm2{};
  std::array<double, kStrokeParts> missed_total_mm2{};
  double missed_crossing_total_mm2 = 0.0;
};

PartCosts AttributeCosts(const std::vector<StrokeTrajectory>& strokes, const Mask& target,
                         const Mask& ink, const PartCostOptions& options = {});

// A mask from an 8-bit grey image of the same frame: ink where the image is
// darker than `threshold` (0..255; < 0 = Otsu's threshold).
Mask MaskFromGrey(const RasterFrame& frame, const std::vector<std::uint8_t>& grey,
                  double threshold = -1.0);

// An RGB picture (row-major, 3 bytes a pixel) of target and ink overlaid:
// covered dark grey, outlying red, missed blue, paper white.
std::vector<std::uint8_t> OverlayImage(const Mask& target, const Mask& ink);

}  // namespace brushlab
