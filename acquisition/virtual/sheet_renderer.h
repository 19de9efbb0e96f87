#pragma once

// The virtual robot's sheets: what the brush drew (ink traces of contact
// samples) and the sheet's fiducial markers, rendered as a clean top view
// (tests: exact geometry, no camera) or as a photo taken from the side
// (perspective, lens blur, uneven lighting, paper texture, sensor noise), with
// the true homography so that calibration can be checked.
//
// Ink (paper section III.B): each trace is the union of the brush's
// footprint outlines (virtual_brush.h) swept along its samples, interpolated
// so that the sweep is continuous; a sample where the brush dwelt gets its
// footprint darkened by the profile's dwell contrast, so the final footprint
// shows darker than the body.
//
// Markers: each is drawn from its OpenCV aruco dictionary as a black square
// of side size_mm (the marker's own one-bit black border included) centred at
// (x_mm, y_mm); the white quiet zone around it is the paper. The marker
// bitmap's top row faces +y (away from the operator), so cv::aruco's corner 0
// is the marker's (-x, +y) corner, then (+x, +y), (+x, -y), (-x, -y).
//
// Pixel convention (OpenCV's): pixel (column c, row r) has its centre at
// image coordinates (c, r). Images are row-major with row 0 at the top.

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "acquisition/virtual/brush_profile.h"
#include "datasets/session.h"
#include "imaging/photo_io.h"

namespace brushlab {

// The brush touching the paper at one instant.
struct ContactSample {
  // Vertical projection of the tool point, sheet frame, mm.
  double x_mm = 0.0;
  double y_mm = 0.0;
  // Insertion depth d (< 0: not touching, nothing drawn), mm.
  double pressure_mm = 0.0;
  double inclination_deg = 0.0;
  // Direction of travel (the footprint's +v), sheet frame, 0 = +x,
  // counter-clockwise, deg.
  double heading_deg = 90.0;
  // How long the brush stayed still here, s (0 while moving).
  double dwell_s = 0.0;
};

// One contact run: from touching down to lifting off.
struct InkTrace {
  // The planned stroke it belongs to (-1: none).
  int stroke = -1;
  std::vector<ContactSample> samples;
};

// The clean top view: sheet frame to pixels by px_per_mm, y up -> row 0 at
// the top (y = height_mm). Paper 255, stroke body 255 * body_transmittance,
// the dwell footprint darker, markers 0; no texture, blur or noise.
struct TopViewOptions {
  double px_per_mm = 20.0;
  // Seed of the ink's mottled drying (BrushInk::dwell_mottle).
  std::uint64_t seed = 1;

  void Check() const;
};

// The camera and what it adds. The camera stands on the operator's side by
// default, looking at the sheet's centre from `tilt_deg` off the vertical. By
// default it is a pinhole on flat paper, so that a homography maps the sheet
// exactly; lens distortion and cockled paper bend that mapping (PhotoGeometry
// below is its truth).
struct PhotoOptions {
  // Image size, px (default 24 MP, 3:2).
  int width_px = 6000;
  int height_px = 4000;
  // Lens focal length and sensor width, mm (APS-C).
  double focal_length_mm = 35.0;
  double sensor_width_mm = 23.5;
  // Angle between the optical axis and the sheet's normal, deg, in [0, 75].
  double tilt_deg = 30.0;
  // Where the camera stands, seen from the sheet's centre, sheet frame, deg
  // (-90 = the operator's side, -y).
  double azimuth_deg = -90.0;
  // Rotation of the camera about its optical axis, deg.
  double roll_deg = 1.0;
  // Lens distortion in OpenCV's model (radial k1, k2, k3, tangential p1, p2,
  // unitless, on normalised image coordinates: principal point at the image
  // centre, focal length focal_length_mm * width_px / sensor_width_mm in px);
  // all 0 = a pinhole. k1 < 0 is barrel distortion.
  double k1 = 0.0;
  double k2 = 0.0;
  double k3 = 0.0;
  double p1 = 0.0;
  double p2 = 0.0;
  // Cockled paper: every sheet point raised by a smooth height field, the
  // mean of three plane waves of this wavelength at 60 deg to each other
  // (orientation and phases from `seed`), its peak height
  // `cockle_amplitude_mm` (0 = flat paper), mm. The paper's stretch (second
  // order in the slope) is neglected.
  double cockle_amplitude_mm = 0.0;
  double cockle_wavelength_mm = 80.0;
  // Camera centre to the sheet's centre, mm; 0 = as close as keeps the whole
  // sheet in the frame with `margin_fraction` of the image free on each side.
  double distance_mm = 0.0;
  double margin_fraction = 0.04;
  // Resolution the ink is rendered at before the camera sees it, px/mm;
  // 0 = the photo's finest resolution on the sheet.
  double ink_px_per_mm = 0.0;
  // Gaussian lens blur, photo px (the ink's bleed is added to it).
  double blur_sigma_px = 1.0;
  // Point-spread function beyond the Gaussian, convolved with it: a defocus
  // disc of this radius (photo px, 0 = none) and a straight motion smear of
  // this length (photo px, 0 = none) along motion_deg (image x to the right,
  // y up).
  double defocus_radius_px = 0.0;
  double motion_length_px = 0.0;
  double motion_deg = 0.0;
  // The sensor integrates light over each pixel. 1: the photo samples the
  // blurred ink at pixel centres (a blur of a pixel or more hides the
  // difference). 2..4: the ink is rendered this many times finer than the
  // photo's finest resolution and the Gaussian blur and the pixel's area (its
  // footprint at the sheet's centre) are applied there before sampling: the
  // sharp photo's edges are those of a real sensor, not of the ink raster.
  int sensor_supersampling = 1;
  // Lighting: brightness lost in the image corners (vignette), the relative
  // brightness change across the image and its direction (deg, image x to
  // the right, y up).
  double vignette = 0.25;
  double light_gradient = 0.15;
  double light_gradient_deg = 60.0;
  // Relative standard deviation of the paper's fibre texture.
  double paper_texture = 0.03;
  // Sensor noise, standard deviation in 8-bit levels.
  double noise_sigma = 2.5;
  // Levels of the paper, of black and of the table around the sheet under
  // full light, 0..255.
  double paper_level = 228.0;
  double black_level = 14.0;
  double table_level = 70.0;
  // RGB (warm paper) or grey.
  bool color = true;
  // How the photo is to be stored: EncodePhoto(image, format, jpeg_quality).
  PhotoFormat format = PhotoFormat::kJpeg;
  int jpeg_quality = 92;
  // Seed of the paper texture, the ink's unevenness and the noise: the same seed gives the
  // same photo.
  std::uint64_t seed = 1;

  void Check() const;
};

struct RenderedPhoto {
  // 8-bit grey or RGB (datasets/session.h Image8).
  Image8 image;
  // The true homography, sheet mm -> photo pixels (row-major 3x3, pixel
  // centres at integer coordinates): p ~ H (x_mm, y_mm, 1). With a lens or
  // cockled paper, the pinhole's on flat paper: the ideal pixel before the
  // lens (PhotoGeometry maps exactly).
  std::array<double, 9> photo_from_sheet{};
  // The true lens: camera matrix (row-major 3x3, px) and OpenCV distortion
  // coefficients (k1, k2, p1, p2, k3); zero distortion for a pinhole.
  std::array<double, 9> camera_matrix{};
  std::array<double, 5> distortion{};
};

// The geometry of a photo of one sheet, exactly as RenderSheetPhoto renders
// it: camera pose, lens and cockled paper. Tests take it as the truth.
class PhotoGeometry {
 public:
  // Throws brushlab::Error for invalid options or a sheet that does not fit.
  PhotoGeometry(const SheetPlan& sheet, const PhotoOptions& options);

  // Where the sheet point (x_mm, y_mm), raised to the paper's height, is
  // seen in the photo, px (pixel centres at integer coordinates).
  void PhotoPoint(double x_mm, double y_mm, double* col, double* row) const;
  // The sheet point seen at photo pixel (col, row); false where none is (the
  // ray misses the paper's plane or the lens cannot be inverted there).
  bool SheetPoint(double col, double row, double* x_mm, double* y_mm) const;
  // The paper's height at a sheet point, mm (0 on flat paper).
  double PaperHeight(double x_mm, double y_mm) const;
  // Ideal (pinhole) pixel -> photo pixel through the lens, and back (false
  // where the inversion fails).
  void Distort(double col, double row, double* out_col, double* out_row) const;
  bool Undistort(double col, double row, double* out_col, double* out_row) const;
  // True without lens distortion and cockling: a homography maps exactly.
  bool IsPinholeOnFlatPaper() const;

  const std::array<double, 9>& photo_from_sheet() const { return photo_from_sheet_; }
  const std::array<double, 9>& camera_matrix() const { return camera_matrix_; }
  // OpenCV order: k1, k2, p1, p2, k3.
  const std::array<double, 5>& distortion() const { return distortion_; }

 private:
  std::array<double, 9> photo_from_sheet_{};
  std::array<double, 9> camera_matrix_{};
  std::array<double, 5> distortion_{};
  // Rows: the camera's x, y, z axes in the sheet frame; its centre, mm.
  std::array<double, 9> rotation_{};
  std::array<double, 3> centre_{};
  // Cockle: peak height, mm; wavenumber, rad/mm; the waves' directions and
  // phases.
  double cockle_amplitude_mm_ = 0.0;
  double cockle_wavenumber_ = 0.0;
  std::array<double, 3> wave_dx_{}, wave_dy_{}, wave_phase_{};
};

// The clean top view of a sheet.
RenderedPhoto RenderTopView(const SheetPlan& sheet, const std::vector<InkTrace>& traces,
                            const BrushProfile& profile, const TopViewOptions& options = {});

// A photo of a sheet. Deterministic for a given options.seed.
RenderedPhoto RenderSheetPhoto(const SheetPlan& sheet, const std::vector<InkTrace>& traces,
                               const BrushProfile& profile, const PhotoOptions& options = {});

// A photo of any flat target (a calibration board): `target` is its grey
// top view at `px_per_mm`, row 0 at the target's top, the target's frame as a
// sheet's (x right, y up, origin at the lower-left corner). The same camera,
// lens and light as RenderSheetPhoto; no ink.
RenderedPhoto RenderPlanarTargetPhoto(const Image8& target, double px_per_mm,
                                      const PhotoOptions& options = {});

// The camera alone: the homography RenderSheetPhoto uses for this sheet (the
// pinhole's, on flat paper).
std::array<double, 9> PhotoFromSheet(const SheetPlan& sheet, const PhotoOptions& options);

// Applies a row-major homography to a point.
void ApplyHomography(const std::array<double, 9>& h, double x, double y, double* out_x,
                     double* out_y);

}  // namespace brushlab
