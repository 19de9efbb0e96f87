#include "calibration/extraction_benchmark.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "acquisition/grid_plan.h"
#include "acquisition/virtual/synthetic_ink.h"
#include "acquisition/virtual/virtual_brush.h"
#include "calibration/across_origin.h"
#include "calibration/benchmark_overlay.h"
#include "datasets/error.h"
#include "datasets/statistics.h"
#include "imaging/photo_io.h"
#include "modeling/footprint_model.h"
#include "modeling/offset_order.h"
#include "modeling/sideways_offset.h"

namespace brushlab {
namespace {

constexpr double kRad = std::numbers::pi / 180.0;

double Seconds(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

}  // namespace

std::string BenchmarkStrokeLine(const PlannedStroke& s, const FootprintExtraction& e,
                                const FootprintTruthError& error, const BrushProfile& profile,
                                double placement_along_mm) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << "    stroke " << s.stroke << " d " << s.pressure_mm
      << " theta " << s.inclination_deg << " flags " << FootprintFlagsToString(e.flags);
  if (!e.found) {
    out << " | why: " << e.why;
    return out.str();
  }
  // The errors in two significant digits (not fixed-point).
  out << " errors" << std::defaultfloat << std::setprecision(2);
  for (int k = 0; k < 8; ++k) out << " " << error.error_mm[k];
  double mu = 0, mv = 0;
  for (int k = 0; k < 8; ++k) {
    mu += error.delta_mm[k].u / 8;
    mv += error.delta_mm[k].v / 8;
  }
  double shape = 0;
  for (int k = 0; k < 8; ++k) {
    shape = std::max(shape, std::hypot(error.delta_mm[k].u - mu, error.delta_mm[k].v - mv));
  }
  std::vector<cv::Point2f> true_outline;
  for (const Point2& q : FootprintOutline(profile, s.pressure_mm, s.inclination_deg, 256)) {
    true_outline.emplace_back(static_cast<float>(q.u), static_cast<float>(q.v));
  }
  const FootprintVertices truth = TrueVertices(profile, s.pressure_mm, s.inclination_deg);
  const double v_mid = 0.5 * (truth[0].v + truth[4].v);
  std::vector<double> front, back;
  for (const Point2& q : e.outline) {
    const double inside = cv::pointPolygonTest(
        true_outline, cv::Point2f(static_cast<float>(q.u), static_cast<float>(q.v)), true);
    (q.v > v_mid ? front : back).push_back(-inside);
  }
  out << " | tip dv " << error.delta_mm[0].v << " se " << e.tip_se_mm << " misfit " << e.tip_misfit << " ink beyond "
      << e.tip_ink_beyond_mm << " se " << e.tip_ink_se_mm << " | outline front " << Quantile(front, 0.5)
      << " back " << Quantile(back, 0.5) << " | dwell " << e.offset_along_mm - placement_along_mm
      << " " << e.offset_across_mm << " | shift " << mu << " " << mv << " shape max " << shape
      << " | centre across " << 0.5 * (error.delta_mm[2].u + error.delta_mm[6].u) << " body "
      << e.body_centre_offset_mm;
  if (!e.why.empty()) out << " | why: " << e.why;
  return out.str();
}

namespace {

// The fitted mapping (sheet -> undistorted px by the homography, then the
// lens) against the photo's true geometry, every 10 mm over the sheet.
void MeasureMapping(const SheetPlan& sheet, const PhotoOptions& photo, const SheetHomography& h,
                    double* rms_px, double* max_px) {
  const PhotoGeometry truth(sheet, photo);
  const std::array<double, 9>& m = h.image_from_sheet;
  double sum = 0.0, largest = 0.0;
  int n = 0;
  for (double y = 0.0; y <= sheet.height_mm; y += 10.0) {
    for (double x = 0.0; x <= sheet.width_mm; x += 10.0) {
      const double w = m[6] * x + m[7] * y + m[8];
      double col = (m[0] * x + m[1] * y + m[2]) / w;
      double row = (m[3] * x + m[4] * y + m[5]) / w;
      if (h.camera.HasDistortion()) h.camera.Distort(col, row, &col, &row);
      double true_col = 0.0, true_row = 0.0;
      truth.PhotoPoint(x, y, &true_col, &true_row);
      const double d = std::hypot(col - true_col, row - true_row);
      sum += d * d;
      largest = std::max(largest, d);
      ++n;
    }
  }
  *rms_px = n > 0 ? std::sqrt(sum / n) : 0.0;
  *max_px = largest;
}

// The fitted registration against the true sheet_from_robot, into the
// summary's largest errors.
void CompareRegistration(const SheetRegistration& fitted, const Rigid2& truth, const SheetPlan& sheet,
                         ScenarioSummary* summary) {
  if (!fitted.IsUsable()) {
    summary->registration_notes += (summary->registration_notes.empty() ? "" : "; ") + fitted.BriefReport();
    return;
  }
  ++summary->sheets_registered;
  if (!fitted.OriginFromPath()) ++summary->sheets_placed;
  summary->robot_scatter_mm = std::max(summary->robot_scatter_mm, fitted.robot_scatter_mm);
  const auto error_at = [&](double x, double y) {
    double fx = 0, fy = 0, tx = 0, ty = 0;
    fitted.Apply(x, y, &fx, &fy);
    truth.Apply(x, y, &tx, &ty);
    return std::hypot(fx - tx, fy - ty);
  };
  summary->transform_centre_error_mm =
      std::max(summary->transform_centre_error_mm, error_at(0.5 * sheet.width_mm, 0.5 * sheet.height_mm));
  for (const double x : {0.0, sheet.width_mm}) {
    for (const double y : {0.0, sheet.height_mm}) {
      summary->transform_corner_error_mm = std::max(summary->transform_corner_error_mm, error_at(x, y));
    }
  }
  summary->transform_angle_error_deg =
      std::max(summary->transform_angle_error_deg, std::abs(fitted.angle_deg - truth.angle_deg));
  summary->transform_sigma_mm =
      std::max({summary->transform_sigma_mm, fitted.sigma_tx_mm, fitted.sigma_ty_mm});
  summary->transform_sigma_deg = std::max(summary->transform_sigma_deg, fitted.sigma_angle_deg);
  summary->mark_offset_mm += fitted.mark_offset_mm;
}

// The registration marks against the truth: each mark's measured centre
// line against where the brush truly put it (the true transform of the
// planned path moved by the robot's repeatability, plus the brush's true
// offset to the right of travel), and the fit repeated with the
// repeatability taken out of the measurements, so that the transform's
// error splits into what the robot's own scatter makes and what the
// measurement and the estimator make.
void DiagnoseMarks(const SheetRegistration& fitted, const Rigid2& truth, const Plan& plan, int sheet,
                   const std::map<int, Point2>& repeat, const BrushProfile& profile,
                   const RegistrationOptions& options, ScenarioSummary* summary) {
  if (!fitted.IsUsable()) return;
  std::vector<MarkMeasurement> corrected = fitted.marks;
  // The marks' true centre lines at the same profiles (the repeatability
  // in, the measurement's error out).
  std::vector<MarkMeasurement> exact = fitted.marks;
  const double c = std::cos(truth.angle_deg * kRad), sn = std::sin(truth.angle_deg * kRad);
  for (MarkMeasurement& m : corrected) {
    if (m.along_mm.empty()) continue;
    const PlannedStroke& s = plan.strokes[static_cast<std::size_t>(m.stroke)];
    const double ex = std::cos(s.direction_deg * kRad), ey = std::sin(s.direction_deg * kRad);
    const Point2 shift = repeat.count(m.stroke) ? repeat.at(m.stroke) : Point2{0.0, 0.0};
    // The shift and the right-hand normal in the sheet frame.
    const double sx = c * shift.u - sn * shift.v, sy = sn * shift.u + c * shift.v;
    const double nx = sn * ex + c * ey, ny = -(c * ex - sn * ey);
    const double offset = SidewaysOffsetMm(profile, s.pressure_mm, s.inclination_deg);
    std::vector<double> error;
    MarkMeasurement& ideal = exact[static_cast<std::size_t>(&m - corrected.data())];
    for (std::size_t k = 0; k < m.along_mm.size(); ++k) {
      const double x0 = s.x_mm - (s.length_mm - m.along_mm[k]) * ex;
      const double y0 = s.y_mm - (s.length_mm - m.along_mm[k]) * ey;
      double tx = 0, ty = 0;
      truth.Apply(x0, y0, &tx, &ty);
      error.push_back((m.centre_x_mm[k] - tx - sx) * nx + (m.centre_y_mm[k] - ty - sy) * ny - offset);
      m.centre_x_mm[k] -= sx;
      m.centre_y_mm[k] -= sy;
      ideal.centre_x_mm[k] = tx + sx + offset * nx;
      ideal.centre_y_mm[k] = ty + sy + offset * ny;
    }
    const double e = UpperMedianInPlace(error);
    const double across = sx * nx + sy * ny;
    summary->mark_error_sum_squares += e * e;
    summary->mark_repeat_sum_squares += across * across;
    summary->mark_error_by_direction[static_cast<std::size_t>(
        std::lround(std::fmod(std::fmod(s.direction_deg, 360.0) + 360.0, 360.0) / 90.0) % 4)] += e;
    ++summary->mark_count_by_direction[static_cast<std::size_t>(
        std::lround(std::fmod(std::fmod(s.direction_deg, 360.0) + 360.0, 360.0) / 90.0) % 4)];
    ++summary->marks_compared;
  }
  std::vector<PlannedStroke> on_sheet;
  for (const PlannedStroke& s : plan.strokes) {
    if (s.sheet == sheet) on_sheet.push_back(s);
  }
  const SheetPlan& sp = plan.sheets[sheet];
  const auto centre_error = [&](const SheetRegistration& r) {
    double fx = 0, fy = 0, tx = 0, ty = 0;
    r.Apply(0.5 * sp.width_mm, 0.5 * sp.height_mm, &fx, &fy);
    truth.Apply(0.5 * sp.width_mm, 0.5 * sp.height_mm, &tx, &ty);
    return std::hypot(fx - tx, fy - ty);
  };
  const SheetRegistration steady = FitSheetRegistration(sp, on_sheet, corrected, options);
  if (steady.IsUsable()) {
    summary->steady_centre_error_mm = std::max(summary->steady_centre_error_mm, centre_error(steady));
    summary->steady_angle_error_deg =
        std::max(summary->steady_angle_error_deg, std::abs(steady.angle_deg - truth.angle_deg));
  }
  const SheetRegistration ideal = FitSheetRegistration(sp, on_sheet, exact, options);
  if (ideal.IsUsable()) {
    summary->exact_centre_error_mm = std::max(summary->exact_centre_error_mm, centre_error(ideal));
    summary->exact_angle_error_deg =
        std::max(summary->exact_angle_error_deg, std::abs(ideal.angle_deg - truth.angle_deg));
  }
}

// A bicubic fitted to footprints (pressure, inclination, vertices), its
// sideways offset at the orders the footprints' centres support
// (modeling/offset_order.h); `choice` (may be null) says which.
std::optional<FootprintModel> FitCubic(const std::vector<std::pair<PlannedStroke, FootprintVertices>>& footprints,
                                       OffsetOrderChoice* choice = nullptr) {
  FootprintData data;
  data.coordinates_mm.resize(static_cast<Eigen::Index>(footprints.size()), 16);
  for (std::size_t i = 0; i < footprints.size(); ++i) {
    data.pressure_mm.push_back(footprints[i].first.pressure_mm);
    data.inclination_deg.push_back(footprints[i].first.inclination_deg);
    for (int k = 0; k < 8; ++k) {
      data.coordinates_mm(static_cast<Eigen::Index>(i), 2 * k) = footprints[i].second[k].u;
      data.coordinates_mm(static_cast<Eigen::Index>(i), 2 * k + 1) = footprints[i].second[k].v;
    }
  }
  try {
    return FitFootprintModelWithOffsetOrder(data, FitOptions(), OffsetOrderOptions(), nullptr, choice);
  } catch (const Error&) {
    return std::nullopt;  // too few footprints (a run of one sheet): no figure
  }
}

// The brush's offset as the model states its own: the u of the centre of
// vertices 3 and 7 of the brush's true footprint at (d, θ) (for a footprint
// symmetric about its centre line SidewaysOffsetMm; for a worn brush's, where
// its width line truly stands).
double TrueWidthLineCentreMm(const BrushProfile& profile, double pressure_mm, double inclination_deg) {
  const FootprintVertices t = TrueVertices(profile, pressure_mm, inclination_deg);
  return 0.5 * (t[2].u + t[6].u);
}

// |model's offset - the brush's| at every (d, θ) of the grid, mm.
std::vector<double> OffsetErrors(const FootprintModel& model, const Grid& grid, const BrushProfile& profile) {
  std::vector<double> errors;
  for (double d : grid.pressures_mm) {
    for (double t : grid.inclinations_deg) {
      errors.push_back(std::abs(ModelSidewaysOffsetMm(model, d, t) - TrueWidthLineCentreMm(profile, d, t)));
    }
  }
  return errors;
}

// The fitted model's sideways offset against the brush's over the grid,
// and where its error comes from: the same cubic fitted to the brush's
// true footprints at the same (d, θ) (what the polynomial cannot follow of
// the brush's shape), and each measured footprint's own offset against the
// truth (the extraction's placement across and the robot's scatter, which
// the fit averages and, at the grid's corners, extrapolates).
void CompareModelOffset(const std::vector<std::pair<PlannedStroke, FootprintVertices>>& footprints,
                        const Grid& grid, const BrushProfile& profile, ScenarioSummary* summary) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  summary->model_offset_error_mm = kNaN;
  OffsetOrderChoice choice;
  std::optional<FootprintModel> model = FitCubic(footprints, &choice);
  if (!model) return;
  summary->model_offset_order = choice.BriefReport();
  const std::vector<double> errors = OffsetErrors(*model, grid, profile);
  summary->model_offset_error_mm = *std::max_element(errors.begin(), errors.end());
  summary->model_offset_median_mm = Median(errors);
  summary->model_offset_p95_mm = Percentile(errors, 95.0);
  double sum_squares = 0.0;
  for (double e : errors) sum_squares += e * e;
  summary->model_offset_rms_mm = std::sqrt(sum_squares / static_cast<double>(errors.size()));
  summary->true_offset_min_mm = std::numeric_limits<double>::infinity();
  summary->true_offset_max_mm = -std::numeric_limits<double>::infinity();
  for (double d : grid.pressures_mm) {
    for (double t : grid.inclinations_deg) {
      const double truth = TrueWidthLineCentreMm(profile, d, t);
      summary->true_offset_min_mm = std::min(summary->true_offset_min_mm, truth);
      summary->true_offset_max_mm = std::max(summary->true_offset_max_mm, truth);
    }
  }
  std::vector<std::pair<PlannedStroke, FootprintVertices>> truth;
  std::vector<double> measured;
  for (const auto& [stroke, vertices] : footprints) {
    const FootprintVertices t = TrueVertices(profile, stroke.pressure_mm, stroke.inclination_deg);
    truth.emplace_back(stroke, t);
    measured.push_back(std::abs(0.5 * (vertices[2].u + vertices[6].u) - 0.5 * (t[2].u + t[6].u)));
  }
  if (const std::optional<FootprintModel> ideal = FitCubic(truth)) {
    const std::vector<double> e = OffsetErrors(*ideal, grid, profile);
    summary->truth_fit_offset_error_mm = *std::max_element(e.begin(), e.end());
  }
  summary->footprint_offset_median_mm = Median(measured);
  summary->footprint_offset_p95_mm = Percentile(measured, 95.0);
  summary->footprint_offset_max_mm = *std::max_element(measured.begin(), measured.end());
  summary->model_offset = ModelSidewaysOffset(*model, grid.pressures_mm, grid.inclinations_deg).BriefReport();
  summary->model = std::move(model);
}

}  // namespace

std::vector<BenchmarkScenario> NamedBenchmarkScenarios() {
  std::vector<BenchmarkScenario> all;
  {
    BenchmarkScenario s;
    s.name = "default";
    s.what = "side-view camera (30 deg), blur, uneven light, noise, JPEG";
    all.push_back(s);
  }
  {
    BenchmarkScenario s;
    s.name = "hard";
    s.what = "stronger perspective (50 deg), lighting gradient, footprint only slightly darker";
    s.photo.tilt_deg = 50.0;
    s.photo.light_gradient = 0.4;
    s.photo.vignette = 0.35;
    s.dwell_contrast = 0.12;
    all.push_back(s);
  }
  {
    BenchmarkScenario s;
    s.name = "placement";
    s.what = "default photos, robot placement error along the stroke (sigma 0.3 mm)";
    s.placement_sigma_mm = 0.3;
    all.push_back(s);
  }
  {
    BenchmarkScenario s;
    s.name = "worn";
    s.what = "default photos, the worn brush (asymmetric, bent tip)";
    s.brush = "worn";
    all.push_back(s);
  }
  {
    BenchmarkScenario s;
    s.name = "camera";
    s.what = "another camera and light: 12 MP, camera from the other side (20 deg), more blur "
             "and noise, greyer paper, lower JPEG quality";
    s.photo.width_px = 4240;
    s.photo.height_px = 2832;
    s.photo.tilt_deg = 20.0;
    s.photo.azimuth_deg = 90.0;
    s.photo.roll_deg = -2.0;
    s.photo.blur_sigma_px = 1.6;
    s.photo.noise_sigma = 4.0;
    s.photo.paper_level = 200.0;
    s.photo.black_level = 30.0;
    s.photo.light_gradient = 0.25;
    s.photo.light_gradient_deg = 200.0;
    s.photo.jpeg_quality = 80;
    all.push_back(s);
  }
  {
    BenchmarkScenario s;
    s.name = "lens";
    s.what = "default photos through a wide-angle lens (20 mm on APS-C), barrel distortion 1.5 % "
             "at the photo's corners";
    s.photo.focal_length_mm = 20.0;
    s.photo.k1 = -0.0301;
    all.push_back(s);
  }
  {
    BenchmarkScenario s;
    s.name = "cockled";
    s.what = "default photos of cockled paper (height waves of 0.5 mm, 100 mm long)";
    s.photo.cockle_amplitude_mm = 0.5;
    s.photo.cockle_wavelength_mm = 100.0;
    all.push_back(s);
  }
  {
    BenchmarkScenario s;
    s.name = "clean";
    s.what = "diagnostic: camera straight above, light blur, no noise, even light, PNG";
    s.photo.tilt_deg = 0.0;
    s.photo.blur_sigma_px = 1.0;
    s.photo.noise_sigma = 0.0;
    s.photo.paper_texture = 0.0;
    s.photo.vignette = 0.0;
    s.photo.light_gradient = 0.0;
    s.photo.format = PhotoFormat::kPng;
    all.push_back(s);
  }
  {
    // Issue 13's case: what registration must measure. Every sheet 1.2 mm
    // right, 0.8 mm towards the operator and turned 0.4 deg; the brush
    // printing 0.15 mm (d 1, theta 5) to 0.45 mm (d 15, theta 50) right of
    // its axis; the robot repeating to 0.02 mm.
    BenchmarkScenario s;
    s.name = "registration";
    s.what = "default photos, the sheet 1.2/-0.8 mm off and turned 0.4 deg, the brush printing "
             "0.15-0.45 mm right of its axis, repeatability 0.02 mm";
    s.sheet_placement = {1.2, -0.8, 0.4};
    s.offset_u_mm = 0.122;
    s.offset_u_per_pressure = 0.01;
    s.offset_u_per_inclination = 0.0036;
    s.repeatability_sigma_mm = 0.02;
    all.push_back(s);
  }
  {
    // Issue 13's figures: every sheet 2.4 mm right, 1.8 mm towards the
    // operator (3 mm off) and turned 1 deg; the brush printing 0.23 mm (d 1,
    // theta 5) to 0.5 mm (d 15, theta 50) right of its axis; the robot
    // repeating to 0.02 mm.
    BenchmarkScenario s;
    s.name = "misplaced";
    s.what = "default photos, the sheet 3 mm off (2.4/-1.8 mm) and turned 1 deg, the brush printing "
             "0.23-0.5 mm right of its axis, repeatability 0.02 mm";
    s.sheet_placement = {2.4, -1.8, 1.0};
    s.offset_u_mm = 0.2;
    s.offset_u_per_pressure = 0.01;
    s.offset_u_per_inclination = 0.003;
    s.repeatability_sigma_mm = 0.02;
    all.push_back(s);
  }
  return all;
}

BenchmarkScenario FindNamedBenchmarkScenario(const std::string& name) {
  std::string names;
  for (const BenchmarkScenario& s : NamedBenchmarkScenarios()) {
    if (s.name == name) return s;
    names += (names.empty() ? "" : ", ") + s.name;
  }
  throw Error("calibrate benchmark: no scenario '" + name + "' (there are " + names + ")");
}

std::string SheetMeasurement::BriefReport() const {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << "sheet " << sheet << ": "
      << homography.BriefReport(corners_planned / 4) << "; mapping vs truth RMS " << mapping_rms_px
      << " px, max " << mapping_max_px << " px; " << registration.BriefReport() << "; "
      << ExtractionBriefReport(extracted) << "; decode " << decode_s << " s, markers+homography "
      << markers_s << " s, extraction " << extraction_s << " s";
  return out.str();
}

SheetMeasurement MeasureSheetPhoto(const Plan& plan, int sheet, const std::vector<InkTrace>& traces,
                                   const BrushProfile& profile, const PhotoOptions& photo,
                                   const ExtractionOptions& extraction,
                                   const HomographyOptions& homography,
                                   const RegistrationOptions& registration) {
  if (sheet < 0 || sheet >= static_cast<int>(plan.sheets.size())) {
    throw Error("benchmark: the plan has no sheet " + std::to_string(sheet));
  }
  const LayoutOptions layout = LayoutOptions::FromNamedValues(plan.layout);
  const std::string name = "sheet-" + std::to_string(sheet);
  const RenderedPhoto rendered = RenderSheetPhoto(plan.sheets[sheet], traces, profile, photo);
  const std::vector<std::uint8_t> bytes = EncodePhoto(rendered.image, photo.format, photo.jpeg_quality);

  SheetMeasurement m;
  m.sheet = sheet;
  const auto t0 = std::chrono::steady_clock::now();
  m.gray = DecodePhotoGray(bytes, name);
  const auto t1 = std::chrono::steady_clock::now();
  m.homography = EstimateSheetHomography(m.gray, plan.sheets[sheet], name, homography);
  const auto t2 = std::chrono::steady_clock::now();
  m.corners_planned = 4 * static_cast<int>(plan.sheets[sheet].markers.size());
  MeasureMapping(plan.sheets[sheet], photo, m.homography, &m.mapping_rms_px, &m.mapping_max_px);
  std::vector<PlannedStroke> on_sheet;
  for (const PlannedStroke& s : plan.strokes) {
    if (s.sheet != sheet) continue;
    on_sheet.push_back(s);
    if (s.role == StrokeRole::kGrid) m.strokes.push_back(s);
  }
  m.registration = RegisterSheet(m.gray, m.homography, plan.sheets[sheet], on_sheet, registration);
  ExtractionOptions registered = extraction;
  std::vector<PlannedStroke> drawn = m.strokes;
  if (m.registration.IsUsable()) {
    for (PlannedStroke& s : drawn) s = m.registration.Register(s);
    registered.origin_from_stroke = m.registration.OriginFromPath();
  }
  m.extracted = ExtractFootprints(m.gray, m.homography, drawn, layout.reference_offset_mm,
                                  layout.reference_length_mm, registered);
  // As the calibration does (calibrate_session.cc): a robot scattering
  // along, the origin along from each reference line.
  std::vector<double> reference_along;
  for (const FootprintExtraction& e : m.extracted) reference_along.push_back(e.found ? e.reference_along_mm : std::nan(""));
  if (ChooseAlongOrigin(reference_along, registration, &m.registration)) {
    registered.registered_along_from_reference = true;
    m.extracted = ExtractFootprints(m.gray, m.homography, drawn, layout.reference_offset_mm,
                                    layout.reference_length_mm, registered);
  }
  if (m.registration.OriginFromPath()) {
    const AcrossOriginSummary across = PlaceOriginAcross(drawn, m.registration.robot_scatter_mm,
                                                         registration.across_origin, &m.extracted);
    m.registration.reason += "; " + across.BriefReport();
  }
  const auto t3 = std::chrono::steady_clock::now();
  m.decode_s = Seconds(t0, t1);
  m.markers_s = Seconds(t1, t2);
  m.extraction_s = Seconds(t2, t3);
  for (std::size_t i = 0; i < m.extracted.size(); ++i) {
    const PlannedStroke& s = m.strokes[i];
    m.errors.push_back(CompareWithTruth(s.stroke, m.extracted[i].vertices, m.extracted[i].flags,
                                        TrueVertices(profile, s.pressure_mm, s.inclination_deg)));
  }
  return m;
}

void BenchmarkOptions::Check() const {
  if (sheets < 0) throw Error("benchmark options: sheets must be >= 0");
  if (!(bad_mm > 0.0)) throw Error("benchmark options: bad_mm must be > 0");
  extraction.Check();
}

std::string ScenarioSummary::BriefReport() const { return figures.BriefReport(); }

std::string ScenarioSummary::Report() const {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3) << "  " << figures.BriefReport() << "\n  "
      << figures.BiasReport();
  out << "\n  marker corners: " << corners_used << "/" << corners_planned << " used, RMS "
      << corner_rms_px << " px (plain homography " << corner_rms_before_distortion_px
      << " px); lens " << lens_sources << "; mapping vs truth RMS " << mapping_rms_px
      << " px, max " << mapping_max_px << " px";
  out << "\n  registration: " << sheets_registered << "/" << sheets << " sheets registered";
  if (sheets_registered > 0) {
    out << " (" << sheets_placed << " of them with the origin at the body's centre line), the robot's "
        << "scatter across up to " << robot_scatter_mm << " mm";
    out << "; transform vs truth: sheet centre within " << transform_centre_error_mm
        << " mm, corners within " << transform_corner_error_mm << " mm, angle within "
        << std::setprecision(4) << transform_angle_error_deg << " deg (fitted standard errors up to "
        << std::setprecision(3) << transform_sigma_mm << " mm, " << std::setprecision(4)
        << transform_sigma_deg << std::setprecision(3) << " deg); the brush's offset at the marks "
        << mark_offset_mm << " mm (true " << true_mark_offset_mm << " mm)";
  }
  if (!registration_notes.empty()) out << "; " << registration_notes;
  if (marks_compared > 0) {
    out << "\n  marks vs truth: centre line error RMS " << std::sqrt(mark_error_sum_squares / marks_compared)
        << " mm, mean by direction 0/90/180/270 deg";
    for (std::size_t d = 0; d < 4; ++d) {
      out << (d == 0 ? " " : "/")
          << (mark_count_by_direction[d] > 0 ? mark_error_by_direction[d] / mark_count_by_direction[d] : 0.0);
    }
    out << " mm; the robot's repeatability across them RMS "
        << std::sqrt(mark_repeat_sum_squares / marks_compared)
        << " mm; with it taken out, the transform within " << steady_centre_error_mm << " mm at the centre, "
        << std::setprecision(4) << steady_angle_error_deg << std::setprecision(3)
        << " deg; from the marks' true centre lines (the repeatability in), within " << exact_centre_error_mm
        << " mm, " << std::setprecision(4) << exact_angle_error_deg << std::setprecision(3) << " deg";
  }
  if (std::isfinite(model_offset_error_mm)) {
    out << "\n  fitted model: " << model_offset << "; vs the brush's (" << true_offset_min_mm << ".."
        << true_offset_max_mm << " mm): within " << model_offset_error_mm << " mm, RMS "
        << model_offset_rms_mm << " mm; offset error over the grid median " << model_offset_median_mm
        << " mm, p95 " << model_offset_p95_mm << " mm, max " << model_offset_error_mm
        << " mm; " << model_offset_order << "; the same fit to the brush's true footprints within " << truth_fit_offset_error_mm
        << " mm; the footprints' own offset error (extraction and robot) median " << footprint_offset_median_mm
        << " mm, p95 " << footprint_offset_p95_mm << " mm, max " << footprint_offset_max_mm << " mm";
  }
  out << "\n  per sheet: decode " << decode_s << " s, markers+homography " << markers_s
      << " s, extraction " << extraction_s << " s\n";
  return out.str();
}

BrushProfile ScenarioBrushProfile(const BenchmarkScenario& scenario) {
  BrushProfile profile = LoadBrushProfile(scenario.brush);
  if (scenario.dwell_contrast >= 0.0) profile.ink.dwell_contrast = scenario.dwell_contrast;
  profile.geometry.offset_u_mm += scenario.offset_u_mm;
  profile.geometry.offset_u_per_pressure += scenario.offset_u_per_pressure;
  profile.geometry.offset_u_per_inclination += scenario.offset_u_per_inclination;
  profile.Check();
  return profile;
}

ScenarioSummary RunBenchmarkScenario(const BenchmarkScenario& scenario,
                                     const BenchmarkOptions& options) {
  options.Check();
  const auto say = [&](const std::string& line) {
    if (options.progress) options.progress(line);
  };
  // The named scenarios are measured with the registration marks laid
  // out (the footprint frame from the registered tool path); their figures
  // count the grid's strokes only.
  LayoutOptions layout;
  layout.registration_marks = 1;
  const Plan plan = MakeGridPlan(options.grid, layout);
  const BrushProfile profile = ScenarioBrushProfile(scenario);
  std::mt19937_64 random(options.seed);
  // Its own stream, so that the placement errors stay those of the seed.
  std::mt19937_64 repeat_random(options.seed ^ 0x9E3779B97F4A7C15ull);
  std::normal_distribution<double> repeat_unit(0.0, 1.0);
  std::normal_distribution<double> along(0.0, 1.0);
  const int sheets = options.sheets > 0
                         ? std::min<int>(options.sheets, static_cast<int>(plan.sheets.size()))
                         : static_cast<int>(plan.sheets.size());
  ScenarioSummary summary;
  summary.name = scenario.name;
  summary.what = scenario.what;
  summary.sheets = sheets;
  say("scenario " + scenario.name + ": " + scenario.what);
  TruthComparison comparison(options.bad_mm);
  double corner_sum = 0.0, corner_sum_before = 0.0, mapping_sum = 0.0;
  std::vector<std::pair<PlannedStroke, FootprintVertices>> fitted;
  std::map<std::string, int> lens_count;
  for (int sheet = 0; sheet < sheets; ++sheet) {
    std::vector<InkTrace> traces = SynthesizePlanInk(plan, sheet);
    // Placement error: the stroke and its reference line move together
    // along the stroke (the line is drawn at the dwell point as reached).
    std::map<int, double> offset;
    for (const PlannedStroke& s : plan.strokes) {
      if (s.sheet == sheet) offset[s.stroke] = scenario.placement_sigma_mm * along(random);
    }
    std::map<int, Point2> repeat;
    if (scenario.repeatability_sigma_mm > 0.0) {
      for (const PlannedStroke& s : plan.strokes) {
        if (s.sheet != sheet) continue;
        const double dx = scenario.repeatability_sigma_mm * repeat_unit(repeat_random);
        repeat[s.stroke] = {dx, scenario.repeatability_sigma_mm * repeat_unit(repeat_random)};
      }
    }
    for (InkTrace& t : traces) {
      const PlannedStroke& s = plan.strokes[static_cast<std::size_t>(t.stroke)];
      const double delta = offset[t.stroke];
      const Point2 shift = repeat.count(t.stroke) ? repeat[t.stroke] : Point2{0.0, 0.0};
      for (ContactSample& c : t.samples) {
        c.x_mm += delta * std::cos(s.direction_deg * kRad) + shift.u;
        c.y_mm += delta * std::sin(s.direction_deg * kRad) + shift.v;
      }
    }
    const Rigid2 sheet_from_robot =
        SheetFromRobot(scenario.sheet_placement, plan.sheets[sheet].width_mm,
                       plan.sheets[sheet].height_mm);
    PlaceTracesOnSheet(sheet_from_robot, &traces);
    PhotoOptions photo = scenario.photo;
    photo.seed = options.seed + static_cast<std::uint64_t>(sheet);
    const SheetMeasurement m = MeasureSheetPhoto(plan, sheet, traces, profile, photo, options.extraction,
                                                 options.homography, options.registration);
    CompareRegistration(m.registration, sheet_from_robot, plan.sheets[sheet], &summary);
    DiagnoseMarks(m.registration, sheet_from_robot, plan, sheet, repeat, profile, options.registration, &summary);
    const SheetHomography& h = m.homography;
    summary.corners_planned += m.corners_planned;
    summary.corners_used += h.num_inliers;
    corner_sum += h.rms_px * h.rms_px * h.num_inliers;
    corner_sum_before += h.rms_before_distortion_px * h.rms_before_distortion_px * h.num_inliers;
    mapping_sum += m.mapping_rms_px * m.mapping_rms_px;
    summary.mapping_max_px = std::max(summary.mapping_max_px, m.mapping_max_px);
    ++lens_count[CameraModelSourceToString(h.camera.source)];
    summary.decode_s += m.decode_s / sheets;
    summary.markers_s += m.markers_s / sheets;
    summary.extraction_s += m.extraction_s / sheets;
    say("  " + m.BriefReport());
    for (std::size_t i = 0; i < m.extracted.size(); ++i) {
      const PlannedStroke& s = m.strokes[i];
      comparison.Add(m.errors[i]);
      if (m.extracted[i].found && m.extracted[i].flags == 0) fitted.emplace_back(s, m.extracted[i].vertices);
      if (options.per_stroke) say(BenchmarkStrokeLine(s, m.extracted[i], m.errors[i], profile, offset[s.stroke]));
      if (!options.dump_dir.empty()) {
        WriteBenchmarkOverlay(m.gray, m.homography, s, offset[s.stroke], profile, m.extracted[i],
                              options.dump_dir + "/" + scenario.name + "-stroke-" +
                                  std::to_string(s.stroke) + ".png");
      }
    }
  }
  summary.figures = comparison.Summary();
  if (summary.sheets_registered > 0) summary.mark_offset_mm /= summary.sheets_registered;
  // A model over part of the grid says nothing of the offset over the rest.
  if (sheets == static_cast<int>(plan.sheets.size())) CompareModelOffset(fitted, plan.grid, profile, &summary);
  for (const PlannedStroke& s : plan.strokes) {
    if (s.role != StrokeRole::kRegistration) continue;
    summary.true_mark_offset_mm = SidewaysOffsetMm(profile, s.pressure_mm, s.inclination_deg);
    break;
  }
  if (summary.corners_used > 0) {
    summary.corner_rms_px = std::sqrt(corner_sum / summary.corners_used);
    summary.corner_rms_before_distortion_px = std::sqrt(corner_sum_before / summary.corners_used);
  }
  if (sheets > 0) summary.mapping_rms_px = std::sqrt(mapping_sum / sheets);
  for (const auto& [source, count] : lens_count) {
    summary.lens_sources += (summary.lens_sources.empty() ? "" : ", ") + source + " " +
                            std::to_string(count);
  }
  return summary;
}

}  // namespace brushlab
