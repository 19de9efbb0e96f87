// interop_make_files OUT_DIR
//
// Writes, with the brushlab libraries, the files the interoperability test
// reads back with no brushlab code (tests/interop/check_files.py, h5py and
// h5dump):
//   OUT_DIR/session.h5     a fully populated session file: the default grid
//                          plan, one raw photo, one top view, automatic and
//                          final footprints, committed through SessionWriter;
//   OUT_DIR/model.h5       a model file (orders 3, 3) trained on two sessions;
//   OUT_DIR/photo.png      the raw photo's original bytes, as imported;
//   OUT_DIR/expected.json  the values a reader must find in them.
// Every value is a known pattern, so that the reader checks values (and the
// row-major order of arrays), not only names.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <iostream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "acquisition/grid_plan.h"
#include "datasets/brushlab_file.h"
#include "datasets/model_file.h"
#include "datasets/review_requests.h"
#include "datasets/provenance.h"
#include "datasets/schema.h"
#include "datasets/session.h"
#include "datasets/session_journal.h"

namespace brushlab {
namespace {

namespace fs = std::filesystem;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// A tiny JSON writer: enough for numbers, strings without control
// characters, arrays and objects.
std::string Quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string Number(double value) {
  if (!std::isfinite(value)) return "null";
  char text[64];
  std::snprintf(text, sizeof(text), "%.17g", value);
  return text;
}

template <typename T>
std::string List(const std::vector<T>& values) {
  std::string out = "[";
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) out += ", ";
    if constexpr (std::is_same_v<T, std::string>) {
      out += Quote(values[i]);
    } else {
      out += Number(static_cast<double>(values[i]));
    }
  }
  return out + "]";
}

// The vertex pattern: value of coordinate c (0 = u, 1 = v) of vertex k+1
// (k = 0..7) of stroke n. Exact in binary, distinct for every (n, k, c), so
// that a transposed or Fortran-ordered read shows up.
double AutoVertex(std::size_t n, std::size_t k, std::size_t c) {
  return static_cast<double>(n) * 100.0 + static_cast<double>(k) * 10.0 +
         static_cast<double>(c) + 0.25;
}

// The top view pattern: channel ch of pixel (row r, column col).
std::uint8_t Pixel(std::uint64_t r, std::uint64_t col, std::uint64_t ch) {
  switch (ch) {
    case 0: return static_cast<std::uint8_t>(r % 256);
    case 1: return static_cast<std::uint8_t>(col % 256);
    default: return static_cast<std::uint8_t>((r * 7 + col * 13) % 256);
  }
}

int Run(const fs::path& out_dir) {
  fs::create_directories(out_dir);
  const std::string session_path = (out_dir / "session.h5").string();
  const std::string model_path = (out_dir / "model.h5").string();
  for (const std::string& p : {session_path, model_path}) fs::remove(p);

  // --- session: header and plan -------------------------------------------
  const Plan plan = MakeGridPlan(GridOptions(), LayoutOptions());
  SessionMetadata metadata;
  metadata.operator_name = "Lam";
  metadata.brush = "wolf hair #3";
  metadata.paper = "xuan paper, 70 g/m2";
  metadata.ink = "Yidege ink";
  metadata.notes = "interoperability test session";
  metadata = CreateSessionFile(session_path, metadata, plan);
  const std::size_t n = plan.strokes.size();

  // --- the raw photo: a PNG signature and a few KB of known bytes ---------
  RawPhoto photo;
  photo.sheet = 0;
  photo.file_name = "sheet0.png";
  photo.mime_type = "image/png";
  photo.bytes = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  std::uint32_t lcg = 12345;
  while (photo.bytes.size() < 5000) {
    lcg = lcg * 1664525u + 1013904223u;
    photo.bytes.push_back(static_cast<std::uint8_t>(lcg >> 24));
  }
  {
    std::ofstream out(out_dir / "photo.png", std::ios::binary);
    out.write(reinterpret_cast<const char*>(photo.bytes.data()),
              static_cast<std::streamsize>(photo.bytes.size()));
  }
  const std::string photo_sha256 = Sha256Hex(photo.bytes.data(), photo.bytes.size());

  // --- the top view: 200 rows x 300 columns, RGB --------------------------
  TopView view;
  view.sheet = 0;
  view.px_per_mm = 2.5;
  view.image.height = 200;
  view.image.width = 300;
  view.image.channels = 3;
  for (std::uint64_t r = 0; r < view.image.height; ++r) {
    for (std::uint64_t c = 0; c < view.image.width; ++c) {
      for (std::uint64_t ch = 0; ch < 3; ++ch) view.image.pixels.push_back(Pixel(r, c, ch));
    }
  }

  // --- automatic footprints: NaN rows, flags ------------------------------
  const std::vector<std::size_t> not_found = {3, 77, n - 1};
  auto is_not_found = [&](std::size_t i) {
    for (auto k : not_found) {
      if (k == i) return true;
    }
    return false;
  };
  AutoFootprints found;
  found.flag_names = {"not_found", "low_contrast", "touches_neighbour"};
  for (std::size_t i = 0; i < n; ++i) {
    const bool missing = is_not_found(i);
    for (std::size_t k = 0; k < 8; ++k) {
      for (std::size_t c = 0; c < 2; ++c) {
        found.vertices_mm.push_back(missing ? kNaN : AutoVertex(i, k, c));
      }
    }
    found.quality.push_back(missing ? kNaN : 0.5 + static_cast<double>(i) / 1024.0);
    std::uint32_t flags = missing ? 1u : 0u;
    if (i % 7 == 2) flags |= 2u;
    if (i % 11 == 5) flags |= 4u;
    found.flags.push_back(flags);
  }

  // --- final footprints: auto, corrected, rejected, missing ---------------
  FinalFootprints final_fp;
  for (std::size_t i = 0; i < n; ++i) {
    FootprintSource source = FootprintSource::kAuto;
    if (is_not_found(i)) {
      source = i == 77 ? FootprintSource::kCorrected : FootprintSource::kMissing;
    } else if (i % 10 == 5) {
      source = FootprintSource::kCorrected;
    } else if (i == 20 || i == 21) {
      source = FootprintSource::kRejected;
    }
    final_fp.source.push_back(source);
    for (std::size_t k = 0; k < 8; ++k) {
      for (std::size_t c = 0; c < 2; ++c) {
        double value = AutoVertex(i, k, c);
        if (source == FootprintSource::kCorrected) value += 0.5;
        if (source == FootprintSource::kRejected || source == FootprintSource::kMissing) {
          value = kNaN;
        }
        final_fp.vertices_mm.push_back(value);
      }
    }
  }

  // --- acquisition record: a program, strokes completed by two runs --------
  AcquisitionRecord acquisition;
  acquisition.program = {{"G21 G90 G94", -1, false},
                         {"(stroke 0: inclination 5 deg, pressure 1 mm, sheet 0)", 0, false},
                         {"G4 P0.01", 0, true}};
  acquisition.strokes.assign(n, StrokeRecord{});
  for (std::size_t i = 0; i < n; ++i) {
    if (i < 100) acquisition.strokes[i] = {StrokeState::kCompleted, i < 60 ? 0 : 1, "2026-01-01T00:00:00Z"};
  }
  acquisition.strokes[60].state = StrokeState::kInterrupted;
  acquisition.runs = {{0, "2026-01-01T00:00:00Z", "2026-01-01T00:10:00Z", "tcp://127.0.0.1:1",
                       "connection lost", "the controller closed the connection", 2,
                       "MPos:1.000,2.000,3.000,0.000,0.000,0.000", false},
                      {1, "2026-01-01T01:00:00Z", "2026-01-01T01:10:00Z", "tcp://127.0.0.1:1",
                       "completed", "", 2, "", true}};

  {
    SessionWriter writer(session_path);
    writer.Commit([&](h5::File& file) {
      WriteAcquisition(file, acquisition);
      AddRawPhoto(file, photo);
      WriteTopView(file, view);
      WriteAutoFootprints(file, found);
      WriteFinalFootprints(file, final_fp);
      // Calibration results (calibration/calibrate_session.cc, corrections.cc).
      const h5::Group sheet = file.OpenGroup("/calibration/sheets/0");
      sheet.SetAttribute("photo", static_cast<std::int64_t>(0));
      sheet.SetAttribute("rms_px", 0.25);
      sheet.SetAttribute("markers_found", "0,1,2,3,4,5");
      sheet.SetAttribute("calibrated_utc", "2026-01-01T02:00:00Z");
      sheet.Write<double>("sheet_from_image", {3, 3}, {0.1, 0, -5, 0, -0.1, 300, 0, 0, 1}, "mm/px");
      h5::Table corners;
      corners.Add("marker_id", std::vector<std::int32_t>{0, 0}, "1")
          .Add("corner", std::vector<std::int32_t>{0, 1}, "1")
          .Add("image_x_px", std::vector<double>{100.5, 300.25}, "px")
          .Add("image_y_px", std::vector<double>{200.5, 201.0}, "px")
          .Add("sheet_x_mm", std::vector<double>{10, 30}, "mm")
          .Add("sheet_y_mm", std::vector<double>{280, 280}, "mm")
          .Add("residual_px", std::vector<double>{0.2, 0.3}, "px")
          .Add("inlier", std::vector<std::int32_t>{1, 1}, "1")
          .Add("residual_x_px", std::vector<double>{0.12, -0.18}, "px")
          .Add("residual_y_px", std::vector<double>{-0.16, 0.24}, "px")
          .Add("residual_before_distortion_px", std::vector<double>{2.5, 3.1}, "px");
      sheet.WriteTable("corner_residuals", corners);
      sheet.SetAttribute("rms_before_distortion_px", 2.8);
      const h5::Group camera = sheet.CreateGroup("camera");
      camera.SetAttribute("source", "self");
      camera.SetAttribute("rms_px", 0.25);
      camera.SetAttribute("width_px", static_cast<std::int64_t>(6000));
      camera.SetAttribute("height_px", static_cast<std::int64_t>(4000));
      camera.SetAttribute("file_name", "");
      camera.SetAttribute("selection", "none 2.800 px, k1 0.250 px -> k1");
      camera.Write<double>("camera_matrix", {3, 3}, {3605.6, 0, 2999.5, 0, 3605.6, 1999.5, 0, 0, 1},
                           "px");
      camera.Write<double>("distortion_coefficients", {5}, {-0.015, 0, 0, 0, 0}, "1");
      const std::size_t n = found.size();
      h5::Table outlines;
      outlines.Add("stroke", std::vector<std::int32_t>{0, 0, 0}, "1")
          .Add("u_mm", std::vector<double>{0, 1, -1}, "mm")
          .Add("v_mm", std::vector<double>{-2, 1, 1}, "mm");
      file.OpenGroup("/footprints/auto").WriteTable("outlines", outlines);
      std::vector<std::int32_t> index(n), zero(n, 0);
      for (std::size_t i = 0; i < n; ++i) index[i] = static_cast<std::int32_t>(i);
      const std::vector<double> values(n, 0.01);
      h5::Table strokes;
      strokes.Add("stroke", index, "1").Add("sheet", zero, "1")
          .Add("dwell_x_mm", values, "mm").Add("dwell_y_mm", values, "mm")
          .Add("offset_along_mm", values, "mm").Add("offset_across_mm", values, "mm")
          .Add("reference_end_offset_across_mm", values, "mm")
          .Add("contrast_snr", values, "1").Add("edge_fraction", values, "1")
          .Add("edge_width_mm", values, "mm")
          .Add("origin", std::vector<std::string>(n, "registered"))
          .Add("reference_along_mm", values, "mm").Add("body_centre_across_mm", values, "mm");
      file.OpenGroup("/footprints/auto").WriteTable("strokes", strokes);
      // The registration (calibration/registration_storage.cc).
      const h5::Dataset registration =
          sheet.Write<double>("sheet_from_robot", {3, 3}, {1, 0, 1.2, 0, 1, -0.8, 0, 0, 1}, "mm");
      registration.SetAttribute("status", "registered");
      registration.SetAttribute("reason", "");
      for (const char* name : {"tx_mm", "ty_mm", "angle_deg", "sigma_tx_mm", "sigma_ty_mm", "sigma_angle_deg",
                               "sigma_scale_x", "sigma_scale_y", "centre_x_mm", "centre_y_mm",
                               "mark_offset_mm", "sigma_mark_offset_mm", "rms_mm", "expected_rms_mm",
                               "robot_scatter_mm", "marks_scatter_mm", "measurement_scatter_mm",
                               "path_error_mm", "centre_line_error_mm", "along_scatter_mm"}) {
        registration.SetAttribute(name, 0.01);
      }
      registration.SetAttribute("robot_scatter_source", "marks");
      registration.SetAttribute("along_origin", "registered");
      registration.SetAttribute("scale_x", 1.0);
      registration.SetAttribute("scale_y", 1.0);
      for (const char* name : {"marks_planned", "marks_found", "marks_used"}) {
        registration.SetAttribute(name, static_cast<std::int64_t>(2));
      }
      h5::Table marks;
      marks.Add("stroke", std::vector<std::int32_t>{150, 151}, "1")
          .Add("direction_deg", std::vector<double>{0, 180}, "deg")
          .Add("profiles", std::vector<std::int32_t>{20, 20}, "1")
          .Add("found", std::vector<std::int32_t>{20, 19}, "1")
          .Add("across_mm", std::vector<double>{0.3, -0.1}, "mm")
          .Add("residual_mm", std::vector<double>{0.01, -0.01}, "mm")
          .Add("used", std::vector<std::int32_t>{1, 1}, "1")
          .Add("why", std::vector<std::string>{"", ""});
      sheet.WriteTable("mark_residuals", marks);
      h5::Table corrections;
      corrections.Add("stroke", std::vector<std::int32_t>{0}, "1")
          .Add("vertex", std::vector<std::int32_t>{1}, "1")
          .Add("old_u_mm", std::vector<double>{0.0}, "mm")
          .Add("old_v_mm", std::vector<double>{-2.0}, "mm")
          .Add("new_u_mm", std::vector<double>{0.1}, "mm")
          .Add("new_v_mm", std::vector<double>{-2.2}, "mm")
          .Add("operator", std::vector<std::string>{"Lam"})
          .Add("time_utc", std::vector<std::string>{"2026-01-01T03:00:00Z"})
          .Add("note", std::vector<std::string>{"tip moved"});
      file.OpenGroup("/footprints").WriteTable("corrections", corrections);
      AppendReviewRequests(file, {{17, "model_outlier", "a-model-id", 0.75, 14.5,
                                   "2026-01-01T04:00:00Z"}});
    });
  }
  {
    // One journal record folded in, as the review's are: the root attribute
    // journal_sequence (the record itself changes nothing here).
    RegisterJournalApplier("interop", [](h5::File&, const std::string&) {});
    SessionWriter writer(session_path);
    writer.Journal("interop", "");
    writer.FoldJournal();
    // As a writer told to accept a file changed outside brushlab records it.
    writer.Commit([](h5::File& file) {
      file.SetAttribute(kChangedContentAttribute,
                        std::string("2026-01-01T05:00:00Z: content_sha256 0123 did not match the data (4567); "
                                    "accepted as it was"));
    });
  }

  std::string session_sha256;
  {
    const h5::File file = OpenSessionFile(session_path);
    session_sha256 = file.GetStringAttribute("content_sha256");
  }

  // --- model -----------------------------------------------------------------
  ModelFileData model;
  model.brush = metadata.brush;
  model.notes = "interoperability test model";
  model.changed_content_accepted =
      "session.h5: 2026-01-01T05:00:00Z: content_sha256 0123 did not match the data (4567); fitted on as it was";
  model.order_d = 3;
  model.order_theta = 3;
  const std::size_t p = model.num_terms();
  for (std::size_t r = 0; r < 16; ++r) {
    for (std::size_t j = 0; j < p; ++j) {
      model.coefficients.push_back(static_cast<double>(r) - static_cast<double>(j) / 8.0);
    }
  }
  model.pressure_min_mm = plan.grid.pressures_mm.front();
  model.pressure_max_mm = plan.grid.pressures_mm.back();
  model.inclination_min_deg = plan.grid.inclinations_deg.front();
  model.inclination_max_deg = plan.grid.inclinations_deg.back();
  model.training = {
      {metadata.session_id, session_sha256, "session.h5", 144},
      {"0b5e9d7c-2f1a-4c3e-9a8b-7d6e5f4a3b2c", std::string(64, 'a'), "archive/older.h5", 150},
  };
  for (std::size_t r = 0; r < 16; ++r) model.rms_mm.push_back(0.125 * static_cast<double>(r + 1));
  model.rank = 16;
  model.condition_number = 42.5;
  model.footprints = 294;
  model.fit_method = "huber";
  for (std::size_t r = 0; r < 16; ++r) model.sigma_mm.push_back(0.1 + 0.01 * static_cast<double>(r));
  for (std::size_t i = 0; i < p * p; ++i) {
    model.covariance_unscaled.push_back(i % (p + 1) == 0 ? 0.5 : 0.0);
  }
  for (std::size_t i = 0; i < 16 * p; ++i) model.coefficient_standard_errors_mm.push_back(0.01);
  model.cv_method = "kfold";
  model.cv_folds = 5;
  model.cross_validation = {{1, 1, 0.4, 0.01}, {3, 3, 0.05, 0.002}};
  model.outliers = {{metadata.session_id, 17, 1.25, 12.5}};
  WriteModelFile(model_path, model);
  std::string model_id;
  {
    const h5::File file = OpenBrushlabFile(model_path, FileKind::kModel);
    model_id = file.GetStringAttribute("model_id");
  }

  // brushlab's own view of the files, for the log (the interop test does not
  // rely on it).
  for (const std::string& path : {session_path, model_path}) {
    const ValidationReport report = ValidateFile(path);
    std::cout << report.BriefReport() << "\n";
    for (const auto& issue : report.issues) std::cout << "  " << issue.ToString() << "\n";
  }

  // --- expected.json ---------------------------------------------------------
  std::ostringstream j;
  j << "{\n  \"session\": {\n";
  j << "    \"file\": \"session.h5\",\n";
  j << "    \"fully_populated\": true,\n";
  j << "    \"session_id\": " << Quote(metadata.session_id) << ",\n";
  j << "    \"content_sha256\": " << Quote(session_sha256) << ",\n";
  j << "    \"operator\": " << Quote(metadata.operator_name) << ",\n";
  j << "    \"brush\": " << Quote(metadata.brush) << ",\n";
  j << "    \"paper\": " << Quote(metadata.paper) << ",\n";
  j << "    \"ink\": " << Quote(metadata.ink) << ",\n";
  j << "    \"notes\": " << Quote(metadata.notes) << ",\n";
  j << "    \"schema_version\": " << kSessionSchemaVersion << ",\n";
  j << "    \"symbols\": {\"N\": " << n << ", \"n_theta\": " << plan.grid.inclinations_deg.size()
    << ", \"n_d\": " << plan.grid.pressures_mm.size() << ", \"H\": " << view.image.height
    << ", \"W\": " << view.image.width << "},\n";
  j << "    \"inclinations_deg\": " << List(plan.grid.inclinations_deg) << ",\n";
  j << "    \"pressures_mm\": " << List(plan.grid.pressures_mm) << ",\n";
  std::vector<std::string> roles;
  for (const PlannedStroke& s : plan.strokes) roles.push_back(Quote(StrokeRoleToString(s.role)));
  j << "    \"roles\": [";
  for (std::size_t i = 0; i < roles.size(); ++i) j << (i ? ", " : "") << roles[i];
  j << "],\n";
  j << "    \"strokes\": [\n";
  // The last row is a registration mark (the default plan lays them out).
  const std::vector<std::size_t> stroke_rows = {0, 1, 14, 15, 75, n - 1};
  for (std::size_t i = 0; i < stroke_rows.size(); ++i) {
    const PlannedStroke& s = plan.strokes[stroke_rows[i]];
    j << "      {\"row\": " << stroke_rows[i] << ", \"stroke\": " << s.stroke
      << ", \"inclination_deg\": " << Number(s.inclination_deg)
      << ", \"pressure_mm\": " << Number(s.pressure_mm) << ", \"sheet\": " << s.sheet
      << ", \"x_mm\": " << Number(s.x_mm) << ", \"y_mm\": " << Number(s.y_mm)
      << ", \"direction_deg\": " << Number(s.direction_deg)
      << ", \"length_mm\": " << Number(s.length_mm)
      << ", \"role\": " << Quote(StrokeRoleToString(s.role)) << "}"
      << (i + 1 < stroke_rows.size() ? "," : "") << "\n";
  }
  j << "    ],\n";
  j << "    \"sheets\": [\n";
  for (std::size_t k = 0; k < plan.sheets.size(); ++k) {
    const SheetPlan& sheet = plan.sheets[k];
    j << "      {\"width_mm\": " << Number(sheet.width_mm)
      << ", \"height_mm\": " << Number(sheet.height_mm)
      << ", \"dictionary\": " << Quote(sheet.dictionary) << ", \"markers\": [";
    for (std::size_t m = 0; m < sheet.markers.size(); ++m) {
      const Marker& marker = sheet.markers[m];
      j << (m ? ", " : "") << "{\"id\": " << marker.id << ", \"x_mm\": " << Number(marker.x_mm)
        << ", \"y_mm\": " << Number(marker.y_mm) << ", \"size_mm\": " << Number(marker.size_mm)
        << "}";
    }
    j << "]}" << (k + 1 < plan.sheets.size() ? "," : "") << "\n";
  }
  j << "    ],\n";
  j << "    \"layout\": {";
  for (std::size_t i = 0; i < plan.layout.size(); ++i) {
    j << (i ? ", " : "") << Quote(plan.layout[i].first) << ": " << Number(plan.layout[i].second);
  }
  j << "},\n";
  j << "    \"photo\": {\"index\": 0, \"sheet\": " << photo.sheet
    << ", \"file_name\": " << Quote(photo.file_name)
    << ", \"mime_type\": " << Quote(photo.mime_type) << ", \"sha256\": " << Quote(photo_sha256)
    << ", \"size\": " << photo.bytes.size() << ", \"original\": \"photo.png\"},\n";
  j << "    \"top_view\": {\"sheet\": " << view.sheet << ", \"px_per_mm\": "
    << Number(view.px_per_mm) << ", \"shape\": [" << view.image.height << ", "
    << view.image.width << ", " << view.image.channels << "], \"pixels\": [";
  const std::vector<std::pair<std::uint64_t, std::uint64_t>> positions = {
      {0, 0}, {0, 299}, {199, 0}, {199, 299}, {13, 257}, {150, 42}, {100, 200}};
  for (std::size_t i = 0; i < positions.size(); ++i) {
    const auto [r, c] = positions[i];
    const std::size_t base = (r * view.image.width + c) * 3;
    j << (i ? ", " : "") << "{\"row\": " << r << ", \"col\": " << c << ", \"rgb\": ["
      << int(view.image.pixels[base]) << ", " << int(view.image.pixels[base + 1]) << ", "
      << int(view.image.pixels[base + 2]) << "]}";
  }
  j << "]},\n";

  // Vertices at chosen (stroke, vertex index, coordinate) as meant, not read
  // back from the buffers: what numpy must show at [n, k, c].
  auto vertex_samples = [&](const auto& meant) {
    std::ostringstream s;
    const std::size_t idx[][3] = {{0, 0, 0}, {0, 0, 1}, {0, 7, 1}, {1, 2, 0}, {5, 4, 1},
                                  {20, 3, 0}, {42, 6, 0}, {77, 3, 1}, {100, 1, 1}, {n - 2, 7, 0}};
    bool first = true;
    for (const auto& v : idx) {
      s << (first ? "" : ", ") << "[" << v[0] << ", " << v[1] << ", " << v[2] << ", "
        << Number(meant(v[0], v[1], v[2])) << "]";
      first = false;
    }
    return s.str();
  };
  auto auto_meant = [&](std::size_t i, std::size_t k, std::size_t c) {
    return is_not_found(i) ? kNaN : AutoVertex(i, k, c);
  };
  auto final_meant = [&](std::size_t i, std::size_t k, std::size_t c) {
    switch (final_fp.source[i]) {
      case FootprintSource::kCorrected: return AutoVertex(i, k, c) + 0.5;
      case FootprintSource::kAuto: return AutoVertex(i, k, c);
      default: return kNaN;
    }
  };
  j << "    \"auto\": {\n";
  j << "      \"vertices\": [" << vertex_samples(auto_meant) << "],\n";
  j << "      \"nan_rows\": " << List(not_found) << ",\n";
  j << "      \"quality\": " << List(found.quality) << ",\n";
  j << "      \"flags\": " << List(found.flags) << ",\n";
  j << "      \"flag_names\": " << List(found.flag_names) << "\n";
  j << "    },\n";
  std::vector<std::string> sources;
  std::vector<std::size_t> final_nan_rows;
  for (std::size_t i = 0; i < n; ++i) {
    sources.push_back(FootprintSourceToString(final_fp.source[i]));
    if (std::isnan(final_fp.vertices_mm[i * 16])) final_nan_rows.push_back(i);
  }
  j << "    \"final\": {\n";
  j << "      \"vertices\": [" << vertex_samples(final_meant) << "],\n";
  j << "      \"nan_rows\": " << List(final_nan_rows) << ",\n";
  j << "      \"source\": " << List(sources) << "\n";
  j << "    }\n";
  j << "  },\n";

  j << "  \"model\": {\n";
  j << "    \"file\": \"model.h5\",\n";
  j << "    \"fully_populated\": true,\n";
  j << "    \"model_id\": " << Quote(model_id) << ",\n";
  j << "    \"brush\": " << Quote(model.brush) << ",\n";
  j << "    \"notes\": " << Quote(model.notes) << ",\n";
  j << "    \"schema_version\": " << kModelSchemaVersion << ",\n";
  j << "    \"order_d\": " << model.order_d << ",\n";
  j << "    \"order_theta\": " << model.order_theta << ",\n";
  j << "    \"symbols\": {\"P\": " << p << ", \"S\": " << model.training.size()
    << ", \"K\": " << model.cross_validation.size() << ", \"O\": " << model.outliers.size()
    << "},\n";
  j << "    \"coefficients\": [";
  const std::size_t coefficient_idx[][2] = {{0, 0}, {0, 15}, {1, 0}, {3, 5}, {15, 0}, {15, 15}};
  for (std::size_t i = 0; i < std::size(coefficient_idx); ++i) {
    const auto [r, c] = std::pair(coefficient_idx[i][0], coefficient_idx[i][1]);
    j << (i ? ", " : "") << "[" << r << ", " << c << ", " << Number(model.coefficients[r * p + c])
      << "]";
  }
  j << "],\n";
  j << "    \"coordinates\": " << List(ModelCoordinateNames()) << ",\n";
  j << "    \"pressure_range_mm\": [" << Number(model.pressure_min_mm) << ", "
    << Number(model.pressure_max_mm) << "],\n";
  j << "    \"inclination_range_deg\": [" << Number(model.inclination_min_deg) << ", "
    << Number(model.inclination_max_deg) << "],\n";
  j << "    \"training\": [";
  for (std::size_t i = 0; i < model.training.size(); ++i) {
    const TrainingSession& s = model.training[i];
    j << (i ? ", " : "") << "{\"session_id\": " << Quote(s.session_id)
      << ", \"content_sha256\": " << Quote(s.content_sha256)
      << ", \"file_name\": " << Quote(s.file_name) << ", \"footprints\": " << s.footprints << "}";
  }
  j << "],\n";
  j << "    \"rms_mm\": " << List(model.rms_mm) << ",\n";
  j << "    \"rank\": " << model.rank << ",\n";
  j << "    \"condition_number\": " << Number(model.condition_number) << ",\n";
  j << "    \"footprints\": " << model.footprints << "\n";
  j << "  }\n}\n";

  std::ofstream out(out_dir / "expected.json");
  out << j.str();
  out.close();
  if (!out) {
    std::cerr << "interop_make_files: cannot write " << (out_dir / "expected.json") << "\n";
    return 1;
  }
  std::cout << "wrote " << session_path << ", " << model_path << ", "
            << (out_dir / "expected.json").string() << "\n";
  return 0;
}

}  // namespace
}  // namespace brushlab

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: interop_make_files OUT_DIR\n";
    return 2;
  }
  try {
    return brushlab::Run(argv[1]);
  } catch (const std::exception& e) {
    std::cerr << "interop_make_files: " << e.what() << "\n";
    return 1;
  }
}
