// Registration against the virtual robot's truth: the transform from the
// marks of a rendered sheet laid off and turned, a disagreeing mark
// rejected, too few or disagreeing marks falling back with the reason, a
// plan without marks, and a session calibrated before registration.

#include "calibration/sheet_registration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <random>
#include <set>

#include "acquisition/grid_plan.h"
#include "acquisition/virtual/brush_profile.h"
#include "acquisition/virtual/sheet_placement.h"
#include "acquisition/virtual/sheet_renderer.h"
#include "acquisition/virtual/synthetic_ink.h"
#include "acquisition/virtual/virtual_brush.h"
#include "calibration/calibrate_session.h"
#include "calibration/registration_storage.h"
#include "datasets/schema.h"
#include "datasets/session.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

constexpr double kRad = std::numbers::pi / 180.0;

Plan OneSheetPlan(bool marks, double robot_repeatability_mm = 0.0) {
  GridOptions grid;
  grid.inclinations_deg = {10, 30};
  grid.pressures_mm = {4, 8, 12};
  LayoutOptions layout;
  layout.registration_marks = marks ? 1 : 0;
  layout.robot_repeatability_mm = robot_repeatability_mm;
  return MakeGridPlan(grid, layout);
}

std::vector<PlannedStroke> StrokesOfSheet(const Plan& plan, int sheet) {
  std::vector<PlannedStroke> out;
  for (const PlannedStroke& s : plan.strokes) {
    if (s.sheet == sheet) out.push_back(s);
  }
  return out;
}

// The marks' centre lines as a photo would show them: each mark's path
// through `truth` (acquisition's own sheet_from_robot), moved `offset_mm`
// to the right of travel.
std::vector<MarkMeasurement> ExactMarks(const Plan& plan, const Rigid2& truth, double offset_mm) {
  std::vector<MarkMeasurement> marks;
  for (const PlannedStroke& s : plan.strokes) {
    if (s.role != StrokeRole::kRegistration || s.sheet != 0) continue;
    MarkMeasurement m;
    m.stroke = s.stroke;
    m.direction_deg = s.direction_deg;
    const double ex = std::cos(s.direction_deg * kRad), ey = std::sin(s.direction_deg * kRad);
    const double heading = truth.ApplyToHeading(s.direction_deg) * kRad;
    for (double along = 0.3 * s.length_mm; along < 0.8 * s.length_mm; along += 0.5) {
      double x = 0, y = 0;
      truth.Apply(s.x_mm - (s.length_mm - along) * ex, s.y_mm - (s.length_mm - along) * ey, &x, &y);
      m.along_mm.push_back(along);
      m.centre_x_mm.push_back(x + offset_mm * std::sin(heading));
      m.centre_y_mm.push_back(y - offset_mm * std::cos(heading));
      ++m.profiles;
      ++m.found;
    }
    marks.push_back(m);
  }
  return marks;
}

TEST(RegisterSheet, TheTransformIsTheVirtualRobotsTruePlacementAndTheBrushsOffset) {
  const Plan plan = OneSheetPlan(true);
  BrushProfile profile = LoadBrushProfile("fresh");
  profile.geometry.offset_u_mm = 0.3;
  profile.geometry.offset_u_per_pressure = 0.01;
  // The sheet 3 mm off and turned 1 deg one way and the other (the marks
  // are placed as a whole before each is measured).
  for (const SheetPlacement& placement : {SheetPlacement{2.4, -1.8, 1.0}, SheetPlacement{-2.1, 2.0, -0.9}}) {
    SCOPED_TRACE(placement.turn_deg);
    const Rigid2 truth = SheetFromRobot(placement, plan.sheets[0].width_mm, plan.sheets[0].height_mm);
    std::vector<InkTrace> traces = SynthesizePlanInk(plan, 0);
    PlaceTracesOnSheet(truth, &traces);
    PhotoOptions photo;
    photo.seed = 7;
    const RenderedPhoto rendered = RenderSheetPhoto(plan.sheets[0], traces, profile, photo);
    const Image8 gray =
        DecodePhotoGray(EncodePhoto(rendered.image, PhotoFormat::kJpeg, photo.jpeg_quality), "sheet-0.jpg");
    const SheetHomography h = EstimateSheetHomography(gray, plan.sheets[0], "sheet-0.jpg");
    const SheetRegistration r = RegisterSheet(gray, h, plan.sheets[0], StrokesOfSheet(plan, 0));
    ASSERT_TRUE(r.IsUsable()) << r.BriefReport();
    EXPECT_EQ(r.marks_used, r.marks_planned);
    // Where the fitted and the true transform put the sheet's centre and
    // corners, and their turn.
    for (const auto& [x, y] : std::vector<std::pair<double, double>>{{210, 148.5}, {0, 0}, {420, 297}}) {
      double fx = 0, fy = 0, tx = 0, ty = 0;
      r.Apply(x, y, &fx, &fy);
      truth.Apply(x, y, &tx, &ty);
      EXPECT_LT(std::hypot(fx - tx, fy - ty), x == 210 ? 0.02 : 0.05) << "at " << x << ", " << y;
    }
    EXPECT_NEAR(r.angle_deg, truth.angle_deg, 0.01);
    EXPECT_NEAR(r.mark_offset_mm, SidewaysOffsetMm(profile, 2.0, 5.0), 0.03);
    EXPECT_LT(r.sigma_tx_mm, 0.02);
    EXPECT_LT(r.sigma_angle_deg, 0.01);
    // A registered stroke lies where the robot drew it on the sheet.
    const PlannedStroke& planned = plan.strokes[0];
    const PlannedStroke drawn = r.Register(planned);
    double tx = 0, ty = 0;
    truth.Apply(planned.x_mm, planned.y_mm, &tx, &ty);
    EXPECT_LT(std::hypot(drawn.x_mm - tx, drawn.y_mm - ty), 0.03);
    EXPECT_NEAR(drawn.direction_deg, truth.ApplyToHeading(planned.direction_deg), 0.01);
  }
}

TEST(FitSheetRegistration, ExactMarksGiveTheTransformAndADisagreeingMarkIsRejected) {
  const Plan plan = OneSheetPlan(true);
  const Rigid2 truth = SheetFromRobot({-1.1, 2.0, -0.7}, plan.sheets[0].width_mm, plan.sheets[0].height_mm);
  std::vector<MarkMeasurement> marks = ExactMarks(plan, truth, 0.25);
  ASSERT_GE(marks.size(), 8u);
  // One mark 0.8 mm beside where it was drawn (a smudge, a wrong line).
  for (double& y : marks[3].centre_y_mm) y += 0.8;
  for (double& x : marks[3].centre_x_mm) x += 0.3;
  const SheetRegistration r = FitSheetRegistration(plan.sheets[0], StrokesOfSheet(plan, 0), marks);
  ASSERT_TRUE(r.IsUsable()) << r.BriefReport();
  EXPECT_FALSE(r.marks[3].used);
  EXPECT_NE(r.marks[3].why.find("residual"), std::string::npos) << r.marks[3].why;
  EXPECT_EQ(r.marks_used, static_cast<int>(marks.size()) - 1);
  for (const auto& [x, y] : std::vector<std::pair<double, double>>{{0, 0}, {420, 0}, {0, 297}, {420, 297}}) {
    double fx = 0, fy = 0, tx = 0, ty = 0;
    r.Apply(x, y, &fx, &fy);
    truth.Apply(x, y, &tx, &ty);
    EXPECT_LT(std::hypot(fx - tx, fy - ty), 1e-6) << "at " << x << ", " << y;
  }
  EXPECT_NEAR(r.mark_offset_mm, 0.25, 1e-6);
  EXPECT_LT(r.rms_mm, 1e-6);
}

TEST(FitSheetRegistration, AScaledMachineIsFittedWithScales) {
  const Plan plan = OneSheetPlan(true);
  // The robot's x steps 0.2 % long: its path lands on the sheet scaled.
  std::vector<MarkMeasurement> marks;
  {
    // Acquisition's rigid transform cannot scale: the truth's matrix here
    // is written out, p_sheet = c + t + R S (p_robot - c).
    const double c = std::cos(0.3 * kRad), s = std::sin(0.3 * kRad);
    marks = ExactMarks(plan, Rigid2{}, 0.0);
    for (MarkMeasurement& m : marks) {
      for (std::size_t k = 0; k < m.along_mm.size(); ++k) {
        const double dx = 1.002 * (m.centre_x_mm[k] - 210), dy = m.centre_y_mm[k] - 148.5;
        m.centre_x_mm[k] = 210 + 0.5 + c * dx - s * dy;
        m.centre_y_mm[k] = 148.5 + s * dx + c * dy;
      }
    }
  }
  RegistrationOptions options;
  options.estimate_scale = true;
  const SheetRegistration r = FitSheetRegistration(plan.sheets[0], StrokesOfSheet(plan, 0), marks, options);
  ASSERT_TRUE(r.IsUsable()) << r.BriefReport();
  EXPECT_NEAR(r.scale_x, 1.002, 1e-6);
  EXPECT_NEAR(r.scale_y, 1.0, 1e-6);
  EXPECT_NEAR(r.angle_deg, 0.3, 1e-6);
  EXPECT_NEAR(r.tx_mm, 0.5, 1e-6);
  // Rigid only, the same marks disagree.
  const SheetRegistration rigid = FitSheetRegistration(plan.sheets[0], StrokesOfSheet(plan, 0), marks);
  EXPECT_FALSE(rigid.IsUsable()) << rigid.BriefReport();
}

TEST(FitSheetRegistration, MarksThatDisagreeOrAreTooFewFallBackWithTheReason) {
  const Plan plan = OneSheetPlan(true);
  const Rigid2 truth = SheetFromRobot({0.5, 0.5, 0.2}, plan.sheets[0].width_mm, plan.sheets[0].height_mm);
  {
    // Every mark off by its own 0.2-0.5 mm: no rigid transform within their
    // uncertainty.
    std::vector<MarkMeasurement> marks = ExactMarks(plan, truth, 0.0);
    std::mt19937 random(3);
    std::uniform_real_distribution<double> shift(0.2, 0.5);
    std::bernoulli_distribution sign(0.5);
    for (std::size_t j = 0; j < marks.size(); ++j) {
      const double d = (sign(random) ? 1 : -1) * shift(random);
      for (double& y : marks[j].centre_y_mm) y += d;
      for (double& x : marks[j].centre_x_mm) x -= d;
    }
    const SheetRegistration r = FitSheetRegistration(plan.sheets[0], StrokesOfSheet(plan, 0), marks);
    EXPECT_EQ(r.status, RegistrationStatus::kFallback) << r.BriefReport();
    EXPECT_NE(r.reason.find("agree"), std::string::npos) << r.reason;
    EXPECT_EQ(r.Matrix()[2], 0.0);
  }
  {
    // Only the marks drawn along x found: the shift along x and the offset
    // apart from it cannot be told.
    std::vector<MarkMeasurement> marks = ExactMarks(plan, truth, 0.0);
    for (MarkMeasurement& m : marks) {
      const double d = std::fmod(m.direction_deg + 360.0, 180.0);
      if (std::abs(d - 90.0) < 1.0) {
        m.along_mm.clear();
        m.centre_x_mm.clear();
        m.centre_y_mm.clear();
        m.found = 0;
      }
    }
    const SheetRegistration r = FitSheetRegistration(plan.sheets[0], StrokesOfSheet(plan, 0), marks);
    EXPECT_EQ(r.status, RegistrationStatus::kFallback);
    EXPECT_NE(r.reason.find("too few"), std::string::npos) << r.reason;
  }
}

TEST(FitSheetRegistration, MarksMeasuredCoarselyAgreeWithinTheirOwnScatter) {
  // A coarse photo: every profile's centre off by 0.3 mm (Gaussian), every
  // mark by the robot's repeatability (0.02 mm). The medians' RMS is well
  // over the 0.06 mm floor, yet it is what their measurement explains: the
  // marks agree, and the transform is the truth within its uncertainty.
  const Plan plan = OneSheetPlan(true);
  const Rigid2 truth = SheetFromRobot({1.2, -0.8, 0.4}, plan.sheets[0].width_mm, plan.sheets[0].height_mm);
  std::vector<MarkMeasurement> marks = ExactMarks(plan, truth, 0.0);
  std::mt19937 random(7);
  std::normal_distribution<double> profile(0.0, 0.3), repeat(0.0, 0.02);
  for (MarkMeasurement& m : marks) {
    const double heading = truth.ApplyToHeading(m.direction_deg) * kRad;
    const double mark = repeat(random);
    for (std::size_t i = 0; i < m.centre_x_mm.size(); ++i) {
      const double across = mark + profile(random);
      m.centre_x_mm[i] += across * std::sin(heading);
      m.centre_y_mm[i] -= across * std::cos(heading);
    }
  }
  const SheetRegistration r = FitSheetRegistration(plan.sheets[0], StrokesOfSheet(plan, 0), marks);
  ASSERT_TRUE(r.IsUsable()) << r.BriefReport() << " " << r.reason;
  EXPECT_GT(r.rms_mm, 0.06) << "the case must be one the fixed floor alone refuses";
  EXPECT_EQ(r.marks_used, r.marks_found);
  double x = 0, y = 0, tx = 0, ty = 0;
  const double cx = 0.5 * plan.sheets[0].width_mm, cy = 0.5 * plan.sheets[0].height_mm;
  r.Apply(cx, cy, &x, &y);
  truth.Apply(cx, cy, &tx, &ty);
  EXPECT_LT(std::hypot(x - tx, y - ty), 4.0 * std::hypot(r.sigma_tx_mm, r.sigma_ty_mm) + 0.01);
}

// Each mark moved across its path by the robot's own scatter: one normal
// shift per mark (the stroke drawn off as a whole), sigma `sigma_mm`.
void ScatterMarks(const Rigid2& truth, double sigma_mm, unsigned seed, std::vector<MarkMeasurement>* marks) {
  std::mt19937 random(seed);
  std::normal_distribution<double> shift(0.0, sigma_mm);
  for (MarkMeasurement& m : *marks) {
    const double heading = truth.ApplyToHeading(m.direction_deg) * kRad;
    const double across = shift(random);
    for (std::size_t i = 0; i < m.centre_x_mm.size(); ++i) {
      m.centre_x_mm[i] += across * std::sin(heading);
      m.centre_y_mm[i] -= across * std::cos(heading);
    }
  }
}

// Distance between where the fitted and the true transform put the sheet's
// centre, mm.
double CentreError(const SheetRegistration& r, const Rigid2& truth, const SheetPlan& sheet) {
  double x = 0, y = 0, tx = 0, ty = 0;
  r.Apply(0.5 * sheet.width_mm, 0.5 * sheet.height_mm, &x, &y);
  truth.Apply(0.5 * sheet.width_mm, 0.5 * sheet.height_mm, &tx, &ty);
  return std::hypot(x - tx, y - ty);
}

TEST(FitSheetRegistration, TheRobotsScatterComesFromTheMarksAndDecidesTheOrigin) {
  // A robot leaving every stroke 0.08 mm off across (RMS), as the virtual
  // controller's placement error does: the marks agree within that scatter.
  const Plan plan = OneSheetPlan(true);
  const Rigid2 truth = SheetFromRobot({1.2, -0.8, 0.4}, plan.sheets[0].width_mm, plan.sheets[0].height_mm);
  for (const unsigned seed : {1u, 2u, 3u}) {
    // A centred brush: the body's centre line follows each stroke as drawn
    // and is the better origin.
    std::vector<MarkMeasurement> marks = ExactMarks(plan, truth, 0.0);
    ScatterMarks(truth, 0.08, seed, &marks);
    const SheetRegistration centred = FitSheetRegistration(plan.sheets[0], StrokesOfSheet(plan, 0), marks);
    ASSERT_TRUE(centred.IsUsable()) << centred.BriefReport();
    EXPECT_EQ(centred.status, RegistrationStatus::kPlaced) << centred.BriefReport();
    EXPECT_EQ(centred.robot_scatter_source, "marks");
    EXPECT_GT(centred.robot_scatter_mm, 0.04) << centred.BriefReport();
    EXPECT_LT(centred.robot_scatter_mm, 0.14) << centred.BriefReport();
    EXPECT_LT(CentreError(centred, truth, plan.sheets[0]), 4.0 * std::hypot(centred.sigma_tx_mm, centred.sigma_ty_mm));
    EXPECT_NE(centred.reason.find("centre line"), std::string::npos) << centred.reason;
    // A brush printing 0.4 mm right of its axis: the registered path is the
    // better origin although the robot scatters.
    std::vector<MarkMeasurement> offset = ExactMarks(plan, truth, 0.4);
    ScatterMarks(truth, 0.08, seed, &offset);
    const SheetRegistration r = FitSheetRegistration(plan.sheets[0], StrokesOfSheet(plan, 0), offset);
    EXPECT_EQ(r.status, RegistrationStatus::kRegistered) << r.BriefReport();
    EXPECT_NEAR(r.mark_offset_mm, 0.4, 4.0 * r.sigma_mark_offset_mm + 0.01);
    EXPECT_LT(r.path_error_mm, r.centre_line_error_mm);
  }
  // A robot repeating to 0.02 mm and a brush 0.25 mm off: registered, the
  // scatter estimated near the truth.
  std::vector<MarkMeasurement> marks = ExactMarks(plan, truth, 0.25);
  ScatterMarks(truth, 0.02, 5, &marks);
  const SheetRegistration r = FitSheetRegistration(plan.sheets[0], StrokesOfSheet(plan, 0), marks);
  EXPECT_EQ(r.status, RegistrationStatus::kRegistered) << r.BriefReport();
  EXPECT_LT(r.robot_scatter_mm, 0.045) << r.BriefReport();
  EXPECT_LT(CentreError(r, truth, plan.sheets[0]), 0.02);
}

TEST(FitSheetRegistration, APlantedBadMarkIsRejectedWithoutInflatingTheScatter) {
  const Plan plan = OneSheetPlan(true);
  const Rigid2 truth = SheetFromRobot({-2.0, 1.5, -0.8}, plan.sheets[0].width_mm, plan.sheets[0].height_mm);
  std::vector<MarkMeasurement> marks = ExactMarks(plan, truth, 0.3);
  ScatterMarks(truth, 0.05, 11, &marks);
  // One mark 0.7 mm beside where the robot drew it (a wrong line).
  const double heading = truth.ApplyToHeading(marks[5].direction_deg) * kRad;
  for (std::size_t i = 0; i < marks[5].centre_x_mm.size(); ++i) {
    marks[5].centre_x_mm[i] += 0.7 * std::sin(heading);
    marks[5].centre_y_mm[i] -= 0.7 * std::cos(heading);
  }
  const SheetRegistration r = FitSheetRegistration(plan.sheets[0], StrokesOfSheet(plan, 0), marks);
  ASSERT_TRUE(r.IsUsable()) << r.BriefReport();
  EXPECT_FALSE(r.marks[5].used);
  EXPECT_NE(r.marks[5].why.find("residual"), std::string::npos) << r.marks[5].why;
  EXPECT_LT(r.robot_scatter_mm, 0.09) << r.BriefReport();
  EXPECT_LT(CentreError(r, truth, plan.sheets[0]), 0.05);
}

TEST(FitSheetRegistration, ASheetWithAScaleErrorIsNotRigidAndFallsBack) {
  // The robot's x steps 0.06 % long (0.13 mm at the sheet's side edges),
  // the robot repeating to 0.02 mm: a rigid transform leaves residuals that
  // a scale explains, however the scatter is estimated.
  const Plan plan = OneSheetPlan(true);
  std::vector<MarkMeasurement> marks = ExactMarks(plan, Rigid2{}, 0.2);
  ScatterMarks(Rigid2{}, 0.02, 9, &marks);
  for (MarkMeasurement& m : marks) {
    for (double& x : m.centre_x_mm) x = 210 + 1.0006 * (x - 210);
  }
  const SheetRegistration r = FitSheetRegistration(plan.sheets[0], StrokesOfSheet(plan, 0), marks);
  EXPECT_EQ(r.status, RegistrationStatus::kFallback) << r.BriefReport();
  EXPECT_NE(r.reason.find("not rigid"), std::string::npos) << r.reason;
  // Fitted with scales, the same marks register with the true scale.
  RegistrationOptions scaled;
  scaled.estimate_scale = true;
  const SheetRegistration s = FitSheetRegistration(plan.sheets[0], StrokesOfSheet(plan, 0), marks, scaled);
  ASSERT_TRUE(s.IsUsable()) << s.BriefReport();
  EXPECT_NEAR(s.scale_x, 1.0006, 4.0 * s.sigma_scale_x + 1e-5);
}

TEST(FitSheetRegistration, FewMarksNeedTheRobotsRepeatability) {
  // One mark per direction and one more, the sheet's last (in the other
  // band, at the other end: the turn rests on it): too few to tell the
  // robot's scatter from the fit; with the repeatability given they
  // register.
  const Plan plan = OneSheetPlan(true);
  const Rigid2 truth = SheetFromRobot({0.6, 0.9, 0.3}, plan.sheets[0].width_mm, plan.sheets[0].height_mm);
  std::vector<MarkMeasurement> marks = ExactMarks(plan, truth, 0.3);
  ScatterMarks(truth, 0.02, 2, &marks);
  std::set<int> seen;
  int kept = 0;
  for (MarkMeasurement& m : marks) {
    const int d = static_cast<int>(std::lround(std::fmod(m.direction_deg + 360.0, 360.0) / 90.0)) % 4;
    if (seen.insert(d).second || &m == &marks.back()) {
      ++kept;
      continue;
    }
    m.along_mm.clear();
    m.centre_x_mm.clear();
    m.centre_y_mm.clear();
    m.found = 0;
  }
  ASSERT_EQ(kept, 5);
  const SheetRegistration unknown = FitSheetRegistration(plan.sheets[0], StrokesOfSheet(plan, 0), marks);
  EXPECT_EQ(unknown.status, RegistrationStatus::kFallback) << unknown.BriefReport();
  EXPECT_NE(unknown.reason.find("repeatability"), std::string::npos) << unknown.reason;
  RegistrationOptions given;
  given.repeatability_prior_mm = 0.02;
  const SheetRegistration r = FitSheetRegistration(plan.sheets[0], StrokesOfSheet(plan, 0), marks, given);
  EXPECT_EQ(r.status, RegistrationStatus::kRegistered) << r.BriefReport();
  EXPECT_EQ(r.robot_scatter_source, "prior");
  EXPECT_DOUBLE_EQ(r.robot_scatter_mm, 0.02);
  EXPECT_LT(CentreError(r, truth, plan.sheets[0]), 0.06);
}

TEST(ChooseAlongOrigin, ARobotScatteringAlongTakesTheReferenceLines) {
  // A registered sheet whose path is good to 0.02 mm; its grid's reference
  // lines, drawn where the brush stopped, sit along from the registered
  // dwell by the robot's own placement error (normal, sigma 0.3 mm as the
  // benchmark's placement scenario) or by their measurement alone (0.01).
  SheetRegistration r;
  r.status = RegistrationStatus::kRegistered;
  r.path_error_mm = 0.02;
  std::mt19937 random(5);
  std::normal_distribution<double> scatter(0.0, 0.3), measurement(0.0, 0.01);
  std::vector<double> scattered, steady;
  for (int i = 0; i < 50; ++i) {
    scattered.push_back(0.05 + scatter(random));
    steady.push_back(0.05 + measurement(random));
  }
  scattered[3] = std::nan("");
  SheetRegistration a = r;
  EXPECT_TRUE(ChooseAlongOrigin(scattered, {}, &a));
  EXPECT_NEAR(a.along_scatter_mm, 0.3, 0.1);
  EXPECT_NE(a.reason.find("reference line"), std::string::npos) << a.reason;
  SheetRegistration b = r;
  EXPECT_FALSE(ChooseAlongOrigin(steady, {}, &b));
  EXPECT_LT(b.along_scatter_mm, 0.02);
  EXPECT_FALSE(b.along_from_reference);
  // Too few lines, or a sheet whose origin is not the path: unchanged.
  SheetRegistration c = r;
  EXPECT_FALSE(ChooseAlongOrigin({0.4, -0.3, 0.2}, {}, &c));
  EXPECT_TRUE(std::isnan(c.along_scatter_mm));
  SheetRegistration placed = r;
  placed.status = RegistrationStatus::kPlaced;
  EXPECT_FALSE(ChooseAlongOrigin(scattered, {}, &placed));
}

// A session of `plan` with sheet 0 photographed as rendered, calibrated.
SheetCalibrationSummary CalibrateRendered(const Plan& plan, const test::TempDir& dir, const std::string& name,
                                          const CalibrateOptions& options = {}) {
  const std::string session = dir.File(name + ".h5");
  CreateSessionFile(session, {}, plan);
  PhotoOptions photo;
  photo.width_px = 4500;
  photo.height_px = 3000;
  const RenderedPhoto rendered =
      RenderSheetPhoto(plan.sheets[0], SynthesizePlanInk(plan, 0), LoadBrushProfile("fresh"), photo);
  const std::vector<std::uint8_t> jpeg = EncodePhoto(rendered.image, PhotoFormat::kJpeg, 92);
  const std::string path = dir.File(name + "-sheet-0.jpg");
  std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(jpeg.data()),
                                              static_cast<std::streamsize>(jpeg.size()));
  SessionWriter writer(session);
  return CalibrateSheetPhoto(writer, 0, path, options);
}

TEST(CalibrateSession, APlanWithoutMarksSaysSoOnceAndKeepsTheCentreLineOrigin) {
  test::TempDir dir;
  const Plan plan = OneSheetPlan(false);
  ASSERT_FALSE(PlanHasRegistrationMarks(plan));
  const SheetCalibrationSummary s = CalibrateRendered(plan, dir, "old");
  EXPECT_EQ(s.registration.status, RegistrationStatus::kNoMarks);
  const std::string brief = s.BriefReport();
  const std::size_t first = brief.find("no registration marks");
  ASSERT_NE(first, std::string::npos) << brief;
  EXPECT_EQ(brief.find("no registration marks", first + 1), std::string::npos) << brief;
  const h5::File file = OpenSessionFile(dir.File("old.h5"));
  const auto automatic = ReadAutoFootprints(file);
  ASSERT_TRUE(automatic);
  for (const std::string& why : automatic->flag_reasons) EXPECT_EQ(why.find("registration"), std::string::npos) << why;
  const h5::Table strokes = file.OpenDataset("/footprints/auto/strokes").ReadTable();
  for (const std::string& origin : strokes.Strings("origin")) EXPECT_EQ(origin, "centre_line");
  const auto stored = ReadSheetRegistration(file.OpenGroup("/calibration/sheets/0"));
  ASSERT_TRUE(stored);
  EXPECT_EQ(stored->status, RegistrationStatus::kNoMarks);
  const ValidationReport report = ValidateFile(dir.File("old.h5"));
  EXPECT_TRUE(report.IsValid()) << report.BriefReport();
}

TEST(CalibrateSession, MarksRegisterTheSheetAndTheResidualsAreStoredAndReported) {
  test::TempDir dir;
  const Plan plan = OneSheetPlan(true);
  const SheetCalibrationSummary s = CalibrateRendered(plan, dir, "new");
  ASSERT_TRUE(s.registration.IsUsable()) << s.registration.BriefReport();
  const h5::File file = OpenSessionFile(dir.File("new.h5"));
  const auto stored = ReadSheetRegistration(file.OpenGroup("/calibration/sheets/0"));
  ASSERT_TRUE(stored);
  EXPECT_EQ(stored->status, RegistrationStatus::kRegistered);
  EXPECT_EQ(stored->marks.size(), static_cast<std::size_t>(stored->marks_planned));
  // Sheet laid exactly: the transform is the identity to its uncertainty.
  EXPECT_LT(std::abs(stored->tx_mm), 0.03);
  EXPECT_LT(std::abs(stored->ty_mm), 0.03);
  EXPECT_LT(std::abs(stored->angle_deg), 0.01);
  const h5::Table strokes = file.OpenDataset("/footprints/auto/strokes").ReadTable();
  for (const std::string& origin : strokes.Strings("origin")) EXPECT_EQ(origin, "registered");
  EXPECT_NE(FormatCalibrationReport(dir.File("new.h5")).find("registered from"), std::string::npos);
  const ValidationReport report = ValidateFile(dir.File("new.h5"));
  EXPECT_TRUE(report.IsValid()) << report.BriefReport();
  for (const auto& issue : report.issues) ADD_FAILURE() << issue.ToString();
}

// The robot's repeatability recorded when the session was created (its
// plan's layout) is the registration's prior: pooled with the marks'
// scatter (here about 0.005 mm: the sheet is drawn exactly), it lifts the
// scatter well towards the recorded figure, as far as the marks' number
// lets it; the operator's figure overrides it; a session without one
// leaves the marks alone.
TEST(CalibrateSession, TheSessionsRecordedRepeatabilityIsThePrior) {
  test::TempDir dir;
  const SheetCalibrationSummary none = CalibrateRendered(OneSheetPlan(true), dir, "none");
  ASSERT_TRUE(none.registration.IsUsable()) << none.registration.BriefReport();
  EXPECT_EQ(none.registration.robot_scatter_source, "marks");
  const SheetCalibrationSummary recorded = CalibrateRendered(OneSheetPlan(true, 0.1), dir, "recorded");
  ASSERT_TRUE(recorded.registration.IsUsable()) << recorded.registration.BriefReport();
  EXPECT_EQ(recorded.registration.robot_scatter_source, "marks and prior");
  EXPECT_GT(recorded.registration.robot_scatter_mm, 4.0 * none.registration.robot_scatter_mm);
  EXPECT_LT(recorded.registration.robot_scatter_mm, 0.1);
  CalibrateOptions given;
  given.registration.repeatability_prior_mm = 0.002;
  const SheetCalibrationSummary overridden = CalibrateRendered(OneSheetPlan(true, 0.1), dir, "given", given);
  ASSERT_TRUE(overridden.registration.IsUsable()) << overridden.registration.BriefReport();
  EXPECT_LT(overridden.registration.robot_scatter_mm, 0.02);
}

}  // namespace
}  // namespace brushlab
