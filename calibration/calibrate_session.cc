#include "calibration/calibrate_session.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <iomanip>
#include <limits>
#include <map>
#include <memory>
#include <numbers>
#include <regex>
#include <sstream>

#include <sys/resource.h>
#include <unistd.h>

#include "calibration/corrections.h"
#include "calibration/registration_storage.h"
#include "calibration/stored_calibration.h"
#include "calibration/truth_comparison.h"
#include "datasets/calibration_records.h"
#include "datasets/error.h"
#include "datasets/provenance.h"
#include "datasets/statistics.h"

namespace brushlab {
namespace {

namespace fs = std::filesystem;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// The top view rendered beside the extraction, with its wall time.
struct TimedTopView {
  TopView view;
  double wall_s = 0.0;
};
using TopViewJob = std::future<TimedTopView>;

double LayoutValue(const Plan& plan, const std::string& name, double fallback) {
  for (const auto& [key, value] : plan.layout) {
    if (key == name) return value;
  }
  return fallback;
}

std::string NotPhotographedReason(int sheet) {
  return "sheet " + std::to_string(sheet) + " has no calibrated photo";
}

AutoFootprints EmptyAutoFootprints(const Plan& plan) {
  const std::size_t n = plan.strokes.size();
  AutoFootprints f;
  f.vertices_mm.assign(n * 16, kNaN);
  f.quality.assign(n, kNaN);
  f.flags.assign(n, kFlagMissing | kFlagNotPhotographed);
  f.flag_names = FootprintFlagNames();
  for (const PlannedStroke& p : plan.strokes) f.flag_reasons.push_back(NotPhotographedReason(p.sheet));
  return f;
}

void WriteSheetCalibration(h5::File& file, const SheetCalibrationSummary& s) {
  const std::string path = "/calibration/sheets/" + std::to_string(s.sheet);
  const h5::Group group = file.OpenOrCreateGroup(path);
  const SheetHomography& h = s.homography;
  group.Write<double>("sheet_from_image", {3, 3},
                      std::vector<double>(h.sheet_from_image.begin(), h.sheet_from_image.end()),
                      "mm/px");
  std::vector<CornerResidualRecord> corners;
  for (const CornerResidual& c : h.corners) corners.push_back(CornerRecord(c));
  // The residuals before and after the distortion correction only where
  // there is one: their presence is what tells a reader the sheet has a lens
  // model (calibration/stored_calibration.h).
  const bool lens_model = h.camera.source != CameraModelSource::kNone;
  (lens_model ? CornerResidualTable() : CornerResidualTableWithoutLens())
      .Write(group, "corner_residuals", corners);
  group.SetAttribute("photo", static_cast<std::int64_t>(s.photo_index));
  group.SetAttribute("rms_px", h.rms_px);
  if (group.HasAttribute("rms_before_distortion_px")) group.DeleteAttribute("rms_before_distortion_px");
  if (lens_model) group.SetAttribute("rms_before_distortion_px", h.rms_before_distortion_px);
  // The camera model, whole: a sheet calibrated again loses the old one.
  if (group.Exists("camera")) group.Remove("camera");
  const h5::Group camera = group.CreateGroup("camera");
  const CameraModel& lens = h.camera;
  camera.SetAttribute("source", CameraModelSourceToString(lens.source));
  camera.SetAttribute("rms_px", lens.rms_px);
  camera.SetAttribute("width_px", static_cast<std::int64_t>(lens.width_px));
  camera.SetAttribute("height_px", static_cast<std::int64_t>(lens.height_px));
  if (!lens.file_name.empty()) camera.SetAttribute("file_name", lens.file_name);
  if (!h.lens_selection.empty()) camera.SetAttribute("selection", h.lens_selection);
  if (lens.source != CameraModelSource::kNone) {
    camera.Write<double>("camera_matrix", {3, 3},
                         {lens.fx_px, 0.0, lens.cx_px, 0.0, lens.fy_px, lens.cy_px, 0.0, 0.0, 1.0},
                         "px");
    camera.Write<double>("distortion_coefficients", {5},
                         std::vector<double>(lens.distortion.begin(), lens.distortion.end()), "1");
  }
  std::string found;
  for (int m : h.markers_found) found += (found.empty() ? "" : ",") + std::to_string(m);
  group.SetAttribute("markers_found", found);
  group.SetAttribute("calibrated_utc", UtcNowIso8601());
  WriteSheetRegistration(group, s.registration);
}

// Where each footprint frame's origin came from (/footprints/auto/strokes
// `origin`).
std::string OriginOf(const SheetRegistration& registration, const ExtractionOptions& extraction) {
  if (registration.OriginFromPath()) return registration.along_from_reference ? "registered_across" : "registered";
  return extraction.across_from_plan ? "plan" : "centre_line";
}

}  // namespace

void CalibrateOptions::Check() const {
  decode.Check();
  homography.Check();
  top_view.Check();
  extraction.Check();
  registration.Check();
}

std::string SheetCalibrationSummary::BriefReport() const {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3);
  out << "sheet " << sheet << ": " << homography.BriefReport(markers_planned) << "; " << strokes
      << " strokes, " << found << " found, " << unflagged << " unflagged; decode " << decode_s
      << " s, markers " << markers_s << " s, homography " << homography_s << " s, top view " << top_view_s
      << " s, extraction " << extraction_s << " s, write " << write_s << " s, total " << total_s
      << " s; " << registration.BriefReport();
  if (!written) out << "; the session already held this calibration: left as it was";
  return out.str();
}

namespace {

// The session's writer, asked for only when the sheet is to be written: the
// work before it needs the session's plan alone.
using WriterFor = std::function<SessionWriter&()>;

SheetCalibrationSummary CalibrateSheetPhotoIn(const std::string& session_path, const WriterFor& writer_for, int sheet,
                                              const std::string& photo_path, const CalibrateOptions& options) {
  options.Check();
  const auto t0 = Clock::now();
  const double c0 = CurrentProcessUsage().cpu_s;
  Plan plan;
  {
    const h5::File file = OpenSessionFile(session_path);
    plan = ReadPlan(file);
  }
  if (sheet < 0 || static_cast<std::size_t>(sheet) >= plan.sheets.size()) {
    throw Error(session_path + ": the plan has no sheet " + std::to_string(sheet) + " (sheets 0.." +
                std::to_string(static_cast<int>(plan.sheets.size()) - 1) + ")");
  }
  SheetCalibrationSummary s;
  s.sheet = sheet;
  s.photo = photo_path;
  RawPhoto raw;
  raw.sheet = sheet;
  raw.file_name = fs::path(photo_path).filename().string();
  raw.bytes = ReadFileBytes(photo_path);
  raw.mime_type = PhotoMimeTypeOf(raw.bytes, photo_path);
  raw.sha256 = Sha256Hex(raw.bytes.data(), raw.bytes.size());
  raw.imported_utc = UtcNowIso8601();
  const Image8 gray = DecodePhotoGray(raw.bytes, photo_path, options.decode);
  s.width_px = static_cast<int>(gray.width);
  s.height_px = static_cast<int>(gray.height);
  s.decoded_rgb_bytes = 3.0 * static_cast<double>(gray.width) * static_cast<double>(gray.height);
  const auto t1 = Clock::now();
  const ProcessUsage u1 = CurrentProcessUsage();
  const double c1 = u1.cpu_s;
  s.decode_peak_bytes = u1.peak_rss_bytes;
  const SheetPlan& sheet_plan = plan.sheets[static_cast<std::size_t>(sheet)];
  s.markers_planned = static_cast<int>(sheet_plan.markers.size());
  s.homography = EstimateSheetHomography(gray, sheet_plan, photo_path + " (sheet " + std::to_string(sheet) + ")",
                                         options.homography);
  const auto t2 = Clock::now();
  const ProcessUsage u2 = CurrentProcessUsage();
  const double c2 = u2.cpu_s;
  s.markers_peak_bytes = u2.peak_rss_bytes;
  // The top view is rendered on a thread of its own while the sheet is
  // registered and its footprints extracted: it needs only the photo and
  // the homography, and the registration leaves a core idle. Its wall time
  // is its thread's; its CPU time is counted with the extraction's (OpenCV
  // spreads the warp over its own threads).
  TopViewJob top_view_job;
  if (options.write_top_view) {
    top_view_job = std::async(std::launch::async, [&gray, &s, &sheet_plan, sheet, &options] {
      const auto start = Clock::now();
      TimedTopView out;
      out.view = RenderRectifiedTopView(gray, s.homography, sheet_plan, sheet, options.top_view);
      out.wall_s = Seconds(start, Clock::now());
      return out;
    });
  }
  std::vector<PlannedStroke> strokes;
  for (const PlannedStroke& p : plan.strokes) {
    if (p.sheet == sheet) strokes.push_back(p);
  }
  // The robot's repeatability: the operator's figure, else the session's
  // (recorded when it was created), else the marks' scatter alone.
  RegistrationOptions registration = options.registration;
  if (std::isnan(registration.repeatability_prior_mm)) {
    const double recorded = LayoutValue(plan, "robot_repeatability_mm", 0.0);
    if (recorded > 0.0) registration.repeatability_prior_mm = recorded;
  }
  s.registration = RegisterSheet(gray, s.homography, sheet_plan, strokes, registration);
  ExtractionOptions extraction = options.extraction;
  if (s.registration.IsUsable()) {
    for (PlannedStroke& p : strokes) p = s.registration.Register(p);
    extraction.origin_from_stroke = s.registration.OriginFromPath();
  }
  const double reference_offset_mm = LayoutValue(plan, "reference_offset_mm", 7.0);
  const double reference_length_mm = LayoutValue(plan, "reference_length_mm", 5.0);
  std::vector<FootprintExtraction> extracted = ExtractFootprints(
      gray, s.homography, strokes, reference_offset_mm, reference_length_mm, extraction, &s.extraction_timing);
  // A robot scattering along its strokes (the grid's reference lines show
  // it, the marks cannot): the origin along from each reference line.
  std::vector<double> reference_along;
  for (const FootprintExtraction& e : extracted) {
    if (plan.strokes[static_cast<std::size_t>(e.stroke)].role == StrokeRole::kGrid) {
      reference_along.push_back(e.found ? e.reference_along_mm : std::nan(""));
    }
  }
  if (ChooseAlongOrigin(reference_along, registration, &s.registration)) {
    extraction.registered_along_from_reference = true;
    extracted = ExtractFootprints(gray, s.homography, strokes, reference_offset_mm, reference_length_mm, extraction,
                                  &s.extraction_timing);
  }
  if (s.registration.OriginFromPath()) {
    const AcrossOriginSummary across = PlaceOriginAcross(strokes, s.registration.robot_scatter_mm,
                                                         registration.across_origin, &extracted);
    s.registration.reason += "; " + across.BriefReport();
  }
  const std::string origin = OriginOf(s.registration, extraction);
  TopView top;
  if (top_view_job.valid()) {
    TimedTopView timed = top_view_job.get();
    top = std::move(timed.view);
    s.top_view_s = timed.wall_s;
  }
  const auto t4 = Clock::now();
  const ProcessUsage u4 = CurrentProcessUsage();
  const double c4 = u4.cpu_s;
  s.extraction_peak_bytes = u4.peak_rss_bytes;
  // The counts are the grid's footprints; the marks' say the registration.
  for (const auto& e : extracted) {
    if (plan.strokes[static_cast<std::size_t>(e.stroke)].role != StrokeRole::kGrid) continue;
    ++s.strokes;
    s.found += e.found;
    s.unflagged += e.found && e.flags == 0;
  }
  const std::size_t n = plan.strokes.size();
  // The same photo calibrated again with the same options gives the same
  // data: the file is then left as it was.
  SessionWriter& writer = writer_for();
  s.written = writer.Commit([&](h5::File& file) {
    s.photo_index = AddRawPhoto(file, raw);
    WriteSheetCalibration(file, s);
    if (options.write_top_view) WriteTopView(file, top);
    AutoFootprints automatic = ReadAutoFootprints(file).value_or(EmptyAutoFootprints(plan));
    if (automatic.size() != n) {
      throw Error(file.file_name() + ":/footprints/auto: " + std::to_string(automatic.size()) +
                  " footprints for a plan of " + std::to_string(n) + " strokes");
    }
    automatic.flag_names = FootprintFlagNames();
    // A session calibrated before the reasons were stored has none: the
    // strokes of sheets not yet photographed get theirs now.
    automatic.flag_reasons.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      if (automatic.flag_reasons[i].empty() && automatic.flags[i] == (kFlagMissing | kFlagNotPhotographed)) {
        automatic.flag_reasons[i] = NotPhotographedReason(plan.strokes[i].sheet);
      }
    }
    std::vector<std::vector<Point2>> outlines = ReadOutlines(file, n);
    // Per-stroke extraction figures, kept beside the footprints: the other
    // sheets' rows as they were (sessions calibrated before registration
    // lack origin, reference_along_mm and body_centre_across_mm).
    std::vector<StrokeFiguresRecord> figures(n);
    if (file.IsDataset("/footprints/auto/strokes")) {
      std::vector<StrokeFiguresRecord> old = StrokeFiguresTable().Read(file.OpenDataset("/footprints/auto/strokes"));
      if (old.size() == n) figures = std::move(old);
    }
    for (std::size_t i = 0; i < n; ++i) {
      figures[i].stroke = static_cast<std::int32_t>(i);
      figures[i].sheet = plan.strokes[i].sheet;
    }
    for (const FootprintExtraction& e : extracted) {
      const std::size_t i = static_cast<std::size_t>(e.stroke);
      for (int k = 0; k < 8; ++k) {
        automatic.vertices_mm[(i * 8 + static_cast<std::size_t>(k)) * 2] = e.vertices[static_cast<std::size_t>(k)].u;
        automatic.vertices_mm[(i * 8 + static_cast<std::size_t>(k)) * 2 + 1] = e.vertices[static_cast<std::size_t>(k)].v;
      }
      automatic.quality[i] = e.quality;
      automatic.flags[i] = e.flags;
      automatic.flag_reasons[i] = e.why;  // the extraction gives every flag its reasons
      outlines[i] = e.outline;
      StrokeFiguresRecord& f = figures[i];
      f.dwell_x_mm = e.dwell_x_mm;
      f.dwell_y_mm = e.dwell_y_mm;
      f.offset_along_mm = e.offset_along_mm;
      f.offset_across_mm = e.offset_across_mm;
      f.reference_end_offset_across_mm = e.reference_end_offset_across_mm;
      f.contrast_snr = e.contrast_snr;
      f.edge_fraction = e.edge_fraction;
      f.edge_width_mm = e.edge_width_mm;
      f.origin = origin;
      f.reference_along_mm = e.reference_along_mm - e.offset_along_mm;
      f.body_centre_across_mm = e.body_centre_offset_mm - e.offset_across_mm;
    }
    WriteAutoFootprints(file, automatic);
    WriteOutlines(file, outlines);
    StrokeFiguresTable().Write(file.OpenGroup("/footprints/auto"), "strokes", figures);
    RebuildFinalFootprints(file);
  }, IfUnchanged::kSkip);
  const auto t5 = Clock::now();
  const ProcessUsage u5 = CurrentProcessUsage();
  const double c5 = u5.cpu_s;
  s.write_peak_bytes = u5.peak_rss_bytes;
  s.decode_cpu_s = c1 - c0;
  s.markers_cpu_s = c2 - c1;
  s.extraction_cpu_s = c4 - c2;
  s.write_cpu_s = c5 - c4;
  s.total_cpu_s = c5 - c0;
  s.decode_s = Seconds(t0, t1);
  s.markers_s = s.homography.markers_s;
  s.homography_s = Seconds(t1, t2) - s.markers_s;
  s.extraction_s = Seconds(t2, t4);
  s.write_s = Seconds(t4, t5);
  s.total_s = Seconds(t0, t5);
  return s;
}

// What can be checked without the work: every photo is there and a file.
void CheckPhotoFiles(const std::vector<std::pair<int, std::string>>& photos) {
  for (const auto& [sheet, path] : photos) {
    std::error_code error;
    const fs::file_status status = fs::status(path, error);
    if (!fs::is_regular_file(status)) {
      throw Error(path + " (sheet " + std::to_string(sheet) + "): " +
                  (!fs::exists(status)         ? "no such photo file"
                   : fs::is_directory(status) ? "is a folder, not a photo"
                                               : "is not a regular file (a pipe or a device?)") +
                  "; no sheet was calibrated");
    }
  }
}

// Each photo in turn through CalibrateSheetPhotoIn; `before_wrapping` is
// called with a sheet's error before it is given with the sheets' state
// (it may throw an error of its own instead).
std::vector<SheetCalibrationSummary> CalibrateEach(
    const std::string& session_path, const WriterFor& writer_for,
    const std::vector<std::pair<int, std::string>>& photos, const CalibrateOptions& options,
    const std::function<void(const SheetCalibrationSummary&)>& done, const std::function<void()>& before_wrapping) {
  std::vector<SheetCalibrationSummary> out;
  for (std::size_t i = 0; i < photos.size(); ++i) {
    try {
      out.push_back(CalibrateSheetPhotoIn(session_path, writer_for, photos[i].first, photos[i].second, options));
    } catch (const Error& e) {
      if (before_wrapping) before_wrapping();
      // "sheet 0 was", "sheets 0, 1 were".
      const auto sheets = [&](std::size_t from, std::size_t to) {
        std::string list;
        for (std::size_t k = from; k < to; ++k) list += (list.empty() ? "" : ", ") + std::to_string(photos[k].first);
        return (to - from == 1 ? "sheet " : "sheets ") + list + (to - from == 1 ? " was" : " were");
      };
      std::string state = i == 0 ? "no sheet was calibrated" : sheets(0, i) + " calibrated and saved";
      state += "; " + sheets(i, photos.size()) + " not";
      throw Error(std::string(e.what()) + " (" + state + ")");
    }
    if (done) done(out.back());
  }
  return out;
}

}  // namespace

SheetCalibrationSummary CalibrateSheetPhoto(SessionWriter& writer, int sheet, const std::string& photo_path,
                                            const CalibrateOptions& options) {
  return CalibrateSheetPhotoIn(writer.path(), [&]() -> SessionWriter& { return writer; }, sheet, photo_path, options);
}

std::vector<SheetCalibrationSummary> CalibrateSheetPhotos(
    SessionWriter& writer, const std::vector<std::pair<int, std::string>>& photos, const CalibrateOptions& options,
    const std::function<void(const SheetCalibrationSummary&)>& done) {
  CheckPhotoFiles(photos);
  return CalibrateEach(writer.path(), [&]() -> SessionWriter& { return writer; }, photos, options, done, nullptr);
}

std::vector<SheetCalibrationSummary> CalibrateSessionPhotos(
    const std::string& session_path, const SessionWriterOptions& writer_options,
    const std::vector<std::pair<int, std::string>>& photos, const CalibrateOptions& options,
    const std::function<void(const SheetCalibrationSummary&)>& done) {
  // The writer is opened (its lock, and the check of the whole file's
  // content hash) when it is first asked for, on this thread: opened on a
  // thread of its own beside the first photo's work, it read the file while
  // this thread opened and closed the same file for the plan, and HDF5 1.10,
  // sharing one file's state between the two opens, now and then crashed
  // decoding an address on the other thread. Its error, if it has one, is
  // the one given, as when it is opened first.
  std::future<std::unique_ptr<SessionWriter>> opening = std::async(std::launch::deferred, [&session_path, &writer_options] {
    return std::make_unique<SessionWriter>(session_path, writer_options);
  });
  std::unique_ptr<SessionWriter> writer;
  std::exception_ptr open_error;
  const auto open = [&]() -> SessionWriter& {
    if (!writer && !open_error) {
      try {
        writer = opening.get();
      } catch (...) {
        open_error = std::current_exception();
      }
    }
    if (open_error) std::rethrow_exception(open_error);
    return *writer;
  };
  try {
    CheckPhotoFiles(photos);
    std::vector<SheetCalibrationSummary> out = CalibrateEach(session_path, open, photos, options, done, [&] { open(); });
    open();  // no photo asked for it: its error, if it has one, all the same
    return out;
  } catch (...) {
    // An error before the writer was asked for: the writer's own error, if
    // it has one, comes first (nothing was written either way).
    if (!writer && !open_error) open();
    throw;
  }
}

ProcessUsage CurrentProcessUsage() {
  rusage r{};
  getrusage(RUSAGE_SELF, &r);
  const auto seconds = [](const timeval& t) { return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec); };
  ProcessUsage u;
  u.cpu_s = seconds(r.ru_utime) + seconds(r.ru_stime);
  u.peak_rss_bytes = 1024.0 * static_cast<double>(r.ru_maxrss);  // Linux: kB
  // Field 22 of /proc/self/stat, after the parenthesised name: the start, in
  // clock ticks since boot; /proc/uptime: now, s since boot.
  std::ifstream stat("/proc/self/stat"), uptime("/proc/uptime");
  std::string text((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  double now_s = 0.0;
  uptime >> now_s;
  const std::size_t name_end = text.rfind(')');
  if (name_end != std::string::npos && now_s > 0) {
    std::istringstream fields(text.substr(name_end + 2));
    std::string field;
    for (int i = 3; i <= 22 && fields >> field; ++i) {
      if (i == 22) u.wall_s = now_s - std::stod(field) / static_cast<double>(sysconf(_SC_CLK_TCK));
    }
  }
  return u;
}

std::string FormatCalibrationTiming(const std::vector<SheetCalibrationSummary>& sheets,
                                    const ProcessUsage& usage) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3);
  double largest_rgb = 0.0;
  for (const SheetCalibrationSummary& s : sheets) {
    largest_rgb = std::max(largest_rgb, s.decoded_rgb_bytes);
    out << "sheet " << s.sheet << " (" << s.width_px << " x " << s.height_px << " px, "
        << std::setprecision(1) << s.width_px * static_cast<double>(s.height_px) / 1e6 << " MP)"
        << std::setprecision(3) << ":\n  stage           wall s    CPU s  peak MB\n";
    // A stage's row; a CPU time or peak < 0: not measured apart.
    const auto row = [&](const char* name, double wall_s, double cpu_s, double peak_bytes, const std::string& note) {
      out << "  " << std::left << std::setw(14) << name << std::right << std::setprecision(3) << std::setw(7)
          << wall_s << "  " << std::setw(7);
      if (cpu_s >= 0) {
        out << cpu_s;
      } else {
        out << "";
      }
      out << "  " << std::setw(7) << std::setprecision(1);
      if (peak_bytes >= 0) {
        out << peak_bytes / 1e6;
      } else {
        out << "";
      }
      out << (note.empty() ? "" : "  (" + note + ")") << "\n";
    };
    row("decode", s.decode_s, s.decode_cpu_s, s.decode_peak_bytes, "");
    row("markers", s.markers_s, s.markers_cpu_s, s.markers_peak_bytes, "CPU and peak with the homography");
    row("homography", s.homography_s, -1, -1, "and lens");
    row("top view", s.top_view_s, -1, -1, "beside the extraction: CPU and peak with it");
    row("extraction", s.extraction_s, s.extraction_cpu_s, s.extraction_peak_bytes, s.extraction_timing.BriefReport());
    row("write", s.write_s, s.write_cpu_s, s.write_peak_bytes, "");
    row("total", s.total_s, s.total_cpu_s, -1, "");
  }
  out << std::setprecision(3);
  out << "process: wall " << usage.wall_s << " s, CPU " << usage.cpu_s << " s, peak memory "
      << std::setprecision(1) << usage.peak_rss_bytes / 1e6 << " MB";
  if (largest_rgb > 0) {
    out << " = " << std::setprecision(2) << usage.peak_rss_bytes / largest_rgb << " x the decoded RGB photo ("
        << std::setprecision(1) << largest_rgb / 1e6 << " MB)";
  }
  out << "\n";
  return out.str();
}

std::vector<std::pair<int, std::string>> FindSheetPhotos(const std::string& dir) {
  std::error_code error;
  if (!fs::is_directory(dir, error)) throw Error(dir + ": not a folder");
  static const std::regex kName(R"(sheet-(\d+)\.(jpg|jpeg|png|tif|tiff|JPG|JPEG|PNG|TIF|TIFF))");
  std::vector<std::pair<int, std::string>> out;
  for (const auto& entry : fs::directory_iterator(dir)) {
    std::smatch m;
    const std::string name = entry.path().filename().string();
    if (std::regex_match(name, m, kName)) out.emplace_back(std::stoi(m[1]), entry.path().string());
  }
  std::sort(out.begin(), out.end());
  for (std::size_t i = 1; i < out.size(); ++i) {
    if (out[i].first == out[i - 1].first) {
      throw Error(dir + ": two photos of sheet " + std::to_string(out[i].first) + ": " +
                  out[i - 1].second + " and " + out[i].second);
    }
  }
  if (out.empty()) throw Error(dir + ": no photos named sheet-K.jpg/.png/.tif");
  return out;
}

std::string EvaluationSummary::BriefReport() const {
  const TruthComparisonSummary& f = footprints;
  std::ostringstream out;
  out << std::fixed << std::setprecision(3);
  out << "vertex error over " << f.vertex_errors_mm.size() << " vertices of " << f.found << "/"
      << f.strokes << " footprints: median " << f.median_mm << " mm, p95 " << f.p95_mm << " mm, max "
      << f.max_mm << " mm; unflagged " << f.unflagged << " (" << std::setprecision(1)
      << f.UnflaggedPercent() << " %), their median " << std::setprecision(3)
      << f.unflagged_median_mm << " mm, p95 " << f.unflagged_p95_mm << " mm; footprints over "
      << f.bad_mm << " mm without a flag: " << f.silent_bad << "; dwell position error median along "
      << dwell_along_median_mm << " mm, across " << dwell_across_median_mm << " mm";
  return out.str();
}

EvaluationSummary EvaluateAgainstTruth(const std::string& session_path, const std::string& truth_csv,
                                       double bad_mm) {
  const h5::File file = OpenSessionFile(session_path);
  const auto automatic = ReadAutoFootprints(file);
  if (!automatic) throw Error(session_path + ": no /footprints/auto (run brushlab calibrate first)");
  std::vector<StrokeFiguresRecord> figures;
  if (file.IsDataset("/footprints/auto/strokes")) {
    figures = StrokeFiguresTable().Read(file.OpenDataset("/footprints/auto/strokes"));
  }
  const Plan plan = ReadPlan(file);
  std::ifstream in(truth_csv);
  if (!in) throw Error(truth_csv + ": cannot open");
  std::string line;
  std::getline(in, line);
  std::map<std::string, std::size_t> col;
  {
    std::stringstream header(line);
    std::string name;
    for (std::size_t i = 0; std::getline(header, name, ','); ++i) col[name] = i;
  }
  for (const char* needed : {"stroke", "dwelt", "dwell_x_mm", "dwell_y_mm", "u1_mm", "v8_mm"}) {
    if (!col.count(needed)) throw Error(truth_csv + " line 1: no column '" + needed + "'");
  }
  TruthComparison comparison(bad_mm);
  std::vector<double> along, across;
  int number = 1;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::stringstream fields(line);
    std::string x;
    while (std::getline(fields, x, ',')) f.push_back(x);
    const auto num = [&](const std::string& name) {
      const std::size_t i = col.at(name);
      if (i >= f.size()) throw Error(truth_csv + " line " + std::to_string(number) + ": too few columns");
      return std::stod(f[i]);
    };
    const int stroke = static_cast<int>(num("stroke"));
    if (num("dwelt") == 0) continue;
    if (stroke < 0 || static_cast<std::size_t>(stroke) >= automatic->size()) {
      throw Error(truth_csv + " line " + std::to_string(number) + ": stroke " + std::to_string(stroke) +
                  " is not in the session");
    }
    const std::size_t i = static_cast<std::size_t>(stroke);
    // A registration mark's footprint is no measurement of the brush.
    if (i < plan.strokes.size() && plan.strokes[i].role != StrokeRole::kGrid) continue;
    FootprintVertices truth, measured;
    for (int k = 0; k < 8; ++k) {
      truth[k] = {num("u" + std::to_string(k + 1) + "_mm"), num("v" + std::to_string(k + 1) + "_mm")};
      measured[k] = {automatic->vertices_mm[(i * 8 + k) * 2], automatic->vertices_mm[(i * 8 + k) * 2 + 1]};
    }
    if (!comparison.Add(stroke, measured, automatic->flags[i], truth).found) continue;
    if (i < figures.size()) {
      const double phi = plan.strokes[i].direction_deg * std::numbers::pi / 180.0;
      const double ex = figures[i].dwell_x_mm - num("dwell_x_mm");
      const double ey = figures[i].dwell_y_mm - num("dwell_y_mm");
      along.push_back(std::abs(ex * std::cos(phi) + ey * std::sin(phi)));
      across.push_back(std::abs(ex * std::sin(phi) - ey * std::cos(phi)));
    }
  }
  EvaluationSummary s;
  s.footprints = comparison.Summary();
  s.dwell_along_median_mm = Quantile(along, 0.5);
  s.dwell_across_median_mm = Quantile(across, 0.5);
  return s;
}

std::string FormatCalibrationReport(const std::string& session_path) {
  const h5::File file = OpenSessionFile(session_path);
  const Plan plan = ReadPlan(file);
  std::ostringstream out;
  out << std::fixed << std::setprecision(3);
  out << "calibration of " << session_path << "\n\nsheets:\n";
  for (std::size_t k = 0; k < plan.sheets.size(); ++k) {
    const std::string path = "/calibration/sheets/" + std::to_string(k);
    if (!file.IsGroup(path) || !file.OpenGroup(path).HasAttribute("rms_px")) {
      out << "  sheet " << k << ": not calibrated\n";
      continue;
    }
    const h5::Group g = file.OpenGroup(path);
    out << "  sheet " << k << ": photo " << g.GetIntAttribute("photo") << ", markers "
        << g.GetStringAttribute("markers_found") << " of " << plan.sheets[k].markers.size()
        << ", homography RMS " << g.GetDoubleAttribute("rms_px") << " px";
    // Sessions calibrated before lens models have no camera group: none.
    if (g.IsGroup("camera")) {
      const h5::Group camera = g.OpenGroup("camera");
      const std::string source = camera.GetStringAttribute("source");
      out << ", camera model " << source;
      if (source != "none" && camera.IsDataset("distortion_coefficients")) {
        const std::vector<double> d =
            camera.OpenDataset("distortion_coefficients").Read<double>();
        out << " (k1 " << std::setprecision(5) << d.at(0) << " k2 " << d.at(1) << " p1 " << d.at(2)
            << " p2 " << d.at(3) << " k3 " << d.at(4) << std::setprecision(3) << ")";
        if (g.HasAttribute("rms_before_distortion_px")) {
          out << ", RMS without it " << g.GetDoubleAttribute("rms_before_distortion_px") << " px";
        }
      }
    }
    out << "\n";
    // Sessions calibrated before registration have none stored.
    if (const auto registration = ReadSheetRegistration(g)) {
      out << "    " << registration->BriefReport() << "\n";
      for (const MarkMeasurement& m : registration->marks) {
        if (!m.used) out << "    mark " << m.stroke << " not used: " << m.why << "\n";
      }
    }
  }
  const auto automatic = ReadAutoFootprints(file);
  if (!automatic) {
    out << "\nno automatic footprints yet (brushlab calibrate)\n";
    return out.str();
  }
  const auto final_footprints = ReadFinalFootprints(file);
  out << "\nstrokes (quality higher is better; flags name the problems):\n";
  out << "  stroke sheet  incl_deg press_mm  quality  width_mm  source     flags\n";
  std::vector<std::pair<double, int>> review;
  std::size_t marks = 0;
  for (std::size_t i = 0; i < automatic->size(); ++i) {
    const auto& p = plan.strokes[i];
    // A registration mark is no footprint to review: its residual is in
    // its sheet's registration above.
    if (p.role != StrokeRole::kGrid) {
      ++marks;
      continue;
    }
    double width = kNaN;
    if (std::isfinite(automatic->vertices_mm[i * 16])) {
      width = std::abs(automatic->vertices_mm[(i * 8 + 6) * 2] - automatic->vertices_mm[(i * 8 + 2) * 2]);
    }
    const std::string source =
        final_footprints && i < final_footprints->size() ? FootprintSourceToString(final_footprints->source[i]) : "-";
    out << "  " << std::setw(6) << i << std::setw(6) << p.sheet << std::setw(10) << std::setprecision(1)
        << p.inclination_deg << std::setw(9) << p.pressure_mm << std::setprecision(3) << std::setw(9)
        << automatic->quality[i] << std::setw(10) << width << "  " << std::left << std::setw(10) << source
        << std::right << " " << FootprintFlagsToString(automatic->flags[i]) << "\n";
    const bool done = final_footprints && i < final_footprints->size() &&
                      (final_footprints->source[i] == FootprintSource::kCorrected ||
                       final_footprints->source[i] == FootprintSource::kRejected);
    if ((automatic->flags[i] != 0 || !(automatic->quality[i] >= 0.5)) && !done) {
      review.push_back({std::isfinite(automatic->quality[i]) ? automatic->quality[i] : -1.0, static_cast<int>(i)});
    }
  }
  if (marks > 0) out << "  (" << marks << " registration marks not listed: see their sheets' registration)\n";
  std::sort(review.begin(), review.end());
  out << "\nto review (" << review.size() << ", worst first):";
  for (const auto& [q, stroke] : review) out << " " << stroke;
  out << "\n";
  // Why each is to be reviewed: its flags and their reasons, or its quality.
  for (const auto& [q, stroke] : review) {
    const std::size_t i = static_cast<std::size_t>(stroke);
    out << "  stroke " << stroke << ": ";
    if (automatic->flags[i] != 0) {
      const std::string& reasons = automatic->flag_reasons[i];
      out << FootprintFlagsToString(automatic->flags[i]);
      if (!reasons.empty()) out << ": " << reasons;
    } else {
      if (std::isfinite(automatic->quality[i])) {
        out << "quality " << automatic->quality[i] << " below 0.5";
      } else {
        out << "no quality figure";
      }
    }
    out << "\n";
  }
  return out.str();
}

}  // namespace brushlab
