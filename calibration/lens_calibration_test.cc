// Calibration through a lens, on photos rendered through a known one
// (acquisition/virtual/sheet_renderer.h PhotoGeometry is the truth): the sheet's
// markers self-calibrate it, a camera file supplies it, an undistorted photo
// gets none, the footprints are measured through it, it is stored in the
// session, and bad input is refused with nothing written.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/grid_plan.h"
#include "acquisition/virtual/sheet_renderer.h"
#include "acquisition/virtual/synthetic_ink.h"
#include "acquisition/virtual/virtual_brush.h"
#include "calibration/calibrate_session.h"
#include "calibration/camera_model.h"
#include "calibration/footprint_extraction.h"
#include "calibration/sheet_homography.h"
#include "datasets/error.h"
#include "datasets/h5.h"
#include "datasets/schema.h"
#include "datasets/session.h"
#include "imaging/photo_io.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using test::ErrorOf;
using ::brushlab::test::TempDir;

const Plan& DefaultPlan() {
  static const Plan* plan = new Plan(MakeGridPlan(GridOptions(), LayoutOptions()));
  return *plan;
}

// 12 MP, wide-angle, 1.5 % barrel distortion at the photo's corners.
PhotoOptions BarrelLens() {
  PhotoOptions o;
  o.width_px = 4500;
  o.height_px = 3000;
  o.focal_length_mm = 20.0;
  o.k1 = -0.0301;
  return o;
}

// Worst distance over the stroke area between where the estimate and the
// truth see a sheet point, photo px.
double WorstMappingError(const SheetHomography& h, const PhotoGeometry& truth,
                         const SheetPlan& sheet) {
  double worst = 0.0;
  for (double x = 10; x <= sheet.width_mm - 10; x += 10) {
    for (double y = 35; y <= sheet.height_mm - 35; y += 10) {
      double col = 0, row = 0;
      MapPoint(h.image_from_sheet, x, y, &col, &row);
      h.camera.Distort(col, row, &col, &row);
      double tc = 0, tr = 0;
      truth.PhotoPoint(x, y, &tc, &tr);
      worst = std::max(worst, std::hypot(col - tc, row - tr));
    }
  }
  return worst;
}

std::vector<std::uint8_t> PhotoBytes(const PhotoOptions& options, bool ink = false) {
  const Plan& plan = DefaultPlan();
  const RenderedPhoto photo =
      RenderSheetPhoto(plan.sheets[0], ink ? SynthesizePlanInk(plan, 0) : std::vector<InkTrace>{},
                       LoadBrushProfile("fresh"), options);
  return EncodePhoto(photo.image, PhotoFormat::kJpeg, 92);
}

// The camera as a calibrated camera file would give it.
CameraModel TrueCamera(const PhotoOptions& options) {
  const PhotoGeometry truth(DefaultPlan().sheets[0], options);
  CameraModel camera;
  camera.source = CameraModelSource::kFile;
  camera.width_px = options.width_px;
  camera.height_px = options.height_px;
  camera.fx_px = truth.camera_matrix()[0];
  camera.fy_px = truth.camera_matrix()[4];
  camera.cx_px = truth.camera_matrix()[2];
  camera.cy_px = truth.camera_matrix()[5];
  camera.distortion = truth.distortion();
  camera.file_name = "camera.yaml";
  return camera;
}

TEST(LensCalibration, TheMarkersSelfCalibrateABarrelLens) {
  const PhotoOptions options = BarrelLens();
  const SheetPlan& sheet = DefaultPlan().sheets[0];
  const Image8 gray = DecodePhotoGray(PhotoBytes(options), "sheet-0.jpg");
  const SheetHomography h = EstimateSheetHomography(gray, sheet, "sheet-0.jpg");
  EXPECT_EQ(h.camera.source, CameraModelSource::kSelf) << h.lens_selection;
  EXPECT_EQ(h.num_inliers, 4 * static_cast<int>(sheet.markers.size())) << h.lens_selection;
  EXPECT_LT(h.rms_px, 0.3) << h.BriefReport(10);
  EXPECT_GT(h.rms_before_distortion_px, 1.0) << h.BriefReport(10);
  EXPECT_LT(WorstMappingError(h, PhotoGeometry(sheet, options), sheet), 0.2) << h.lens_selection;
  // Residuals: detected minus predicted, in photo pixels through the lens.
  for (const CornerResidual& c : h.corners) {
    double col = 0, row = 0;
    MapPoint(h.image_from_sheet, c.sheet_x_mm, c.sheet_y_mm, &col, &row);
    h.camera.Distort(col, row, &col, &row);
    EXPECT_NEAR(c.residual_x_px, c.image_x_px - col, 1e-6);
    EXPECT_NEAR(c.residual_y_px, c.image_y_px - row, 1e-6);
  }
}

TEST(LensCalibration, UndistortedPhotosGetNoLens) {
  const SheetPlan& sheet = DefaultPlan().sheets[0];
  for (const auto& [tilt, azimuth, seed] :
       std::vector<std::tuple<double, double, int>>{{30, -90, 1}, {50, -70, 2}, {0, -90, 3}, {20, 90, 4}}) {
    PhotoOptions options;
    options.width_px = 4500;
    options.height_px = 3000;
    options.tilt_deg = tilt;
    options.azimuth_deg = azimuth;
    options.seed = static_cast<std::uint64_t>(seed);
    const Image8 gray = DecodePhotoGray(PhotoBytes(options), "sheet-0.jpg");
    const SheetHomography h = EstimateSheetHomography(gray, sheet, "sheet-0.jpg");
    EXPECT_EQ(h.camera.source, CameraModelSource::kNone)
        << "tilt " << tilt << ": " << h.lens_selection;
    EXPECT_EQ(h.rms_px, h.rms_before_distortion_px);
    EXPECT_LT(WorstMappingError(h, PhotoGeometry(sheet, options), sheet), 0.2);
  }
}

TEST(LensCalibration, ACameraFileTakesTheLensOut) {
  const PhotoOptions options = BarrelLens();
  const SheetPlan& sheet = DefaultPlan().sheets[0];
  const Image8 gray = DecodePhotoGray(PhotoBytes(options), "sheet-0.jpg");
  HomographyOptions with_file;
  with_file.camera = TrueCamera(options);
  const SheetHomography h = EstimateSheetHomography(gray, sheet, "sheet-0.jpg", with_file);
  EXPECT_EQ(h.camera.source, CameraModelSource::kFile);
  EXPECT_EQ(h.num_inliers, 4 * static_cast<int>(sheet.markers.size()));
  EXPECT_LT(h.rms_px, 0.3);
  EXPECT_LT(WorstMappingError(h, PhotoGeometry(sheet, options), sheet), 0.2);
}

struct Figures {
  int strokes = 0, found = 0, unflagged = 0, silent_bad = 0, far_from_plan = 0;
  double median_mm = 0, p95_mm = 0;
  std::string camera;
};

// The footprints of sheet 0 photographed with `options`, against the truth.
Figures MeasureFootprints(const PhotoOptions& options, bool self_calibrate = true) {
  const Plan& plan = DefaultPlan();
  const BrushProfile profile = LoadBrushProfile("fresh");
  const Image8 gray = DecodePhotoGray(PhotoBytes(options, true), "sheet-0.jpg");
  HomographyOptions homography;
  homography.lens.self_calibrate = self_calibrate;
  // A homography alone through a lens is far off: let it through to measure.
  if (!self_calibrate) homography.max_rms_px = 10.0;
  const SheetHomography h = EstimateSheetHomography(gray, plan.sheets[0], "sheet-0.jpg", homography);
  std::vector<PlannedStroke> strokes;
  for (const PlannedStroke& s : plan.strokes) {
    if (s.sheet == 0) strokes.push_back(s);
  }
  const LayoutOptions layout = LayoutOptions::FromNamedValues(plan.layout);
  const auto extracted =
      ExtractFootprints(gray, h, strokes, layout.reference_offset_mm, layout.reference_length_mm);
  Figures f;
  f.camera = CameraModelSourceToString(h.camera.source);
  std::vector<double> errors;
  for (std::size_t i = 0; i < extracted.size(); ++i) {
    const FootprintExtraction& e = extracted[i];
    ++f.strokes;
    f.far_from_plan += (e.flags & kFlagFarFromPlan) != 0;
    if (!e.found) continue;
    ++f.found;
    const FootprintVertices truth = TrueVertices(profile, strokes[i].pressure_mm, strokes[i].inclination_deg);
    double worst = 0;
    for (int k = 0; k < 8; ++k) {
      const double err = std::hypot(e.vertices[k].u - truth[k].u, e.vertices[k].v - truth[k].v);
      errors.push_back(err);
      worst = std::max(worst, err);
    }
    if (e.flags == 0) {
      ++f.unflagged;
      f.silent_bad += worst > 0.5;
    }
  }
  std::sort(errors.begin(), errors.end());
  if (!errors.empty()) {
    f.median_mm = errors[errors.size() / 2];
    f.p95_mm = errors[static_cast<std::size_t>(0.95 * (errors.size() - 1))];
  }
  return f;
}

// Through the lens as accurate as through the same camera without it (at
// 12 MP and 20 mm the extraction's flags vary by a few footprints with the
// pixels' phase alone: turning this camera by 0.1 deg changes 4 of 57), and
// far better than a homography alone.
TEST(LensCalibration, FootprintsAreMeasuredThroughTheLens) {
  PhotoOptions pinhole = BarrelLens();
  pinhole.k1 = 0.0;
  const Figures lens = MeasureFootprints(BarrelLens());
  const Figures none = MeasureFootprints(pinhole);
  const Figures plain = MeasureFootprints(BarrelLens(), false);
  EXPECT_EQ(lens.camera, "self");
  EXPECT_EQ(none.camera, "none");
  EXPECT_EQ(lens.far_from_plan, 0);
  EXPECT_EQ(lens.silent_bad, 0);
  EXPECT_GE(lens.found, none.found - 2);
  EXPECT_GE(lens.unflagged, none.unflagged - 6) << none.unflagged << " without the lens";
  EXPECT_LT(lens.median_mm, none.median_mm + 0.005) << none.median_mm << " mm without the lens";
  EXPECT_LT(lens.p95_mm, none.p95_mm + 0.03) << none.p95_mm << " mm without the lens";
  EXPECT_GT(plain.far_from_plan, 5) << "a homography alone through this lens";
}

// Writes `bytes` to `path`.
std::string WriteFile(const std::string& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  return path;
}

std::vector<std::uint8_t> FileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(LensCalibration, TheCameraModelIsStoredPerSheetAndOldSessionsStillRead) {
  TempDir dir;
  const std::string session = dir.File("s.h5");
  CreateSessionFile(session, {}, DefaultPlan());
  const std::string photo = WriteFile(dir.File("sheet-0.jpg"), PhotoBytes(BarrelLens(), true));
  SessionWriter writer(session);
  CalibrateOptions options;
  options.write_top_view = false;
  const SheetCalibrationSummary s = CalibrateSheetPhoto(writer, 0, photo, options);
  ASSERT_EQ(s.homography.camera.source, CameraModelSource::kSelf);
  {
    const ValidationReport report = ValidateFile(session);
    EXPECT_TRUE(report.IsValid()) << report.BriefReport();
    for (const auto& issue : report.issues) ADD_FAILURE() << issue.ToString();
    const h5::File file = OpenSessionFile(session);
    const h5::Group sheet = file.OpenGroup("/calibration/sheets/0");
    EXPECT_EQ(sheet.OpenGroup("camera").GetStringAttribute("source"), "self");
    EXPECT_NEAR(sheet.GetDoubleAttribute("rms_before_distortion_px"),
                s.homography.rms_before_distortion_px, 1e-12);
    const std::vector<double> d =
        sheet.OpenDataset("camera/distortion_coefficients").Read<double>();
    ASSERT_EQ(d.size(), 5u);
    EXPECT_EQ(d[0], s.homography.camera.distortion[0]);
    const h5::Table corners = sheet.OpenDataset("corner_residuals").ReadTable();
    const std::vector<double> x = corners.Doubles("residual_x_px");
    ASSERT_EQ(x.size(), s.homography.corners.size());
    EXPECT_EQ(x[3], s.homography.corners[3].residual_x_px);
    EXPECT_NE(FormatCalibrationReport(session).find("camera model self (k1 "), std::string::npos)
        << FormatCalibrationReport(session);
  }
  {
    // The same sheet again from an undistorted photo: no lens, and none of
    // the lens's residuals left behind from the first calibration.
    PhotoOptions pinhole = BarrelLens();
    pinhole.k1 = 0.0;
    const std::string flat = WriteFile(dir.File("sheet-0-flat.jpg"), PhotoBytes(pinhole, true));
    const SheetCalibrationSummary again = CalibrateSheetPhoto(writer, 0, flat, options);
    ASSERT_EQ(again.homography.camera.source, CameraModelSource::kNone);
    const h5::File file = OpenSessionFile(session);
    const h5::Group sheet = file.OpenGroup("/calibration/sheets/0");
    EXPECT_EQ(sheet.OpenGroup("camera").GetStringAttribute("source"), "none");
    EXPECT_FALSE(sheet.HasAttribute("rms_before_distortion_px"));
    const h5::Table corners = sheet.OpenDataset("corner_residuals").ReadTable();
    EXPECT_FALSE(corners.Has("residual_x_px"));
    EXPECT_TRUE(ValidateFile(session).IsValid()) << ValidateFile(session).BriefReport();
  }
  ASSERT_EQ(CalibrateSheetPhoto(writer, 0, photo, options).homography.camera.source,
            CameraModelSource::kSelf);
  // As a session calibrated before lens models: no camera group, no
  // rms_before_distortion_px, corner_residuals without the new fields.
  writer.Commit([&](h5::File& file) {
    const h5::Group sheet = file.OpenGroup("/calibration/sheets/0");
    sheet.Remove("camera");
    sheet.DeleteAttribute("rms_before_distortion_px");
    const h5::Table all = sheet.OpenDataset("corner_residuals").ReadTable();
    h5::Table old;
    old.Add("marker_id", all.Int32s("marker_id"), "1").Add("corner", all.Int32s("corner"), "1")
        .Add("image_x_px", all.Doubles("image_x_px"), "px")
        .Add("image_y_px", all.Doubles("image_y_px"), "px")
        .Add("sheet_x_mm", all.Doubles("sheet_x_mm"), "mm")
        .Add("sheet_y_mm", all.Doubles("sheet_y_mm"), "mm")
        .Add("residual_px", all.Doubles("residual_px"), "px")
        .Add("inlier", all.Int32s("inlier"), "1");
    sheet.Remove("corner_residuals");
    sheet.WriteTable("corner_residuals", old);
  });
  const ValidationReport report = ValidateFile(session);
  EXPECT_TRUE(report.IsValid()) << report.BriefReport();
  for (const auto& issue : report.issues) ADD_FAILURE() << issue.ToString();
  const std::string text = FormatCalibrationReport(session);
  EXPECT_NE(text.find("sheet 0: photo 0"), std::string::npos) << text;
  EXPECT_EQ(text.find("camera model"), std::string::npos) << text;
}

TEST(LensCalibration, ACameraFileOfAnotherResolutionIsRefusedAndNothingWritten) {
  TempDir dir;
  const std::string session = dir.File("s.h5");
  CreateSessionFile(session, {}, DefaultPlan());
  const std::string photo = WriteFile(dir.File("sheet-0.jpg"), PhotoBytes(BarrelLens()));
  PhotoOptions other = BarrelLens();
  other.width_px = 6000;
  other.height_px = 4000;
  const std::string camera_file = dir.File("camera.yaml");
  WriteCameraFile(TrueCamera(other), camera_file);
  const std::vector<std::uint8_t> before = FileBytes(session);
  CalibrateOptions options;
  options.homography.camera = ReadCameraFile(camera_file);
  SessionWriter writer(session);
  const std::string message = ErrorOf([&] { CalibrateSheetPhoto(writer, 0, photo, options); });
  EXPECT_NE(message.find("sheet-0.jpg"), std::string::npos) << message;
  EXPECT_NE(message.find("camera model of camera.yaml is for 6000 x 4000 px photos, this photo is "
                         "4500 x 3000 px"),
            std::string::npos)
      << message;
  EXPECT_EQ(FileBytes(session), before) << "the session changed";
}

TEST(LensCalibration, ADistortionTooStrongForTheMarkersIsRefusedAndNothingWritten) {
  TempDir dir;
  const std::string session = dir.File("s.h5");
  CreateSessionFile(session, {}, DefaultPlan());
  // Pincushion so strong that most markers are pushed out of the frame and
  // the rest bent out of shape (0.6 is still fitted from 8 markers).
  PhotoOptions options = BarrelLens();
  options.k1 = 5.0;
  const std::string photo = WriteFile(dir.File("sheet-0.jpg"), PhotoBytes(options));
  const std::vector<std::uint8_t> before = FileBytes(session);
  SessionWriter writer(session);
  const std::string message = ErrorOf([&] { CalibrateSheetPhoto(writer, 0, photo); });
  EXPECT_NE(message.find("sheet-0.jpg (sheet 0): found markers "), std::string::npos) << message;
  EXPECT_NE(message.find("camera calibrate"), std::string::npos) << message;
  EXPECT_EQ(FileBytes(session), before) << "the session changed";
}

}  // namespace
}  // namespace brushlab

