#pragma once

// The calibration grid and its layout on sheets (paper section III.B): one
// test stroke per (inclination, pressure), each a straight line in +y of the
// sheet frame ending at its dwell position, with a short reference line
// beside it, perpendicular to it, at the dwell position; fiducial markers
// along the top and bottom edges of every sheet, corners included (five per
// edge by default: besides the homography, their corners along the border
// let the calibration fit a lens's radial distortion,
// calibration/marker_lens_fit.h).
//
//   y ^   [M]     [M]     [M]     [M]     [M]   <- markers (top band)
//     |    |  |  |  |  |  |  |  |  ...          <- row: strokes drawn upwards,
//     |    |- |- |- |- |- |- |- |-  ...            reference line at the dwell end
//     |   [M]     [M]     [M]     [M]     [M]   <- markers (bottom band)
//     +-------------------------------------> x
//
// Strokes fill rows left to right, rows top to bottom, sheets in turn, in
// grid order (inclination major, pressure minor). The registration marks
// (LayoutOptions::registration_marks) follow the grid's strokes in
// /plan/strokes, sheet by sheet, with role kRegistration: the program draws
// a sheet's strokes in row order, so a sheet's marks after its grid strokes.

#include <string>
#include <vector>

#include "datasets/session.h"

namespace brushlab {

struct GridOptions {
  // Inclinations of the brush from the vertical, deg, ascending, in [0, 90).
  std::vector<double> inclinations_deg = {5, 10, 15, 20, 25, 30, 35, 40, 45, 50};
  // Pressures (insertion depths), mm, ascending, >= 0.
  std::vector<double> pressures_mm = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15};

  // Throws brushlab::Error naming the violated constraint.
  void Check() const;
};

// Parses "5:50:5" (start:stop:step, stop included) or "5,10,20" into values.
std::vector<double> ParseValueList(const std::string& text, const std::string& what);

struct LayoutOptions {
  // Paper size, mm (default A3 landscape).
  double sheet_width_mm = 420.0;
  double sheet_height_mm = 297.0;
  // Free border on every side of the sheet, mm.
  double margin_mm = 10.0;
  // Length of each test stroke, start to dwell position, mm.
  double stroke_length_mm = 50.0;
  // Distance between neighbouring strokes of a row, centre to centre, mm.
  double stroke_spacing_mm = 20.0;
  // Space between rows, dwell end of one row to start of the next, mm; room
  // for the footprint's front beyond the dwell position.
  double row_gap_mm = 15.0;
  // Reference line: its length and the distance from the stroke's centre
  // line to its near end, mm (it lies to the right of the stroke).
  double reference_length_mm = 5.0;
  double reference_offset_mm = 7.0;
  // Side of the square fiducial markers, and their gap to the stroke area, mm.
  double marker_size_mm = 20.0;
  double marker_gap_mm = 5.0;
  // Markers along each of the top and bottom edges, evenly spaced from corner
  // to corner, >= 2 (plans made before this was stored had 3).
  int markers_per_edge = 5;
  // OpenCV aruco dictionary the markers come from.
  std::string marker_dictionary = "DICT_4X4_50";
  // Registration marks (1) or none (0): in the marker bands, between
  // neighbouring markers, pairs of short strokes drawn in opposite
  // directions, along the edge in one gap and across it in the next
  // (alternating, the top band the other way round), so that the
  // robot-to-sheet transform follows from their centre lines with a brush's
  // sideways offset cancelled (calibration/sheet_registration.h). Where
  // they do not fit (a sheet too small, markers too close), none: the
  // calibration then says the plan has none. Plans stored before marks had
  // none (LayoutOptions::FromNamedValues keeps that for them).
  int registration_marks = 1;
  // Pairs of marks per gap between markers, side by side along the edge, >=
  // 1 (fewer where they do not fit, down to one). The transform's error is
  // the robot's own scatter per stroke averaged over the marks: with the
  // robot repeating to 0.02 mm per axis (and each mark measured to about
  // 0.01 mm), one pair per gap (16 marks on an A3 sheet, 8 across each
  // axis: 0.0078 mm per axis at the sheet's centre) leaves the centre over
  // 0.02 mm off on about one sheet in 30, two pairs (0.0056 mm) on about
  // one in 600. Plans stored before this was had one pair per gap.
  int mark_pairs_per_gap = 2;
  // Length of a mark along the band's edge, mm (shortened to fit between
  // the markers, down to 8 mm), and across it (it must fit the marker
  // band's height), mm.
  double mark_length_mm = 20.0;
  double mark_cross_length_mm = 14.0;
  // Pressure and inclination the marks are drawn with: a narrow body whose
  // two sides stand out sharply, a short trailing tip.
  double mark_pressure_mm = 2.0;
  double mark_inclination_deg = 5.0;
  // Clear paper between a mark's ink and a marker, between the dwell ends
  // of a pair drawn towards each other (the fresh brush's dwell footprint
  // reaches 0.4 mm beyond it at the marks' d and θ), and between the
  // neighbouring pairs of one gap (their start ends, the thin touchdowns), mm.
  double mark_clearance_mm = 6.0;
  double mark_dwell_gap_mm = 6.0;
  double mark_pair_gap_mm = 4.0;
  // Distance between the two marks of a pair drawn across the edge, mm.
  double mark_cross_spacing_mm = 25.0;
  // Dwell at the end of each stroke, s.
  double dwell_s = 4.0;
  // Re-ink before the first stroke and every this many strokes.
  int reink_every_strokes = 10;
  // Where the sheet's lower-left corner lies in the robot's frame, mm.
  double sheet_origin_x_mm = 40.0;
  double sheet_origin_y_mm = 50.0;
  // The robot's reachable x and y range, mm.
  double workspace_min_x_mm = 0.0;
  double workspace_max_x_mm = 500.0;
  double workspace_min_y_mm = 0.0;
  double workspace_max_y_mm = 400.0;
  // The ink well, in the robot's frame, mm (outside the sheet).
  double ink_well_x_mm = 20.0;
  double ink_well_y_mm = 200.0;

  // The robot program (acquisition/motion.h), machine frame of kinematics.h.
  // Tool point (roll/pitch head centre) to the tip of the undeformed brush, mm.
  double brush_length_mm = 40.0;
  // Least clearance of the brush tip above z = 0 while travelling, mm; it
  // must also clear the ink well's rim and the blotting pad.
  double safe_height_mm = 10.0;
  // Feed descending to touch and lifting off (paper, ink, pad), mm/min.
  double plunge_feed_mm_per_min = 300.0;
  // Feed along strokes and reference lines, mm/min.
  double draw_feed_mm_per_min = 600.0;
  // Part of each stroke, from its start, over which the pressure rises from
  // 0 to the target, in (0, 1]; the rest is drawn at full pressure.
  double pressure_ramp_fraction = 1.0 / 3.0;
  // Insertion of the vertical brush drawing the reference line, mm.
  double reference_pressure_mm = 1.0;
  // Height of the ink's surface in the well, mm.
  double ink_surface_z_mm = 0.0;
  // How far the tip goes below the ink's surface, mm.
  double ink_dip_depth_mm = 10.0;
  // How long the brush stays in the ink, s.
  double ink_dip_s = 1.0;
  // Centre of the blotting pad (takes the excess ink), machine frame, mm.
  double blot_x_mm = 20.0;
  double blot_y_mm = 120.0;
  // Height of the blotting pad's surface, mm.
  double blot_surface_z_mm = 0.0;
  // How far the tip is pressed into the blotting pad, mm.
  double blot_pressure_mm = 3.0;
  // Axial servo (C) turn that straightens the hairs on the pad, there and back, deg.
  double hair_turn_deg = 180.0;
  // Speed of that turn, deg/min.
  double hair_turn_feed_deg_per_min = 3600.0;
  // Where the lifted brush waits while the operator changes the sheet, and
  // at the end, machine frame, mm (off the sheet).
  double park_x_mm = 20.0;
  double park_y_mm = 380.0;
  // The robot's repeatability across a stroke (its random placement error
  // per stroke, one standard deviation), mm, as its maker or the lab gives
  // it; 0 = not known. The calibration pools it with the scatter the
  // registration marks show (calibrate --repeatability-mm overrides it).
  double robot_repeatability_mm = 0.0;
  // The robot's reachable tool point height, mm.
  double workspace_min_z_mm = -20.0;
  double workspace_max_z_mm = 200.0;
  // The largest |A| (roll) and |B| (pitch) the head reaches, deg.
  double workspace_max_tilt_deg = 70.0;

  void Check() const;
  // The options as named numbers for /plan/layout, and back.
  std::vector<std::pair<std::string, double>> ToNamedValues() const;
  static LayoutOptions FromNamedValues(const std::vector<std::pair<std::string, double>>& values);
};

// Number of markers a dictionary holds ("DICT_4X4_50" -> 50); throws for
// an unknown name.
int MarkerDictionarySize(const std::string& dictionary);

// Lays out every stroke of the grid. Throws brushlab::Error when the layout
// cannot fit, saying by how much (a row taller than the stroke area, a sheet
// beyond the workspace, more sheets than the dictionary has markers for).
Plan MakeGridPlan(const GridOptions& grid, const LayoutOptions& layout);

}  // namespace brushlab
