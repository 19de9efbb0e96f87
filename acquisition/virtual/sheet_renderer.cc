#include "acquisition/virtual/sheet_renderer.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <sstream>

#include <opencv2/aruco.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "acquisition/virtual/ink_effects.h"
#include "acquisition/virtual/photo_optics.h"
#include "acquisition/virtual/virtual_brush.h"
#include "datasets/error.h"
#include "datasets/marker_dictionary.h"

namespace brushlab {
namespace {

constexpr double kRad = std::numbers::pi / 180.0;
// Fixed-point bits of polygon vertices (exact in the hull computation).
constexpr int kShift = 8;
constexpr double kOne = 1 << kShift;
// Outline points of a footprint in the swept body (the dwell footprint uses
// the full truth resolution, 256).
constexpr int kBodyOutlinePoints = 72;
// The sweep is a chain of convex hulls of consecutive footprints; these bound
// how much the footprint may change from one to the next.
constexpr double kMaxStepPressureMm = 0.25;
constexpr double kMaxStepInclinationDeg = 1.0;
constexpr double kMaxStepHeadingDeg = 2.0;
constexpr double kMaxStepTravelMm = 3.0;
// How far dropped samples may lie from the straight interpolation between the
// samples kept, mm (and mm of pressure).
constexpr double kSampleTolerance = 0.02;

using Matrix3 = std::array<double, 9>;

Matrix3 Multiply(const Matrix3& a, const Matrix3& b) {
  Matrix3 c{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      for (int k = 0; k < 3; ++k) c[i * 3 + j] += a[i * 3 + k] * b[k * 3 + j];
    }
  }
  return c;
}

// The raster of the sheet: pixel (c, r) centred at sheet point
// ((c + 0.5) / s, height - (r + 0.5) / s).
struct SheetRaster {
  double px_per_mm = 10.0;
  double height_mm = 0.0;

  double Col(double x_mm) const { return x_mm * px_per_mm - 0.5; }
  double Row(double y_mm) const { return (height_mm - y_mm) * px_per_mm - 0.5; }
  cv::Point Fixed(double x_mm, double y_mm) const {
    return {static_cast<int>(std::lround(Col(x_mm) * kOne)),
            static_cast<int>(std::lround(Row(y_mm) * kOne))};
  }
  // raster pixel <- sheet mm, and back.
  Matrix3 FromSheet() const {
    return {px_per_mm, 0.0, -0.5, 0.0, -px_per_mm, height_mm * px_per_mm - 0.5, 0.0, 0.0, 1.0};
  }
  Matrix3 ToSheet() const {
    return {1.0 / px_per_mm, 0.0,  0.5 / px_per_mm, 0.0, -1.0 / px_per_mm,
            height_mm - 0.5 / px_per_mm, 0.0, 0.0, 1.0};
  }
};

// The shared table's id, checked against OpenCV's enumeration.
cv::aruco::PREDEFINED_DICTIONARY_NAME DictionaryByName(const std::string& name) {
  static_assert(cv::aruco::DICT_4X4_50 == 0 && cv::aruco::DICT_7X7_1000 == 15 &&
                    cv::aruco::DICT_ARUCO_ORIGINAL == 16,
                "datasets/marker_dictionary.cc follows cv::aruco's numbering");
  return static_cast<cv::aruco::PREDEFINED_DICTIONARY_NAME>(FindMarkerDictionary(name).opencv_id);
}

// Markers: each cell of the marker's bitmap (one pixel per bit, border
// included) covers size/(n+2) mm; a raster pixel takes the value of the cell
// its centre falls in, so edges are placed to the raster's sampling.
void DrawMarkers(const SheetPlan& sheet, const SheetRaster& raster, cv::Mat* canvas) {
  if (sheet.markers.empty()) return;
  const cv::Ptr<cv::aruco::Dictionary> dictionary =
      cv::aruco::getPredefinedDictionary(DictionaryByName(sheet.dictionary));
  const int cells = dictionary->markerSize + 2;
  for (const Marker& marker : sheet.markers) {
    if (marker.id < 0 || marker.id >= dictionary->bytesList.rows) {
      throw Error("sheet: marker id " + std::to_string(marker.id) + " is not in " +
                  sheet.dictionary);
    }
    if (!(marker.size_mm > 0.0)) {
      throw Error("sheet: marker " + std::to_string(marker.id) + " has no size");
    }
    cv::Mat bits;
    dictionary->drawMarker(marker.id, cells, bits, 1);
    const double x0 = marker.x_mm - marker.size_mm / 2;
    const double y1 = marker.y_mm + marker.size_mm / 2;
    const double cell_mm = marker.size_mm / cells;
    const int c_lo = std::max(0, static_cast<int>(std::floor(raster.Col(x0))));
    const int c_hi = std::min(canvas->cols - 1,
                              static_cast<int>(std::ceil(raster.Col(x0 + marker.size_mm))));
    const int r_lo = std::max(0, static_cast<int>(std::floor(raster.Row(y1))));
    const int r_hi = std::min(canvas->rows - 1,
                              static_cast<int>(std::ceil(raster.Row(y1 - marker.size_mm))));
    for (int r = r_lo; r <= r_hi; ++r) {
      const double y = raster.height_mm - (r + 0.5) / raster.px_per_mm;
      const double bit_row = (y1 - y) / cell_mm;
      if (bit_row < 0.0 || bit_row >= cells) continue;
      std::uint8_t* row = canvas->ptr<std::uint8_t>(r);
      const std::uint8_t* bit = bits.ptr<std::uint8_t>(static_cast<int>(bit_row));
      for (int c = c_lo; c <= c_hi; ++c) {
        const double x = (c + 0.5) / raster.px_per_mm;
        const double bit_col = (x - x0) / cell_mm;
        if (bit_col < 0.0 || bit_col >= cells) continue;
        row[c] = bit[static_cast<int>(bit_col)] ? 255 : 0;
      }
    }
  }
}

// Ink by the share of each pixel the polygon covers (vertices in fixed
// point, kShift bits; even-odd rule): a raster that only fills the pixels
// whose centres lie inside puts every straight edge on the pixel grid, up to
// half a pixel (at the photo's resolution, about 0.035 mm) from where the
// brush put it, by an amount that depends on where the sheet lies under the
// raster: a bias per stroke that no calibration can remove. The share is
// exact across each of kCoverageSubrows lines per pixel row (a horizontal
// edge is placed to 1/(2 kCoverageSubrows) px). cv::fillPoly also draws the
// edges, which fills pixels up to ~0.7 px outside.
constexpr int kCoverageSubrows = 16;

class CoverageFiller {
 public:
  // How the polygon's ink meets what is there: kUnion for the overlapping
  // hulls of one swept body (coincident edges must not add up: the darker of
  // the two), kOver for a dwell footprint laid on its own body (its
  // darkening below the body level, by its share: exact where the body
  // covers the pixel at least as much).
  enum class Mode { kUnion, kOver };

  void Fill(const std::vector<cv::Point>& polygon, std::uint8_t value, Mode mode, std::uint8_t body,
            cv::Mat* canvas) {
    const std::size_t n = polygon.size();
    if (n < 3) return;
    double y_lo = std::numeric_limits<double>::infinity(), y_hi = -y_lo;
    double x_lo = y_lo, x_hi = -y_lo;
    for (const cv::Point& p : polygon) {
      y_lo = std::min(y_lo, p.y / kOne), y_hi = std::max(y_hi, p.y / kOne);
      x_lo = std::min(x_lo, p.x / kOne), x_hi = std::max(x_hi, p.x / kOne);
    }
    // Pixel (c, r) covers [c - 0.5, c + 0.5] x [r - 0.5, r + 0.5].
    const int r0 = std::max(0, static_cast<int>(std::floor(y_lo + 0.5)));
    const int r1 = std::min(canvas->rows - 1, static_cast<int>(std::floor(y_hi + 0.5)));
    const int c0 = std::max(0, static_cast<int>(std::floor(x_lo + 0.5)));
    const int c1 = std::min(canvas->cols - 1, static_cast<int>(std::floor(x_hi + 0.5)));
    if (r1 < r0 || c1 < c0) return;
    const int rows = r1 - r0 + 1, cols = c1 - c0 + 1;
    // Sub-row j of the tile lies at y = r0 - 0.5 + (j + 0.5) / S.
    const int subrows = rows * kCoverageSubrows;
    crossings_.clear();
    for (std::size_t i = 0; i < n; ++i) {
      const cv::Point& a = polygon[i];
      const cv::Point& b = polygon[(i + 1) % n];
      if (a.y == b.y) continue;
      const double ya = a.y / kOne, yb = b.y / kOne;
      const double xa = a.x / kOne, xb = b.x / kOne;
      const double lo = std::min(ya, yb), hi = std::max(ya, yb);
      const auto index = [&](double y) { return (y - r0 + 0.5) * kCoverageSubrows - 0.5; };
      const int j0 = std::max(0, static_cast<int>(std::ceil(index(lo))));
      const int j1 = std::min(subrows - 1, static_cast<int>(std::ceil(index(hi))) - 1);
      const double slope = (xb - xa) / (yb - ya);
      for (int j = j0; j <= j1; ++j) {
        const double y = r0 - 0.5 + (j + 0.5) / kCoverageSubrows;
        crossings_.push_back({j, xa + (y - ya) * slope});
      }
    }
    std::sort(crossings_.begin(), crossings_.end(), [](const Crossing& p, const Crossing& q) {
      return p.subrow < q.subrow || (p.subrow == q.subrow && p.x < q.x);
    });
    // Per pixel row: the partial pixels' shares directly, the fully covered
    // runs as differences (summed once per row).
    cover_.assign(static_cast<std::size_t>(cols + 1), 0.0f);
    const float w = 1.0f / kCoverageSubrows;
    std::size_t i = 0;
    for (int row = 0; row < rows; ++row) {
      std::fill(cover_.begin(), cover_.end(), 0.0f);
      delta_.assign(static_cast<std::size_t>(cols + 1), 0.0f);
      int used_lo = cols, used_hi = -1;
      const int j_end = (row + 1) * kCoverageSubrows;
      while (i < crossings_.size() && crossings_[i].subrow < j_end) {
        if (i + 1 >= crossings_.size() || crossings_[i + 1].subrow != crossings_[i].subrow) {
          ++i;  // cannot happen for a closed polygon
          continue;
        }
        const double left = std::max(crossings_[i].x - c0, -0.5);
        const double right = std::min(crossings_[i + 1].x - c0, cols - 0.5);
        i += 2;
        if (!(right > left)) continue;
        const int a = static_cast<int>(std::floor(left + 0.5));
        const int b = std::min(cols - 1, static_cast<int>(std::floor(right + 0.5)));
        used_lo = std::min(used_lo, a), used_hi = std::max(used_hi, b);
        if (a == b) {
          cover_[a] += w * static_cast<float>(right - left);
          continue;
        }
        cover_[a] += w * static_cast<float>(a + 0.5 - left);
        cover_[b] += w * static_cast<float>(right - (b - 0.5));
        delta_[a + 1] += w;
        delta_[b] -= w;
      }
      if (used_hi < used_lo) continue;
      std::uint8_t* out = canvas->ptr<std::uint8_t>(r0 + row) + c0;
      float run = 0.0f;
      for (int c = used_lo; c <= used_hi; ++c) {
        run += delta_[c];
        const float share = std::min(1.0f, cover_[c] + run);
        if (share <= 0.0f) continue;
        Composite(share, value, mode, body, &out[c]);
      }
    }
  }

 private:
  static void Composite(float share, std::uint8_t value, Mode mode, std::uint8_t body, std::uint8_t* pixel) {
    const float old = *pixel;
    float next = old;
    if (mode == Mode::kUnion) {
      next = std::min(old, 255.0f - share * (255.0f - value));
    } else {
      next = std::max(old - share * (static_cast<float>(body) - value), std::min(old, static_cast<float>(value)));
      next = std::min(next, old);
    }
    *pixel = static_cast<std::uint8_t>(std::clamp(std::lround(next), 0L, 255L));
  }

  struct Crossing {
    int subrow;
    double x;
  };
  std::vector<Crossing> crossings_;
  std::vector<float> cover_, delta_;
};

// A brush state along a trace.
struct BrushState {
  double x = 0, y = 0, d = 0, theta = 0, heading = 0;
};

double HeadingDelta(double from_deg, double to_deg) {
  double delta = std::fmod(to_deg - from_deg, 360.0);
  if (delta > 180.0) delta -= 360.0;
  if (delta < -180.0) delta += 360.0;
  return delta;
}

BrushState StateOf(const ContactSample& s) {
  return {s.x_mm, s.y_mm, s.pressure_mm, s.inclination_deg, s.heading_deg};
}

BrushState Lerp(const BrushState& a, const BrushState& b, double t) {
  return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y), a.d + t * (b.d - a.d),
          a.theta + t * (b.theta - a.theta), a.heading + t * HeadingDelta(a.heading, b.heading)};
}

// How many hull steps the change from a to b needs.
int StepsBetween(const BrushState& a, const BrushState& b) {
  const double n = std::max({std::abs(b.d - a.d) / kMaxStepPressureMm,
                             std::abs(b.theta - a.theta) / kMaxStepInclinationDeg,
                             std::abs(HeadingDelta(a.heading, b.heading)) / kMaxStepHeadingDeg,
                             std::hypot(b.x - a.x, b.y - a.y) / kMaxStepTravelMm});
  return std::max(1, static_cast<int>(std::ceil(n - 1e-9)));
}

// The states the sweep is drawn through: the samples that straight
// interpolation cannot stand in for (a dense trace from the controller is
// thinned), then each gap subdivided so that footprints change little.
std::vector<BrushState> SweepStates(const std::vector<ContactSample>& run) {
  std::vector<std::size_t> keys = {0};
  for (std::size_t j = 2; j < run.size(); ++j) {
    const std::size_t i = keys.back();
    const BrushState a = StateOf(run[i]);
    const BrushState b = StateOf(run[j]);
    bool ok = StepsBetween(a, b) == 1 && run[j - 1].dwell_s <= 0.0;
    for (std::size_t k = i + 1; ok && k < j; ++k) {
      const double t = static_cast<double>(k - i) / static_cast<double>(j - i);
      const BrushState m = Lerp(a, b, t);
      const BrushState& s = StateOf(run[k]);
      ok = std::hypot(s.x - m.x, s.y - m.y) <= kSampleTolerance &&
           std::abs(s.d - m.d) <= kSampleTolerance &&
           std::abs(s.theta - m.theta) <= 0.1 && std::abs(HeadingDelta(m.heading, s.heading)) <= 0.2;
    }
    if (!ok) keys.push_back(j - 1);
  }
  if (run.size() > 1) keys.push_back(run.size() - 1);

  std::vector<BrushState> states = {StateOf(run[keys[0]])};
  for (std::size_t k = 1; k < keys.size(); ++k) {
    const BrushState a = StateOf(run[keys[k - 1]]);
    const BrushState b = StateOf(run[keys[k]]);
    const int n = StepsBetween(a, b);
    for (int i = 1; i <= n; ++i) states.push_back(Lerp(a, b, static_cast<double>(i) / n));
  }
  return states;
}

// A footprint outline placed on the sheet, in fixed-point raster pixels.
std::vector<cv::Point> PlacedOutline(const BrushProfile& profile, const BrushState& s,
                                     int num_points, const SheetRaster& raster) {
  const std::vector<Point2> outline =
      FootprintOutline(profile, s.d, s.theta, num_points);
  // +v along the heading, +u to its right.
  const double c = std::cos(s.heading * kRad);
  const double n = std::sin(s.heading * kRad);
  std::vector<cv::Point> placed;
  placed.reserve(outline.size());
  for (const Point2& p : outline) {
    placed.push_back(raster.Fixed(s.x + p.u * n + p.v * c, s.y - p.u * c + p.v * n));
  }
  return placed;
}

std::uint8_t Level(double brightness) {
  return static_cast<std::uint8_t>(std::clamp(std::lround(brightness * 255.0), 0L, 255L));
}

void CheckSample(const ContactSample& s, int stroke) {
  if (!std::isfinite(s.x_mm) || !std::isfinite(s.y_mm) || !std::isfinite(s.pressure_mm) ||
      !std::isfinite(s.inclination_deg) || !std::isfinite(s.heading_deg) ||
      !std::isfinite(s.dwell_s) || s.dwell_s < 0.0) {
    throw Error("ink trace of stroke " + std::to_string(stroke) +
                ": a sample has a non-finite value or a negative dwell");
  }
  if (s.pressure_mm >= 0.0 && !(s.inclination_deg >= 0.0 && s.inclination_deg < 90.0)) {
    throw Error("ink trace of stroke " + std::to_string(stroke) + ": inclination " +
                std::to_string(s.inclination_deg) + " deg is outside [0, 90)");
  }
}

// The sheet's brightness before any camera: paper 255, ink and markers
// darker. `seed`: of the ink's effects (ink_effects.h).
cv::Mat RenderInk(const SheetPlan& sheet, const std::vector<InkTrace>& traces,
                  const BrushProfile& profile, double px_per_mm, std::uint64_t seed) {
  if (!(sheet.width_mm > 0.0) || !(sheet.height_mm > 0.0)) {
    throw Error("sheet: width and height must be > 0");
  }
  profile.Check();
  const SheetRaster raster{px_per_mm, sheet.height_mm};
  const int cols = static_cast<int>(std::ceil(sheet.width_mm * px_per_mm - 1e-9));
  const int rows = static_cast<int>(std::ceil(sheet.height_mm * px_per_mm - 1e-9));
  cv::Mat canvas(rows, cols, CV_8UC1, cv::Scalar(255));

  const BrushInk& ink = profile.ink;
  const std::uint8_t body = Level(ink.body_transmittance);
  struct Dwell {
    double brightness;
    std::vector<cv::Point> outline;
  };
  std::vector<Dwell> dwells;
  std::vector<cv::Point> hull;
  CoverageFiller filler;
  using Mode = CoverageFiller::Mode;
  for (const InkTrace& trace : traces) {
    for (const ContactSample& s : trace.samples) CheckSample(s, trace.stroke);
    // Contact runs: consecutive samples with d >= 0.
    std::size_t begin = 0;
    while (begin < trace.samples.size()) {
      if (trace.samples[begin].pressure_mm < 0.0) {
        ++begin;
        continue;
      }
      std::size_t end = begin;
      while (end < trace.samples.size() && trace.samples[end].pressure_mm >= 0.0) ++end;
      const std::vector<ContactSample> run(trace.samples.begin() + begin,
                                           trace.samples.begin() + end);
      const std::vector<BrushState> states = SweepStates(run);
      std::vector<cv::Point> previous = PlacedOutline(profile, states[0], kBodyOutlinePoints, raster);
      if (states.size() == 1) filler.Fill(previous, body, Mode::kUnion, body, &canvas);
      for (std::size_t i = 1; i < states.size(); ++i) {
        std::vector<cv::Point> current = PlacedOutline(profile, states[i], kBodyOutlinePoints, raster);
        std::vector<cv::Point> both = previous;
        both.insert(both.end(), current.begin(), current.end());
        cv::convexHull(both, hull);
        filler.Fill(hull, body, Mode::kUnion, body, &canvas);
        previous = std::move(current);
      }
      for (const ContactSample& s : run) {
        if (s.dwell_s <= 0.0) continue;
        const double darkening =
            ink.dwell_contrast * -std::expm1(-s.dwell_s / ink.dwell_time_constant_s);
        dwells.push_back({ink.body_transmittance * (1.0 - darkening),
                          PlacedOutline(profile, StateOf(s), 256, raster)});
      }
      begin = end;
    }
  }
  // Darker last, so that where footprints overlap the darkest wins.
  std::stable_sort(dwells.begin(), dwells.end(),
                   [](const Dwell& a, const Dwell& b) { return a.brightness > b.brightness; });
  for (const Dwell& dwell : dwells) {
    filler.Fill(dwell.outline, Level(dwell.brightness), Mode::kOver, body, &canvas);
  }
  ApplyInkEffects(ink, px_per_mm, body, seed, &canvas);
  DrawMarkers(sheet, raster, &canvas);
  return canvas;
}

Image8 ToImage8(const cv::Mat& mat) {
  Image8 image;
  image.height = static_cast<std::uint64_t>(mat.rows);
  image.width = static_cast<std::uint64_t>(mat.cols);
  image.channels = static_cast<std::uint64_t>(mat.channels());
  const std::size_t row_bytes = static_cast<std::size_t>(mat.cols) * mat.channels();
  image.pixels.resize(row_bytes * mat.rows);
  for (int r = 0; r < mat.rows; ++r) {
    std::memcpy(image.pixels.data() + row_bytes * r, mat.ptr(r), row_bytes);
  }
  return image;
}

// ---------------------------------------------------------------- camera --

struct Camera {
  double f_px = 0.0;
  double cx = 0.0, cy = 0.0;
  // Rows: the camera's x (image right), y (image down), z (optical axis) in
  // the sheet frame.
  std::array<double, 9> rotation{};
  std::array<double, 3> centre{};

  Matrix3 PhotoFromSheet() const {
    const auto& r = rotation;
    // t = -R C; H = K [r1 r2 t] for points on z = 0.
    std::array<double, 3> t{};
    for (int i = 0; i < 3; ++i) {
      t[i] = -(r[i * 3 + 0] * centre[0] + r[i * 3 + 1] * centre[1] + r[i * 3 + 2] * centre[2]);
    }
    const Matrix3 rt = {r[0], r[1], t[0], r[3], r[4], t[1], r[6], r[7], t[2]};
    const Matrix3 k = {f_px, 0.0, cx, 0.0, f_px, cy, 0.0, 0.0, 1.0};
    return Multiply(k, rt);
  }
};

std::array<double, 3> Cross(const std::array<double, 3>& a, const std::array<double, 3>& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

Camera MakeCamera(const SheetPlan& sheet, const PhotoOptions& o, double distance_mm) {
  Camera camera;
  camera.f_px = o.focal_length_mm * o.width_px / o.sensor_width_mm;
  camera.cx = 0.5 * (o.width_px - 1);
  camera.cy = 0.5 * (o.height_px - 1);
  const double t = o.tilt_deg * kRad;
  const double az = o.azimuth_deg * kRad;
  const std::array<double, 3> toward_camera = {std::sin(t) * std::cos(az),
                                               std::sin(t) * std::sin(az), std::cos(t)};
  const std::array<double, 3> z = {-toward_camera[0], -toward_camera[1], -toward_camera[2]};
  const std::array<double, 3> x0 = {-std::sin(az), std::cos(az), 0.0};
  const std::array<double, 3> y0 = Cross(z, x0);
  const double roll = o.roll_deg * kRad;
  std::array<double, 3> x{}, y{};
  for (int i = 0; i < 3; ++i) {
    x[i] = std::cos(roll) * x0[i] + std::sin(roll) * y0[i];
    y[i] = -std::sin(roll) * x0[i] + std::cos(roll) * y0[i];
  }
  camera.rotation = {x[0], x[1], x[2], y[0], y[1], y[2], z[0], z[1], z[2]};
  for (int i = 0; i < 3; ++i) {
    const double target = i == 0 ? sheet.width_mm / 2 : i == 1 ? sheet.height_mm / 2 : 0.0;
    camera.centre[i] = target + distance_mm * toward_camera[i];
  }
  return camera;
}

std::array<std::array<double, 2>, 4> SheetCorners(const SheetPlan& sheet) {
  return {{{0.0, 0.0}, {sheet.width_mm, 0.0}, {sheet.width_mm, sheet.height_mm},
           {0.0, sheet.height_mm}}};
}

bool SheetFits(const SheetPlan& sheet, const PhotoOptions& o, double distance_mm) {
  const Matrix3 h = MakeCamera(sheet, o, distance_mm).PhotoFromSheet();
  const double mx = o.margin_fraction * o.width_px;
  const double my = o.margin_fraction * o.height_px;
  for (const auto& [x, y] : SheetCorners(sheet)) {
    const double w = h[6] * x + h[7] * y + h[8];
    if (!(w > 1e-9)) return false;
    const double u = (h[0] * x + h[1] * y + h[2]) / w;
    const double v = (h[3] * x + h[4] * y + h[5]) / w;
    if (u < mx - 0.5 || u > o.width_px - 0.5 - mx || v < my - 0.5 || v > o.height_px - 0.5 - my) {
      return false;
    }
  }
  return true;
}

double CameraDistance(const SheetPlan& sheet, const PhotoOptions& o) {
  if (o.distance_mm > 0.0) return o.distance_mm;
  double lo = 1.0, hi = 1e7;
  if (!SheetFits(sheet, o, hi)) throw Error("photo: the sheet does not fit in the frame");
  for (int i = 0; i < 100 && hi / lo > 1.0 + 1e-9; ++i) {
    const double mid = std::sqrt(lo * hi);
    (SheetFits(sheet, o, mid) ? hi : lo) = mid;
  }
  return hi;
}

// The homography's local scale at a sheet point, px per mm: the largest
// singular value of its Jacobian and the geometric mean of both.
struct Scale {
  double largest = 0.0;
  double mean = 0.0;
};
Scale LocalScale(const Matrix3& h, double x, double y) {
  const double w = h[6] * x + h[7] * y + h[8];
  const double u = (h[0] * x + h[1] * y + h[2]) / w;
  const double v = (h[3] * x + h[4] * y + h[5]) / w;
  const double a = (h[0] - u * h[6]) / w, b = (h[1] - u * h[7]) / w;
  const double c = (h[3] - v * h[6]) / w, d = (h[4] - v * h[7]) / w;
  const double det = std::abs(a * d - b * c);
  const double s1 = a * a + b * b + c * c + d * d;
  const double s2 = std::sqrt(std::max(0.0, s1 * s1 - 4.0 * det * det));
  return {std::sqrt(0.5 * (s1 + s2)), std::sqrt(det)};
}

// The Jacobian (row-major 2x2) of photo pixels by ink raster pixels at the
// sheet's centre (the raster's rows run down the sheet's y).
std::array<double, 4> PhotoFromRasterJacobian(const Matrix3& h, const SheetPlan& sheet,
                                              double px_per_mm) {
  const double x = sheet.width_mm / 2, y = sheet.height_mm / 2;
  const double w = h[6] * x + h[7] * y + h[8];
  const double u = (h[0] * x + h[1] * y + h[2]) / w;
  const double v = (h[3] * x + h[4] * y + h[5]) / w;
  const double a = (h[0] - u * h[6]) / w, b = (h[1] - u * h[7]) / w;
  const double c = (h[3] - v * h[6]) / w, d = (h[4] - v * h[7]) / w;
  return {a / px_per_mm, -b / px_per_mm, c / px_per_mm, -d / px_per_mm};
}

// The largest scale of the homography over the sheet, px per mm.
double FinestScale(const Matrix3& h, const SheetPlan& sheet) {
  double finest = 0.0;
  for (int i = 0; i <= 4; ++i) {
    for (int j = 0; j <= 4; ++j) {
      finest = std::max(finest,
                        LocalScale(h, sheet.width_mm * i / 4.0, sheet.height_mm * j / 4.0).largest);
    }
  }
  return finest;
}

// A fast deterministic generator for the sensor noise (xorshift64*).
class NoiseSource {
 public:
  NoiseSource(std::uint64_t seed, double sigma) : state_(Mix(seed) | 1) {
    cv::RNG rng(Mix(seed ^ 0x9E3779B97F4A7C15ULL));
    for (float& value : table_) value = static_cast<float>(rng.gaussian(sigma));
  }
  // Four noise values from one draw.
  void Next4(float* out) {
    state_ ^= state_ >> 12;
    state_ ^= state_ << 25;
    state_ ^= state_ >> 27;
    const std::uint64_t bits = state_ * 0x2545F4914F6CDD1DULL;
    out[0] = table_[bits & 0xFFF];
    out[1] = table_[(bits >> 16) & 0xFFF];
    out[2] = table_[(bits >> 32) & 0xFFF];
    out[3] = table_[(bits >> 48) & 0xFFF];
  }

 private:
  static std::uint64_t Mix(std::uint64_t z) {
    z += 0x9E3779B97F4A7C15ULL;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  std::uint64_t state_;
  std::array<float, 4096> table_;
};

// Smooth zero-mean unit-variance noise: white noise blurred by sigma (px).
cv::Mat SmoothNoise(cv::RNG* rng, int rows, int cols, double sigma) {
  cv::Mat noise(rows, cols, CV_32F);
  rng->fill(noise, cv::RNG::NORMAL, 0.0, 1.0);
  if (sigma > 0.0) cv::GaussianBlur(noise, noise, cv::Size(0, 0), sigma, sigma, cv::BORDER_REFLECT);
  cv::Scalar mean, stddev;
  cv::meanStdDev(noise, mean, stddev);
  noise = (noise - mean[0]) / std::max(stddev[0], 1e-12);
  return noise;
}

// One stretch of a photo row: light * (black + (top - black) * reflectance)
// + noise, per channel, rounded and clamped to 8 bits.
template <int kChannels>
void ComposeRow(int begin, int end, const float* light, const float* reflectance,
                const float* noise, const std::array<float, 3>& black,
                const std::array<float, 3>& top, float reflectance_scale, std::uint8_t* out) {
  for (int c = begin; c < end; ++c) {
    const float ref = std::min(1.0f, reflectance[c] * reflectance_scale);
    for (int k = 0; k < kChannels; ++k) {
      const float value =
          light[c] * (black[k] + (top[k] - black[k]) * ref) + noise[c * kChannels + k] + 0.5f;
      out[c * kChannels + k] = static_cast<std::uint8_t>(std::clamp(value, 0.0f, 255.0f));
    }
  }
}

// Photo pixels between the exact nodes of SeeThroughLens's map: its
// bilinear interpolation errs by under 1e-3 px for the distortions and
// cockles PhotoOptions::Check admits (the mapping's second derivative times
// kMapStep^2 / 8).
constexpr int kMapStep = 8;

// The raster as the camera sees it through its lens on the (cockled) paper:
// the exact inverse mapping on a grid of nodes every kMapStep photo pixels,
// bilinear between them, remapped band by band; outside the sheet (or where
// the mapping fails) `border`.
cv::Mat SeeThroughLens(const cv::Mat& ink, const SheetRaster& raster,
                       const PhotoGeometry& geometry, int width, int height, double border) {
  const int node_cols = width / kMapStep + 2;
  const int node_rows = height / kMapStep + 2;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  cv::Mat node_col(node_rows, node_cols, CV_64F, cv::Scalar(nan));
  cv::Mat node_row(node_rows, node_cols, CV_64F, cv::Scalar(nan));
  cv::parallel_for_(cv::Range(0, node_rows), [&](const cv::Range& range) {
    for (int j = range.start; j < range.end; ++j) {
      for (int i = 0; i < node_cols; ++i) {
        double x_mm = 0.0, y_mm = 0.0;
        if (geometry.SheetPoint(i * kMapStep, j * kMapStep, &x_mm, &y_mm)) {
          node_col.at<double>(j, i) = raster.Col(x_mm);
          node_row.at<double>(j, i) = raster.Row(y_mm);
        }
      }
    }
  });
  cv::Mat seen(height, width, CV_8UC1);
  const int bands = (height + kMapStep - 1) / kMapStep;
  cv::parallel_for_(cv::Range(0, bands), [&](const cv::Range& range) {
    cv::Mat map_col(kMapStep, width, CV_32F), map_row(kMapStep, width, CV_32F);
    for (int band = range.start; band < range.end; ++band) {
      const int r0 = band * kMapStep;
      const int r1 = std::min(height, r0 + kMapStep);
      for (int r = r0; r < r1; ++r) {
        const double wy = static_cast<double>(r - r0) / kMapStep;
        float* out_col = map_col.ptr<float>(r - r0);
        float* out_row = map_row.ptr<float>(r - r0);
        for (int c = 0; c < width; ++c) {
          const int i = c / kMapStep;
          const double wx = static_cast<double>(c % kMapStep) / kMapStep;
          const auto lerp = [&](const cv::Mat& node) {
            const double* n0 = node.ptr<double>(band);
            const double* n1 = node.ptr<double>(band + 1);
            return (1 - wy) * ((1 - wx) * n0[i] + wx * n0[i + 1]) +
                   wy * ((1 - wx) * n1[i] + wx * n1[i + 1]);
          };
          const double mc = lerp(node_col), mr = lerp(node_row);
          // A failed node (NaN) sends the pixel off the raster.
          const bool ok = std::isfinite(mc) && std::isfinite(mr);
          out_col[c] = ok ? static_cast<float>(mc) : -1e5f;
          out_row[c] = ok ? static_cast<float>(mr) : -1e5f;
        }
      }
      cv::Mat dst = seen.rowRange(r0, r1);
      cv::remap(ink, dst, map_col.rowRange(0, r1 - r0), map_row.rowRange(0, r1 - r0),
                cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(border));
    }
  });
  return seen;
}

// The sheet's outline in the photo, a polygon: its corners for a pinhole on
// flat paper, else its edges' curves (bent by the lens and the cockle)
// sampled finely.
std::vector<std::array<double, 2>> SheetOutlineInPhoto(const SheetPlan& sheet,
                                                       const PhotoGeometry& geometry) {
  const auto corners = SheetCorners(sheet);
  std::vector<std::array<double, 2>> outline;
  const int per_edge = geometry.IsPinholeOnFlatPaper() ? 1 : 256;
  for (int e = 0; e < 4; ++e) {
    const auto& a = corners[e];
    const auto& b = corners[(e + 1) % 4];
    for (int k = 0; k < per_edge; ++k) {
      const double t = static_cast<double>(k) / per_edge;
      std::array<double, 2> p{};
      if (per_edge == 1) {
        ApplyHomography(geometry.photo_from_sheet(), a[0], a[1], &p[0], &p[1]);
      } else {
        geometry.PhotoPoint(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), &p[0], &p[1]);
      }
      outline.push_back(p);
    }
  }
  return outline;
}

}  // namespace

PhotoGeometry::PhotoGeometry(const SheetPlan& sheet, const PhotoOptions& o) {
  o.Check();
  if (!(sheet.width_mm > 0.0) || !(sheet.height_mm > 0.0)) {
    throw Error("sheet: width and height must be > 0");
  }
  const Camera camera = MakeCamera(sheet, o, CameraDistance(sheet, o));
  photo_from_sheet_ = camera.PhotoFromSheet();
  camera_matrix_ = {camera.f_px, 0.0, camera.cx, 0.0, camera.f_px, camera.cy, 0.0, 0.0, 1.0};
  distortion_ = {o.k1, o.k2, o.p1, o.p2, o.k3};
  rotation_ = camera.rotation;
  centre_ = camera.centre;
  cockle_amplitude_mm_ = o.cockle_amplitude_mm;
  cockle_wavenumber_ = 2.0 * std::numbers::pi / o.cockle_wavelength_mm;
  // The waves' orientation and phases: their own generator, so that the
  // other random fields of a seed stay as they were.
  std::mt19937_64 random(o.seed ^ 0xC0C7'1ED0'0000'0001ULL);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double orientation = uniform(random) * std::numbers::pi / 3.0;
  for (int i = 0; i < 3; ++i) {
    const double angle = orientation + i * std::numbers::pi / 3.0;
    wave_dx_[i] = std::cos(angle);
    wave_dy_[i] = std::sin(angle);
    wave_phase_[i] = uniform(random) * 2.0 * std::numbers::pi;
  }
}

bool PhotoGeometry::IsPinholeOnFlatPaper() const {
  return cockle_amplitude_mm_ == 0.0 &&
         std::all_of(distortion_.begin(), distortion_.end(), [](double k) { return k == 0.0; });
}

double PhotoGeometry::PaperHeight(double x_mm, double y_mm) const {
  if (cockle_amplitude_mm_ == 0.0) return 0.0;
  double sum = 0.0;
  for (int i = 0; i < 3; ++i) {
    sum += std::cos(cockle_wavenumber_ * (wave_dx_[i] * x_mm + wave_dy_[i] * y_mm) + wave_phase_[i]);
  }
  return cockle_amplitude_mm_ * sum / 3.0;
}

void PhotoGeometry::Distort(double col, double row, double* out_col, double* out_row) const {
  const double f = camera_matrix_[0], cx = camera_matrix_[2], cy = camera_matrix_[5];
  const auto& [k1, k2, p1, p2, k3] = distortion_;
  const double x = (col - cx) / f, y = (row - cy) / f;
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  const double xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x);
  const double yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y;
  *out_col = cx + f * xd;
  *out_row = cy + f * yd;
}

bool PhotoGeometry::Undistort(double col, double row, double* out_col, double* out_row) const {
  const double f = camera_matrix_[0], cx = camera_matrix_[2], cy = camera_matrix_[5];
  const auto& [k1, k2, p1, p2, k3] = distortion_;
  const double xd = (col - cx) / f, yd = (row - cy) / f;
  // Newton's method on the distortion, from the distorted point.
  double x = xd, y = yd;
  for (int iteration = 0; iteration < 50; ++iteration) {
    const double r2 = x * x + y * y;
    const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
    const double dradial = 2.0 * (k1 + r2 * (2.0 * k2 + 3.0 * r2 * k3));  // d radial / d r2 * 2
    const double fx = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x) - xd;
    const double fy = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y - yd;
    const double a = radial + x * x * dradial + 2.0 * p1 * y + 6.0 * p2 * x;
    const double b = x * y * dradial + 2.0 * p1 * x + 2.0 * p2 * y;
    const double c = x * y * dradial + 2.0 * p1 * x + 2.0 * p2 * y;
    const double d = radial + y * y * dradial + 6.0 * p1 * y + 2.0 * p2 * x;
    const double det = a * d - b * c;
    if (!(std::abs(det) > 1e-12)) return false;
    const double dx = (d * fx - b * fy) / det;
    const double dy = (a * fy - c * fx) / det;
    x -= dx;
    y -= dy;
    if (std::hypot(dx, dy) < 1e-14) break;
  }
  double check_col = 0.0, check_row = 0.0;
  *out_col = cx + f * x;
  *out_row = cy + f * y;
  Distort(*out_col, *out_row, &check_col, &check_row);
  return std::hypot(check_col - col, check_row - row) < 1e-6;
}

void PhotoGeometry::PhotoPoint(double x_mm, double y_mm, double* col, double* row) const {
  const std::array<double, 3> p = {x_mm - centre_[0], y_mm - centre_[1],
                                   PaperHeight(x_mm, y_mm) - centre_[2]};
  std::array<double, 3> in_camera{};
  for (int i = 0; i < 3; ++i) {
    in_camera[i] = rotation_[i * 3] * p[0] + rotation_[i * 3 + 1] * p[1] + rotation_[i * 3 + 2] * p[2];
  }
  const double f = camera_matrix_[0], cx = camera_matrix_[2], cy = camera_matrix_[5];
  Distort(cx + f * in_camera[0] / in_camera[2], cy + f * in_camera[1] / in_camera[2], col, row);
}

bool PhotoGeometry::SheetPoint(double col, double row, double* x_mm, double* y_mm) const {
  double ideal_col = 0.0, ideal_row = 0.0;
  if (!Undistort(col, row, &ideal_col, &ideal_row)) return false;
  const double f = camera_matrix_[0], cx = camera_matrix_[2], cy = camera_matrix_[5];
  const double xn = (ideal_col - cx) / f, yn = (ideal_row - cy) / f;
  // The ray's direction in the sheet frame: R^T (xn, yn, 1).
  std::array<double, 3> d{};
  for (int i = 0; i < 3; ++i) d[i] = rotation_[i] * xn + rotation_[3 + i] * yn + rotation_[6 + i];
  if (!(d[2] < -1e-9)) return false;
  // Where the ray meets the paper: on the plane at the height found at the
  // last point, until the height settles (the paper's slope times the ray's
  // obliquity is well under 1, so this contracts fast).
  double height = 0.0;
  double x = 0.0, y = 0.0;
  for (int iteration = 0; iteration < 50; ++iteration) {
    const double t = (height - centre_[2]) / d[2];
    x = centre_[0] + t * d[0];
    y = centre_[1] + t * d[1];
    const double next = PaperHeight(x, y);
    if (std::abs(next - height) < 1e-12) break;
    height = next;
  }
  *x_mm = x;
  *y_mm = y;
  return true;
}

void TopViewOptions::Check() const {
  if (!(px_per_mm >= 0.5 && px_per_mm <= 200.0)) {
    throw Error("top view: px_per_mm must be in [0.5, 200] (got " + std::to_string(px_per_mm) + ")");
  }
}

void PhotoOptions::Check() const {
  const auto fail = [](const std::string& what) { throw Error("photo options: " + what); };
  if (width_px < 16 || height_px < 16 || width_px > 20000 || height_px > 20000) {
    fail("width_px and height_px must be in [16, 20000]");
  }
  if (!(focal_length_mm > 0.0) || !(sensor_width_mm > 0.0)) {
    fail("focal_length_mm and sensor_width_mm must be > 0");
  }
  if (!(tilt_deg >= 0.0 && tilt_deg <= 75.0)) fail("tilt_deg must be in [0, 75]");
  for (const double k : {k1, k2, k3, p1, p2}) {
    if (!(std::abs(k) <= 10.0)) fail("k1, k2, k3, p1 and p2 must be in [-10, 10]");
  }
  {
    // The radial distortion must not fold the image back on itself inside
    // the frame: r (1 + k1 r^2 + k2 r^4 + k3 r^6) rising up to the corners.
    const double f_px = focal_length_mm * width_px / sensor_width_mm;
    const double corner = 0.5 * std::hypot(width_px - 1.0, height_px - 1.0) / f_px;
    const double step = corner / 1000.0;
    double previous = 0.0;
    for (double r = step;; r += step) {
      const double r2 = r * r;
      const double distorted = r * (1.0 + r2 * (k1 + r2 * (k2 + r2 * k3)));
      if (!(distorted > previous)) {
        fail("the lens distortion folds the image before its corners (radial distortion too "
             "strong for this field of view)");
      }
      if (distorted >= 1.05 * corner || r > 20.0 * corner) break;
      previous = distorted;
    }
  }
  if (!(cockle_amplitude_mm >= 0.0 && cockle_amplitude_mm <= 20.0)) {
    fail("cockle_amplitude_mm must be in [0, 20]");
  }
  if (!(cockle_wavelength_mm >= 10.0 && cockle_wavelength_mm <= 10000.0)) {
    fail("cockle_wavelength_mm must be in [10, 10000]");
  }
  if (!std::isfinite(azimuth_deg) || !std::isfinite(roll_deg)) {
    fail("azimuth_deg and roll_deg must be finite");
  }
  if (!(distance_mm >= 0.0) || !std::isfinite(distance_mm)) fail("distance_mm must be >= 0");
  if (!(margin_fraction >= 0.0 && margin_fraction < 0.4)) fail("margin_fraction must be in [0, 0.4)");
  if (!(ink_px_per_mm == 0.0 || (ink_px_per_mm >= 1.0 && ink_px_per_mm <= 100.0))) {
    fail("ink_px_per_mm must be 0 (auto) or in [1, 100]");
  }
  if (!(blur_sigma_px >= 0.0 && blur_sigma_px <= 50.0)) fail("blur_sigma_px must be in [0, 50]");
  if (!(defocus_radius_px >= 0.0 && defocus_radius_px <= 20.0)) {
    fail("defocus_radius_px must be in [0, 20]");
  }
  if (!(motion_length_px >= 0.0 && motion_length_px <= 20.0)) fail("motion_length_px must be in [0, 20]");
  if (!std::isfinite(motion_deg)) fail("motion_deg must be finite");
  if (sensor_supersampling < 1 || sensor_supersampling > 4) fail("sensor_supersampling must be in [1, 4]");
  if (!(vignette >= 0.0 && vignette < 1.0)) fail("vignette must be in [0, 1)");
  if (!(light_gradient >= 0.0 && light_gradient < 1.0)) fail("light_gradient must be in [0, 1)");
  if (!std::isfinite(light_gradient_deg)) fail("light_gradient_deg must be finite");
  if (!(paper_texture >= 0.0 && paper_texture <= 0.5)) fail("paper_texture must be in [0, 0.5]");
  if (!(noise_sigma >= 0.0 && noise_sigma <= 100.0)) fail("noise_sigma must be in [0, 100]");
  if (!(black_level >= 0.0 && black_level < paper_level && paper_level <= 255.0)) {
    fail("levels must satisfy 0 <= black_level < paper_level <= 255");
  }
  if (!(table_level >= 0.0 && table_level <= 255.0)) fail("table_level must be in [0, 255]");
  if (jpeg_quality < 1 || jpeg_quality > 100) fail("jpeg_quality must be in [1, 100]");
}

RenderedPhoto RenderTopView(const SheetPlan& sheet, const std::vector<InkTrace>& traces,
                            const BrushProfile& profile, const TopViewOptions& options) {
  options.Check();
  const cv::Mat canvas = RenderInk(sheet, traces, profile, options.px_per_mm, options.seed);
  RenderedPhoto photo;
  photo.image = ToImage8(canvas);
  photo.photo_from_sheet = SheetRaster{options.px_per_mm, sheet.height_mm}.FromSheet();
  return photo;
}

std::array<double, 9> PhotoFromSheet(const SheetPlan& sheet, const PhotoOptions& options) {
  options.Check();
  if (!(sheet.width_mm > 0.0) || !(sheet.height_mm > 0.0)) {
    throw Error("sheet: width and height must be > 0");
  }
  return MakeCamera(sheet, options, CameraDistance(sheet, options)).PhotoFromSheet();
}

void ApplyHomography(const std::array<double, 9>& h, double x, double y, double* out_x,
                     double* out_y) {
  const double w = h[6] * x + h[7] * y + h[8];
  *out_x = (h[0] * x + h[1] * y + h[2]) / w;
  *out_y = (h[3] * x + h[4] * y + h[5]) / w;
}

namespace {

// The photo of a sheet whose brightness before any camera is `ink_in` (a
// SheetRaster at ink_px_per_mm): the camera's geometry, then its light.
RenderedPhoto PhotographSheet(const SheetPlan& sheet, const cv::Mat& ink_in, double ink_px_per_mm,
                              const BrushProfile& profile, const PhotoOptions& o) {
  const PhotoGeometry geometry(sheet, o);
  const Matrix3& photo_from_sheet = geometry.photo_from_sheet();
  const int supersampling = o.sensor_supersampling;
  // The sensor's averaging below works in place: never on the caller's pixels.
  cv::Mat ink = supersampling > 1 ? ink_in.clone() : ink_in;
  const SheetRaster raster{ink_px_per_mm, sheet.height_mm};
  if (supersampling > 1) {
    // The Gaussian blur and the ink's bleed as the default path has them,
    // less what the bilinear sampling of the raster adds (a triangle of one
    // raster pixel: variance 1/6 raster px^2), and the pixel's area.
    const double scale = LocalScale(photo_from_sheet, sheet.width_mm / 2, sheet.height_mm / 2).mean;
    const double bleed = profile.ink.bleed_mm * scale;
    const double spacing = scale / ink_px_per_mm;
    const double variance = o.blur_sigma_px * o.blur_sigma_px + bleed * bleed - spacing * spacing / 6.0;
    AverageOverPhotoPixels(PhotoFromRasterJacobian(photo_from_sheet, sheet, ink_px_per_mm),
                           std::sqrt(std::max(0.0, variance)), &ink);
  }

  // The camera sees the raster; outside the sheet, the table.
  // The table's reflectance relative to the paper (kept above 0: the composite
  // divides by it to give the table its own colour).
  const double table = std::clamp(o.table_level / o.paper_level, 0.02, 1.0) * 255.0;
  cv::Mat seen;
  if (geometry.IsPinholeOnFlatPaper()) {
    const Matrix3 photo_from_ink = Multiply(photo_from_sheet, raster.ToSheet());
    const cv::Mat m(3, 3, CV_64F, const_cast<double*>(photo_from_ink.data()));
    cv::warpPerspective(ink, seen, m, cv::Size(o.width_px, o.height_px), cv::INTER_LINEAR,
                        cv::BORDER_CONSTANT, cv::Scalar(table));
  } else {
    seen = SeeThroughLens(ink, raster, geometry, o.width_px, o.height_px, table);
  }
  // Lens blur and the ink's bleed (at the sheet's mean scale), one pass.
  const double centre_scale =
      LocalScale(photo_from_sheet, sheet.width_mm / 2, sheet.height_mm / 2).mean;
  const double bleed_px = profile.ink.bleed_mm * centre_scale;
  const double sigma = supersampling > 1 ? 0.0 : std::hypot(o.blur_sigma_px, bleed_px);
  if (o.defocus_radius_px > 0.0 || o.motion_length_px > 0.0) {
    const cv::Mat psf = PsfKernel(sigma, o.defocus_radius_px, o.motion_length_px, o.motion_deg);
    cv::filter2D(seen, seen, -1, psf, cv::Point(-1, -1), 0.0, cv::BORDER_REPLICATE);
  } else if (sigma >= 0.05) {
    cv::GaussianBlur(seen, seen, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
  }

  // Smooth fields on a coarse grid (every kStep photo pixels): lighting times
  // paper texture, and the ink's uneven density; interpolated per pixel.
  constexpr int kStep = 4;
  const int grid_cols = o.width_px / kStep + 2;
  const int grid_rows = o.height_px / kStep + 2;
  cv::RNG rng(o.seed * 0x9E3779B97F4A7C15ULL + 0x632BE59BD9B4E019ULL);
  const auto coarse_noise = [&](int factor, double sigma) {
    cv::Mat coarse = SmoothNoise(&rng, grid_rows / factor + 2, grid_cols / factor + 2, sigma);
    cv::Mat fine;
    cv::resize(coarse, fine, cv::Size(grid_cols, grid_rows), 0, 0, cv::INTER_CUBIC);
    return fine;
  };
  const cv::Mat fibres = SmoothNoise(&rng, grid_rows, grid_cols, 0.7);
  const cv::Mat mottle = coarse_noise(12, 1.0);
  const cv::Mat density = coarse_noise(6, 1.0);
  cv::Mat gain(grid_rows, grid_cols, CV_32F);
  cv::Mat ink_gain(grid_rows, grid_cols, CV_32F);
  const double half_diagonal = 0.5 * std::hypot(o.width_px, o.height_px);
  const double gx = std::cos(o.light_gradient_deg * kRad);
  const double gy = std::sin(o.light_gradient_deg * kRad);
  for (int r = 0; r < grid_rows; ++r) {
    for (int c = 0; c < grid_cols; ++c) {
      const double px = c * kStep - 0.5 * (o.width_px - 1);
      const double py = r * kStep - 0.5 * (o.height_px - 1);
      const double radius2 = (px * px + py * py) / (half_diagonal * half_diagonal);
      const double light = (1.0 - o.vignette * radius2) *
                           (1.0 + o.light_gradient * (gx * px / o.width_px - gy * py / o.height_px));
      const double texture = 1.0 + o.paper_texture * (0.9 * fibres.at<float>(r, c) +
                                                      0.4 * mottle.at<float>(r, c));
      gain.at<float>(r, c) = static_cast<float>(std::max(0.0, light * texture));
      ink_gain.at<float>(r, c) =
          static_cast<float>(1.0 + profile.ink.body_variation * density.at<float>(r, c));
    }
  }

  // Where the sheet lies on each photo row (its outline is convex).
  const std::vector<std::array<double, 2>> quad = SheetOutlineInPhoto(sheet, geometry);
  const auto sheet_span = [&](double y, int* begin, int* end) {
    double lo = 1e18, hi = -1e18;
    for (std::size_t i = 0; i < quad.size(); ++i) {
      const auto& a = quad[i];
      const auto& b = quad[(i + 1) % quad.size()];
      if ((a[1] <= y && b[1] > y) || (b[1] <= y && a[1] > y)) {
        const double x = a[0] + (y - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
        lo = std::min(lo, x);
        hi = std::max(hi, x);
      }
    }
    *begin = static_cast<int>(std::clamp(std::ceil(lo), 0.0, static_cast<double>(o.width_px)));
    *end = static_cast<int>(std::clamp(std::floor(hi) + 1.0, static_cast<double>(*begin),
                                       static_cast<double>(o.width_px)));
  };

  // Paper and ink tints (warm xuan paper, neutral black ink), table wood.
  const int channels = o.color ? 3 : 1;
  const std::array<float, 3> paper_tint = {1.0f, 0.975f, 0.925f};
  const std::array<float, 3> table_tint = {1.0f, 0.78f, 0.58f};
  const std::array<float, 3> black_tint = {0.97f, 0.98f, 1.0f};
  std::array<float, 3> paper{}, black{}, table_color{};
  for (int k = 0; k < 3; ++k) {
    paper[k] = static_cast<float>(o.paper_level) * (o.color ? paper_tint[k] : 1.0f);
    black[k] = static_cast<float>(o.black_level) * (o.color ? black_tint[k] : 1.0f);
    table_color[k] = static_cast<float>(o.table_level) * (o.color ? table_tint[k] : 1.0f);
  }

  RenderedPhoto photo;
  photo.photo_from_sheet = photo_from_sheet;
  photo.camera_matrix = geometry.camera_matrix();
  photo.distortion = geometry.distortion();
  Image8& image = photo.image;
  image.width = static_cast<std::uint64_t>(o.width_px);
  image.height = static_cast<std::uint64_t>(o.height_px);
  image.channels = static_cast<std::uint64_t>(channels);
  image.pixels.resize(image.width * image.height * image.channels);

  const int width = o.width_px;
  std::vector<int> grid_col(static_cast<std::size_t>(width));
  std::vector<float> grid_weight(static_cast<std::size_t>(width));
  for (int c = 0; c < width; ++c) {
    grid_col[c] = c / kStep;
    grid_weight[c] = static_cast<float>(c % kStep) / kStep;
  }
  std::vector<float> gain_row(static_cast<std::size_t>(grid_cols));
  std::vector<float> ink_row(static_cast<std::size_t>(grid_cols));
  std::vector<float> light(static_cast<std::size_t>(width));
  std::vector<float> reflectance(static_cast<std::size_t>(width));
  std::vector<float> noise_row(static_cast<std::size_t>(width) * channels + 4);
  NoiseSource noise(o.seed, o.noise_sigma);
  const float table_reflectance = static_cast<float>(table) / 255.0f;
  for (int r = 0; r < o.height_px; ++r) {
    const int g0 = r / kStep;
    const float wy = static_cast<float>(r % kStep) / kStep;
    const float* gain0 = gain.ptr<float>(g0);
    const float* gain1 = gain.ptr<float>(g0 + 1);
    const float* ink0 = ink_gain.ptr<float>(g0);
    const float* ink1 = ink_gain.ptr<float>(g0 + 1);
    for (int c = 0; c < grid_cols; ++c) {
      gain_row[c] = gain0[c] + wy * (gain1[c] - gain0[c]);
      ink_row[c] = ink0[c] + wy * (ink1[c] - ink0[c]);
    }
    int sheet_begin = 0, sheet_end = 0;
    sheet_span(r, &sheet_begin, &sheet_end);
    const std::uint8_t* in = seen.ptr<std::uint8_t>(r);
    for (int c = 0; c < width; ++c) {
      const int gc = grid_col[c];
      const float wx = grid_weight[c];
      light[c] = gain_row[gc] + wx * (gain_row[gc + 1] - gain_row[gc]);
      reflectance[c] = in[c] * (1.0f / 255.0f);
    }
    // On the sheet the ink's density varies; the table is its own colour.
    for (int c = sheet_begin; c < sheet_end; ++c) {
      const int gc = grid_col[c];
      const float wx = grid_weight[c];
      const float density = ink_row[gc] + wx * (ink_row[gc + 1] - ink_row[gc]);
      reflectance[c] = std::max(0.0f, 1.0f - (1.0f - reflectance[c]) * density);
    }
    for (int i = 0; i < width * channels; i += 4) noise.Next4(&noise_row[i]);
    std::uint8_t* out = image.pixels.data() + static_cast<std::size_t>(r) * width * channels;
    const auto compose = [&](int begin, int end, const std::array<float, 3>& top,
                             float reflectance_scale) {
      if (channels == 1) {
        ComposeRow<1>(begin, end, light.data(), reflectance.data(), noise_row.data(), black, top,
                      reflectance_scale, out);
      } else {
        ComposeRow<3>(begin, end, light.data(), reflectance.data(), noise_row.data(), black, top,
                      reflectance_scale, out);
      }
    };
    compose(0, sheet_begin, table_color, 1.0f / table_reflectance);
    compose(sheet_begin, sheet_end, paper, 1.0f);
    compose(sheet_end, width, table_color, 1.0f / table_reflectance);
  }
  return photo;
}

}  // namespace

RenderedPhoto RenderSheetPhoto(const SheetPlan& sheet, const std::vector<InkTrace>& traces,
                               const BrushProfile& profile, const PhotoOptions& o) {
  const Matrix3 photo_from_sheet = PhotoFromSheet(sheet, o);
  const double finest = FinestScale(photo_from_sheet, sheet);
  const double ink_px_per_mm =
      o.ink_px_per_mm > 0.0 ? o.ink_px_per_mm
                            : std::clamp(std::ceil(finest * o.sensor_supersampling), 1.0, 100.0);
  const cv::Mat ink = RenderInk(sheet, traces, profile, ink_px_per_mm, o.seed);
  return PhotographSheet(sheet, ink, ink_px_per_mm, profile, o);
}

RenderedPhoto RenderPlanarTargetPhoto(const Image8& target, double px_per_mm,
                                      const PhotoOptions& options) {
  if (target.channels != 1 || target.width < 2 || target.height < 2 ||
      target.pixels.size() != target.width * target.height) {
    throw Error("planar target: a grey image of at least 2 x 2 pixels is needed");
  }
  if (!(px_per_mm >= 0.5 && px_per_mm <= 200.0)) {
    throw Error("planar target: px_per_mm must be in [0.5, 200] (got " +
                std::to_string(px_per_mm) + ")");
  }
  SheetPlan sheet;
  sheet.width_mm = static_cast<double>(target.width) / px_per_mm;
  sheet.height_mm = static_cast<double>(target.height) / px_per_mm;
  const cv::Mat ink(static_cast<int>(target.height), static_cast<int>(target.width), CV_8UC1,
                    const_cast<std::uint8_t*>(target.pixels.data()));
  // Printed, not inked: no bleed, no uneven density.
  BrushProfile printed;
  printed.ink.bleed_mm = 0.0;
  printed.ink.body_variation = 0.0;
  return PhotographSheet(sheet, ink, px_per_mm, printed, options);
}

}  // namespace brushlab
