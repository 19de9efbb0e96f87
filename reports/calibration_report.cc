#include "reports/calibration_report.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <array>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>

#include "brushlab_version.h"
#include "calibration/corrections.h"
#include "calibration/footprint_extraction.h"
#include "calibration/registration_storage.h"
#include "calibration/stored_calibration.h"
#include "datasets/error.h"
#include "datasets/file_transaction.h"
#include "datasets/session.h"
#include "datasets/statistics.h"
#include "imaging/photo_io.h"
#include "reports/html_page.h"
#include "reports/svg_plot.h"

namespace brushlab {
namespace {

namespace fs = std::filesystem;
using svg::Escape;
using svg::Number;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// The files a report folder holds; anything else in it is not ours.
const std::vector<std::string> kReportFiles = {"index.html", "summary.json", "report.pdf"};

// One marker corner and its residual, as drawn.
struct CornerVector {
  StoredCorner stored;
  // The residual, photo px (column, row): detected minus mapped corner.
  double dx_px = 0.0;
  double dy_px = 0.0;
  // Its direction on the sheet (unit, sheet frame) and the size of one
  // photo pixel there, mm.
  double sheet_ux = 0.0;
  double sheet_uy = 0.0;
  double mm_per_px = 0.0;
};

struct SheetData {
  SheetReportFigures figures;
  std::optional<StoredSheetCalibration> stored;
  std::vector<CornerVector> corners;
};

struct StrokeRow {
  PlannedStroke plan;
  bool found = false;
  double quality = kNaN;
  std::uint32_t flags = 0;
  std::vector<std::string> flag_names;  // of its flags, bit order
  std::vector<std::string> reasons;
  FootprintSource source = FootprintSource::kMissing;
  bool sheet_calibrated = false;
  // Measured minus planned dwell position, mm (NaN where not measured).
  double along_mm = kNaN;
  double across_mm = kNaN;
  // The footprint frame's origin on the sheet: measured, else planned.
  double origin_x_mm = 0.0;
  double origin_y_mm = 0.0;
  bool Flagged() const { return found && flags != 0; }
  bool NotPhotographed() const { return (flags & kFlagNotPhotographed) != 0; }
  // Shown with a thumbnail: flagged or missing, on a calibrated sheet.
  bool WantsThumbnail() const { return (flags != 0 || !found) && sheet_calibrated; }
};

struct Thumbnail {
  std::string data_uri;
  FootprintCropBox box;
};

struct ReportData {
  std::string session_path;
  SessionMetadata metadata;
  Plan plan;
  AutoFootprints automatic;
  std::optional<FinalFootprints> final_footprints;
  std::vector<std::vector<Point2>> outlines;
  std::vector<std::string> flag_names;
  std::vector<std::string> flag_codes;
  // The grid's strokes, in plan order (registration marks left out).
  std::vector<StrokeRow> strokes;
  std::vector<SheetData> sheets;
  std::map<int, Thumbnail> thumbnails;
  // Page px per photo px of residual, and the round residual the scale bar shows.
  double arrow_scale = 1.0;
  double arrow_bar_px = 1.0;
  // The longest arrow's length on the page, px.
  double longest_arrow_px = 36.0;
  CalibrationReportSummary summary;
};

std::vector<std::string> SplitReasons(const std::string& text) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find("; ", start);
    if (end == std::string::npos) end = text.size();
    if (end > start) out.push_back(text.substr(start, end - start));
    start = end + 2;
  }
  return out;
}

// "irregular_outline" -> "IO": the initials, unique among the names.
std::vector<std::string> FlagCodes(const std::vector<std::string>& names) {
  std::vector<std::string> codes;
  for (const std::string& name : names) {
    std::string code;
    bool start = true;
    for (char c : name) {
      if (c == '_') {
        start = true;
      } else if (start) {
        code += static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
        start = false;
      }
    }
    while (std::find(codes.begin(), codes.end(), code) != codes.end()) code += "'";
    codes.push_back(code);
  }
  return codes;
}

std::string Words(const std::string& name) {
  std::string out = name;
  std::replace(out.begin(), out.end(), '_', ' ');
  return out;
}

// The 3x3 inverse of a row-major homography (adjugate over determinant).
std::array<double, 9> Inverse(const std::array<double, 9>& m) {
  const double a = m[0], b = m[1], c = m[2], d = m[3], e = m[4], f = m[5], g = m[6], h = m[7], i = m[8];
  const double det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
  return {(e * i - f * h) / det, (c * h - b * i) / det, (b * f - c * e) / det,
          (f * g - d * i) / det, (a * i - c * g) / det, (c * d - a * f) / det,
          (d * h - e * g) / det, (b * g - a * h) / det, (a * e - b * d) / det};
}

// The derivative of the homography's map at (x, y): [dX/dx dX/dy; dY/dx dY/dy].
std::array<double, 4> Jacobian(const std::array<double, 9>& h, double x, double y) {
  const double X = h[0] * x + h[1] * y + h[2], Y = h[3] * x + h[4] * y + h[5];
  const double w = h[6] * x + h[7] * y + h[8];
  return {(h[0] * w - X * h[6]) / (w * w), (h[1] * w - X * h[7]) / (w * w),
          (h[3] * w - Y * h[6]) / (w * w), (h[4] * w - Y * h[7]) / (w * w)};
}

// The largest of 1, 2, 5 x 10^k not above `value` (> 0).
double RoundDown125(double value) {
  const double magnitude = std::pow(10.0, std::floor(std::log10(value)));
  for (double m : {5.0, 2.0, 1.0}) {
    if (m * magnitude <= value * (1 + 1e-12)) return m * magnitude;
  }
  return magnitude;
}

std::string SheetPath(int sheet) { return "/calibration/sheets/" + std::to_string(sheet); }

std::string StrokeAnchor(int stroke) { return "stroke-" + std::to_string(stroke); }

// "stroke 17 (sheet 0): θ 10°, d 4 mm"
std::string StrokeTitle(const StrokeRow& s) {
  return "stroke " + std::to_string(s.plan.stroke) + " (sheet " + std::to_string(s.plan.sheet) +
         "): θ " + Number(s.plan.inclination_deg, 1) + "°, d " + Number(s.plan.pressure_mm, 1) + " mm";
}

std::string FlagList(const StrokeRow& s) {
  std::string out;
  for (const std::string& f : s.flag_names) out += (out.empty() ? "" : ", ") + Words(f);
  return out;
}

// ---------------------------------------------------------------------------
// Reading

void CheckOutputFolder(const std::string& dir) {
  std::error_code error;
  if (!fs::exists(dir, error)) return;
  if (!fs::is_directory(dir, error)) throw Error(dir + ": exists and is not a folder");
  std::vector<std::string> others;
  for (const auto& entry : fs::directory_iterator(dir, error)) {
    const std::string name = entry.path().filename().string();
    if (std::find(kReportFiles.begin(), kReportFiles.end(), name) == kReportFiles.end()) {
      others.push_back(name);
    }
  }
  if (error) throw Error(dir + ": cannot list the folder: " + error.message());
  if (!others.empty()) {
    std::sort(others.begin(), others.end());
    std::string list;
    for (std::size_t i = 0; i < others.size() && i < 3; ++i) list += (i ? ", " : "") + others[i];
    if (others.size() > 3) list += " and " + std::to_string(others.size() - 3) + " more";
    throw Error(dir + ": the folder holds other files than a report's (" + list +
                "); give a new or empty folder (-o DIR)");
  }
}

void ComputeCorners(SheetData& sheet) {
  const StoredSheetCalibration& s = *sheet.stored;
  const std::array<double, 9> image_from_sheet = Inverse(s.sheet_from_image);
  const bool stored_vectors = s.HasLensModel();
  for (const StoredCorner& stored : s.corners) {
    CornerVector c;
    c.stored = stored;
    const CornerResidual& r = stored.corner;
    if (stored_vectors && std::isfinite(stored.residual_x_px) && std::isfinite(stored.residual_y_px)) {
      c.dx_px = stored.residual_x_px;
      c.dy_px = stored.residual_y_px;
    } else {
      double px = 0.0, py = 0.0;
      MapPoint(image_from_sheet, r.sheet_x_mm, r.sheet_y_mm, &px, &py);
      c.dx_px = r.image_x_px - px;
      c.dy_px = r.image_y_px - py;
    }
    const std::array<double, 4> j = Jacobian(s.sheet_from_image, r.image_x_px, r.image_y_px);
    const double ux = j[0] * c.dx_px + j[1] * c.dy_px, uy = j[2] * c.dx_px + j[3] * c.dy_px;
    const double length = std::hypot(ux, uy);
    c.sheet_ux = length > 0 ? ux / length : 0.0;
    c.sheet_uy = length > 0 ? uy / length : 0.0;
    c.mm_per_px = std::sqrt(std::abs(j[0] * j[3] - j[1] * j[2]));
    sheet.corners.push_back(c);
  }
}

ReportData Read(const std::string& session_path, const CalibrationReportOptions& options) {
  ReportData r;
  r.session_path = session_path;
  const h5::File file = OpenSessionFile(session_path);
  r.metadata = ReadSessionMetadata(file);
  r.plan = ReadPlan(file);
  const std::size_t n = r.plan.strokes.size();
  for (std::size_t k = 0; k < r.plan.sheets.size(); ++k) {
    SheetData sheet;
    sheet.figures.sheet = static_cast<int>(k);
    sheet.figures.markers_planned = static_cast<int>(r.plan.sheets[k].markers.size());
    sheet.stored = ReadSheetCalibration(file, static_cast<int>(k));
    const std::string group = "/calibration/sheets/" + std::to_string(k);
    if (file.IsGroup(group)) {
      if (const auto registration = ReadSheetRegistration(file.OpenGroup(group))) {
        sheet.figures.registration_status = RegistrationStatusToString(registration->status);
        sheet.figures.registration = registration->BriefReport();
        sheet.figures.registration_marks.assign(registration->marks.begin(), registration->marks.end());
      }
    }
    r.sheets.push_back(std::move(sheet));
  }
  const bool any = std::any_of(r.sheets.begin(), r.sheets.end(), [](const SheetData& s) { return s.stored.has_value(); });
  std::optional<AutoFootprints> automatic = ReadAutoFootprints(file);
  if (!any || !automatic) {
    throw Error(session_path + ": not calibrated: " +
                (!any ? std::string("no sheet has a homography (/calibration/sheets/<k>)")
                      : std::string("no automatic footprints (/footprints/auto)")) +
                "; run brushlab calibrate SESSION --all PHOTOS first");
  }
  if (automatic->size() != n) {
    throw Error(session_path + ":/footprints/auto: " + std::to_string(automatic->size()) +
                " footprints for a plan of " + std::to_string(n) + " strokes");
  }
  r.automatic = std::move(*automatic);
  if (options.thumbnails) {
    for (const SheetData& s : r.sheets) {
      if (s.stored && !s.stored->has_top_view) {
        throw Error(session_path + ": sheet " + std::to_string(s.figures.sheet) + " has no top view (" +
                    SheetPath(s.figures.sheet) + "/top_view; it was calibrated with --no-top-view): the "
                    "thumbnails are cut from it. Calibrate the sheet again with a top view, or give "
                    "--no-thumbnails");
      }
    }
  }
  r.final_footprints = ReadFinalFootprints(file);
  r.outlines = ReadOutlines(file, n);
  r.flag_names = r.automatic.flag_names.empty() ? FootprintFlagNames() : r.automatic.flag_names;
  r.flag_codes = FlagCodes(r.flag_names);
  const std::vector<StrokeFiguresRecord> figures = ReadStoredStrokeFigures(file, n);
  r.automatic.flag_reasons.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    // A registration mark is no footprint of the grid: the registration
    // section shows it, as its sheet's transform and residuals.
    if (r.plan.strokes[i].role != StrokeRole::kGrid) continue;
    StrokeRow s;
    s.plan = r.plan.strokes[i];
    s.found = std::isfinite(r.automatic.vertices_mm[i * 16]);
    s.quality = r.automatic.quality[i];
    s.flags = r.automatic.flags[i];
    for (std::size_t b = 0; b < 32; ++b) {
      if (s.flags & (1u << b)) s.flag_names.push_back(b < r.flag_names.size() ? r.flag_names[b] : "bit_" + std::to_string(b));
    }
    s.reasons = SplitReasons(r.automatic.flag_reasons[i]);
    s.source = r.final_footprints && i < r.final_footprints->size()
                   ? r.final_footprints->source[i]
                   : (s.found ? FootprintSource::kAuto : FootprintSource::kMissing);
    const std::size_t sheet = static_cast<std::size_t>(s.plan.sheet);
    s.sheet_calibrated = sheet < r.sheets.size() && r.sheets[sheet].stored.has_value();
    const StrokeFiguresRecord& f = figures[i];
    s.along_mm = f.offset_along_mm;
    s.across_mm = f.offset_across_mm;
    const bool measured = std::isfinite(f.dwell_x_mm) && std::isfinite(f.dwell_y_mm);
    s.origin_x_mm = measured ? f.dwell_x_mm : s.plan.x_mm;
    s.origin_y_mm = measured ? f.dwell_y_mm : s.plan.y_mm;
    r.strokes.push_back(std::move(s));
  }
  return r;
}

void Summarise(ReportData& r, const CalibrationReportOptions& options) {
  CalibrationReportSummary& s = r.summary;
  s.strokes = static_cast<int>(r.strokes.size());
  s.per_flag.clear();
  for (const std::string& name : r.flag_names) s.per_flag.emplace_back(name, 0);
  for (const StrokeRow& stroke : r.strokes) {
    s.found += stroke.found;
    s.unflagged += stroke.found && stroke.flags == 0;
    s.flagged += stroke.Flagged();
    s.missing += !stroke.found;
    s.corrected += stroke.source == FootprintSource::kCorrected;
    s.rejected += stroke.source == FootprintSource::kRejected;
    for (std::size_t b = 0; b < s.per_flag.size(); ++b) s.per_flag[b].second += (stroke.flags >> b) & 1u;
    if (static_cast<std::size_t>(stroke.plan.sheet) < r.sheets.size()) {
      SheetReportFigures& f = r.sheets[static_cast<std::size_t>(stroke.plan.sheet)].figures;
      f.strokes += 1;
      f.found += stroke.found;
      f.unflagged += stroke.found && stroke.flags == 0;
      f.missing += !stroke.found;
    }
  }
  double longest = 0.0;
  for (SheetData& sheet : r.sheets) {
    SheetReportFigures& f = sheet.figures;
    f.calibrated = sheet.stored.has_value();
    f.rms_px = kNaN;
    f.rms_before_distortion_px = kNaN;
    if (!sheet.stored) {
      s.warnings.push_back("sheet " + std::to_string(f.sheet) + " has no calibrated photo: its " +
                           std::to_string(f.strokes) + " strokes are missing");
      continue;
    }
    ComputeCorners(sheet);
    const StoredSheetCalibration& stored = *sheet.stored;
    f.markers_found = static_cast<int>(stored.markers_found.size());
    f.corners = static_cast<int>(stored.corners.size());
    f.rms_px = stored.rms_px;
    f.rms_before_distortion_px = stored.rms_before_distortion_px;
    f.lens_model = stored.HasLensModel();
    for (const CornerVector& c : sheet.corners) {
      if (!c.stored.corner.inlier) continue;
      f.inlier_corners += 1;
      f.max_residual_px = std::max(f.max_residual_px, c.stored.corner.residual_px);
    }
    for (const CornerVector& c : sheet.corners) longest = std::max(longest, c.stored.corner.residual_px);
  }
  const bool lens = std::any_of(r.sheets.begin(), r.sheets.end(), [](const SheetData& d) { return d.figures.lens_model; });
  if (!lens) {
    s.warnings.push_back("no lens model: the marker corners' residuals are those of the homography "
                         "alone, computed from the stored homography (no distortion correction)");
  }
  r.arrow_bar_px = longest > 0 ? RoundDown125(longest) : 1.0;
  r.arrow_scale = longest > 0 ? RoundDown125(options.longest_residual_arrow_px / longest) : 1.0;
  r.longest_arrow_px = options.longest_residual_arrow_px;
  s.sheets.clear();
  for (const SheetData& sheet : r.sheets) s.sheets.push_back(sheet.figures);
}

// ---------------------------------------------------------------------------
// Thumbnails

// Where a footprint not found would lie: the median box of the automatic
// vertices found at the same pressure (its size follows the pressure), else
// at any; none when nothing was found.
std::pair<Point2, Point2> TypicalBox(const ReportData& r, double pressure_mm) {
  for (bool same_pressure : {true, false}) {
    std::array<std::vector<double>, 4> sides;
    for (const StrokeRow& s : r.strokes) {
      const std::size_t j = static_cast<std::size_t>(s.plan.stroke);
      if (!s.found || (same_pressure && s.plan.pressure_mm != pressure_mm)) continue;
      double u_lo = 1e300, u_hi = -1e300, v_lo = 1e300, v_hi = -1e300;
      for (std::size_t v = 0; v < 8; ++v) {
        const double pu = r.automatic.vertices_mm[(j * 8 + v) * 2], pv = r.automatic.vertices_mm[(j * 8 + v) * 2 + 1];
        u_lo = std::min(u_lo, pu), u_hi = std::max(u_hi, pu), v_lo = std::min(v_lo, pv), v_hi = std::max(v_hi, pv);
      }
      sides[0].push_back(u_lo), sides[1].push_back(u_hi), sides[2].push_back(v_lo), sides[3].push_back(v_hi);
    }
    if (sides[0].empty()) continue;
    std::array<double, 4> median{};
    for (std::size_t k = 0; k < 4; ++k) {
      median[k] = UpperMedian(std::move(sides[k]));
    }
    return {{median[0], median[2]}, {median[1], median[3]}};
  }
  return {{kNaN, kNaN}, {kNaN, kNaN}};
}

void MakeThumbnails(ReportData& r, const CalibrationReportOptions& options) {
  if (!options.thumbnails) return;
  const h5::File file = OpenSessionFile(r.session_path);
  const std::size_t n = r.strokes.size();
  for (const SheetData& sheet : r.sheets) {
    if (!sheet.stored) continue;
    const int k = sheet.figures.sheet;
    std::vector<std::size_t> wanted;
    for (std::size_t i = 0; i < n; ++i) {
      if (r.strokes[i].plan.sheet == k && r.strokes[i].WantsThumbnail()) wanted.push_back(i);
    }
    if (wanted.empty()) continue;
    const std::optional<TopView> view = ReadTopView(file, k);
    if (!view) throw Error(r.session_path + ": " + SheetPath(k) + "/top_view: missing");
    FootprintCropOptions crop = options.thumbnail;
    crop.px_per_mm = std::min(crop.px_per_mm, view->px_per_mm);
    for (std::size_t k_row : wanted) {
      const StrokeRow& s = r.strokes[k_row];
      // r.strokes holds the grid's rows; the file's arrays every row.
      const std::size_t i = static_cast<std::size_t>(s.plan.stroke);
      // The dwell position (the frame's origin) always in view.
      std::vector<Point2> points = r.outlines[i];
      points.push_back({0.0, 0.0});
      auto add_vertices = [&](const std::vector<double>& vertices, std::size_t j) {
        for (std::size_t v = 0; v < 8; ++v) points.push_back({vertices[(j * 8 + v) * 2], vertices[(j * 8 + v) * 2 + 1]});
      };
      add_vertices(r.automatic.vertices_mm, i);
      if (s.source == FootprintSource::kCorrected) add_vertices(r.final_footprints->vertices_mm, i);
      if (!s.found) {
        const auto [lo, hi] = TypicalBox(r, s.plan.pressure_mm);
        points.push_back(lo);
        points.push_back(hi);
      }
      Thumbnail t;
      t.box = FootprintCropBoxAround(points, crop);
      const Image8 image = CropTopView(*view, r.plan.sheets[static_cast<std::size_t>(k)].height_mm,
                                       s.origin_x_mm, s.origin_y_mm, s.plan.direction_deg, t.box);
      t.data_uri = html::DataUri("image/png", EncodePng(image, 9));
      r.thumbnails[static_cast<int>(i)] = std::move(t);
    }
  }
  r.summary.thumbnails = static_cast<int>(r.thumbnails.size());
}

// ---------------------------------------------------------------------------
// Figures

// Viridis is dark below about this value: text on it is white.
constexpr double kViridisDarkBelow = 0.62;

bool DarkFill(double quality) { return !(quality > kViridisDarkBelow); }

// One stroke's cell of the grid at (x, y0), size (w, ch): its quality's
// colour, its flags' codes or a cross, a corner mark once reviewed, its
// tooltip, a link to its thumbnail.
void DrawGridCell(const ReportData& r, const StrokeRow& s, double x, double y0, double w, double ch,
                  svg::Figure& figure) {
  std::string tooltip = StrokeTitle(s) + "; ";
  if (s.found) {
    tooltip += "quality " + Number(s.quality, 2);
  } else {
    tooltip += "no footprint";
  }
  if (s.flags != 0) tooltip += "; flags: " + FlagList(s);
  for (const std::string& reason : s.reasons) tooltip += "\n· " + reason;
  if (s.source == FootprintSource::kCorrected) tooltip += "\ncorrected by the operator";
  if (s.source == FootprintSource::kRejected) tooltip += "\nrejected by the operator";
  const bool link = r.thumbnails.count(s.plan.stroke) > 0;
  if (link) {
    figure.BeginLink("#" + StrokeAnchor(s.plan.stroke), tooltip);
  } else {
    figure.BeginGroup(tooltip);
  }
  std::string flags;
  for (const std::string& f : s.flag_names) flags += (flags.empty() ? "" : "|") + f;
  const std::string data = "class=\"grid-cell\" data-stroke=\"" + std::to_string(s.plan.stroke) +
                           "\" data-sheet=\"" + std::to_string(s.plan.sheet) + "\" data-inclination=\"" +
                           Number(s.plan.inclination_deg, 4) + "\" data-pressure=\"" +
                           Number(s.plan.pressure_mm, 4) + "\" data-quality=\"" +
                           (s.found ? Number(s.quality, 6) : std::string("nan")) +
                           "\" data-flags=\"" + flags + "\"";
  const std::string fill = s.found ? svg::Viridis(s.quality).Hex() : (s.NotPhotographed() ? "#d9d9d9" : "#f4f4f4");
  figure.Rect(x + 0.5, y0 + 0.5, w - 1, ch - 1, fill, data + " stroke=\"#fff\"");
  const double cx = x + 0.5 * w, cy = y0 + 0.5 * ch;
  if (!s.found) {
    if (s.NotPhotographed()) {
      figure.Text(cx, cy + 3, "no photo", "middle", 8, "fill=\"#666\"");
    } else {
      figure.Line(x + 6, y0 + 5, x + w - 6, y0 + ch - 5, "#d62728", 2.5, "class=\"missing-mark\"");
      figure.Line(x + w - 6, y0 + 5, x + 6, y0 + ch - 5, "#d62728", 2.5);
    }
  } else {
    const std::string ink = DarkFill(s.quality) ? "#ffffff" : "#222222";
    if (s.flags != 0) {
      figure.Rect(x + 2, y0 + 2, w - 4, ch - 4, "none", "stroke=\"#d62728\" stroke-width=\"3\" class=\"flag-mark\"");
      std::string codes;
      int shown = 0;
      for (std::size_t b = 0; b < 32; ++b) {
        if (!(s.flags & (1u << b)) || b >= r.flag_codes.size()) continue;
        if (shown == 2) {
          codes += "+";
          break;
        }
        codes += (shown ? " " : "") + r.flag_codes[b];
        ++shown;
      }
      figure.Text(cx, cy + 3, codes, "middle", 8, "font-weight=\"bold\" fill=\"" + ink + "\"");
    } else {
      figure.Text(cx, cy + 3.5, Number(s.quality, 2), "middle", 9, "fill=\"" + ink + "\"");
    }
  }
  if (s.source == FootprintSource::kCorrected || s.source == FootprintSource::kRejected) {
    figure.Polyline({{x + w - 10, y0 + 1}, {x + w - 1, y0 + 1}, {x + w - 1, y0 + 10}}, "none", 0, true,
                    "class=\"review-mark\"", s.source == FootprintSource::kCorrected ? "#ff7f0e" : "#111111");
  }
  if (link) {
    figure.EndLink();
  } else {
    figure.EndGroup();
  }
}

// The grid's colour bar, marks and the codes of the flags it shows.
void GridLegend(const ReportData& r, double legend_x, double top, svg::Figure& figure) {
  figure.ColorBar(legend_x, top, 12, 110, 0.0, 1.0, "quality");
  double ly = top + 140;
  figure.Rect(legend_x, ly - 10, 16, 13, svg::Viridis(0.8).Hex(), "stroke=\"#d62728\" stroke-width=\"3\"");
  figure.Text(legend_x + 22, ly, "flagged (codes below)", "start", 10);
  ly += 18;
  figure.Rect(legend_x, ly - 10, 16, 13, "#f4f4f4");
  figure.Line(legend_x + 3, ly - 8, legend_x + 13, ly + 1, "#d62728", 2.0);
  figure.Line(legend_x + 13, ly - 8, legend_x + 3, ly + 1, "#d62728", 2.0);
  figure.Text(legend_x + 22, ly, "missing (no footprint found)", "start", 10);
  ly += 18;
  figure.Rect(legend_x, ly - 10, 16, 13, "#d9d9d9");
  figure.Text(legend_x + 22, ly, "sheet not photographed", "start", 10);
  ly += 18;
  figure.Polyline({{legend_x + 6, ly - 10}, {legend_x + 16, ly - 10}, {legend_x + 16, ly}}, "none", 0, true, "", "#ff7f0e");
  figure.Text(legend_x + 22, ly, "corrected (black: rejected)", "start", 10);
  ly += 20;
  std::vector<bool> present(r.flag_names.size(), false);
  for (const StrokeRow& s : r.strokes) {
    for (std::size_t b = 0; b < present.size(); ++b) present[b] = present[b] || ((s.flags >> b) & 1u);
  }
  for (std::size_t b = 0; b < r.flag_names.size(); ++b) {
    if (!present[b] || r.flag_names[b] == "missing" || r.flag_names[b] == "not_photographed") continue;
    figure.Text(legend_x, ly, r.flag_codes[b], "start", 10, "font-weight=\"bold\"");
    figure.Text(legend_x + 30, ly, Words(r.flag_names[b]), "start", 10);
    ly += 14;
  }
}

// The plan's grid, one cell per stroke, coloured by quality.
std::string GridFigure(const ReportData& r) {
  std::vector<double> pressures = r.plan.grid.pressures_mm, inclinations = r.plan.grid.inclinations_deg;
  for (const StrokeRow& s : r.strokes) {
    pressures.push_back(s.plan.pressure_mm);
    inclinations.push_back(s.plan.inclination_deg);
  }
  std::sort(pressures.begin(), pressures.end());
  pressures.erase(std::unique(pressures.begin(), pressures.end()), pressures.end());
  std::sort(inclinations.begin(), inclinations.end());
  inclinations.erase(std::unique(inclinations.begin(), inclinations.end()), inclinations.end());
  const double cw = std::clamp(690.0 / static_cast<double>(pressures.size()), 30.0, 56.0);
  const double ch = std::clamp(0.72 * cw, 24.0, 36.0);
  const double left = 62, top = 44;
  const double grid_w = cw * static_cast<double>(pressures.size());
  const double grid_h = ch * static_cast<double>(inclinations.size());
  const double legend_x = left + grid_w + 28;
  const double width = legend_x + 210, height = std::max(top + grid_h + 48, 330.0);
  svg::Figure figure(width, height, "the plan's grid: quality and flags of every footprint");
  figure.Text(left + 0.5 * grid_w, 14, "pressure d (mm)", "middle", 11);
  const double mid_y = top + 0.5 * grid_h;
  figure.Text(14, mid_y, "inclination θ (deg)", "middle", 11,
              "transform=\"rotate(-90 14 " + Number(mid_y) + ")\"");
  for (std::size_t i = 0; i < pressures.size(); ++i) {
    figure.Text(left + cw * (static_cast<double>(i) + 0.5), top - 8, Number(pressures[i], pressures[i] == std::round(pressures[i]) ? 0 : 1), "middle", 10);
  }
  for (std::size_t j = 0; j < inclinations.size(); ++j) {
    figure.Text(left - 6, top + ch * (static_cast<double>(j) + 0.5) + 3.5,
                Number(inclinations[j], inclinations[j] == std::round(inclinations[j]) ? 0 : 1), "end", 10);
  }
  // Strokes per cell (a plan may repeat a cell): each gets a slice.
  std::map<std::pair<std::size_t, std::size_t>, std::vector<const StrokeRow*>> cells;
  for (const StrokeRow& s : r.strokes) {
    const std::size_t i = static_cast<std::size_t>(std::lower_bound(pressures.begin(), pressures.end(), s.plan.pressure_mm) - pressures.begin());
    const std::size_t j = static_cast<std::size_t>(std::lower_bound(inclinations.begin(), inclinations.end(), s.plan.inclination_deg) - inclinations.begin());
    cells[{i, j}].push_back(&s);
  }
  for (std::size_t j = 0; j < inclinations.size(); ++j) {
    for (std::size_t i = 0; i < pressures.size(); ++i) {
      if (!cells.count({i, j})) figure.Rect(left + cw * i, top + ch * j, cw, ch, "#ffffff", "stroke=\"#eee\"");
    }
  }
  for (const auto& [ij, list] : cells) {
    const double x0 = left + cw * static_cast<double>(ij.first), y0 = top + ch * static_cast<double>(ij.second);
    const double w = cw / static_cast<double>(list.size());
    for (std::size_t k = 0; k < list.size(); ++k) DrawGridCell(r, *list[k], x0 + w * static_cast<double>(k), y0, w, ch, figure);
  }
  GridLegend(r, legend_x, top, figure);
  return figure.ToString();
}

// The marker corners' residuals drawn on the sheet. The markers are drawn
// kMarkerZoom times their size around their centres, so that each corner's
// arrow stands clear of the others.
constexpr double kMarkerZoom = 3.0;

std::string ResidualFigure(const ReportData& r, const SheetData& sheet) {
  const SheetPlan& plan = r.plan.sheets[static_cast<std::size_t>(sheet.figures.sheet)];
  // The enlarged markers and the arrows may reach beyond the sheet's edges:
  // a border for them, the whole figure about 384 px wide.
  double marker_mm = 0.0;
  for (const Marker& m : plan.markers) marker_mm = std::max(marker_mm, m.size_mm);
  const double arrow_room = 1.15 * r.longest_arrow_px;
  const double draw_w = (384.0 - 2 * arrow_room) / (1.0 + kMarkerZoom * marker_mm / plan.width_mm);
  const double s = draw_w / plan.width_mm;  // page px per mm
  const double pad = 0.5 * kMarkerZoom * marker_mm * s + arrow_room;
  const double left = pad, top = 22 + pad;
  const double draw_h = plan.height_mm * s;
  const double width = left + draw_w + pad, height = top + draw_h + pad + 58;
  const std::string name = "sheet " + std::to_string(sheet.figures.sheet);
  svg::Figure figure(width, height, name + ": marker corner residuals");
  figure.Text(6, 14, name + ": RMS " + Number(sheet.figures.rms_px, 3) + " px over " +
                            std::to_string(sheet.figures.inlier_corners) + " corners" +
                            (sheet.figures.lens_model ? " (before the distortion correction " +
                                                            Number(sheet.figures.rms_before_distortion_px, 3) + " px)"
                                                      : std::string()),
              "start", 11, "font-weight=\"bold\"");
  auto px = [&](double x_mm) { return left + x_mm * s; };
  auto py = [&](double y_mm) { return top + (plan.height_mm - y_mm) * s; };
  figure.Rect(left, top, draw_w, draw_h, "#fbfbf8", "stroke=\"#999\" class=\"sheet\"");
  // The strokes, faintly, for orientation.
  for (const StrokeRow& st : r.strokes) {
    if (st.plan.sheet != sheet.figures.sheet) continue;
    const double phi = st.plan.direction_deg * std::numbers::pi / 180.0;
    const double x1 = st.plan.x_mm, y1 = st.plan.y_mm;
    const double x0 = x1 - st.plan.length_mm * std::cos(phi), y0 = y1 - st.plan.length_mm * std::sin(phi);
    figure.Line(px(x0), py(y0), px(x1), py(y1), "#e2e2e2", 1.5);
  }
  const std::vector<int>& found = sheet.stored->markers_found;
  std::map<int, const Marker*> markers;
  for (const Marker& m : plan.markers) {
    markers[m.id] = &m;
    const bool seen = std::find(found.begin(), found.end(), m.id) != found.end();
    const double h = 0.5 * m.size_mm * kMarkerZoom;
    figure.Rect(px(m.x_mm - h), py(m.y_mm + h), 2 * h * s, 2 * h * s, seen ? "#e6e6e6" : "none",
                "class=\"marker\" data-id=\"" + std::to_string(m.id) + "\" data-found=\"" + (seen ? "1" : "0") +
                    "\" stroke=\"" + (seen ? "#aaa" : "#d62728") + "\"" + (seen ? "" : " stroke-dasharray=\"3 2\""),
                "marker " + std::to_string(m.id) + (seen ? "" : ": not found in the photo"));
    figure.Text(px(m.x_mm), py(m.y_mm) + 3, std::to_string(m.id), "middle", 8, "fill=\"#888\"");
  }
  const double k = r.arrow_scale;
  for (const CornerVector& c : sheet.corners) {
    const CornerResidual& cr = c.stored.corner;
    // The corner on the enlarged marker (its planned place where the plan
    // lacks the marker).
    double sx = cr.sheet_x_mm, sy = cr.sheet_y_mm;
    if (const auto it = markers.find(cr.marker_id); it != markers.end()) {
      sx = it->second->x_mm + kMarkerZoom * (sx - it->second->x_mm);
      sy = it->second->y_mm + kMarkerZoom * (sy - it->second->y_mm);
    }
    const double x = px(sx), y = py(sy);
    const double length = cr.residual_px * k;
    const std::string color = cr.inlier ? "#1f4e99" : "#d62728";
    if (std::isfinite(c.stored.residual_before_distortion_px)) {
      figure.Circle(x, y, c.stored.residual_before_distortion_px * k, "none",
                    "stroke=\"#888\" stroke-dasharray=\"2 2\" class=\"before\" data-before-px=\"" +
                        Number(c.stored.residual_before_distortion_px, 6) + "\"");
    }
    figure.Circle(x, y, 1.8, color);
    // Sheet y up is page y down.
    figure.Arrow(x, y, x + length * c.sheet_ux, y - length * c.sheet_uy, color, 1.6, 5.0,
                 "class=\"residual\" data-marker=\"" + std::to_string(cr.marker_id) + "\" data-corner=\"" +
                     std::to_string(cr.corner) + "\" data-residual-px=\"" + Number(cr.residual_px, 6) +
                     "\" data-dx-px=\"" + Number(c.dx_px, 6) + "\" data-dy-px=\"" + Number(c.dy_px, 6) +
                     "\" data-inlier=\"" + (cr.inlier ? "1" : "0") + "\"");
  }
  // Scale: an arrow of arrow_bar_px, and what that magnifies.
  double mm_per_px = 0.0;
  for (const CornerVector& c : sheet.corners) mm_per_px += c.mm_per_px;
  if (!sheet.corners.empty()) mm_per_px /= static_cast<double>(sheet.corners.size());
  const double bar = r.arrow_bar_px * k;
  const double by = top + draw_h + pad + 16;
  figure.Arrow(6, by, 6 + bar, by, "#1f4e99", 1.6, 5.0, "class=\"scale-bar\"");
  const double magnification = mm_per_px > 0 ? (1.0 / s) / mm_per_px * k : kNaN;
  figure.Text(12 + bar, by + 4,
              Number(r.arrow_bar_px, r.arrow_bar_px < 1 ? 2 : 1) + " px in the photo (" +
                  Number(r.arrow_bar_px * mm_per_px, 3) + " mm on the sheet): arrows ×" +
                  Number(magnification, magnification >= 10 ? 0 : 1),
              "start", 10, "class=\"scale-text\"");
  double lx = 6;
  const double ly = by + 20;
  figure.Circle(lx + 4, ly - 4, 3, "#1f4e99");
  figure.Text(lx + 11, ly, "corner used", "start", 10);
  lx += 82;
  figure.Circle(lx + 4, ly - 4, 3, "#d62728");
  figure.Text(lx + 11, ly, "rejected (outlier)", "start", 10);
  lx += 108;
  figure.Rect(lx, ly - 9, 10, 10, "none", "stroke=\"#d62728\" stroke-dasharray=\"3 2\"");
  figure.Text(lx + 14, ly, "marker not found", "start", 10);
  std::string note = "markers drawn " + Number(kMarkerZoom, 0) + "× their size";
  if (sheet.figures.lens_model) {
    figure.Circle(11, ly + 16, 5, "none", "stroke=\"#888\" stroke-dasharray=\"2 2\"");
    note = "before the distortion correction; " + note;
    figure.Text(20, ly + 20, note, "start", 10);
  } else {
    figure.Text(6, ly + 20, note + "; no lens model", "start", 10);
  }
  return figure.ToString();
}

// A flagged or missing footprint's crop with its vertices over it.
std::string ThumbnailFigure(const ReportData& r, const StrokeRow& s, const Thumbnail& t,
                            double width_px) {
  const FootprintCropBox& b = t.box;
  const double scale = width_px / static_cast<double>(b.width);  // page px per crop px
  const double w = width_px, h = scale * static_cast<double>(b.height);
  svg::Figure figure(w, h, "stroke " + std::to_string(s.plan.stroke));
  figure.Image(0, 0, w, h, t.data_uri, "class=\"crop\"");
  const double q = b.px_per_mm * scale;  // page px per mm
  auto at = [&](double u, double v) {
    return svg::Point{(u - b.u_min) * q + 0.5 * scale, (b.v_max - v) * q + 0.5 * scale};
  };
  const std::size_t i = static_cast<std::size_t>(s.plan.stroke);
  std::vector<svg::Point> outline;
  for (const Point2& p : r.outlines[i]) outline.push_back(at(p.u, p.v));
  if (!outline.empty()) figure.Polyline(outline, "#2ca02c", 0.9, true, "class=\"outline\" stroke-opacity=\"0.9\"");
  auto polygon = [&](const std::vector<double>& vertices, const std::string& color, const std::string& cls,
                     const std::string& dash) {
    std::vector<svg::Point> points;
    for (std::size_t v = 0; v < 8; ++v) points.push_back(at(vertices[(i * 8 + v) * 2], vertices[(i * 8 + v) * 2 + 1]));
    if (!std::isfinite(vertices[i * 16])) return;
    figure.Polyline(points, color, 1.6, true, "class=\"" + cls + "\"" + dash);
    for (std::size_t v = 0; v < 8; ++v) figure.Circle(points[v].first, points[v].second, v == 0 ? 3.0 : 2.0, color);
    figure.Text(points[0].first + 5, points[0].second + 4, "1", "start", 10, "fill=\"" + color + "\" font-weight=\"bold\"");
  };
  polygon(r.automatic.vertices_mm, "#1f77ff", "automatic", "");
  if (s.source == FootprintSource::kCorrected) {
    polygon(r.final_footprints->vertices_mm, "#ff7f0e", "final", " stroke-dasharray=\"4 2\"");
  }
  const svg::Point o = at(0, 0);
  figure.Line(o.first - 5, o.second, o.first + 5, o.second, "#ffffff", 2.5);
  figure.Line(o.first, o.second - 5, o.first, o.second + 5, "#ffffff", 2.5);
  figure.Line(o.first - 5, o.second, o.first + 5, o.second, "#d62728", 1.2);
  figure.Line(o.first, o.second - 5, o.first, o.second + 5, "#d62728", 1.2);
  // A 2 mm scale bar (1 mm on a small crop).
  const double bar_mm = (b.width / b.px_per_mm) > 6 ? 2.0 : 1.0;
  figure.Rect(6, h - 12, bar_mm * q, 4, "#ffffff", "stroke=\"#000\" stroke-width=\"0.6\"");
  figure.Text(10 + bar_mm * q, h - 7, Number(bar_mm, 0) + " mm", "start", 9, "fill=\"#000\" stroke=\"#fff\" stroke-width=\"2.5\" paint-order=\"stroke\"");
  return figure.ToString();
}

std::string YieldChart(const ReportData& r) {
  svg::BarChart chart;
  chart.title = "footprints per flag";
  chart.y_label = "strokes";
  chart.series_names = {"strokes"};
  chart.tick_precision = 0;
  chart.values.assign(1, {});
  for (std::size_t b = 0; b < r.summary.per_flag.size(); ++b) {
    if (r.summary.per_flag[b].second == 0) continue;
    chart.categories.push_back(r.flag_codes[b]);
    chart.values[0].push_back(r.summary.per_flag[b].second);
  }
  chart.width = std::max(300.0, 170.0 + 48.0 * static_cast<double>(chart.categories.size()));
  chart.height = 220;
  return svg::RenderBarChart(chart);
}

std::string DwellScatter(const ReportData& r) {
  svg::ScatterChart chart;
  chart.title = "dwell position: measured minus planned";
  chart.x_label = "across the stroke, +u (mm)";
  chart.y_label = "along the stroke, +v (mm)";
  chart.equal_aspect = true;
  std::map<int, svg::ScatterSeries> by_sheet;
  for (const StrokeRow& s : r.strokes) {
    if (!std::isfinite(s.along_mm) || !std::isfinite(s.across_mm)) continue;
    svg::ScatterSeries& series = by_sheet[s.plan.sheet];
    series.name = "sheet " + std::to_string(s.plan.sheet);
    series.x.push_back(s.across_mm);
    series.y.push_back(s.along_mm);
    series.ids.push_back(std::to_string(s.plan.stroke));
    series.tooltips.push_back(StrokeTitle(s) + ": along " + Number(s.along_mm, 3) + " mm, across " +
                              Number(s.across_mm, 3) + " mm" + (s.flags ? "; flags: " + FlagList(s) : ""));
    series.links.push_back(r.thumbnails.count(s.plan.stroke) ? "#" + StrokeAnchor(s.plan.stroke) : "");
  }
  for (auto& [sheet, series] : by_sheet) chart.series.push_back(std::move(series));
  return svg::RenderScatterChart(chart);
}

std::string DwellMap(const ReportData& r, bool along) {
  svg::HeatMap map;
  map.title = along ? "correction along the stroke" : "correction across the stroke";
  map.x_label = "d (mm)";
  map.y_label = "θ (deg)";
  map.value_label = "mm";
  map.x = r.plan.grid.pressures_mm;
  map.y = r.plan.grid.inclinations_deg;
  std::sort(map.x.begin(), map.x.end());
  std::sort(map.y.begin(), map.y.end());
  map.values.assign(map.x.size() * map.y.size(), kNaN);
  std::vector<int> count(map.values.size(), 0);
  std::vector<double> sum(map.values.size(), 0.0);
  for (const StrokeRow& s : r.strokes) {
    const double value = along ? s.along_mm : s.across_mm;
    const auto i = std::find(map.x.begin(), map.x.end(), s.plan.pressure_mm);
    const auto j = std::find(map.y.begin(), map.y.end(), s.plan.inclination_deg);
    if (!std::isfinite(value) || i == map.x.end() || j == map.y.end()) continue;
    const std::size_t c = static_cast<std::size_t>(j - map.y.begin()) * map.x.size() + static_cast<std::size_t>(i - map.x.begin());
    sum[c] += value;
    count[c] += 1;
  }
  for (std::size_t c = 0; c < sum.size(); ++c) {
    if (count[c] > 0) map.values[c] = sum[c] / count[c];
  }
  map.width = 330;
  map.height = 250;
  return svg::RenderHeatMap(map);
}

struct OffsetFigures {
  int measured = 0;
  double mean_mm = kNaN;
  double sd_mm = kNaN;
  double max_abs_mm = kNaN;
};

OffsetFigures Offsets(const ReportData& r, bool along) {
  OffsetFigures f;
  double sum = 0.0, sq = 0.0, worst = 0.0;
  for (const StrokeRow& s : r.strokes) {
    const double v = along ? s.along_mm : s.across_mm;
    if (!std::isfinite(v)) continue;
    ++f.measured;
    sum += v;
    sq += v * v;
    worst = std::max(worst, std::abs(v));
  }
  if (f.measured == 0) return f;
  f.mean_mm = sum / f.measured;
  f.sd_mm = f.measured > 1 ? std::sqrt(std::max(0.0, (sq - f.measured * f.mean_mm * f.mean_mm) / (f.measured - 1))) : 0.0;
  f.max_abs_mm = worst;
  return f;
}

// ---------------------------------------------------------------------------
// The page

std::string Tile(const std::string& id, const std::string& value, const std::string& label,
                 const std::string& cls = "") {
  return "<div class=\"tile" + (cls.empty() ? "" : " " + cls) + "\"><div class=\"value\" id=\"" + id +
         "\">" + value + "</div><div class=\"label\">" + label + "</div></div>";
}

std::string Percent(int part, int whole) {
  return whole > 0 ? Number(100.0 * part / whole, 1) + " %" : std::string("-");
}

constexpr char kCss[] =
    ".tiles{display:flex;flex-wrap:wrap;gap:10px;margin:1em 0}"
    ".tile{border:1px solid #ddd;border-radius:6px;padding:6px 14px;min-width:96px;background:#fafafa}"
    ".tile .value{font-size:1.6em;font-weight:bold;font-variant-numeric:tabular-nums}"
    ".tile .label{font-size:0.85em;color:#555}"
    ".tile.bad .value{color:#c0392b}.tile.good .value{color:#1e7b34}\n"
    ".thumbs{display:flex;flex-wrap:wrap;gap:12px}"
    "figure.thumbnail{margin:0;width:200px;border:1px solid #ddd;border-radius:4px;padding:4px;"
    "background:#fff;break-inside:avoid}"
    "figure.thumbnail:target{outline:3px solid #ff7f0e}"
    "figure.thumbnail figcaption{font-size:0.8em;line-height:1.3}"
    ".chip{display:inline-block;background:#fdecea;color:#a61b12;border-radius:3px;padding:0 4px;"
    "margin:1px 2px 1px 0;font-size:0.9em}.chip.missing{background:#c0392b;color:#fff}"
    ".chip.done{background:#fff3e0;color:#a65a00}"
    "ul.reasons{margin:2px 0 0 0;padding-left:1.1em;color:#333}\n"
    "td.sheet-bad{color:#c0392b;font-weight:bold}\n";

// The title, the session, the counts at a glance, the warnings, the contents.
void HeaderSection(const ReportData& r, std::ostringstream& h) {
  const CalibrationReportSummary& s = r.summary;
  const std::string file = fs::path(r.session_path).filename().string();
  h << "<h1>Calibration report: " << Escape(file) << "</h1>\n";
  int calibrated = 0;
  for (const SheetData& sheet : r.sheets) calibrated += sheet.stored.has_value();
  h << "<p>Session <code>" << Escape(r.metadata.session_id) << "</code>"
    << (r.metadata.brush.empty() ? "" : ", brush " + Escape(r.metadata.brush))
    << (r.metadata.operator_name.empty() ? "" : ", operator " + Escape(r.metadata.operator_name)) << ". "
    << calibrated << " of " << r.sheets.size() << " sheet(s) calibrated; grid of "
    << r.plan.grid.inclinations_deg.size() << " inclinations × " << r.plan.grid.pressures_mm.size()
    << " pressures, " << s.strokes << " strokes.</p>\n";
  double worst_rms = 0.0;
  for (const SheetData& sheet : r.sheets) {
    if (sheet.stored) worst_rms = std::max(worst_rms, sheet.figures.rms_px);
  }
  int to_review = 0;
  for (const StrokeRow& st : r.strokes) {
    const bool done = st.source == FootprintSource::kCorrected || st.source == FootprintSource::kRejected;
    to_review += (st.flags != 0 || !st.found) && !st.NotPhotographed() && !done;
  }
  h << "<div class=\"tiles\" id=\"yield-tiles\">"
    << Tile("strokes", std::to_string(s.strokes), "strokes planned")
    << Tile("found", std::to_string(s.found), "found (" + Percent(s.found, s.strokes) + ")")
    << Tile("unflagged", std::to_string(s.unflagged), "unflagged (" + Percent(s.unflagged, s.strokes) + ")",
            s.unflagged == s.strokes ? "good" : "")
    << Tile("flagged", std::to_string(s.flagged), "flagged", s.flagged ? "bad" : "")
    << Tile("missing", std::to_string(s.missing), "missing", s.missing ? "bad" : "")
    << Tile("to-review", std::to_string(to_review), "to review",
            to_review ? "bad" : "good")
    << Tile("worst-rms", Number(worst_rms, 2) + " px", "worst homography RMS")
    << "</div>\n";
  if (!s.warnings.empty()) {
    h << "<ul class=\"warn\" id=\"warnings\">\n";
    for (const std::string& w : s.warnings) h << "<li>" << Escape(w) << "</li>\n";
    h << "</ul>\n";
  }
  h << "<p>Contents: <a href=\"#grid\">the grid</a> · <a href=\"#review\">footprints to look at</a> · "
       "<a href=\"#yield\">yield</a> · <a href=\"#dwell\">dwell-position corrections</a> · "
       "<a href=\"#sheets\">marker corners per sheet</a>. Data: <a href=\"summary.json\">summary.json</a>."
       "</p>\n";
}

// The grid by quality and flags.
void GridSection(const ReportData& r, std::ostringstream& h) {
  h << "<h2 id=\"grid\">The grid: quality and flags</h2>\n<p>One cell per stroke of the plan, at its "
       "inclination and pressure, coloured by the extraction's quality figure (higher is better). A "
       "red frame marks a flagged footprint (the codes name its flags), a red cross a footprint not "
       "found. Hover a cell for its stroke, flags and reasons; a flagged or missing cell links to its "
       "thumbnail below.</p>\n<div class=\"figures\" id=\"grid-figure\">"
    << GridFigure(r) << "</div>\n";
}

// The thumbnails of the flagged and missing footprints.
void ReviewSection(const ReportData& r, const CalibrationReportOptions& options, std::ostringstream& h) {
  h << "<h2 id=\"review\">Footprints to look at</h2>\n";
  std::vector<const StrokeRow*> shown, unphotographed;
  for (const StrokeRow& st : r.strokes) {
    if (r.thumbnails.count(st.plan.stroke)) shown.push_back(&st);
    if (!st.found && !st.sheet_calibrated) unphotographed.push_back(&st);
  }
  if (!options.thumbnails) {
    h << "<p>Thumbnails not made (<code>--no-thumbnails</code>).</p>\n";
  } else if (shown.empty()) {
    h << "<p id=\"review-none\">No footprint is flagged or missing on the calibrated sheets.</p>\n";
  } else {
    h << "<p>Every flagged or missing footprint of the calibrated sheets (" << shown.size()
      << "), cut from its sheet's rectified top view around its dwell position, travel up (+v), the "
         "right of travel right (+u). Blue: the automatic vertices (1 = the tip); orange dashed: the "
         "operator's correction; green: the traced outline; the red cross: the dwell position (the "
         "footprint frame's origin).</p>\n";
    int sheet = -1;
    for (const StrokeRow* st : shown) {
      if (st->plan.sheet != sheet) {
        if (sheet >= 0) h << "</div>\n";
        sheet = st->plan.sheet;
        h << "<h3>Sheet " << sheet << "</h3>\n<div class=\"thumbs\">\n";
      }
      std::string flags;
      for (const std::string& f : st->flag_names) flags += (flags.empty() ? "" : "|") + f;
      h << "<figure class=\"thumbnail\" id=\"" << StrokeAnchor(st->plan.stroke) << "\" data-stroke=\""
        << st->plan.stroke << "\" data-flags=\"" << flags << "\">"
        << ThumbnailFigure(r, *st, r.thumbnails.at(st->plan.stroke), options.thumbnail_width_px)
        << "<figcaption><b>stroke " << st->plan.stroke << "</b> · θ " << Number(st->plan.inclination_deg, 1)
        << "° · d " << Number(st->plan.pressure_mm, 1) << " mm · "
        << (st->found ? "quality " + Number(st->quality, 2) : std::string("not found")) << "<br>";
      for (const std::string& f : st->flag_names) {
        h << "<span class=\"chip" << (f == "missing" ? " missing" : "") << "\">" << Escape(Words(f)) << "</span>";
      }
      if (st->source == FootprintSource::kCorrected) h << "<span class=\"chip done\">corrected</span>";
      if (st->source == FootprintSource::kRejected) h << "<span class=\"chip done\">rejected</span>";
      h << "<ul class=\"reasons\">";
      for (const std::string& reason : st->reasons) h << "<li>" << Escape(reason) << "</li>";
      h << "</ul></figcaption></figure>\n";
    }
    h << "</div>\n";
  }
  if (!unphotographed.empty()) {
    h << "<p id=\"not-photographed\">" << unphotographed.size()
      << " stroke(s) are on sheets with no calibrated photo and have no thumbnail: ";
    for (std::size_t i = 0; i < unphotographed.size(); ++i) {
      if (i == 12) {
        h << " …";
        break;
      }
      h << (i ? ", " : "") << unphotographed[i]->plan.stroke;
    }
    h << ".</p>\n";
  }
}

// The yield per sheet and per flag.
void YieldSection(const ReportData& r, std::ostringstream& h) {
  const CalibrationReportSummary& s = r.summary;
  h << "<h2 id=\"yield\">Yield</h2>\n<table id=\"sheet-yield\"><tr><th>sheet</th><th>strokes</th>"
       "<th>found</th><th>unflagged</th><th>flagged</th><th>missing</th></tr>\n";
  for (const SheetData& sheet : r.sheets) {
    const SheetReportFigures& f = sheet.figures;
    h << "<tr class=\"sheet-row\"><td>" << f.sheet << (f.calibrated ? "" : " (no photo)") << "</td>"
      << html::NumberCell(f.strokes, 0) << html::NumberCell(f.found, 0) << html::NumberCell(f.unflagged, 0)
      << html::NumberCell(f.found - f.unflagged, 0) << html::NumberCell(f.missing, 0) << "</tr>\n";
  }
  h << "<tr><th>all</th>" << html::NumberCell(s.strokes, 0) << html::NumberCell(s.found, 0)
    << html::NumberCell(s.unflagged, 0) << html::NumberCell(s.flagged, 0) << html::NumberCell(s.missing, 0)
    << "</tr>\n</table>\n";
  h << "<table id=\"flag-table\"><tr><th>flag</th><th>code</th><th>strokes</th></tr>\n";
  for (std::size_t b = 0; b < s.per_flag.size(); ++b) {
    h << "<tr class=\"flag-row\" data-flag=\"" << Escape(s.per_flag[b].first) << "\"><td>"
      << Escape(Words(s.per_flag[b].first)) << "</td><td>" << Escape(r.flag_codes[b]) << "</td>"
      << html::NumberCell(s.per_flag[b].second, 0, "flag-" + s.per_flag[b].first) << "</tr>\n";
  }
  h << "</table>\n<p>A stroke may have several flags. Operator: " << s.corrected << " corrected, "
    << s.rejected << " rejected.</p>\n";
  if (s.flagged + s.missing > 0) h << "<div class=\"figures\" id=\"flag-chart\">" << YieldChart(r) << "</div>\n";
}

// The dwell-position corrections.
void DwellSection(const ReportData& r, std::ostringstream& h) {
  const OffsetFigures along = Offsets(r, true), across = Offsets(r, false);
  h << "<h2 id=\"dwell\">Dwell-position corrections</h2>\n<p>Where the extraction put each footprint's "
       "origin (the tool point's dwell position) relative to the plan: along the stroke from the "
       "reference line's centre, across it from the stroke body's centre line, mm. A tight cloud "
       "near 0 is a robot that went where it was told; a common offset is a placement error of the "
       "sheet or the robot; a trend over the grid is the brush. The extraction flags far_from_plan "
       "beyond "
    << Number(ExtractionOptions{}.max_plan_offset_mm, 1) << " mm (its default).</p>\n"
    << "<table id=\"dwell-table\"><tr><th></th><th>strokes</th><th>mean (mm)</th><th>SD (mm)</th>"
       "<th>largest |offset| (mm)</th></tr>\n";
  const std::vector<std::pair<std::string, OffsetFigures>> offsets = {{"along", along}, {"across", across}};
  for (const auto& [name, f] : offsets) {
    h << "<tr><th>" << name << "</th>" << html::NumberCell(f.measured, 0)
      << html::NumberCell(f.mean_mm, 3, "dwell-" + name + "-mean") << html::NumberCell(f.sd_mm, 3, "dwell-" + name + "-sd")
      << html::NumberCell(f.max_abs_mm, 3, "dwell-" + name + "-max") << "</tr>\n";
  }
  h << "</table>\n<div class=\"figures\" id=\"dwell-figures\">" << DwellScatter(r) << DwellMap(r, true)
    << DwellMap(r, false) << "</div>\n";
}

// The marker corners per sheet.
void SheetsSection(const ReportData& r, std::ostringstream& h) {
  h << "<h2 id=\"sheets\">Marker corners per sheet</h2>\n<p>Each detected marker corner's residual: "
       "the detected corner minus where the homography puts the marker's planned corner, drawn as an "
       "arrow on the sheet (its direction on the sheet, its length magnified, one scale for all "
       "sheets). Random arrows a fraction of a pixel long are a good homography; arrows that turn "
       "together round the sheet are lens distortion.</p>\n";
  h << "<table id=\"sheet-table\"><tr><th>sheet</th><th>markers found</th><th>corners used</th>"
       "<th>RMS (px)</th><th>RMS before distortion correction (px)</th><th>largest (px)</th>"
       "<th>residuals from</th></tr>\n";
  for (const SheetData& sheet : r.sheets) {
    const SheetReportFigures& f = sheet.figures;
    h << "<tr class=\"sheet-row\"><td>" << f.sheet << "</td>";
    if (!f.calibrated) {
      h << "<td colspan=\"6\">not calibrated (no photo)</td></tr>\n";
      continue;
    }
    h << "<td class=\"num" << (f.markers_found < f.markers_planned ? " sheet-bad" : "") << "\">"
      << f.markers_found << " / " << f.markers_planned << "</td><td class=\"num\">" << f.inlier_corners
      << " / " << f.corners << "</td>" << html::NumberCell(f.rms_px, 3, "rms-sheet" + std::to_string(f.sheet))
      << (f.lens_model ? html::NumberCell(f.rms_before_distortion_px, 3, "rms-before-sheet" + std::to_string(f.sheet))
                       : std::string("<td>no lens model</td>"))
      << html::NumberCell(f.max_residual_px, 3) << "<td>"
      << (f.lens_model ? "the lens model's stored vectors" : "the stored homography") << "</td></tr>\n";
  }
  h << "</table>\n";
  // Where the robot drew against each sheet (registration marks).
  h << "<ul id=\"registration\">\n";
  for (const SheetData& sheet : r.sheets) {
    const SheetReportFigures& f = sheet.figures;
    if (!f.calibrated || f.registration_status.empty()) continue;
    h << "<li class=\"registration-" << f.registration_status << "\">sheet " << f.sheet << ": "
      << svg::Escape(f.registration);
    if (!f.registration_marks.empty()) {
      h << "\n<table class=\"registration-marks\" id=\"registration-marks-sheet" << f.sheet
        << "\"><tr><th>mark (stroke)</th><th>direction, deg</th><th>profiles found</th>"
           "<th>across, mm</th><th>residual, mm</th><th>used</th></tr>\n";
      for (const MarkResidualRecord& m : f.registration_marks) {
        h << "<tr><td class=\"num\">" << m.stroke << "</td>" << html::NumberCell(m.direction_deg, 0)
          << "<td class=\"num\">" << m.found << " / " << m.profiles << "</td>" << html::NumberCell(m.across_mm, 3)
          << html::NumberCell(m.residual_mm, 3) << "<td>" << (m.used ? "yes" : "no: " + svg::Escape(m.why))
          << "</td></tr>\n";
      }
      h << "</table>";
    }
    h << "</li>\n";
  }
  h << "</ul>\n";
  h << "<div class=\"figures\" id=\"residuals\">\n";
  for (const SheetData& sheet : r.sheets) {
    if (!sheet.stored) continue;
    h << "<div id=\"residuals-sheet" << sheet.figures.sheet << "\">" << ResidualFigure(r, sheet) << "</div>\n";
  }
  h << "</div>\n";
}

std::string Html(const ReportData& r, const CalibrationReportOptions& options) {
  std::ostringstream h;
  h << html::PageStart("Calibration report: " + fs::path(r.session_path).filename().string(), kCss);
  HeaderSection(r, h);
  GridSection(r, h);
  ReviewSection(r, options, h);
  YieldSection(r, h);
  DwellSection(r, h);
  SheetsSection(r, h);
  h << "<p>Made by brushlab " << BRUSHLAB_VERSION << " from " << Escape(fs::path(r.session_path).filename().string()) << ".</p>\n";
  h << html::PageEnd();
  return h.str();
}

nlohmann::ordered_json Json(const ReportData& r) {
  using nlohmann::ordered_json;
  const CalibrationReportSummary& s = r.summary;
  auto number = [](double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr); };
  ordered_json j;
  j["schema"] = "brushlab.calibration_report";
  j["schema_version"] = 1;
  j["software_version"] = std::string("brushlab ") + BRUSHLAB_VERSION;
  j["session"] = {{"file", fs::path(r.session_path).filename().string()},
                  {"session_id", r.metadata.session_id},
                  {"brush", r.metadata.brush},
                  {"operator", r.metadata.operator_name},
                  {"inclinations_deg", r.plan.grid.inclinations_deg},
                  {"pressures_mm", r.plan.grid.pressures_mm}};
  ordered_json per_flag = ordered_json::object();
  for (const auto& [name, count] : s.per_flag) per_flag[name] = count;
  j["yield"] = {{"strokes", s.strokes},       {"found", s.found},         {"unflagged", s.unflagged},
                {"flagged", s.flagged},       {"missing", s.missing},     {"corrected", s.corrected},
                {"rejected", s.rejected},     {"unflagged_percent", s.UnflaggedPercent()},
                {"per_flag", per_flag}};
  ordered_json sheets = ordered_json::array();
  for (const SheetData& sheet : r.sheets) {
    const SheetReportFigures& f = sheet.figures;
    ordered_json corners = ordered_json::array();
    for (const CornerVector& c : sheet.corners) {
      const CornerResidual& cr = c.stored.corner;
      corners.push_back({{"marker_id", cr.marker_id},
                         {"corner", cr.corner},
                         {"sheet_x_mm", cr.sheet_x_mm},
                         {"sheet_y_mm", cr.sheet_y_mm},
                         {"residual_px", cr.residual_px},
                         {"dx_px", c.dx_px},
                         {"dy_px", c.dy_px},
                         {"before_distortion_px", number(c.stored.residual_before_distortion_px)},
                         {"inlier", cr.inlier}});
    }
    std::vector<int> found;
    if (sheet.stored) found = sheet.stored->markers_found;
    ordered_json marks = ordered_json::array();
    for (const MarkResidualRecord& m : f.registration_marks) {
      marks.push_back({{"stroke", m.stroke},
                       {"direction_deg", m.direction_deg},
                       {"profiles", m.profiles},
                       {"found", m.found},
                       {"across_mm", number(m.across_mm)},
                       {"residual_mm", number(m.residual_mm)},
                       {"used", m.used},
                       {"why", m.why}});
    }
    sheets.push_back({{"sheet", f.sheet},
                      {"calibrated", f.calibrated},
                      {"markers_planned", f.markers_planned},
                      {"markers_found", found},
                      {"corners", f.corners},
                      {"inlier_corners", f.inlier_corners},
                      {"rms_px", number(f.rms_px)},
                      {"rms_before_distortion_px", number(f.rms_before_distortion_px)},
                      {"lens_model", f.lens_model},
                      {"residuals_from", f.lens_model ? "lens model" : "homography"},
                      {"max_residual_px", f.calibrated ? number(f.max_residual_px) : ordered_json(nullptr)},
                      {"strokes", f.strokes},
                      {"found", f.found},
                      {"unflagged", f.unflagged},
                      {"missing", f.missing},
                      {"registration_status", f.registration_status},
                      {"registration", f.registration},
                      {"registration_marks", marks},
                      {"corner_residuals", corners}});
  }
  j["sheets"] = sheets;
  ordered_json dwell = ordered_json::object();
  for (bool along : {true, false}) {
    const OffsetFigures f = Offsets(r, along);
    dwell[along ? "along" : "across"] = {{"strokes", f.measured},
                                         {"mean_mm", number(f.mean_mm)},
                                         {"sd_mm", number(f.sd_mm)},
                                         {"max_abs_mm", number(f.max_abs_mm)}};
  }
  j["dwell_offsets"] = dwell;
  ordered_json strokes = ordered_json::array();
  for (const StrokeRow& st : r.strokes) {
    strokes.push_back({{"stroke", st.plan.stroke},
                       {"sheet", st.plan.sheet},
                       {"inclination_deg", st.plan.inclination_deg},
                       {"pressure_mm", st.plan.pressure_mm},
                       {"found", st.found},
                       {"quality", number(st.quality)},
                       {"flags", st.flag_names},
                       {"reasons", st.reasons},
                       {"source", FootprintSourceToString(st.source)},
                       {"offset_along_mm", number(st.along_mm)},
                       {"offset_across_mm", number(st.across_mm)},
                       {"thumbnail", r.thumbnails.count(st.plan.stroke) > 0}});
  }
  j["strokes"] = strokes;
  j["warnings"] = s.warnings;
  return j;
}

}  // namespace

void CalibrationReportOptions::Check() const {
  if (output_dir.empty()) throw Error("calibration report: no output folder (-o DIR)");
  thumbnail.Check();
  if (!(thumbnail_width_px >= 40)) throw Error("calibration report: thumbnail_width_px must be >= 40");
  if (!(longest_residual_arrow_px > 0)) throw Error("calibration report: longest_residual_arrow_px must be > 0");
}

std::string CalibrationReportSummary::BriefReport() const {
  std::ostringstream out;
  out << "calibration report: " << strokes << " strokes, " << found << " found, " << unflagged
      << " unflagged (" << Number(UnflaggedPercent(), 1) << " %), " << flagged << " flagged, " << missing
      << " missing";
  int calibrated = 0;
  double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
  for (const SheetReportFigures& s : sheets) {
    if (!s.calibrated) continue;
    ++calibrated;
    lo = std::min(lo, s.rms_px);
    hi = std::max(hi, s.rms_px);
  }
  out << "; " << calibrated << "/" << sheets.size() << " sheets calibrated";
  if (calibrated > 0) {
    out << ", homography RMS " << Number(lo, 2);
    if (hi > lo) out << ".." << Number(hi, 2);
    out << " px";
  }
  out << "; " << thumbnails << " thumbnails";
  return out.str();
}

CalibrationReportSummary WriteCalibrationReport(const std::string& session_path,
                                                const CalibrationReportOptions& options) {
  options.Check();
  CheckOutputFolder(options.output_dir);
  ReportData r = Read(session_path, options);
  Summarise(r, options);
  MakeThumbnails(r, options);
  std::error_code error;
  fs::create_directories(options.output_dir, error);
  if (error) throw Error(options.output_dir + ": cannot create the report folder: " + error.message());
  CalibrationReportSummary& s = r.summary;
  const fs::path dir(options.output_dir);
  s.html_path = (dir / "index.html").string();
  s.summary_path = (dir / "summary.json").string();
  WriteTextFileAtomically(s.summary_path, Json(r).dump(2) + "\n");
  WriteTextFileAtomically(s.html_path, Html(r, options));
  if (options.pdf) {
    s.pdf_path = (dir / "report.pdf").string();
    PrintHtmlToPdf(s.html_path, s.pdf_path, options.chromium);
  }
  return s;
}

}  // namespace brushlab
