#include "acquisition/grid_plan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>

#include "datasets/error.h"
#include "datasets/schema.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {


struct Box {
  double x0, y0, x1, y1;
  bool Overlaps(const Box& o) const { return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1; }
};

// The area a stroke occupies: its line from start to dwell, its reference
// line to the right, widened by `pad` on each side.
Box StrokeBox(const PlannedStroke& s, const LayoutOptions& layout, double pad) {
  const double dx = std::cos(s.direction_deg * std::numbers::pi / 180.0);
  const double dy = std::sin(s.direction_deg * std::numbers::pi / 180.0);
  const double sx = s.x_mm - s.length_mm * dx, sy = s.y_mm - s.length_mm * dy;
  // Right of travel is (dy, -dx).
  const double rx = s.x_mm + (layout.reference_offset_mm + layout.reference_length_mm) * dy;
  const double ry = s.y_mm - (layout.reference_offset_mm + layout.reference_length_mm) * dx;
  return {std::min({sx, s.x_mm, rx}) - pad, std::min({sy, s.y_mm, ry}) - pad,
          std::max({sx, s.x_mm, rx}) + pad, std::max({sy, s.y_mm, ry}) + pad};
}

// The grid's strokes (registration marks apart: GridPlan.RegistrationMarks).
std::vector<PlannedStroke> GridStrokes(const Plan& plan) {
  std::vector<PlannedStroke> out;
  for (const PlannedStroke& s : plan.strokes) {
    if (s.role == StrokeRole::kGrid) out.push_back(s);
  }
  return out;
}

void ExpectPlanIsSound(const Plan& whole_plan, const GridOptions& grid, const LayoutOptions& layout) {
  Plan plan = whole_plan;
  plan.strokes = GridStrokes(whole_plan);
  ASSERT_EQ(plan.strokes.size(), grid.inclinations_deg.size() * grid.pressures_mm.size());
  // Every (inclination, pressure) exactly once.
  std::map<std::pair<double, double>, int> seen;
  for (const PlannedStroke& s : plan.strokes) ++seen[{s.inclination_deg, s.pressure_mm}];
  for (double t : grid.inclinations_deg) {
    for (double d : grid.pressures_mm) EXPECT_EQ((seen[{t, d}]), 1) << t << " " << d;
  }
  for (std::size_t i = 0; i < plan.strokes.size(); ++i) {
    const PlannedStroke& s = plan.strokes[i];
    EXPECT_EQ(s.stroke, static_cast<int>(i));
    EXPECT_DOUBLE_EQ(s.length_mm, layout.stroke_length_mm);
    ASSERT_GE(s.sheet, 0);
    ASSERT_LT(s.sheet, static_cast<int>(plan.sheets.size()));
    const SheetPlan& sheet = plan.sheets[static_cast<std::size_t>(s.sheet)];
    // Inside the paper, with the margin, and with the footprint's room
    // (row gap) beyond the dwell position.
    const Box box = StrokeBox(s, layout, 0.0);
    EXPECT_GE(box.x0, layout.margin_mm - 1e-9);
    EXPECT_LE(box.x1, sheet.width_mm - layout.margin_mm + 1e-9);
    EXPECT_GE(box.y0, layout.margin_mm - 1e-9);
    EXPECT_LE(box.y1 + layout.row_gap_mm, sheet.height_mm - layout.margin_mm + 1e-9);
    // Clear of every marker.
    for (const Marker& m : sheet.markers) {
      const Box marker{m.x_mm - m.size_mm / 2, m.y_mm - m.size_mm / 2, m.x_mm + m.size_mm / 2,
                       m.y_mm + m.size_mm / 2};
      EXPECT_FALSE(box.Overlaps(marker)) << "stroke " << i << " overlaps marker " << m.id;
    }
  }
  // No two strokes on a sheet closer than the spacing asked for: their boxes,
  // padded by a little less than half the free space, do not overlap.
  const double pad = (layout.stroke_spacing_mm - layout.reference_offset_mm -
                      layout.reference_length_mm) / 2.0 - 1e-6;
  for (std::size_t i = 0; i < plan.strokes.size(); ++i) {
    for (std::size_t j = i + 1; j < plan.strokes.size(); ++j) {
      const PlannedStroke &a = plan.strokes[i], &b = plan.strokes[j];
      if (a.sheet != b.sheet) continue;
      EXPECT_FALSE(StrokeBox(a, layout, pad).Overlaps(StrokeBox(b, layout, pad)))
          << "strokes " << i << " and " << j;
      const double distance = std::hypot(a.x_mm - b.x_mm, a.y_mm - b.y_mm);
      EXPECT_GE(distance, layout.stroke_spacing_mm - 1e-9);
    }
  }
  // Marker ids unique over the whole session.
  std::map<int, int> ids;
  for (const SheetPlan& sheet : plan.sheets) {
    for (const Marker& m : sheet.markers) EXPECT_EQ(++ids[m.id], 1) << "marker id " << m.id;
    EXPECT_GE(sheet.markers.size(), 4u);
  }
}

TEST(GridPlan, DefaultGridFitsOnA3Sheets) {
  const GridOptions grid;
  const LayoutOptions layout;
  const Plan plan = MakeGridPlan(grid, layout);
  EXPECT_EQ(GridStrokes(plan).size(), 150u);
  ExpectPlanIsSound(plan, grid, layout);
  // Neighbours in a row are exactly one spacing apart.
  EXPECT_DOUBLE_EQ(plan.strokes[1].x_mm - plan.strokes[0].x_mm, layout.stroke_spacing_mm);
  EXPECT_EQ(plan.layout, layout.ToNamedValues());
}

TEST(GridPlan, OtherSizesAndGrids) {
  for (const auto& [w, h] : std::vector<std::pair<double, double>>{
           {297, 210}, {210, 297}, {594, 420}, {150, 200}}) {
    GridOptions grid;
    grid.inclinations_deg = {10, 20, 30};
    grid.pressures_mm = ParseValueList("0.5:6:0.5", "p");
    LayoutOptions layout;
    layout.sheet_width_mm = w;
    layout.sheet_height_mm = h;
    layout.workspace_max_x_mm = 1000;
    layout.workspace_max_y_mm = 1000;
    layout.marker_dictionary = "DICT_4X4_250";
    SCOPED_TRACE(std::to_string(w) + " x " + std::to_string(h));
    ExpectPlanIsSound(MakeGridPlan(grid, layout), grid, layout);
  }
}

TEST(GridPlan, LayoutThatCannotFitSaysByHowMuch) {
  LayoutOptions layout;
  layout.sheet_height_mm = 100;  // 100 - 2*10 - 2*25 = 30 mm < 65 mm
  try {
    MakeGridPlan(GridOptions(), layout);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("35.0 mm short"), std::string::npos) << e.what();
  }
  LayoutOptions beyond;
  beyond.sheet_origin_x_mm = 100;  // 100 + 420 = 520 > 500
  try {
    MakeGridPlan(GridOptions(), beyond);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("20.0 mm beyond the robot's workspace in x"),
              std::string::npos)
        << e.what();
  }
  GridOptions many;
  many.pressures_mm = ParseValueList("0.1:15:0.1", "p");  // 1500 strokes, 27 sheets
  EXPECT_THROW(MakeGridPlan(many, LayoutOptions()), Error);
}

TEST(GridPlan, BadGridsAreRefused) {
  GridOptions empty;
  empty.pressures_mm.clear();
  EXPECT_THROW(MakeGridPlan(empty, LayoutOptions()), Error);
  GridOptions unsorted;
  unsorted.inclinations_deg = {10, 5};
  EXPECT_THROW(MakeGridPlan(unsorted, LayoutOptions()), Error);
  GridOptions steep;
  steep.inclinations_deg = {95};
  EXPECT_THROW(MakeGridPlan(steep, LayoutOptions()), Error);
  LayoutOptions layout;
  layout.reference_offset_mm = 18;  // the reference line would reach the next stroke
  EXPECT_THROW(MakeGridPlan(GridOptions(), layout), Error);
  layout = LayoutOptions();
  layout.marker_dictionary = "DICT_9X9_1";
  EXPECT_THROW(MakeGridPlan(GridOptions(), layout), Error);
}

TEST(GridPlan, ParseValueList) {
  EXPECT_EQ(ParseValueList("5:50:5", "x").size(), 10u);
  EXPECT_EQ(ParseValueList("5:50:5", "x").back(), 50.0);
  EXPECT_EQ(ParseValueList("1,2.5,4", "x"), (std::vector<double>{1, 2.5, 4}));
  EXPECT_EQ(ParseValueList("0.1:0.3:0.1", "x").size(), 3u);
  EXPECT_THROW(ParseValueList("1:2", "x"), Error);
  EXPECT_THROW(ParseValueList("1:5:0", "x"), Error);
  EXPECT_THROW(ParseValueList("a,b", "x"), Error);
  EXPECT_THROW(ParseValueList("5:1:1", "x"), Error);
  EXPECT_THROW(ParseValueList("1,,2", "x"), Error);
}

TEST(GridPlan, LayoutNamedValuesRoundTrip) {
  LayoutOptions layout;
  layout.dwell_s = 6.5;
  layout.reink_every_strokes = 7;
  layout.sheet_width_mm = 297;
  const LayoutOptions back = LayoutOptions::FromNamedValues(layout.ToNamedValues());
  EXPECT_EQ(back.ToNamedValues(), layout.ToNamedValues());
}

// The marks: on every sheet, in the marker bands clear of the markers and
// of the grid's strokes, in pairs drawn in opposite directions along both
// axes, numbered after the grid, of the layout's (d, θ).
TEST(GridPlan, RegistrationMarks) {
  // Laid out by default: a sheet laid by hand is registered.
  const LayoutOptions layout;
  const Plan plan = MakeGridPlan(GridOptions(), layout);
  ASSERT_TRUE(PlanHasRegistrationMarks(plan));
  const std::size_t grid_size = GridStrokes(plan).size();
  for (std::size_t i = 0; i < plan.strokes.size(); ++i) {
    EXPECT_EQ(plan.strokes[i].role == StrokeRole::kRegistration, i >= grid_size) << "stroke " << i;
  }
  for (std::size_t k = 0; k < plan.sheets.size(); ++k) {
    std::map<int, int> directions;
    const SheetPlan& sheet = plan.sheets[k];
    for (const PlannedStroke& s : plan.strokes) {
      if (s.sheet != static_cast<int>(k) || s.role != StrokeRole::kRegistration) continue;
      const int d = static_cast<int>(std::lround(std::fmod(s.direction_deg + 360.0, 360.0)));
      ++directions[d];
      EXPECT_EQ(s.pressure_mm, layout.mark_pressure_mm);
      EXPECT_EQ(s.inclination_deg, layout.mark_inclination_deg);
      const Box box = StrokeBox(s, layout, 0.0);
      EXPECT_GE(box.x0, 0.0);
      EXPECT_GE(box.y0, 0.0);
      EXPECT_LE(box.x1, sheet.width_mm);
      EXPECT_LE(box.y1, sheet.height_mm);
      // Clear of the markers by the clearance asked for, and of the grid.
      for (const Marker& m : sheet.markers) {
        const double half = m.size_mm / 2 + layout.mark_clearance_mm - 1e-9;
        const Box marker{m.x_mm - half, m.y_mm - half, m.x_mm + half, m.y_mm + half};
        EXPECT_FALSE(StrokeBox(s, layout, 0.0).Overlaps(marker)) << "mark " << s.stroke << ", marker " << m.id;
      }
      for (const PlannedStroke& g : plan.strokes) {
        if (g.sheet != s.sheet || g.role != StrokeRole::kGrid) continue;
        EXPECT_FALSE(StrokeBox(s, layout, 1.0).Overlaps(StrokeBox(g, layout, 1.0)))
            << "mark " << s.stroke << ", stroke " << g.stroke;
      }
      // Clear of the other marks (lines and reference lines a millimetre
      // apart at least), the two of a pair drawn along the edge towards each
      // other by the dwell gap asked for.
      for (const PlannedStroke& o : plan.strokes) {
        if (o.sheet != s.sheet || o.role != StrokeRole::kRegistration || o.stroke == s.stroke) continue;
        const Box a = StrokeBox(s, layout, 0.5), b = StrokeBox(o, layout, 0.5);
        const bool same_line = std::abs(s.y_mm - o.y_mm) < 1e-9 && std::fmod(s.direction_deg, 180.0) == 0.0 &&
                               std::fmod(o.direction_deg, 180.0) == 0.0;
        if (!same_line) {
          EXPECT_FALSE(a.Overlaps(b)) << "mark " << s.stroke << ", mark " << o.stroke;
          continue;
        }
        // On one line: their spans along it apart.
        const double s0 = std::min(s.x_mm, s.x_mm - s.length_mm * std::cos(s.direction_deg * std::numbers::pi / 180.0));
        const double s1 = std::max(s.x_mm, s.x_mm - s.length_mm * std::cos(s.direction_deg * std::numbers::pi / 180.0));
        const double o0 = std::min(o.x_mm, o.x_mm - o.length_mm * std::cos(o.direction_deg * std::numbers::pi / 180.0));
        const double o1 = std::max(o.x_mm, o.x_mm - o.length_mm * std::cos(o.direction_deg * std::numbers::pi / 180.0));
        const double apart = std::max(o0 - s1, s0 - o1);
        EXPECT_GE(apart, std::min(layout.mark_dwell_gap_mm, layout.mark_pair_gap_mm) - 1e-9)
            << "mark " << s.stroke << ", mark " << o.stroke;
      }
    }
    // As many pairs per gap as the layout asks for (they fit on A3):
    // along and across alternating over the gaps of both bands.
    const int gaps = 2 * (layout.markers_per_edge - 1);
    EXPECT_EQ(directions[0] + directions[90] + directions[180] + directions[270],
              gaps * layout.mark_pairs_per_gap * 2)
        << "sheet " << k;
    // Both ways along both axes, as many each way.
    ASSERT_EQ(directions.size(), 4u) << "sheet " << k;
    EXPECT_EQ(directions[0], directions[180]);
    EXPECT_EQ(directions[90], directions[270]);
    EXPECT_GE(directions[0], 2);
    EXPECT_GE(directions[90], 2);
  }
  // Marks off: the grid alone; a plan stored before marks has none.
  LayoutOptions none = layout;
  none.registration_marks = 0;
  EXPECT_FALSE(PlanHasRegistrationMarks(MakeGridPlan(GridOptions(), none)));
  std::vector<std::pair<std::string, double>> old = layout.ToNamedValues();
  old.erase(std::remove_if(old.begin(), old.end(), [](const auto& v) { return v.first == "registration_marks"; }),
            old.end());
  EXPECT_EQ(LayoutOptions::FromNamedValues(old).registration_marks, 0);
  // A plan stored before mark_pairs_per_gap had one pair per gap, and lays
  // them out again as it did: the two marks of a pair along the edge at the
  // gap's ends, those across it about the gap's middle.
  std::vector<std::pair<std::string, double>> one_pair = layout.ToNamedValues();
  one_pair.erase(std::remove_if(one_pair.begin(), one_pair.end(),
                                [](const auto& v) { return v.first == "mark_pairs_per_gap"; }),
                 one_pair.end());
  const LayoutOptions before = LayoutOptions::FromNamedValues(one_pair);
  EXPECT_EQ(before.mark_pairs_per_gap, 1);
  const Plan single = MakeGridPlan(GridOptions(), before);
  const double pitch = (layout.sheet_width_mm - 2 * layout.margin_mm - layout.marker_size_mm) /
                       (layout.markers_per_edge - 1);
  const double gap_start = layout.margin_mm + layout.marker_size_mm;
  const double gap = pitch - layout.marker_size_mm;
  int marks_on_first_sheet = 0;
  for (const PlannedStroke& s : single.strokes) {
    if (s.role != StrokeRole::kRegistration || s.sheet != 0) continue;
    ++marks_on_first_sheet;
    // Where the mark lies in its gap (from the gap's left end).
    const double in_gap = std::fmod(s.x_mm - gap_start, pitch);
    if (s.direction_deg == 0.0) {
      EXPECT_NEAR(in_gap, layout.mark_clearance_mm + s.length_mm, 1e-9);
    } else if (s.direction_deg == 180.0) {
      EXPECT_NEAR(in_gap, gap - layout.mark_clearance_mm - s.length_mm, 1e-9);
    } else {
      EXPECT_NEAR(std::abs(in_gap - gap / 2), layout.mark_cross_spacing_mm / 2, 1e-9);
    }
  }
  EXPECT_EQ(marks_on_first_sheet, 2 * (layout.markers_per_edge - 1) * 2);
  // Gaps between markers too narrow for the marks: none. An A4 sheet's
  // marks along the edge are shortened to fit.
  LayoutOptions crowded = layout;
  crowded.markers_per_edge = 8;
  EXPECT_FALSE(PlanHasRegistrationMarks(MakeGridPlan(GridOptions(), crowded)));
  LayoutOptions a4 = layout;
  a4.sheet_width_mm = 297;
  a4.sheet_height_mm = 210;
  a4.marker_dictionary = "DICT_4X4_250";
  const Plan small = MakeGridPlan(GridOptions(), a4);
  ASSERT_TRUE(PlanHasRegistrationMarks(small));
  for (const PlannedStroke& s : small.strokes) {
    if (s.role == StrokeRole::kRegistration && std::fmod(s.direction_deg, 180.0) == 0.0) {
      EXPECT_LT(s.length_mm, layout.mark_length_mm);
      EXPECT_GE(s.length_mm, 8.0);
    }
  }
}

TEST(GridPlan, DefaultPlanRoundTripsThroughASessionFile) {
  test::TempDir dir;
  const std::string path = dir.File("s.h5");
  const Plan plan = MakeGridPlan(GridOptions(), LayoutOptions());
  CreateSessionFile(path, {}, plan);
  const Plan back = ReadPlan(OpenSessionFile(path));
  ASSERT_EQ(back.strokes.size(), plan.strokes.size());
  for (std::size_t i = 0; i < plan.strokes.size(); ++i) {
    EXPECT_EQ(back.strokes[i].x_mm, plan.strokes[i].x_mm);
    EXPECT_EQ(back.strokes[i].y_mm, plan.strokes[i].y_mm);
    EXPECT_EQ(back.strokes[i].sheet, plan.strokes[i].sheet);
    EXPECT_EQ(back.strokes[i].inclination_deg, plan.strokes[i].inclination_deg);
    EXPECT_EQ(back.strokes[i].pressure_mm, plan.strokes[i].pressure_mm);
    EXPECT_EQ(back.strokes[i].direction_deg, plan.strokes[i].direction_deg);
    EXPECT_EQ(back.strokes[i].length_mm, plan.strokes[i].length_mm);
    EXPECT_EQ(back.strokes[i].role, plan.strokes[i].role);
  }
  const LayoutOptions layout = LayoutOptions::FromNamedValues(back.layout);
  EXPECT_EQ(layout.ToNamedValues(), LayoutOptions().ToNamedValues());
  EXPECT_TRUE(ValidateFile(path).IsValid());
}

}  // namespace
}  // namespace brushlab
