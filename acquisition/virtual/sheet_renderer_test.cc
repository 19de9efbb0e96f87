#include "acquisition/virtual/sheet_renderer.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <cmath>
#include <fstream>
#include <numbers>
#include <opencv2/aruco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <tuple>
#include <vector>

#include "acquisition/grid_plan.h"
#include "acquisition/virtual/synthetic_ink.h"
#include "acquisition/virtual/virtual_brush.h"
#include "datasets/error.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;

constexpr double kPxPerMm = 20.0;
constexpr double kPx = 1.0 / kPxPerMm;  // one pixel, mm

cv::Mat AsMat(const Image8& image) {
  return cv::Mat(static_cast<int>(image.height), static_cast<int>(image.width),
                 image.channels == 3 ? CV_8UC3 : CV_8UC1,
                 const_cast<std::uint8_t*>(image.pixels.data()));
}

SheetPlan BlankSheet(double width_mm = 100.0, double height_mm = 100.0) {
  SheetPlan sheet;
  sheet.width_mm = width_mm;
  sheet.height_mm = height_mm;
  return sheet;
}

// Where a footprint frame lies on the sheet: tool point and heading.
struct Placement {
  double x_mm = 0.0, y_mm = 0.0, heading_deg = 90.0;
};

// Written here, not taken from the renderer: footprint frame <-> sheet.
Point2 SheetToFootprint(const Placement& at, double x, double y) {
  const double c = std::cos(at.heading_deg * std::numbers::pi / 180.0);
  const double s = std::sin(at.heading_deg * std::numbers::pi / 180.0);
  const double dx = x - at.x_mm, dy = y - at.y_mm;
  return {dx * s - dy * c, dx * c + dy * s};
}

// A placement that puts the footprint's middle at the sheet's centre.
Placement Centred(const BrushProfile& profile, double d, double theta, double heading,
                  const SheetPlan& sheet) {
  const FootprintVertices v = TrueVertices(profile, d, theta);
  const double mid_v = 0.5 * (v[0].v + v[4].v);
  const double c = std::cos(heading * std::numbers::pi / 180.0), s = std::sin(heading * std::numbers::pi / 180.0);
  // The footprint point (0, mid_v) goes to the centre.
  return {sheet.width_mm / 2 - mid_v * c, sheet.height_mm / 2 - mid_v * s, heading};
}

// The outline of the largest region darker than `threshold`, in the
// footprint frame. cv::findContours traces the region's boundary pixels,
// whose centres lie up to a pixel inside the edge; the edge itself crosses
// the segment from each boundary pixel to each of its 4-neighbours outside,
// so the outline is made of those segments' midpoints (within half a pixel
// of the edge), in order around the region (a droplet is star-shaped about
// its centroid). Pixel (c, r) is the sheet point ((c + 0.5) / s,
// height - (r + 0.5) / s).
std::vector<Point2> SegmentDarker(const RenderedPhoto& view, const SheetPlan& sheet,
                                  int threshold, const Placement& at) {
  const cv::Mat image = AsMat(view.image);
  const cv::Mat mask = image < threshold;
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_NONE);
  EXPECT_FALSE(contours.empty());
  if (contours.empty()) return {};
  const auto largest = std::max_element(
      contours.begin(), contours.end(),
      [](const auto& a, const auto& b) { return cv::contourArea(a) < cv::contourArea(b); });
  std::vector<cv::Point2d> cracks;
  const auto inside = [&](int c, int r) {
    return c >= 0 && r >= 0 && c < mask.cols && r < mask.rows && mask.at<std::uint8_t>(r, c) != 0;
  };
  for (const cv::Point& p : *largest) {
    for (const auto& [dc, dr] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
      if (!inside(p.x + dc, p.y + dr)) cracks.emplace_back(p.x + 0.5 * dc, p.y + 0.5 * dr);
    }
  }
  std::sort(cracks.begin(), cracks.end(), [](const cv::Point2d& a, const cv::Point2d& b) {
    return a.x < b.x || (a.x == b.x && a.y < b.y);
  });
  cracks.erase(std::unique(cracks.begin(), cracks.end()), cracks.end());
  cv::Point2d centroid(0, 0);
  for (const cv::Point2d& p : cracks) centroid += p;
  centroid *= 1.0 / static_cast<double>(cracks.size());
  std::sort(cracks.begin(), cracks.end(), [&](const cv::Point2d& a, const cv::Point2d& b) {
    return std::atan2(a.y - centroid.y, a.x - centroid.x) <
           std::atan2(b.y - centroid.y, b.x - centroid.x);
  });
  std::vector<Point2> outline;
  for (const cv::Point2d& p : cracks) {
    outline.push_back(SheetToFootprint(at, (p.x + 0.5) / kPxPerMm,
                                       sheet.height_mm - (p.y + 0.5) / kPxPerMm));
  }
  return outline;
}

double DistanceToSegment(const Point2& p, const Point2& a, const Point2& b) {
  const double du = b.u - a.u, dv = b.v - a.v;
  const double length2 = du * du + dv * dv;
  const double t =
      length2 > 0 ? std::clamp(((p.u - a.u) * du + (p.v - a.v) * dv) / length2, 0.0, 1.0) : 0.0;
  return std::hypot(p.u - (a.u + t * du), p.v - (a.v + t * dv));
}

double DistanceToPolygon(const Point2& p, const std::vector<Point2>& polygon) {
  double best = 1e18;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    best = std::min(best, DistanceToSegment(p, polygon[i], polygon[(i + 1) % polygon.size()]));
  }
  return best;
}

double Hausdorff(const std::vector<Point2>& a, const std::vector<Point2>& b) {
  double worst = 0.0;
  for (const Point2& p : a) worst = std::max(worst, DistanceToPolygon(p, b));
  for (const Point2& p : b) worst = std::max(worst, DistanceToPolygon(p, a));
  return worst;
}

int Level(double brightness) { return static_cast<int>(std::lround(brightness * 255.0)); }

int DwellLevel(const BrushProfile& profile, double dwell_s) {
  const BrushInk& ink = profile.ink;
  return Level(ink.body_transmittance *
               (1.0 - ink.dwell_contrast * (1.0 - std::exp(-dwell_s / ink.dwell_time_constant_s))));
}

// A stroke as the robot draws it: touch down `length_mm` before the dwell
// point, press down over the first third, dwell. `step_mm` 0: only the
// three corner samples (the renderer interpolates).
InkTrace Stroke(const Placement& at, double d, double theta, double length_mm, double dwell_s,
                double step_mm = 0.0) {
  const double c = std::cos(at.heading_deg * std::numbers::pi / 180.0), s = std::sin(at.heading_deg * std::numbers::pi / 180.0);
  InkTrace trace{0, {}};
  const auto add = [&](double back, double pressure, double dwell) {
    trace.samples.push_back({at.x_mm - back * c, at.y_mm - back * s, pressure, theta,
                             at.heading_deg, dwell});
  };
  if (step_mm <= 0.0) {
    add(length_mm, 0.0, 0.0);
    add(length_mm * 2 / 3, d, 0.0);
    add(0.0, d, dwell_s);
    return trace;
  }
  const int n = static_cast<int>(std::lround(length_mm / step_mm));
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    add((1 - t) * length_mm, d * std::min(1.0, 3 * t), i == n ? dwell_s : 0.0);
  }
  return trace;
}

// ------------------------------------------------ ground truth of footprints

struct FootprintCase {
  const char* profile;
  double pressure_mm;
  double inclination_deg;
  double heading_deg;
};

std::ostream& operator<<(std::ostream& out, const FootprintCase& c) {
  return out << c.profile << " d=" << c.pressure_mm << " theta=" << c.inclination_deg
             << " heading=" << c.heading_deg;
}

class FootprintTruthTest : public ::testing::TestWithParam<FootprintCase> {
 protected:
  // `tolerance_px`: how far the segmented outline may lie from the true
  // one, raster px.
  void Check(const std::vector<Point2>& segmented, double tolerance_px = 1.0) {
    const FootprintCase& c = GetParam();
    const BrushProfile profile = ShippedBrushProfile(c.profile);
    const std::vector<Point2> truth =
        FootprintOutline(profile, c.pressure_mm, c.inclination_deg);
    const double hausdorff = Hausdorff(segmented, truth);
    EXPECT_LE(hausdorff, tolerance_px * kPx);
    RecordProperty("hausdorff_px", std::to_string(hausdorff / kPx));

    const std::optional<FootprintVertices> measured = ConstructVertices(segmented);
    ASSERT_TRUE(measured.has_value());
    const FootprintVertices expected = TrueVertices(profile, c.pressure_mm, c.inclination_deg);
    for (int k = 0; k < 8; ++k) {
      if (k == 4) {
        // The bottom is the extreme point of a round front: its v is sharp,
        // its u is not (a pixel along v is sqrt(2 R px) across); the
        // construction only uses its v.
        EXPECT_NEAR((*measured)[k].v, expected[k].v, 1.0 * kPx) << "vertex 5";
        continue;
      }
      EXPECT_LE(std::hypot((*measured)[k].u - expected[k].u, (*measured)[k].v - expected[k].v),
                tolerance_px * kPx)
          << "vertex " << k + 1;
    }
    // Two edges, each found to within half a pixel and a little.
    EXPECT_NEAR(FootprintWidth(*measured), FootprintWidth(expected), 1.5 * kPx);
  }
};

// The dwell footprint alone (no body): paper and footprint.
TEST_P(FootprintTruthTest, SegmentedDwellFootprintMatchesTheTrueOutline) {
  const FootprintCase& c = GetParam();
  const BrushProfile profile = ShippedBrushProfile(c.profile);
  const SheetPlan sheet = BlankSheet();
  const Placement at = Centred(profile, c.pressure_mm, c.inclination_deg, c.heading_deg, sheet);
  const InkTrace dwell{0, {{at.x_mm, at.y_mm, c.pressure_mm, c.inclination_deg, c.heading_deg, 4.0}}};
  const RenderedPhoto view = RenderTopView(sheet, {dwell}, profile, TopViewOptions{kPxPerMm});
  Check(SegmentDarker(view, sheet, (255 + DwellLevel(profile, 4.0)) / 2, at));
}

// A whole stroke: the footprint is segmented as the part darker than the
// body, as calibration does.
TEST_P(FootprintTruthTest, SegmentedDarkerPartOfAStrokeMatchesTheTrueOutline) {
  const FootprintCase& c = GetParam();
  const BrushProfile profile = ShippedBrushProfile(c.profile);
  const SheetPlan sheet = BlankSheet();
  const Placement at = Centred(profile, c.pressure_mm, c.inclination_deg, c.heading_deg, sheet);
  const InkTrace stroke = Stroke(at, c.pressure_mm, c.inclination_deg, 30.0, 4.0);
  const RenderedPhoto view = RenderTopView(sheet, {stroke}, profile, TopViewOptions{kPxPerMm});
  const int body = Level(profile.ink.body_transmittance);
  const int dwell = DwellLevel(profile, 4.0);
  ASSERT_LT(dwell, body);
  // Where the footprint meets the paper (its front), a pixel the ink
  // covers by a share a is 255 - a (255 - dwell): the level between body
  // and dwell is crossed at a share of about 0.94, up to half a pixel inside
  // the true edge (on top of the pixel grid's own half pixel).
  Check(SegmentDarker(view, sheet, (body + dwell + 1) / 2, at), 1.5);
}

INSTANTIATE_TEST_SUITE_P(
    Grid, FootprintTruthTest,
    ::testing::Values(FootprintCase{"fresh", 1.0, 5.0, 90.0}, FootprintCase{"fresh", 8.0, 25.0, 90.0},
                      FootprintCase{"fresh", 15.0, 50.0, 90.0}, FootprintCase{"fresh", 12.0, 35.0, 37.0},
                      FootprintCase{"fresh", 4.0, 10.0, 200.0}, FootprintCase{"worn", 1.0, 5.0, 90.0},
                      FootprintCase{"worn", 10.0, 30.0, 90.0}, FootprintCase{"worn", 15.0, 50.0, -60.0}));

// ------------------------------------------------------------------ strokes

// Darkness-weighted centre of a top view's ink, sheet frame up to a
// constant (which cancels between two views), mm.
std::pair<double, double> InkCentre(const RenderedPhoto& view, double px_per_mm) {
  const cv::Mat m = AsMat(view.image);
  double sum = 0, sx = 0, sy = 0;
  for (int r = 0; r < m.rows; ++r) {
    for (int c = 0; c < m.cols; ++c) {
      const double dark = 255.0 - m.at<std::uint8_t>(r, c);
      sum += dark, sx += dark * c, sy += dark * r;
    }
  }
  return {sx / sum / px_per_mm, -sy / sum / px_per_mm};
}

// A brush that prints beside its axis: its rendered footprint's centre
// stands offset_u = a + b d + c theta to the right of travel of the centred
// brush's, and not along it (to a fifth of a pixel: the raster of a moved
// outline differs at its edge).
TEST(SheetRendererTest, SidewaysOffsetMovesTheRenderedFootprintToTheRight) {
  const BrushProfile centred = ShippedBrushProfile("fresh");
  BrushProfile offset = centred;
  offset.geometry.offset_u_mm = 0.12;
  offset.geometry.offset_u_per_pressure = 0.01;
  offset.geometry.offset_u_per_inclination = 0.004;
  const SheetPlan sheet = BlankSheet();
  for (const auto& [d, theta, heading] :
       {std::tuple{2.0, 5.0, 90.0}, {8.0, 30.0, 30.0}, {14.0, 45.0, -120.0}}) {
    const Placement at = Centred(centred, d, theta, heading, sheet);
    const InkTrace dwell{0, {{at.x_mm, at.y_mm, d, theta, heading, 4.0}}};
    const auto [x0, y0] = InkCentre(RenderTopView(sheet, {dwell}, centred, TopViewOptions{kPxPerMm}), kPxPerMm);
    const auto [x1, y1] = InkCentre(RenderTopView(sheet, {dwell}, offset, TopViewOptions{kPxPerMm}), kPxPerMm);
    // Right of travel is (sin h, -cos h); along is (cos h, sin h).
    const double h = heading * std::numbers::pi / 180;
    const double du = (x1 - x0) * std::sin(h) - (y1 - y0) * std::cos(h);
    const double dv = (x1 - x0) * std::cos(h) + (y1 - y0) * std::sin(h);
    EXPECT_NEAR(du, 0.12 + 0.01 * d + 0.004 * theta, 0.2 * kPx) << d << " " << theta;
    EXPECT_NEAR(dv, 0.0, 0.2 * kPx) << d << " " << theta;
  }
}

// Ink is drawn where the brush was, at any placement under the raster: a
// stroke moved by a fraction of a pixel moves its ink by as much, across and
// along (a raster that inks whole pixels moves it in steps of a pixel, by up
// to half a pixel wrong), on a coarse raster (4 px/mm: a pixel is 0.25 mm).
TEST(SheetRendererTest, InkMovesWithTheBrushBySubPixelSteps) {
  const BrushProfile profile = ShippedBrushProfile("fresh");
  const SheetPlan sheet = BlankSheet(100.0, 100.0);
  constexpr double kCoarse = 4.0;
  for (const double heading : {90.0, 0.0, 30.0}) {
    const Placement base{65.0, 50.0, heading};
    const auto [x0, y0] =
        InkCentre(RenderTopView(sheet, {Stroke(base, 6.0, 20.0, 30.0, 4.0)}, profile, TopViewOptions{kCoarse}), kCoarse);
    for (const double shift : {0.03, 0.07, 0.11, 0.16, 0.2}) {
      for (const auto& [sx, sy] : {std::pair{shift, 0.0}, std::pair{0.0, shift}}) {
        const Placement moved{base.x_mm + sx, base.y_mm + sy, heading};
        const auto [x1, y1] = InkCentre(
            RenderTopView(sheet, {Stroke(moved, 6.0, 20.0, 30.0, 4.0)}, profile, TopViewOptions{kCoarse}), kCoarse);
        EXPECT_NEAR(x1 - x0, sx, 0.01) << "heading " << heading << ", moved " << sx << ", " << sy;
        EXPECT_NEAR(y1 - y0, sy, 0.01) << "heading " << heading << ", moved " << sx << ", " << sy;
      }
    }
  }
}

TEST(SheetRendererTest, StrokeBodyIsContinuousAndAsWideAsTheFootprint) {
  const BrushProfile profile = ShippedBrushProfile("fresh");
  const SheetPlan sheet = BlankSheet(60.0, 100.0);
  const Placement at{30.0, 80.0, 90.0};
  const double d = 10.0, theta = 20.0;
  const RenderedPhoto view =
      RenderTopView(sheet, {Stroke(at, d, theta, 50.0, 4.0)}, profile, TopViewOptions{kPxPerMm});
  const cv::Mat ink = AsMat(view.image) < 250;
  cv::Mat labels;
  EXPECT_EQ(cv::connectedComponents(ink, labels), 2);  // background and one stroke
  // Well past the ramp and behind the dwell footprint, the sweep of the
  // widest part of the footprint is as wide as the footprint.
  const FootprintVertices v = TrueVertices(profile, d, theta);
  const double y = at.y_mm + v[0].v - 5.0;
  const int row = static_cast<int>(std::lround((sheet.height_mm - y) * kPxPerMm - 0.5));
  const double width_mm = cv::countNonZero(ink.row(row)) / kPxPerMm;
  EXPECT_NEAR(width_mm, TrueFootprintSize(profile, d, theta).width_mm, 1.5 * kPx);
}

TEST(SheetRendererTest, DenseAndSparseTracesDrawTheSameStroke) {
  // The controller samples every 0.1 mm; a program's corners alone must give
  // the same ink (the renderer thins and interpolates).
  const BrushProfile profile = ShippedBrushProfile("worn");
  const SheetPlan sheet = BlankSheet(80.0, 100.0);
  const Placement at{45.0, 75.0, 75.0};
  const RenderedPhoto sparse = RenderTopView(sheet, {Stroke(at, 12.0, 40.0, 50.0, 4.0)}, profile,
                                             TopViewOptions{kPxPerMm});
  const RenderedPhoto dense = RenderTopView(sheet, {Stroke(at, 12.0, 40.0, 50.0, 4.0, 0.1)},
                                            profile, TopViewOptions{kPxPerMm});
  cv::Mat diff;
  cv::absdiff(AsMat(sparse.image), AsMat(dense.image), diff);
  const int inked = cv::countNonZero(AsMat(sparse.image) < 250);
  EXPECT_LT(cv::countNonZero(diff), inked / 100);
}

TEST(SheetRendererTest, DwellDarkensTheFootprintWithTime) {
  const BrushProfile profile = ShippedBrushProfile("fresh");
  const SheetPlan sheet = BlankSheet(60.0, 60.0);
  const Placement at{30.0, 40.0, 90.0};
  const auto darkest = [&](double dwell_s, const BrushProfile& p) {
    const RenderedPhoto view =
        RenderTopView(sheet, {Stroke(at, 8.0, 15.0, 20.0, dwell_s)}, p, TopViewOptions{10.0});
    double lowest = 0.0;
    cv::minMaxLoc(AsMat(view.image), &lowest);
    return static_cast<int>(lowest);
  };
  const int body = Level(profile.ink.body_transmittance);
  EXPECT_EQ(darkest(0.0, profile), body);
  EXPECT_EQ(darkest(1.0, profile), DwellLevel(profile, 1.0));
  EXPECT_LT(darkest(1.0, profile), body);
  EXPECT_LT(darkest(4.0, profile), darkest(1.0, profile));
  BrushProfile no_contrast = profile;
  no_contrast.ink.dwell_contrast = 0.0;
  EXPECT_EQ(darkest(4.0, no_contrast), body);
}

TEST(SheetRendererTest, LiftingOffSplitsATrace) {
  const BrushProfile profile = ShippedBrushProfile("fresh");
  const SheetPlan sheet = BlankSheet(80.0, 40.0);
  InkTrace trace{3, {{15, 20, 3.0, 0.0, 0.0, 0.0}, {20, 20, 3.0, 0.0, 0.0, 0.0},
                     {40, 20, -1.0, 0.0, 0.0, 0.0}, {60, 20, 3.0, 0.0, 0.0, 0.0},
                     {65, 20, 3.0, 0.0, 0.0, 0.0}}};
  const RenderedPhoto view = RenderTopView(sheet, {trace}, profile, TopViewOptions{10.0});
  cv::Mat labels;
  EXPECT_EQ(cv::connectedComponents(AsMat(view.image) < 250, labels), 3);
}

TEST(SheetRendererTest, TopViewMapsTheSheetFrameYUp) {
  const SheetPlan sheet = BlankSheet(30.0, 20.0);
  const RenderedPhoto view = RenderTopView(sheet, {}, ShippedBrushProfile("fresh"), TopViewOptions{10.0});
  EXPECT_EQ(view.image.width, 300u);
  EXPECT_EQ(view.image.height, 200u);
  EXPECT_EQ(view.image.channels, 1u);
  double c = 0, r = 0;
  ApplyHomography(view.photo_from_sheet, 0.0, 20.0, &c, &r);  // top-left corner of the sheet
  EXPECT_DOUBLE_EQ(c, -0.5);
  EXPECT_DOUBLE_EQ(r, -0.5);
  ApplyHomography(view.photo_from_sheet, 30.0, 0.0, &c, &r);
  EXPECT_DOUBLE_EQ(c, 299.5);
  EXPECT_DOUBLE_EQ(r, 199.5);
}

// ------------------------------------------------------------------ markers

// The marker's corners in the sheet frame in cv::aruco's order.
std::array<std::array<double, 2>, 4> MarkerCorners(const Marker& m) {
  const double h = m.size_mm / 2;
  return {{{m.x_mm - h, m.y_mm + h}, {m.x_mm + h, m.y_mm + h}, {m.x_mm + h, m.y_mm - h},
           {m.x_mm - h, m.y_mm - h}}};
}

// Detects the markers with cv::aruco (independent of the renderer) and
// returns the worst distance of their corners from where `project` (sheet
// mm -> photo px) puts the plan's; fails if a marker is missing or unknown.
double WorstMarkerCornerError(const RenderedPhoto& photo, const SheetPlan& sheet,
                              const std::function<void(double, double, double*, double*)>& project) {
  cv::Mat gray = AsMat(photo.image);
  if (photo.image.channels == 3) cv::cvtColor(gray, gray, cv::COLOR_RGB2GRAY);
  const cv::Ptr<cv::aruco::Dictionary> dictionary =
      cv::aruco::getPredefinedDictionary(cv::aruco::DICT_4X4_50);
  cv::Ptr<cv::aruco::DetectorParameters> parameters = cv::aruco::DetectorParameters::create();
  parameters->cornerRefinementMethod = cv::aruco::CORNER_REFINE_SUBPIX;
  std::vector<std::vector<cv::Point2f>> corners;
  std::vector<int> ids;
  cv::aruco::detectMarkers(gray, dictionary, corners, ids, parameters);
  EXPECT_EQ(ids.size(), sheet.markers.size());
  double worst = 0.0;
  for (const Marker& marker : sheet.markers) {
    const auto it = std::find(ids.begin(), ids.end(), marker.id);
    if (it == ids.end()) {
      ADD_FAILURE() << "marker " << marker.id << " not detected";
      continue;
    }
    const auto& found = corners[static_cast<std::size_t>(it - ids.begin())];
    const auto expected = MarkerCorners(marker);
    for (int k = 0; k < 4; ++k) {
      double c = 0, r = 0;
      project(expected[k][0], expected[k][1], &c, &r);
      worst = std::max(worst, std::hypot(found[k].x - c, found[k].y - r));
    }
  }
  return worst;
}

// The same against the true homography.
double WorstMarkerCornerError(const RenderedPhoto& photo, const SheetPlan& sheet) {
  return WorstMarkerCornerError(photo, sheet, [&photo](double x, double y, double* c, double* r) {
    ApplyHomography(photo.photo_from_sheet, x, y, c, r);
  });
}

Plan DefaultPlan() { return MakeGridPlan(GridOptions(), LayoutOptions()); }

TEST(SheetRendererTest, MarkersInTheTopViewSitWhereThePlanSays) {
  const Plan plan = DefaultPlan();
  const RenderedPhoto view =
      RenderTopView(plan.sheets[0], {}, ShippedBrushProfile("fresh"), TopViewOptions{4.0});
  EXPECT_LE(WorstMarkerCornerError(view, plan.sheets[0]), 0.5);
}

struct CameraCase {
  double tilt_deg;
  double azimuth_deg;
  int width_px;
  int height_px;
  bool color;
  std::uint64_t seed;
};

class PhotoTest : public ::testing::TestWithParam<CameraCase> {};

// A perspective photo with blur, uneven light, texture and noise: the
// detected marker corners agree with the true homography.
TEST_P(PhotoTest, DetectedMarkersAgreeWithTheTrueHomography) {
  const CameraCase& c = GetParam();
  const Plan plan = DefaultPlan();
  PhotoOptions options;
  options.tilt_deg = c.tilt_deg;
  options.azimuth_deg = c.azimuth_deg;
  options.width_px = c.width_px;
  options.height_px = c.height_px;
  options.color = c.color;
  options.seed = c.seed;
  const RenderedPhoto photo = RenderSheetPhoto(plan.sheets[1], SynthesizePlanInk(plan, 1),
                                               ShippedBrushProfile("worn"), options);
  EXPECT_EQ(photo.image.width, static_cast<std::uint64_t>(c.width_px));
  EXPECT_EQ(photo.image.channels, c.color ? 3u : 1u);
  EXPECT_LE(WorstMarkerCornerError(photo, plan.sheets[1]), 1.5);
}

INSTANTIATE_TEST_SUITE_P(Cameras, PhotoTest,
                         ::testing::Values(CameraCase{30.0, -90.0, 3000, 2000, true, 1},
                                           CameraCase{45.0, -70.0, 3000, 2000, false, 2},
                                           CameraCase{0.0, -90.0, 2400, 1600, true, 3},
                                           CameraCase{30.0, -90.0, 6000, 4000, true, 4}));

TEST(SheetRendererTest, TheWholeSheetIsInTheFrame) {
  const Plan plan = DefaultPlan();
  PhotoOptions options;
  options.tilt_deg = 40.0;
  const std::array<double, 9> h = PhotoFromSheet(plan.sheets[0], options);
  double tightest = 1e9;
  for (const auto& [x, y] : {std::pair{0.0, 0.0}, {420.0, 0.0}, {0.0, 297.0}, {420.0, 297.0}}) {
    double c = 0, r = 0;
    ApplyHomography(h, x, y, &c, &r);
    const double mx = options.margin_fraction * options.width_px;
    const double my = options.margin_fraction * options.height_px;
    EXPECT_GE(c, mx - 0.5 - 1e-6);
    EXPECT_LE(c, options.width_px - 0.5 - mx + 1e-6);
    EXPECT_GE(r, my - 0.5 - 1e-6);
    EXPECT_LE(r, options.height_px - 0.5 - my + 1e-6);
    tightest = std::min({tightest, c - mx + 0.5, options.width_px - 0.5 - mx - c, r - my + 0.5,
                         options.height_px - 0.5 - my - r});
  }
  EXPECT_LT(tightest, 1.0);  // as close as fits
  // The far edge (y = height) is at the top of the photo.
  double c0, r0, c1, r1;
  ApplyHomography(h, 210.0, 0.0, &c0, &r0);
  ApplyHomography(h, 210.0, 297.0, &c1, &r1);
  EXPECT_GT(r0, r1);
}

TEST(SheetRendererTest, PhotosAreDeterministicPerSeed) {
  const Plan plan = DefaultPlan();
  const std::vector<InkTrace> traces = SynthesizePlanInk(plan, 0);
  PhotoOptions options;
  options.width_px = 900;
  options.height_px = 600;
  const BrushProfile profile = ShippedBrushProfile("fresh");
  const RenderedPhoto a = RenderSheetPhoto(plan.sheets[0], traces, profile, options);
  const RenderedPhoto b = RenderSheetPhoto(plan.sheets[0], traces, profile, options);
  EXPECT_EQ(a.image.pixels, b.image.pixels);
  EXPECT_EQ(a.photo_from_sheet, PhotoFromSheet(plan.sheets[0], options));
  options.seed = 2;
  const RenderedPhoto c = RenderSheetPhoto(plan.sheets[0], traces, profile, options);
  EXPECT_NE(a.image.pixels, c.image.pixels);
  EXPECT_EQ(a.photo_from_sheet, c.photo_from_sheet);
}

// ------------------------------------------------------------- files, errors

TEST(SheetRendererTest, BadInputIsAnError) {
  const BrushProfile profile = ShippedBrushProfile("fresh");
  PhotoOptions options;
  options.tilt_deg = 80.0;
  try {
    PhotoFromSheet(BlankSheet(), options);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("tilt_deg"));
  }
  EXPECT_THROW(RenderTopView(BlankSheet(), {}, profile, TopViewOptions{0.0}), Error);
  EXPECT_THROW(RenderTopView(BlankSheet(0.0, 10.0), {}, profile), Error);
  SheetPlan sheet = BlankSheet();
  sheet.dictionary = "DICT_3X3_1";
  sheet.markers.push_back({0, 20, 20, 10});
  EXPECT_THROW(RenderTopView(sheet, {}, profile, TopViewOptions{2.0}), Error);
  sheet.dictionary = "DICT_4X4_50";
  sheet.markers[0].id = 50;
  EXPECT_THROW(RenderTopView(sheet, {}, profile, TopViewOptions{2.0}), Error);
  const InkTrace bad{7, {{10, 10, 2.0, 95.0, 0.0, 0.0}}};
  try {
    RenderTopView(BlankSheet(), {bad}, profile, TopViewOptions{2.0});
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("stroke 7"));
  }
  const InkTrace nan{8, {{NAN, 10, 2.0, 5.0, 0.0, 0.0}}};
  EXPECT_THROW(RenderTopView(BlankSheet(), {nan}, profile, TopViewOptions{2.0}), Error);
  BrushProfile broken = profile;
  broken.geometry.max_width_mm = -1.0;
  EXPECT_THROW(RenderTopView(BlankSheet(), {}, broken, TopViewOptions{2.0}), Error);
  EXPECT_THROW(StringToPhotoFormat("tiff"), Error);
}

// ------------------------------------------------- lens and cockled paper

// PhotoGeometry's lens is OpenCV's model: cv::projectPoints of points on the
// camera's z = 1 plane lands where Distort puts their ideal pixels, and
// Undistort inverts it.
TEST(PhotoGeometryTest, TheLensIsOpenCvsDistortionModel) {
  PhotoOptions options;
  options.focal_length_mm = 20.0;
  options.k1 = -0.05;
  options.k2 = 0.01;
  options.k3 = -0.002;
  options.p1 = 3e-4;
  options.p2 = -2e-4;
  const PhotoGeometry geometry(BlankSheet(420, 297), options);
  const auto& k = geometry.camera_matrix();
  EXPECT_DOUBLE_EQ(k[0], 20.0 * 6000 / 23.5);
  EXPECT_DOUBLE_EQ(k[2], 2999.5);
  EXPECT_DOUBLE_EQ(k[5], 1999.5);
  std::vector<cv::Point3d> rays;
  for (double x = -0.6; x <= 0.6; x += 0.1) {
    for (double y = -0.4; y <= 0.4; y += 0.1) rays.emplace_back(x, y, 1.0);
  }
  const cv::Matx33d camera(k.data());
  const std::vector<double> distortion(geometry.distortion().begin(), geometry.distortion().end());
  std::vector<cv::Point2d> projected;
  cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), camera, distortion, projected);
  double worst = 0.0, worst_inverse = 0.0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    double col = 0, row = 0;
    geometry.Distort(k[2] + k[0] * rays[i].x, k[5] + k[4] * rays[i].y, &col, &row);
    worst = std::max(worst, std::hypot(col - projected[i].x, row - projected[i].y));
    double ideal_col = 0, ideal_row = 0;
    ASSERT_TRUE(geometry.Undistort(col, row, &ideal_col, &ideal_row));
    worst_inverse = std::max(worst_inverse, std::hypot(ideal_col - (k[2] + k[0] * rays[i].x),
                                                       ideal_row - (k[5] + k[4] * rays[i].y)));
  }
  EXPECT_LT(worst, 1e-6) << "px";
  EXPECT_LT(worst_inverse, 1e-6) << "px";
  EXPECT_FALSE(geometry.IsPinholeOnFlatPaper());
  // Sheet point -> photo -> sheet point.
  for (double x = 10; x <= 410; x += 50) {
    for (double y = 10; y <= 290; y += 40) {
      double col = 0, row = 0, bx = 0, by = 0;
      geometry.PhotoPoint(x, y, &col, &row);
      ASSERT_TRUE(geometry.SheetPoint(col, row, &bx, &by));
      EXPECT_NEAR(bx, x, 1e-7);
      EXPECT_NEAR(by, y, 1e-7);
    }
  }
}

// Marker corners found by cv::aruco in the photo (independent of the
// renderer) against where `geometry` sees the plan's corners: worst and
// best distance, px.
std::pair<double, double> MarkerCornerErrors(const RenderedPhoto& photo, const SheetPlan& sheet,
                                             const PhotoGeometry& geometry) {
  const double worst = WorstMarkerCornerError(photo, sheet, [&geometry](double x, double y, double* c, double* r) {
    geometry.PhotoPoint(x, y, c, r);
  });
  // How far the pinhole on flat paper is from the truth at the same corners.
  double pinhole_worst = 0.0;
  for (const Marker& marker : sheet.markers) {
    for (const auto& [x, y] : MarkerCorners(marker)) {
      double c = 0, r = 0, hc = 0, hr = 0;
      geometry.PhotoPoint(x, y, &c, &r);
      ApplyHomography(photo.photo_from_sheet, x, y, &hc, &hr);
      pinhole_worst = std::max(pinhole_worst, std::hypot(hc - c, hr - r));
    }
  }
  return {worst, pinhole_worst};
}

TEST(PhotoGeometryTest, MarkersThroughADistortingLensSitWhereTheLensPutsThem) {
  const Plan plan = DefaultPlan();
  PhotoOptions options;
  options.width_px = 3000;
  options.height_px = 2000;
  options.focal_length_mm = 20.0;
  options.k1 = -0.03;  // 1.5 % barrel at the corners
  options.p1 = 2e-4;
  options.p2 = -1e-4;
  const RenderedPhoto photo = RenderSheetPhoto(plan.sheets[0], {}, ShippedBrushProfile("fresh"), options);
  const PhotoGeometry geometry(plan.sheets[0], options);
  EXPECT_EQ(photo.distortion, (std::array<double, 5>{-0.03, 0.0, 2e-4, -1e-4, 0.0}));
  const auto [worst, pinhole_worst] = MarkerCornerErrors(photo, plan.sheets[0], geometry);
  EXPECT_LT(worst, 1.0) << "px";
  EXPECT_GT(pinhole_worst, 10.0) << "px: the lens must bend the mapping";
}

TEST(PhotoGeometryTest, CockledPaperIsSeenRaised) {
  const Plan plan = DefaultPlan();
  PhotoOptions options;
  options.width_px = 3000;
  options.height_px = 2000;
  options.cockle_amplitude_mm = 3.0;
  options.cockle_wavelength_mm = 120.0;
  const PhotoGeometry geometry(plan.sheets[0], options);
  double highest = 0.0;
  for (double x = 0; x <= 420; x += 5) {
    for (double y = 0; y <= 297; y += 5) {
      highest = std::max(highest, std::abs(geometry.PaperHeight(x, y)));
    }
  }
  EXPECT_LE(highest, 3.0 + 1e-12);
  EXPECT_GT(highest, 1.5);
  const RenderedPhoto photo = RenderSheetPhoto(plan.sheets[0], {}, ShippedBrushProfile("fresh"), options);
  const auto [worst, flat_worst] = MarkerCornerErrors(photo, plan.sheets[0], geometry);
  EXPECT_LT(worst, 1.0) << "px";
  EXPECT_GT(flat_worst, 2.0) << "px: the raised paper must be seen displaced";
}

// With a distortion far below a pixel, the lens path (remap) must render what
// the pinhole path (warpPerspective) does.
TEST(PhotoGeometryTest, ANegligibleLensRendersAsThePinhole) {
  const Plan plan = DefaultPlan();
  PhotoOptions options;
  options.width_px = 1500;
  options.height_px = 1000;
  options.noise_sigma = 0.0;
  const BrushProfile profile = ShippedBrushProfile("fresh");
  const std::vector<InkTrace> ink = SynthesizePlanInk(plan, 0);
  const RenderedPhoto pinhole = RenderSheetPhoto(plan.sheets[0], ink, profile, options);
  options.k1 = 1e-9;
  const RenderedPhoto lens = RenderSheetPhoto(plan.sheets[0], ink, profile, options);
  cv::Mat difference;
  cv::absdiff(AsMat(pinhole.image), AsMat(lens.image), difference);
  // Both sample the raster to 1/32 px (OpenCV's fixed point), rounded at
  // slightly different places: a level or a few at the sharpest edges; a
  // shift of a tenth of a pixel would be tens of levels there.
  double largest = 0.0;
  cv::minMaxLoc(difference.reshape(1), nullptr, &largest);
  EXPECT_LE(largest, 8.0);
  EXPECT_LT(cv::mean(difference)[0], 0.05);
  EXPECT_LT(cv::countNonZero(difference.reshape(1) > 2), difference.total() / 1000);
}

// A chessboard as a planar target: its corners found by OpenCV in the photo
// lie where the geometry sees them (the target's frame is a sheet's).
TEST(PhotoGeometryTest, APlanarTargetIsPhotographedWhereTheGeometrySays) {
  const double px_per_mm = 8.0;
  const int squares_x = 9, squares_y = 6;
  const double square_mm = 30.0, margin_mm = 20.0;
  Image8 target;
  target.width = static_cast<std::uint64_t>((squares_x * square_mm + 2 * margin_mm) * px_per_mm);
  target.height = static_cast<std::uint64_t>((squares_y * square_mm + 2 * margin_mm) * px_per_mm);
  target.pixels.assign(target.width * target.height, 255);
  for (std::uint64_t r = 0; r < target.height; ++r) {
    for (std::uint64_t c = 0; c < target.width; ++c) {
      const double x = (c + 0.5) / px_per_mm - margin_mm;
      const double y = target.height / px_per_mm - (r + 0.5) / px_per_mm - margin_mm;
      if (x < 0 || y < 0 || x >= squares_x * square_mm || y >= squares_y * square_mm) continue;
      const int i = static_cast<int>(x / square_mm), j = static_cast<int>(y / square_mm);
      if ((i + j) % 2 == 0) target.pixels[r * target.width + c] = 0;
    }
  }
  PhotoOptions options;
  options.width_px = 2400;
  options.height_px = 1600;
  options.tilt_deg = 25.0;
  options.focal_length_mm = 20.0;
  options.k1 = -0.04;
  options.k2 = 0.01;
  options.format = PhotoFormat::kPng;
  options.color = false;
  const RenderedPhoto photo = RenderPlanarTargetPhoto(target, px_per_mm, options);
  SheetPlan board;
  board.width_mm = target.width / px_per_mm;
  board.height_mm = target.height / px_per_mm;
  const PhotoGeometry geometry(board, options);
  const cv::Mat gray = AsMat(photo.image);
  std::vector<cv::Point2f> found;
  ASSERT_TRUE(cv::findChessboardCorners(gray, cv::Size(squares_x - 1, squares_y - 1), found));
  cv::cornerSubPix(gray, found, cv::Size(7, 7), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-3));
  // Each found corner is near exactly one true inner corner.
  double worst = 0.0;
  for (const cv::Point2f& p : found) {
    double nearest = 1e9;
    for (int i = 1; i < squares_x; ++i) {
      for (int j = 1; j < squares_y; ++j) {
        double c = 0, r = 0;
        geometry.PhotoPoint(margin_mm + i * square_mm, margin_mm + j * square_mm, &c, &r);
        nearest = std::min(nearest, std::hypot(p.x - c, p.y - r));
      }
    }
    worst = std::max(worst, nearest);
  }
  EXPECT_EQ(found.size(), static_cast<std::size_t>((squares_x - 1) * (squares_y - 1)));
  EXPECT_LT(worst, 0.3) << "px";
}

TEST(PhotoGeometryTest, AFoldingLensAndBadCocklesAreErrors) {
  PhotoOptions options;
  options.focal_length_mm = 20.0;
  options.k1 = -1.0;
  try {
    PhotoGeometry(BlankSheet(), options);
    FAIL();
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr("folds the image"));
  }
  options.k1 = 0.0;
  options.cockle_amplitude_mm = -1.0;
  EXPECT_THROW(PhotoGeometry(BlankSheet(), options), Error);
  options.cockle_amplitude_mm = 1.0;
  options.cockle_wavelength_mm = 1.0;
  EXPECT_THROW(PhotoGeometry(BlankSheet(), options), Error);
  Image8 rgb;
  rgb.width = rgb.height = 10;
  rgb.channels = 3;
  rgb.pixels.assign(300, 0);
  EXPECT_THROW(RenderPlanarTargetPhoto(rgb, 10.0), Error);
}

TEST(SyntheticInkTest, OneBodyAndOneReferenceLinePerStrokeOfTheSheet) {
  const Plan plan = DefaultPlan();
  const std::vector<InkTrace> traces = SynthesizePlanInk(plan, 0);
  int on_sheet = 0;
  for (const PlannedStroke& s : plan.strokes) on_sheet += s.sheet == 0;
  ASSERT_EQ(traces.size(), 2u * on_sheet);
  const PlannedStroke& first = plan.strokes[0];
  const InkTrace& body = traces[0];
  EXPECT_EQ(body.stroke, first.stroke);
  EXPECT_NEAR(body.samples.back().x_mm, first.x_mm, 1e-9);
  EXPECT_NEAR(body.samples.back().y_mm, first.y_mm, 1e-9);
  EXPECT_EQ(body.samples.back().pressure_mm, first.pressure_mm);
  EXPECT_EQ(body.samples.back().dwell_s, LayoutOptions().dwell_s);
  EXPECT_EQ(body.samples.front().pressure_mm, 0.0);
  EXPECT_NEAR(std::hypot(body.samples.back().x_mm - body.samples.front().x_mm,
                         body.samples.back().y_mm - body.samples.front().y_mm),
              first.length_mm, 1e-9);
  const InkTrace& reference = traces[1];
  // Beside the dwell point, to the right of travel (+x for a stroke in +y).
  EXPECT_NEAR(reference.samples.front().x_mm - first.x_mm, LayoutOptions().reference_offset_mm, 1e-9);
  EXPECT_NEAR(reference.samples.front().y_mm, first.y_mm, 1e-9);
  EXPECT_THROW(SynthesizePlanInk(plan, 99), Error);
}

}  // namespace
}  // namespace brushlab
