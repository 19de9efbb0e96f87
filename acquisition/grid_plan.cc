#include "acquisition/grid_plan.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <sstream>

#include "datasets/error.h"
#include "datasets/marker_dictionary.h"

namespace brushlab {
namespace {

std::string Mm(double value) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(1) << value << " mm";
  return out.str();
}

void CheckAscending(const std::vector<double>& values, const std::string& name) {
  for (std::size_t i = 1; i < values.size(); ++i) {
    if (!(values[i] > values[i - 1])) {
      throw Error(name + " must be strictly ascending (" + std::to_string(values[i - 1]) +
                  " then " + std::to_string(values[i]) + ")");
    }
  }
}

double ParseNumber(const std::string& text, const std::string& what) {
  std::size_t used = 0;
  double value = 0.0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size() || !std::isfinite(value)) {
    throw Error(what + ": '" + text + "' is not a number");
  }
  return value;
}


// The registration marks of one sheet (LayoutOptions::registration_marks),
// in the marker bands: per gap between neighbouring markers, side by side,
// up to mark_pairs_per_gap pairs drawn in opposite directions, along the
// edge (0 and 180 deg, on the markers' centre line) in one gap and across
// it (90 and 270 deg) in the next; the top band alternates the other way,
// so that both bands hold both kinds. The gap, less the clearance to the
// markers, is split into one cell per pair. A cell too narrow for
// mark_length_mm shortens the marks along the edge down to
// kMinMarkLengthMm; where even those, or the marks across, do not fit, one
// pair fewer per gap, and where not one fits (small sheets, many markers),
// the plan has no marks.
constexpr double kMinMarkLengthMm = 8.0;

// Where the pairs of one gap go: the cells' ends (along the edge, from the
// gap's left end), and the length of the marks along the edge.
struct MarkCells {
  int pairs = 0;
  double along_length_mm = 0.0;
  std::vector<std::pair<double, double>> cells;
};

MarkCells FitMarkCells(const LayoutOptions& layout, double gap, int pairs) {
  const double c = layout.mark_clearance_mm;
  const double width = (gap - 2 * c) / pairs;
  MarkCells out;
  out.pairs = pairs;
  out.along_length_mm = layout.mark_length_mm;
  for (int i = 0; i < pairs; ++i) {
    const double lo = c + i * width + (i > 0 ? layout.mark_pair_gap_mm / 2 : 0.0);
    const double hi = c + (i + 1) * width - (i + 1 < pairs ? layout.mark_pair_gap_mm / 2 : 0.0);
    out.cells.emplace_back(lo, hi);
    out.along_length_mm = std::min(out.along_length_mm, (hi - lo - layout.mark_dwell_gap_mm) / 2);
    if (hi - lo < layout.mark_cross_spacing_mm) out.along_length_mm = 0.0;
  }
  return out;
}

std::vector<PlannedStroke> RegistrationMarks(const LayoutOptions& layout, int sheet) {
  std::vector<PlannedStroke> marks;
  if (layout.registration_marks == 0) return marks;
  const double w = layout.sheet_width_mm, h = layout.sheet_height_mm, m = layout.margin_mm;
  const double s = layout.marker_size_mm;
  const int per_edge = layout.markers_per_edge;
  const double pitch = (w - 2 * m - s) / (per_edge - 1);
  const double gap = pitch - s;
  const double c = layout.mark_clearance_mm;
  const double ref_far = layout.reference_offset_mm + layout.reference_length_mm;
  if (!(layout.mark_cross_length_mm + 2 * c <= s + layout.marker_gap_mm + m && ref_far <= m + s / 2)) {
    return marks;
  }
  MarkCells fitted;
  for (int pairs = layout.mark_pairs_per_gap; pairs >= 1; --pairs) {
    fitted = FitMarkCells(layout, gap, pairs);
    if (fitted.along_length_mm >= kMinMarkLengthMm) break;
  }
  if (!(fitted.along_length_mm >= kMinMarkLengthMm)) return marks;
  const double along_length = fitted.along_length_mm;
  const auto mark = [&](double x, double y, double direction_deg, double length_mm) {
    PlannedStroke p;
    p.inclination_deg = layout.mark_inclination_deg;
    p.pressure_mm = layout.mark_pressure_mm;
    p.sheet = sheet;
    p.x_mm = x;
    p.y_mm = y;
    p.direction_deg = direction_deg;
    p.length_mm = length_mm;
    p.role = StrokeRole::kRegistration;
    marks.push_back(p);
  };
  const double half_cross = layout.mark_cross_length_mm / 2;
  int band_index = 0;
  for (const double yc : {m + s / 2, h - m - s / 2}) {
    for (int g = 0; g + 1 < per_edge; ++g) {
      const double a = m + s + g * pitch;  // the gap's left end
      for (const auto& [lo, hi] : fitted.cells) {
        if ((g + band_index) % 2 == 0) {
          mark(a + lo + along_length, yc, 0.0, along_length);
          mark(a + hi - along_length, yc, 180.0, along_length);
        } else {
          const double xm = a + 0.5 * (lo + hi);
          mark(xm - layout.mark_cross_spacing_mm / 2, yc + half_cross, 90.0, layout.mark_cross_length_mm);
          mark(xm + layout.mark_cross_spacing_mm / 2, yc - half_cross, 270.0, layout.mark_cross_length_mm);
        }
      }
    }
    ++band_index;
  }
  return marks;
}

}  // namespace

void GridOptions::Check() const {
  if (inclinations_deg.empty()) throw Error("the grid needs at least one inclination");
  if (pressures_mm.empty()) throw Error("the grid needs at least one pressure");
  CheckAscending(inclinations_deg, "inclinations");
  CheckAscending(pressures_mm, "pressures");
  for (double t : inclinations_deg) {
    if (!(t >= 0.0 && t < 90.0)) {
      throw Error("inclination " + std::to_string(t) + " deg is outside [0, 90)");
    }
  }
  for (double d : pressures_mm) {
    if (!(d >= 0.0)) throw Error("pressure " + std::to_string(d) + " mm is negative");
  }
}

std::vector<double> ParseValueList(const std::string& text, const std::string& what) {
  std::vector<double> values;
  if (text.find(':') != std::string::npos) {
    std::vector<std::string> parts;
    std::stringstream in(text);
    for (std::string part; std::getline(in, part, ':');) parts.push_back(part);
    if (parts.size() != 3) throw Error(what + ": '" + text + "' is not START:STOP:STEP");
    const double start = ParseNumber(parts[0], what);
    const double stop = ParseNumber(parts[1], what);
    const double step = ParseNumber(parts[2], what);
    if (!(step > 0.0)) throw Error(what + ": step must be > 0 in '" + text + "'");
    if (stop < start) throw Error(what + ": stop < start in '" + text + "'");
    const long n = std::lround(std::floor((stop - start) / step + 1e-9)) + 1;
    if (n > 100000) throw Error(what + ": '" + text + "' gives too many values");
    for (long i = 0; i < n; ++i) values.push_back(start + static_cast<double>(i) * step);
    return values;
  }
  std::stringstream in(text);
  for (std::string part; std::getline(in, part, ',');) values.push_back(ParseNumber(part, what));
  if (values.empty()) throw Error(what + ": no values in '" + text + "'");
  return values;
}

void LayoutOptions::Check() const {
  auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw Error(std::string("layout: ") + name + " must be > 0 (got " + std::to_string(v) + ")");
    }
  };
  auto non_negative = [](double v, const char* name) {
    if (!(v >= 0.0) || !std::isfinite(v)) {
      throw Error(std::string("layout: ") + name + " must be >= 0 (got " + std::to_string(v) +
                  ")");
    }
  };
  positive(sheet_width_mm, "sheet_width_mm");
  positive(sheet_height_mm, "sheet_height_mm");
  non_negative(margin_mm, "margin_mm");
  positive(stroke_length_mm, "stroke_length_mm");
  positive(stroke_spacing_mm, "stroke_spacing_mm");
  non_negative(row_gap_mm, "row_gap_mm");
  positive(reference_length_mm, "reference_length_mm");
  positive(reference_offset_mm, "reference_offset_mm");
  positive(marker_size_mm, "marker_size_mm");
  non_negative(marker_gap_mm, "marker_gap_mm");
  non_negative(dwell_s, "dwell_s");
  if (reink_every_strokes < 1) throw Error("layout: reink_every_strokes must be >= 1");
  if (!(robot_repeatability_mm >= 0.0) || !std::isfinite(robot_repeatability_mm)) {
    throw Error("layout: robot_repeatability_mm must be >= 0 (0 = not known; got " +
                std::to_string(robot_repeatability_mm) + ")");
  }
  if (registration_marks != 0 && registration_marks != 1) {
    throw Error("layout: registration_marks must be 0 (none) or 1 (got " +
                std::to_string(registration_marks) + ")");
  }
  if (mark_pairs_per_gap < 1) {
    throw Error("layout: mark_pairs_per_gap must be >= 1 (got " + std::to_string(mark_pairs_per_gap) + ")");
  }
  positive(mark_length_mm, "mark_length_mm");
  positive(mark_cross_length_mm, "mark_cross_length_mm");
  non_negative(mark_pressure_mm, "mark_pressure_mm");
  if (!(mark_inclination_deg >= 0.0 && mark_inclination_deg < 90.0)) {
    throw Error("layout: mark_inclination_deg must be in [0, 90) (got " +
                std::to_string(mark_inclination_deg) + ")");
  }
  non_negative(mark_clearance_mm, "mark_clearance_mm");
  non_negative(mark_dwell_gap_mm, "mark_dwell_gap_mm");
  non_negative(mark_pair_gap_mm, "mark_pair_gap_mm");
  positive(mark_cross_spacing_mm, "mark_cross_spacing_mm");
  if (markers_per_edge < 2) throw Error("layout: markers_per_edge must be >= 2 (the corners)");
  if (reference_offset_mm + reference_length_mm >= stroke_spacing_mm) {
    throw Error("layout: the reference line (offset " + Mm(reference_offset_mm) + " + length " +
                Mm(reference_length_mm) + ") reaches the next stroke (spacing " +
                Mm(stroke_spacing_mm) + ")");
  }
  if (!(workspace_max_x_mm > workspace_min_x_mm) || !(workspace_max_y_mm > workspace_min_y_mm)) {
    throw Error("layout: the workspace is empty (max <= min)");
  }
  MarkerDictionarySize(marker_dictionary);

  auto finite = [](double v, const char* name) {
    if (!std::isfinite(v)) {
      throw Error(std::string("layout: ") + name + " must be a finite number (got " +
                  std::to_string(v) + ")");
    }
  };
  positive(brush_length_mm, "brush_length_mm");
  positive(safe_height_mm, "safe_height_mm");
  positive(plunge_feed_mm_per_min, "plunge_feed_mm_per_min");
  positive(draw_feed_mm_per_min, "draw_feed_mm_per_min");
  positive(hair_turn_feed_deg_per_min, "hair_turn_feed_deg_per_min");
  if (!(pressure_ramp_fraction > 0.0 && pressure_ramp_fraction <= 1.0)) {
    throw Error("layout: pressure_ramp_fraction must be in (0, 1] (got " +
                std::to_string(pressure_ramp_fraction) + ")");
  }
  non_negative(reference_pressure_mm, "reference_pressure_mm");
  non_negative(ink_dip_depth_mm, "ink_dip_depth_mm");
  non_negative(ink_dip_s, "ink_dip_s");
  non_negative(blot_pressure_mm, "blot_pressure_mm");
  finite(ink_surface_z_mm, "ink_surface_z_mm");
  finite(blot_surface_z_mm, "blot_surface_z_mm");
  finite(blot_x_mm, "blot_x_mm");
  finite(blot_y_mm, "blot_y_mm");
  finite(park_x_mm, "park_x_mm");
  finite(park_y_mm, "park_y_mm");
  finite(hair_turn_deg, "hair_turn_deg");
  finite(workspace_min_z_mm, "workspace_min_z_mm");
  finite(workspace_max_z_mm, "workspace_max_z_mm");
  if (!(workspace_max_z_mm > workspace_min_z_mm)) {
    throw Error("layout: the workspace's z range is empty "
                "(workspace_max_z_mm <= workspace_min_z_mm)");
  }
  if (!(workspace_max_tilt_deg > 0.0 && workspace_max_tilt_deg < 90.0)) {
    throw Error("layout: workspace_max_tilt_deg must be in (0, 90) (got " +
                std::to_string(workspace_max_tilt_deg) + ")");
  }
  if (!(safe_height_mm > ink_surface_z_mm) || !(safe_height_mm > blot_surface_z_mm)) {
    throw Error("layout: safe_height_mm (" + Mm(safe_height_mm) +
                ") must be above the ink's surface (" + Mm(ink_surface_z_mm) +
                ") and the blotting pad (" + Mm(blot_surface_z_mm) +
                "), or the brush hits them while travelling");
  }
}

// Every numeric option, named with its unit, in a fixed order.
#define BRUSHLAB_LAYOUT_FIELDS(X)                                                         \
  X(sheet_width_mm) X(sheet_height_mm) X(margin_mm) X(stroke_length_mm)                  \
  X(stroke_spacing_mm) X(row_gap_mm) X(reference_length_mm) X(reference_offset_mm)       \
  X(marker_size_mm) X(marker_gap_mm) X(dwell_s) X(sheet_origin_x_mm) X(sheet_origin_y_mm) \
  X(workspace_min_x_mm) X(workspace_max_x_mm) X(workspace_min_y_mm) X(workspace_max_y_mm) \
  X(ink_well_x_mm) X(ink_well_y_mm) X(brush_length_mm) X(safe_height_mm)                  \
  X(plunge_feed_mm_per_min) X(draw_feed_mm_per_min) X(pressure_ramp_fraction)             \
  X(reference_pressure_mm) X(ink_surface_z_mm) X(ink_dip_depth_mm) X(ink_dip_s)           \
  X(blot_x_mm) X(blot_y_mm) X(blot_surface_z_mm) X(blot_pressure_mm) X(hair_turn_deg)     \
  X(hair_turn_feed_deg_per_min) X(park_x_mm) X(park_y_mm) X(workspace_min_z_mm)           \
  X(workspace_max_z_mm) X(workspace_max_tilt_deg) X(mark_length_mm) X(mark_cross_length_mm) \
  X(mark_pressure_mm) X(mark_inclination_deg) X(mark_clearance_mm) X(mark_dwell_gap_mm)    \
  X(mark_cross_spacing_mm) X(robot_repeatability_mm) X(mark_pair_gap_mm)

std::vector<std::pair<std::string, double>> LayoutOptions::ToNamedValues() const {
  std::vector<std::pair<std::string, double>> values;
#define BRUSHLAB_ADD(name) values.emplace_back(#name, name);
  BRUSHLAB_LAYOUT_FIELDS(BRUSHLAB_ADD)
#undef BRUSHLAB_ADD
  values.emplace_back("reink_every_strokes", reink_every_strokes);
  values.emplace_back("markers_per_edge", markers_per_edge);
  values.emplace_back("registration_marks", registration_marks);
  values.emplace_back("mark_pairs_per_gap", mark_pairs_per_gap);
  return values;
}

LayoutOptions LayoutOptions::FromNamedValues(
    const std::vector<std::pair<std::string, double>>& values) {
  LayoutOptions layout;
  // A plan stored before markers_per_edge was had three per edge.
  layout.markers_per_edge = 3;
  // ... and no registration marks, and those stored before
  // mark_pairs_per_gap one pair per gap.
  layout.registration_marks = 0;
  layout.mark_pairs_per_gap = 1;
  for (const auto& [key, value] : values) {
#define BRUSHLAB_SET(name) \
  if (key == #name) layout.name = value;
    BRUSHLAB_LAYOUT_FIELDS(BRUSHLAB_SET)
#undef BRUSHLAB_SET
    if (key == "reink_every_strokes") layout.reink_every_strokes = static_cast<int>(value);
    if (key == "markers_per_edge") layout.markers_per_edge = static_cast<int>(value);
    if (key == "registration_marks") layout.registration_marks = static_cast<int>(value);
    if (key == "mark_pairs_per_gap") layout.mark_pairs_per_gap = static_cast<int>(value);
  }
  return layout;
}

int MarkerDictionarySize(const std::string& dictionary) {
  return FindMarkerDictionary(dictionary).size;
}

Plan MakeGridPlan(const GridOptions& grid, const LayoutOptions& layout) {
  grid.Check();
  layout.Check();
  const double w = layout.sheet_width_mm;
  const double h = layout.sheet_height_mm;
  const double m = layout.margin_mm;
  const double band = layout.marker_size_mm + layout.marker_gap_mm;

  // The stroke area: inside the margins, between the marker bands.
  const double area_x0 = m;
  const double area_x1 = w - m;
  const double area_y0 = m + band;
  const double area_y1 = h - m - band;
  // A row band: the stroke, then room for the footprint's front beyond the
  // dwell position.
  const double row_height = layout.stroke_length_mm + layout.row_gap_mm;
  const double row_pitch = layout.stroke_length_mm + layout.row_gap_mm;
  if (area_y1 - area_y0 < row_height) {
    throw Error("layout does not fit: a row of strokes needs " + Mm(row_height) +
                " but the sheet leaves " + Mm(area_y1 - area_y0) + " between the marker bands (" +
                Mm(row_height - (area_y1 - area_y0)) + " short)");
  }
  // A stroke occupies half a spacing to its left and, to its right, its
  // reference line; the first stroke sits half a spacing in.
  const double half = layout.stroke_spacing_mm / 2.0;
  const double right_extent = layout.reference_offset_mm + layout.reference_length_mm;
  const double first_x = area_x0 + half;
  if (first_x + right_extent > area_x1) {
    throw Error("layout does not fit: one stroke with its reference line needs " +
                Mm(half + right_extent) + " across but the sheet leaves " +
                Mm(area_x1 - area_x0) + " (" + Mm(half + right_extent - (area_x1 - area_x0)) +
                " short)");
  }
  const int columns =
      1 + static_cast<int>(std::floor((area_x1 - right_extent - first_x) / layout.stroke_spacing_mm + 1e-9));
  const int rows = 1 + static_cast<int>(std::floor((area_y1 - area_y0 - row_height) / row_pitch + 1e-9));
  const int per_sheet = columns * rows;
  const int total = static_cast<int>(grid.inclinations_deg.size() * grid.pressures_mm.size());
  const int sheets = (total + per_sheet - 1) / per_sheet;

  // Markers: along the bottom edge, then the top, corners included, evenly
  // spaced.
  const double s = layout.marker_size_mm;
  const int per_edge = layout.markers_per_edge;
  const double marker_pitch = (w - 2 * m - s) / (per_edge - 1);
  std::vector<std::pair<double, double>> marker_centres;
  for (const double y : {m + s / 2, h - m - s / 2}) {
    for (int i = 0; i < per_edge; ++i) marker_centres.emplace_back(m + s / 2 + i * marker_pitch, y);
  }
  const int markers_per_sheet = static_cast<int>(marker_centres.size());
  const int dictionary_size = MarkerDictionarySize(layout.marker_dictionary);
  if (sheets * markers_per_sheet > dictionary_size) {
    throw Error("layout does not fit: " + std::to_string(sheets) + " sheets need " +
                std::to_string(sheets * markers_per_sheet) + " distinct markers but " +
                layout.marker_dictionary + " has " + std::to_string(dictionary_size) +
                "; use a larger dictionary or larger sheets");
  }
  if (marker_pitch < s + layout.marker_gap_mm) {
    throw Error("layout does not fit: the sheet is too narrow for " + std::to_string(per_edge) +
                " markers of " + Mm(s) + " per edge, " + Mm(layout.marker_gap_mm) +
                " apart (fewer markers_per_edge or smaller markers)");
  }

  // The whole sheet must lie in the robot's workspace.
  const double over_x = std::max(layout.workspace_min_x_mm - layout.sheet_origin_x_mm,
                                 layout.sheet_origin_x_mm + w - layout.workspace_max_x_mm);
  const double over_y = std::max(layout.workspace_min_y_mm - layout.sheet_origin_y_mm,
                                 layout.sheet_origin_y_mm + h - layout.workspace_max_y_mm);
  if (over_x > 1e-9 || over_y > 1e-9) {
    throw Error("layout does not fit: the sheet reaches " + Mm(std::max(over_x, over_y)) +
                " beyond the robot's workspace in " + (over_x >= over_y ? "x" : "y"));
  }
  const auto inside_workspace = [&](double x, double y) {
    return x >= layout.workspace_min_x_mm && x <= layout.workspace_max_x_mm &&
           y >= layout.workspace_min_y_mm && y <= layout.workspace_max_y_mm;
  };
  if (!inside_workspace(layout.ink_well_x_mm, layout.ink_well_y_mm)) {
    throw Error("layout: the ink well (" + Mm(layout.ink_well_x_mm) + ", " +
                Mm(layout.ink_well_y_mm) + ") is outside the robot's workspace");
  }
  if (!inside_workspace(layout.blot_x_mm, layout.blot_y_mm)) {
    throw Error("layout: the blotting pad (" + Mm(layout.blot_x_mm) + ", " +
                Mm(layout.blot_y_mm) + ") is outside the robot's workspace");
  }
  if (!inside_workspace(layout.park_x_mm, layout.park_y_mm)) {
    throw Error("layout: the park position (" + Mm(layout.park_x_mm) + ", " +
                Mm(layout.park_y_mm) + ") is outside the robot's workspace");
  }

  Plan plan;
  plan.grid.inclinations_deg = grid.inclinations_deg;
  plan.grid.pressures_mm = grid.pressures_mm;
  plan.layout = layout.ToNamedValues();
  for (int k = 0; k < sheets; ++k) {
    SheetPlan sheet;
    sheet.width_mm = w;
    sheet.height_mm = h;
    sheet.dictionary = layout.marker_dictionary;
    for (int i = 0; i < markers_per_sheet; ++i) {
      sheet.markers.push_back({k * markers_per_sheet + i, marker_centres[i].first,
                               marker_centres[i].second, s});
    }
    plan.sheets.push_back(std::move(sheet));
  }
  int n = 0;
  for (double inclination : grid.inclinations_deg) {
    for (double pressure : grid.pressures_mm) {
      const int on_sheet = n % per_sheet;
      const int row = on_sheet / columns;
      const int column = on_sheet % columns;
      PlannedStroke stroke;
      stroke.stroke = n;
      stroke.inclination_deg = inclination;
      stroke.pressure_mm = pressure;
      stroke.sheet = n / per_sheet;
      stroke.x_mm = first_x + column * layout.stroke_spacing_mm;
      // Rows from the top: the dwell end of row r is r pitches below the top.
      stroke.y_mm = area_y1 - layout.row_gap_mm - row * row_pitch;
      stroke.direction_deg = 90.0;
      stroke.length_mm = layout.stroke_length_mm;
      plan.strokes.push_back(stroke);
      ++n;
    }
  }
  for (int k = 0; k < sheets; ++k) {
    for (PlannedStroke mark : RegistrationMarks(layout, k)) {
      mark.stroke = static_cast<std::int32_t>(plan.strokes.size());
      plan.strokes.push_back(mark);
    }
  }
  return plan;
}

}  // namespace brushlab
