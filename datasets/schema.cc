#include "datasets/schema.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <tuple>

#include "datasets/brushlab_file.h"
#include "datasets/calibration_records.h"
#include "datasets/correction_log.h"
#include "datasets/error.h"
#include "datasets/session_journal.h"
#include "datasets/h5.h"
#include "datasets/model_file.h"
#include "datasets/plan_records.h"
#include "datasets/review_requests.h"
#include "datasets/session.h"

namespace brushlab {
namespace {

using Kind = SchemaEntry::Kind;

SchemaEntry Group(std::string path, bool required, std::string description) {
  SchemaEntry e;
  e.kind = Kind::kGroup;
  e.path = std::move(path);
  e.required = required;
  e.description = std::move(description);
  return e;
}

SchemaEntry Data(std::string path, std::string dtype, std::vector<std::string> shape,
                 std::string units, bool required, std::string description) {
  SchemaEntry e;
  e.kind = Kind::kDataset;
  e.path = std::move(path);
  e.dtype = std::move(dtype);
  e.shape = std::move(shape);
  e.units = std::move(units);
  e.required = required;
  e.description = std::move(description);
  return e;
}

SchemaEntry Table(std::string path, std::string shape_symbol, bool required,
                  std::string description, std::vector<FieldSpec> fields) {
  SchemaEntry e = Data(std::move(path), "compound", {std::move(shape_symbol)}, "", required,
                       std::move(description));
  e.fields = std::move(fields);
  return e;
}

SchemaEntry Attr(std::string path, std::string name, std::string dtype, bool required,
                 std::string description) {
  SchemaEntry e;
  e.kind = Kind::kAttribute;
  e.path = std::move(path);
  e.attribute = std::move(name);
  e.dtype = std::move(dtype);
  e.required = required;
  e.description = std::move(description);
  return e;
}

// Root attributes shared by both kinds.
void AddHeader(std::vector<SchemaEntry>& s, FileKind kind) {
  s.push_back(Attr("/", "schema", "string", true,
                   "`" + FileKindToString(kind) + "`: what kind of brushlab file this is."));
  s.push_back(Attr("/", "schema_version", "int64", true,
                   "Version of this layout (" +
                       std::to_string(CurrentSchemaVersion(kind)) +
                       "). A reader refuses a newer version."));
  s.push_back(Attr("/", "software_version", "string", true,
                   "The brushlab that last wrote the file, e.g. `brushlab 0.1.0`."));
  s.push_back(Attr("/", "created_utc", "string", true, "ISO 8601 UTC time of creation."));
  s.push_back(Attr("/", "modified_utc", "string", true, "ISO 8601 UTC time of the last write."));
  s.push_back(Attr("/", "content_sha256", "string", true,
                   "SHA-256 (hex) over every dataset's path, type, shape and values in path "
                   "order; attributes are not part of it. Equal data, equal hash."));
}

std::vector<SchemaEntry> MakeSessionSchema() {
  std::vector<SchemaEntry> s;
  AddHeader(s, FileKind::kSession);
  s.push_back(Attr("/", "session_id", "string", true,
                   "RFC 4122 UUID of the session, made at creation, never changed."));
  s.push_back(Attr("/", "operator", "string", true, "Free text: who ran the session."));
  s.push_back(Attr("/", "brush", "string", true, "Free text: the brush used."));
  s.push_back(Attr("/", "paper", "string", true, "Free text: the paper used."));
  s.push_back(Attr("/", "ink", "string", true, "Free text: the ink used."));
  s.push_back(Attr("/", "notes", "string", true, "Free text."));
  s.push_back(Attr("/", "journal_sequence", "int64", false,
                   "Number of the last record of the write-ahead journal `.NAME.journal` folded "
                   "into the file (see Safety); absent until the first."));
  s.push_back(Attr("/", "changed_content_accepted", "string", false,
                   "One line per time a writer was told (`--accept-changed`) to work on the file "
                   "although its data did not match its `content_sha256` (changed outside "
                   "brushlab): when, and both hashes. Absent when never."));

  s.push_back(Group("/plan", true, "What the session is to draw."));
  s.push_back(Group("/plan/grid", true, "The (inclination, pressure) grid measured."));
  s.push_back(Data("/plan/grid/inclinations_deg", "float64", {"n_theta"}, "deg", true,
                   "Inclinations of the brush from the vertical, ascending."));
  s.push_back(Data("/plan/grid/pressures_mm", "float64", {"n_d"}, "mm", true,
                   "Pressures (insertion depths below the touch height), ascending."));
  s.push_back(Table(
      "/plan/strokes", "N", true,
      "One row per stroke, drawn sheet by sheet, in row order within a sheet. The dwell position is where the tool point "
      "stops, in the sheet frame; the stroke starts `length_mm` before it along `direction_deg`.",
      PlannedStrokeTable().Fields()));
  s.push_back(Group("/plan/sheets", true, "One numbered child group per sheet: 0, 1, ..."));
  s.push_back(Group("/plan/sheets/<k>", true, "Sheet k."));
  s.push_back(Attr("/plan/sheets/<k>", "width_mm", "float64", true, "Sheet width (x), mm."));
  s.push_back(Attr("/plan/sheets/<k>", "height_mm", "float64", true, "Sheet height (y), mm."));
  s.push_back(Table("/plan/sheets/<k>/markers", "*", true,
                    "Fiducial markers printed on sheet k.",
                    MarkerTable().Fields()));
  s.push_back(Attr("/plan/sheets/<k>/markers", "dictionary", "string", true,
                   "OpenCV name of the marker dictionary, e.g. `DICT_4X4_50`."));
  s.push_back(Group("/plan/layout", true,
                    "The layout the plan was made with: float64 attributes named with their "
                    "unit (`stroke_length_mm`, `dwell_s`, ...)."));

  s.push_back(Group("/acquisition", false,
                    "The robot program and what became of it, updated durably after every "
                    "completed stroke."));
  s.push_back(Table("/acquisition/program", "L", true,
                    "The program streamed to the controller, one row per G-code line.",
                    ProgramLineTable().Fields()));
  s.push_back(Table("/acquisition/strokes", "N", true,
                    "Per planned stroke: whether it was completed.",
                    StrokeRecordTable().Fields()));
  s.push_back(Table("/acquisition/runs", "R", true, "One row per run of `acquire run`.",
                    RunRecordTable().Fields()));

  s.push_back(Group("/photos", false, "Raw photos as imported, numbered 0, 1, ..."));
  s.push_back(Data("/photos/<k>", "uint8", {"*"}, "byte", true,
                   "The photo file's original bytes, unchanged."));
  s.push_back(Attr("/photos/<k>", "sheet", "int64", true, "Sheet the photo shows."));
  s.push_back(Attr("/photos/<k>", "file_name", "string", true, "Name of the imported file."));
  s.push_back(Attr("/photos/<k>", "mime_type", "string", true,
                   "`image/png`, `image/jpeg` or `image/tiff`."));
  s.push_back(Attr("/photos/<k>", "sha256", "string", true, "SHA-256 (hex) of the bytes."));
  s.push_back(Attr("/photos/<k>", "imported_utc", "string", true, "ISO 8601 UTC import time."));

  s.push_back(Group("/calibration", false, "Results of calibrating the photos."));
  s.push_back(Group("/calibration/sheets", true, "One numbered child group per sheet."));
  s.push_back(Group("/calibration/sheets/<k>", false, "Calibration of sheet k."));
  s.push_back(Data("/calibration/sheets/<k>/top_view", "uint8", {"H", "W", "*"}, "1", false,
                   "The photo rectified to the sheet frame: an HDF5 image (`CLASS=IMAGE`), "
                   "(H, W) grayscale or (H, W, 3) RGB, chunked in 256x256 tiles (smaller "
                   "for a smaller image), shuffled, deflated. Row 0 is the top of the sheet "
                   "(largest y)."));
  s.push_back(Attr("/calibration/sheets/<k>/top_view", "px_per_mm", "float64", true,
                   "Resolution of the top view, pixels per mm."));
  s.push_back(Attr("/calibration/sheets/<k>", "photo", "int64", false,
                   "The photo (child of /photos) the sheet was calibrated from."));
  s.push_back(Attr("/calibration/sheets/<k>", "rms_px", "float64", false,
                   "Reprojection RMS of the homography (and the lens model, where the sheet "
                   "has one) over the inlier marker corners, photo px."));
  s.push_back(Attr("/calibration/sheets/<k>", "rms_before_distortion_px", "float64", false,
                   "The same RMS for a plain homography (no lens model) fitted to the same "
                   "corners, photo px. Only where the sheet has a lens model (camera source not `none`)."));
  s.push_back(Attr("/calibration/sheets/<k>", "markers_found", "string", false,
                   "Ids of the plan's markers found in the photo, comma-separated."));
  s.push_back(Attr("/calibration/sheets/<k>", "calibrated_utc", "string", false,
                   "ISO 8601 UTC time of the calibration."));
  s.push_back(Data("/calibration/sheets/<k>/sheet_from_image", "float64", {"3", "3"}, "mm/px",
                   false,
                   "Homography, row-major: (x_mm, y_mm, 1) ~ H (col, row, 1), photo pixel "
                   "centres at integer coordinates (OpenCV), sheet frame in mm; H[2][2] = 1. "
                   "(col, row) are undistorted pixels where the sheet's camera model has a "
                   "lens (`camera`): the photo pixel undistorted by it, same camera matrix."));
  s.push_back(Group("/calibration/sheets/<k>/camera", false,
                    "The camera model the homography is in: OpenCV's pinhole and distortion. "
                    "Absent in sessions calibrated before lens models (read as `none`)."));
  s.push_back(Attr("/calibration/sheets/<k>/camera", "source", "string", true,
                   "`none` (photo pixels as they are), `self` (fitted to the sheet's own "
                   "marker corners) or `file` (a camera calibrated once from ChArUco board "
                   "photos, `brushlab camera calibrate`)."));
  s.push_back(Attr("/calibration/sheets/<k>/camera", "rms_px", "float64", true,
                   "Reprojection RMS of the calibration that made the model, px: the board's "
                   "corners (file) or the sheet's marker corners (self); 0 for none."));
  s.push_back(Attr("/calibration/sheets/<k>/camera", "width_px", "int64", true,
                   "Photo width the model holds for, px."));
  s.push_back(Attr("/calibration/sheets/<k>/camera", "height_px", "int64", true,
                   "Photo height the model holds for, px."));
  s.push_back(Attr("/calibration/sheets/<k>/camera", "file_name", "string", false,
                   "The camera file's name (source `file`)."));
  s.push_back(Attr("/calibration/sheets/<k>/camera", "selection", "string", false,
                   "The lens models tried on the marker corners and their RMS, and the one "
                   "chosen (source `self` or `none`)."));
  s.push_back(Data("/calibration/sheets/<k>/camera/camera_matrix", "float64", {"3", "3"}, "px",
                   false,
                   "K = [fx 0 cx; 0 fy cy; 0 0 1], row-major (not for source `none`). A self "
                   "model has the principal point at the image centre and fx = fy = half the "
                   "diagonal (only f times the coefficients shows in one photo)."));
  s.push_back(Data("/calibration/sheets/<k>/camera/distortion_coefficients", "float64", {"5"},
                   "1", false,
                   "OpenCV's k1, k2, p1, p2, k3 of normalised coordinates (not for source "
                   "`none`)."));
  s.push_back(Data("/calibration/sheets/<k>/sheet_from_robot", "float64", {"3", "3"}, "mm", false,
                   "Where the robot drew against the sheet, from the registration marks "
                   "(`role` `registration` in /plan/strokes): row-major, (x_sheet, y_sheet, 1) = M "
                   "(x_robot, y_robot, 1), the robot frame being the plan's coordinates as the robot "
                   "draws them; M = [R(angle) diag(scale_x, scale_y) | c + t - R S c] with c the "
                   "sheet's centre. The identity unless `status` is `registered` or `placed`. Footprints "
                   "of a registered sheet have their frame's origin at the registered tool point."));
  for (const auto& [name, dtype, text] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"status", "string",
            "`registered` (the transform places the strokes and each footprint's origin is the "
            "registered tool point), `placed` (the transform places the strokes; each footprint's "
            "origin across is its body's centre line, the robot scattering more than the brush's "
            "offset), `fallback` (marks too few, disagreeing or not rigid: each footprint's origin "
            "across is its body's centre line, as without marks), `no_marks` (the plan has none: "
            "the same)."},
           {"reason", "string",
            "Why this status, in words and figures: why not registered, or the two origins' "
            "expected errors that chose it."},
           {"tx_mm", "float64", "t: the sheet centre's shift, x, mm."},
           {"ty_mm", "float64", "t: the sheet centre's shift, y, mm."},
           {"angle_deg", "float64", "The robot frame's turn on the sheet, counter-clockwise, deg."},
           {"scale_x", "float64", "Scale of the robot's x (1 unless fitted)."},
           {"scale_y", "float64", "Scale of the robot's y (1 unless fitted)."},
           {"sigma_tx_mm", "float64", "Standard error of tx_mm, mm."},
           {"sigma_ty_mm", "float64", "Standard error of ty_mm, mm."},
           {"sigma_angle_deg", "float64", "Standard error of angle_deg, deg."},
           {"sigma_scale_x", "float64", "Standard error of scale_x (0 when not fitted)."},
           {"sigma_scale_y", "float64", "Standard error of scale_y (0 when not fitted)."},
           {"centre_x_mm", "float64", "c: the sheet's centre, x, mm."},
           {"centre_y_mm", "float64", "c: the sheet's centre, y, mm."},
           {"mark_offset_mm", "float64",
            "The brush's sideways offset (to the right of travel) at the marks' pressure and "
            "inclination, fitted with the transform, mm."},
           {"sigma_mark_offset_mm", "float64", "Its standard error, mm."},
           {"rms_mm", "float64", "RMS of the used marks' residuals, mm."},
           {"expected_rms_mm", "float64",
            "The RMS their measurement and the robot's scatter explain, mm (NaN: calibrated "
            "before it was stored)."},
           {"robot_scatter_mm", "float64",
            "The robot's scatter across a stroke the marks were judged with, mm: estimated from "
            "their residuals, pooled with the repeatability given at calibration."},
           {"robot_scatter_source", "string", "`marks`, `marks and prior` or `prior`."},
           {"marks_scatter_mm", "float64",
            "The robot's scatter from the marks alone, mm (NaN: too few marks)."},
           {"measurement_scatter_mm", "float64",
            "A mark's centre line's measurement scatter on this photo, median over the marks, mm."},
           {"path_error_mm", "float64",
            "A footprint origin's expected error across from the registered path (the robot's "
            "scatter and the transform's), mm."},
           {"centre_line_error_mm", "float64",
            "The same from the body's centre line (the brush's offset at the marks and the "
            "measurement), mm; the smaller decides `registered` against `placed`."},
           {"along_scatter_mm", "float64",
            "`registered`: how far the grid's reference lines scatter along their strokes from "
            "the registered dwell (1.4826 MAD), mm: the robot's placement along, which the marks "
            "cannot show (NaN: not measured)."},
           {"along_origin", "string",
            "`registered`: the footprints' origin along, `registered` (the registered dwell) or "
            "`reference_line` (each footprint's reference line: the robot scatters along beyond "
            "the path's error)."},
           {"marks_planned", "int64", "Registration marks planned on the sheet."},
           {"marks_found", "int64", "Marks whose body was found on enough profiles."},
           {"marks_used", "int64", "Marks the transform was fitted to (found, not rejected)."}}) {
    // The figures added with the robot's scatter are absent from sheets
    // calibrated before them (read as NaN), so a reader may not rely on them.
    const bool late = name == "expected_rms_mm" || name == "robot_scatter_mm" ||
                      name == "robot_scatter_source" || name == "marks_scatter_mm" ||
                      name == "measurement_scatter_mm" || name == "path_error_mm" ||
                      name == "centre_line_error_mm" || name == "along_scatter_mm" ||
                      name == "along_origin";
    s.push_back(Attr("/calibration/sheets/<k>/sheet_from_robot", name, dtype, !late, text));
  }
  s.push_back(Table("/calibration/sheets/<k>/mark_residuals", "*", false,
                    "One row per registration mark of the sheet: what was measured of it and how "
                    "far the fitted transform leaves it.",
                    MarkResidualTable().Fields()));
  s.push_back(Table("/calibration/sheets/<k>/corner_residuals", "*", false,
                    "One row per marker corner found: where it is in the photo and the sheet, "
                    "and how far the homography maps the sheet corner from it.",
                    CornerResidualTable().Fields()));

  s.push_back(Group("/footprints", false, "Footprints measured from the photos."));
  s.push_back(Group("/footprints/auto", false,
                    "What the automatic extraction found; never overwritten by corrections."));
  s.push_back(Data("/footprints/auto/vertices", "float64", {"N", "8", "2"}, "mm", true,
                   "Vertices 1..8 (u, v) of each stroke's footprint, footprint frame; NaN "
                   "where none was found."));
  s.push_back(Data("/footprints/auto/quality", "float64", {"N"}, "1", true,
                   "Quality figure per footprint, higher is better; NaN where missing."));
  s.push_back(Data("/footprints/auto/flags", "uint32", {"N"}, "1", true,
                   "Bit set of problems found, 0 = none; attribute `flag_names` names bit "
                   "0, 1, ..."));
  s.push_back(Attr("/footprints/auto/flags", "flag_names", "string", true,
                   "Name of each flag bit, in bit order."));
  s.push_back(Data("/footprints/auto/flag_reasons", "string", {"N"}, "", false,
                   "Per stroke, why it was flagged, in words and figures (reasons separated "
                   "by `; `); empty where no flag was raised. Sessions calibrated before it "
                   "was stored lack it: read as all empty."));
  s.push_back(Table("/footprints/auto/outlines", "*", false,
                    "The sub-pixel outline of each footprint found, a closed polygon per "
                    "stroke, its points in order, footprint frame (origin at the measured "
                    "dwell position). Vertices 2-4 and 6-8 are recomputed from it when an "
                    "operator moves vertex 1 or 5.",
                    OutlinePointTable().Fields()));
  s.push_back(Table("/footprints/auto/strokes", "N", false,
                    "Per stroke, what the extraction measured; NaN where not measured.",
                    StrokeFiguresTable().Fields()));
  s.push_back(Group("/footprints/final", false,
                    "The footprints models are fitted from: automatic, corrected by hand, "
                    "or rejected."));
  s.push_back(Data("/footprints/final/vertices", "float64", {"N", "8", "2"}, "mm", true,
                   "Vertices 1..8 (u, v), footprint frame; NaN where a stroke has none."));
  s.push_back(Data("/footprints/final/source", "string", {"N"}, "", true,
                   "Per stroke: `auto`, `corrected`, `rejected` or `missing`."));
  s.push_back(Table("/footprints/corrections", "*", false,
                    "Append-only log of manual corrections, in the order made; "
                    "/footprints/final is rebuilt from /footprints/auto, the outlines and "
                    "this log. Vertex 0 rejects the stroke's footprint; -1, -2, -3 are "
                    "the review tool's verdicts (accepted, flagged, withdrawn).",
                    CorrectionLogTable().Fields()));
  s.push_back(Table("/footprints/review_requests", "*", false,
                    "Append-only log of requests to review a footprint, e.g. an outlier of a "
                    "robust model fit (`brushlab fit --flag-outliers`). A request changes no "
                    "footprint; the operator corrects, rejects or keeps it.",
                    ReviewRequestTable().Fields()));
  return s;
}

std::vector<SchemaEntry> MakeModelSchema() {
  std::vector<SchemaEntry> s;
  AddHeader(s, FileKind::kModel);
  s.push_back(Attr("/", "model_id", "string", true, "RFC 4122 UUID of the model."));
  s.push_back(Attr("/", "brush", "string", true, "Free text: the brush modelled."));
  s.push_back(Attr("/", "notes", "string", true, "Free text."));
  s.push_back(Group("/model", true,
                    "The polynomial footprint model f(d, θ) = Σ_i Σ_j a_ij s_d^i s_θ^j of each "
                    "of the 16 vertex coordinates."));
  s.push_back(Attr("/model", "order_d", "int64", true, "Highest power i of the pressure."));
  s.push_back(Attr("/model", "order_theta", "int64", true,
                   "Highest power j of the inclination."));
  s.push_back(Attr("/model", "basis", "string", true,
                   "The basis and column order, in words: column i*(order_theta+1)+j holds "
                   "a_ij; s = 2*(x - min)/(max - min) - 1."));
  s.push_back(Data("/model/coefficients", "float64", {"16", "P"}, "mm", true,
                   "a_ij per coordinate: row r is coordinate r of /model/coordinates, "
                   "P = (order_d+1)*(order_theta+1)."));
  s.push_back(Data("/model/coordinates", "string", {"16"}, "", true,
                   "Names of the rows: `u1_mm`, `v1_mm`, ..., `u8_mm`, `v8_mm`."));
  s.push_back(Data("/model/pressure_range_mm", "float64", {"2"}, "mm", true,
                   "[min, max] of the training pressures: the scaling of d."));
  s.push_back(Data("/model/inclination_range_deg", "float64", {"2"}, "deg", true,
                   "[min, max] of the training inclinations: the scaling of θ."));
  s.push_back(Group("/training", true, "The exact training set."));
  s.push_back(Attr("/", "changed_content_accepted", "string", false,
                   "One line per training session whose data did not match its `content_sha256` "
                   "(changed outside brushlab) and was fitted on as it was (`fit "
                   "--accept-changed`): when, and both hashes. /training/sessions holds the hash "
                   "of the data fitted on. Absent when none."));
  s.push_back(Table("/training/sessions", "S", true, "One row per session trained on.",
                    TrainingSessionTable().Fields()));
  s.push_back(Group("/fit", true, "Fit figures."));
  s.push_back(Attr("/fit", "rank", "int64", true, "Numerical rank of the design matrix."));
  s.push_back(Attr("/fit", "condition_number", "float64", true,
                   "Condition number of the (scaled) design matrix."));
  s.push_back(Attr("/fit", "footprints", "int64", true, "Footprints fitted."));
  s.push_back(Data("/fit/rms_mm", "float64", {"16"}, "mm", true,
                   "RMS residual of each coordinate over the training set."));
  s.push_back(Attr("/fit", "method", "string", false,
                   "How the coefficients were fitted: `least_squares` (column-pivoted QR), "
                   "`huber` or `cauchy` (robust, Ceres)."));
  s.push_back(Data("/fit/sigma_mm", "float64", {"16"}, "mm", false,
                   "Residual standard deviation sqrt(RSS / (N - P)) of each coordinate (for a "
                   "robust fit, the robust scale 1.4826 MAD)."));
  s.push_back(Data("/fit/covariance_unscaled", "float64", {"P", "P"}, "1", false,
                   "(X^T X)^{-1} of the scaled design matrix (robust fit: X^T W X with the final "
                   "weights). Covariance of row r's coefficients = sigma_mm[r]^2 times it; the "
                   "standard error of a prediction at basis vector phi is "
                   "sigma_mm[r] sqrt(phi^T C phi)."));
  s.push_back(Data("/fit/coefficient_standard_errors_mm", "float64", {"16", "P"}, "mm", false,
                   "Standard error of each coefficient of /model/coefficients."));
  s.push_back(Table("/fit/cross_validation", "K", false,
                    "Cross-validation over orders, one row per order tried (infeasible orders: "
                    "inf); attributes `method` (`kfold`, `loso`) and `folds`.",
                    CrossValidationTable().Fields()));
  s.push_back(Table("/fit/outliers", "O", false,
                    "Footprints whose residual stayed large in a robust fit (kept in the fit, "
                    "down-weighted; to be sent back to review).",
                    OutlierTable().Fields()));
  return s;
}

std::vector<SchemaEntry> MakePlanSchema() {
  std::vector<SchemaEntry> s;
  s.push_back(Attr("/", "schema", "string", true,
                   "`brushlab.plan`: what kind of brushlab file this is."));
  s.push_back(Attr("/", "schema_version", "int64", true,
                   "Version of this layout (" + std::to_string(kPlanSchemaVersion) +
                       "; 1 had no `/program`, `/sheet`, `/writing`, training range, "
                       "`out_of_range` or holes; readers take both). A reader refuses a newer "
                       "version."));
  s.push_back(Attr("/", "plan_id", "string", true, "RFC 4122 UUID of the plan."));
  s.push_back(Attr("/", "created_utc", "string", true, "ISO 8601 UTC time of creation."));
  s.push_back(Attr("/", "software_version", "string", true,
                   "The brushlab that wrote the file, e.g. `brushlab 0.1.0`."));
  s.push_back(Attr("/", "text", "string", true,
                   "The characters planned (UTF-8), or the image's or JSON file's name."));
  s.push_back(Attr("/", "character_source", "string", true,
                   "`hanzi-writer-data`, `json file NAME` or `image NAME`."));
  s.push_back(Attr("/", "model_file", "string", true, "File name of the footprint model used."));
  s.push_back(Attr("/", "model_id", "string", true, "Its `model_id`."));
  s.push_back(Attr("/", "model_sha256", "string", true,
                   "SHA-256 (hex) of the model file's bytes."));
  s.push_back(Attr("/", "model_brush", "string", true, "The model's `brush`."));
  s.push_back(Attr("/", "method", "string", true,
                   "`inside` (default), `paper` or `width` (planner/trajectory.h)."));
  s.push_back(Attr("/", "model_pressure_range_mm", "float64", false,
                   "The model's training range of d, (min, max), mm."));
  s.push_back(Attr("/", "model_inclination_range_deg", "float64", false,
                   "The model's training range of θ, (min, max), deg."));
  s.push_back(Attr("/", "range_policy", "string", false,
                   "What the planner did at the edge of the training range: `bound` (d and θ "
                   "searched within it) or `report` (d down to 0, extrapolated samples flagged)."));
  s.push_back(Attr("/", "samples_out_of_range", "int64", false,
                   "The number of samples outside the training range (the sum of every "
                   "`out_of_range`)."));
  s.push_back(Attr("/", "frame", "string", false, "The frames of the file, in words."));
  s.push_back(Group("/options", true,
                    "One float64 attribute per planner option (`step_mm`, `lambda_distance`, "
                    "...)."));
  s.push_back(Table("/characters", "C", false, "One row per character planned.",
                    PlanCharacterTable().Fields()));
  s.push_back(Group("/strokes", true,
                    "Attribute `count`: the number of planned strokes K; groups `0` .. `K-1` in "
                    "writing order."));
  s.push_back(Attr("/strokes", "count", "int64", true, "K, the number of planned strokes."));
  s.push_back(Group("/strokes/<k>", true, "Planned stroke (or part of a stroke) k."));
  s.push_back(Attr("/strokes/<k>", "character", "int64", true,
                   "Character (0-based, row of `/characters`)."));
  s.push_back(Attr("/strokes/<k>", "stroke", "int64", true,
                   "Its stroke (0-based, in the source's stroke order)."));
  s.push_back(Attr("/strokes/<k>", "part", "int64", true,
                   "The part (0-based: a stroke split at a sharp turn is written in parts)."));
  s.push_back(Data("/strokes/<k>/outline", "float64", {"*", "2"}, "mm", true,
                   "The target outline of the stroke, a closed polygon (first point not "
                   "repeated), sheet frame."));
  s.push_back(Group("/strokes/<k>/holes", false,
                    "The holes of the stroke's region (the counters of 口 or 国 when the region "
                    "comes from an image); absent when the region has none."));
  s.push_back(Data("/strokes/<k>/holes/<k>", "float64", {"*", "2"}, "mm", true,
                   "One hole, a closed polygon, sheet frame; not ink."));
  s.push_back(Data("/strokes/<k>/median", "float64", {"*", "2"}, "mm", true,
                   "The medial axis the part was planned along."));
  s.push_back(Data("/strokes/<k>/samples", "float64", {"S<k>", "2"}, "mm", true,
                   "Medial-axis samples."));
  s.push_back(Data("/strokes/<k>/arc_mm", "float64", {"S<k>"}, "mm", true,
                   "Their arc length from the part's start."));
  s.push_back(Data("/strokes/<k>/stroke_width_mm", "float64", {"S<k>"}, "mm", true,
                   "SW: the outline's chord across the medial direction (or the image's "
                   "width)."));
  s.push_back(Data("/strokes/<k>/pressure_mm", "float64", {"S<k>"}, "mm", true, "d, final."));
  s.push_back(Data("/strokes/<k>/inclination_deg", "float64", {"S<k>"}, "deg", true,
                   "θ, final."));
  s.push_back(Data("/strokes/<k>/matched_pressure_mm", "float64", {"S<k>"}, "mm", true,
                   "d after width matching, before the improvement."));
  s.push_back(Data("/strokes/<k>/matched_inclination_deg", "float64", {"S<k>"}, "deg", true,
                   "θ after width matching, before the improvement."));
  s.push_back(Data("/strokes/<k>/heading_deg", "float64", {"S<k>"}, "deg", true,
                   "Direction of travel of the tool point (the footprint's +v), 0 = +x, "
                   "counter-clockwise."));
  s.push_back(Data("/strokes/<k>/centres", "float64", {"S<k>", "2"}, "mm", true,
                   "Footprint centres (midpoint of vertices 3 and 7)."));
  s.push_back(Data("/strokes/<k>/footprints", "float64", {"S<k>", "8", "2"}, "mm", true,
                   "The model's predicted 8 vertices per sample, sheet frame."));
  s.push_back(Data("/strokes/<k>/outside_mm", "float64", {"S<k>"}, "mm", true,
                   "Distance of the worst vertex outside the outline (0 = inside)."));
  s.push_back(Data("/strokes/<k>/out_of_range", "uint8", {"S<k>"}, "1", false,
                   "1 where the sample's (d, θ) lies outside the model's training range (its "
                   "footprint is extrapolated)."));
  s.push_back(Data("/strokes/<k>/dwell_s", "float64", {"S<k>"}, "s", false,
                   "How long the brush stays pressed at the sample before it moves on (the "
                   "corner pause, `plan --corner-pause-s`; the program's `G4 P` after the "
                   "sample's move); 0 = none. Absent in files written before it existed: read "
                   "as 0."));
  s.push_back(Data("/strokes/<k>/poses", "float64", {"S<k>", "5"}, "mm, mm, mm, deg, deg", false,
                   "Robot pose per sample: x, y, z of the tool point, roll A, pitch B (attribute "
                   "`columns`). The controller interpolates linearly between them."));
  s.push_back(Attr("/strokes/<k>/poses", "columns", "string", true,
                   "`x_mm`, `y_mm`, `z_mm`, `roll_deg`, `pitch_deg`."));
  s.push_back(Table("/figures", "F", false,
                    "One row per check of the plan; areas are fractions of the target area.",
                    PlanFiguresTable().Fields()));
  s.push_back(Group("/images", false,
                    "Overlays of target and ink: covered grey, outlying red, missed blue; the "
                    "same raster as `/figures`."));
  s.push_back(Data("/images/<name>", "uint8", {"*", "*", "3"}, "1", true,
                   "An RGB HDF5 image (`CLASS=IMAGE`), (H, W, 3)."));
  s.push_back(Attr("/images/<name>", "title", "string", true,
                   "`simulated`, `robot`, `width/simulated`, ..."));
  s.push_back(Data("/gcode", "string", {"1"}, "", false,
                   "The robot program, as `--gcode` writes it (acquisition's writer)."));
  s.push_back(Table("/program", "L", false,
                    "The same program line by line, as `brushlab write` streams it; `stroke` is "
                    "the row of `/strokes` the line draws.",
                    ProgramLineTable().Fields()));
  s.push_back(Group("/sheet", false, "Where the sheet lies in the machine frame."));
  s.push_back(Attr("/sheet", "origin_x_mm", "float64", true,
                   "The sheet's lower-left corner (the sheet frame's origin) in the machine "
                   "frame: poses = sheet frame + origin."));
  s.push_back(Attr("/sheet", "origin_y_mm", "float64", true, "The same, y."));
  s.push_back(Attr("/sheet", "width_mm", "float64", true, "The sheet's width."));
  s.push_back(Attr("/sheet", "height_mm", "float64", true, "The sheet's height."));
  s.push_back(Attr("/sheet", "frame", "string", false, "The frame, in words."));
  s.push_back(Group("/writing", false,
                    "The record of writing the plan on a robot (`brushlab write`), updated "
                    "durably before each stroke's first line is sent and after its closing line "
                    "is acknowledged. Absent until the first `write`."));
  s.push_back(Table("/writing/program", "L", true, "The program as streamed.",
                    ProgramLineTable().Fields()));
  s.push_back(Table("/writing/strokes", "K", true,
                    "Per row of `/strokes`: whether it was written; `run` is the row of "
                    "`/writing/runs`.",
                    StrokeRecordTable().Fields()));
  s.push_back(Table("/writing/runs", "R", true,
                    "One row per run of `brushlab write`; `last_acknowledged_line` is a row of "
                    "`/writing/program`.",
                    RunRecordTable().Fields()));
  s.push_back(Attr("/", "parent_plan_id", "string", false,
                   "A plan refined from another (`brushlab plan refine`): its parent's "
                   "`plan_id`. Absent in a planned plan."));
  s.push_back(Attr("/", "parent_plan_file", "string", false, "The parent's file name."));
  s.push_back(Attr("/", "refinement", "int64", false,
                   "Refinements since the planned plan (1, 2, ...)."));
  s.push_back(Attr("/", "refinement_summary", "string", false,
                   "What the refinement changed: samples measured and changed, mean steps, "
                   "steps bounded, values held at the training range or the machine's limits."));
  s.push_back(Group("/assessment", false,
                    "The written sheet measured from its photo (`brushlab assess`, "
                    "planner/assessment.h), replaced by the next assessment, dropped when the "
                    "plan is planned again."));
  s.push_back(Attr("/assessment", "photo_file", "string", true, "The photo's file name."));
  s.push_back(Attr("/assessment", "photo_sha256", "string", true, "SHA-256 (hex) of the photo's bytes."));
  s.push_back(Attr("/assessment", "plan_id", "string", true, "The `plan_id` of the plan assessed."));
  s.push_back(Attr("/assessment", "created_utc", "string", true, "ISO 8601 UTC time of the assessment."));
  s.push_back(Attr("/assessment", "software_version", "string", true, "The brushlab that assessed it."));
  s.push_back(Attr("/assessment", "registration", "string", true, "How the photo was registered to the sheet: `markers` (the printed markers, the calibration's homography and lens)."));
  s.push_back(Attr("/assessment", "registration_summary", "string", true, "The registration in words."));
  s.push_back(Attr("/assessment", "markers_found", "int64", true, "Markers found on the photo."));
  s.push_back(Attr("/assessment", "markers_planned", "int64", true, "Markers printed on the sheet."));
  s.push_back(Attr("/assessment", "rms_px", "float64", true, "The markers' corner RMS, photo px."));
  s.push_back(Attr("/assessment", "lens", "string", true, "The lens model used."));
  s.push_back(Attr("/assessment", "paper_level", "float64", true, "Paper's brightness once the light is divided out."));
  s.push_back(Attr("/assessment", "ink_level", "float64", true, "Ink's brightness, the same way."));
  s.push_back(Attr("/assessment", "threshold", "float64", true, "Ink is below this: half way between the two levels."));
  s.push_back(Attr("/assessment", "otsu_threshold", "float64", true, "Otsu's split of the same histogram, for the record."));
  s.push_back(Attr("/assessment", "seconds", "float64", true, "The assessment's wall-clock time, s."));
  s.push_back(Attr("/assessment", "cpu_seconds", "float64", true, "Its CPU time, s."));
  s.push_back(Attr("/assessment", "raster_min_x_mm", "float64", true, "The comparison raster, as `/figures`'s: pixel (c, r) centred at x = min_x + (c + 0.5) / s, y = max_y - (r + 0.5) / s."));
  s.push_back(Attr("/assessment", "raster_max_y_mm", "float64", true, "See `raster_min_x_mm`."));
  s.push_back(Attr("/assessment", "raster_px_per_mm", "float64", true, "s, the raster's resolution, px/mm."));
  s.push_back(Data("/assessment/ink", "uint8", {"H", "W"}, "1", true,
                   "The ink segmented from the photo on the comparison raster, 1 = ink."));
  s.push_back(Data("/assessment/overlay", "uint8", {"H", "W", "3"}, "1", true,
                   "The target and the ink overlaid (HDF5 image): covered grey, outlying red, "
                   "missed blue."));
  s.push_back(Table(
      "/assessment/regions", "G", true,
      "One row for the sheet, one per character, one per row of `/strokes`; every raster pixel "
      "belongs to the stroke of the nearest planned sample, so the strokes' areas add up to the "
      "sheet's. Parts as `plan evaluate` names them; `hook`: a turn within 8 mm of a stroke's "
      "end; `crossing`: missed target inside two or more strokes' regions.",
      AssessmentRegionTable().Fields()));
  s.push_back(Table("/assessment/samples", "S", true,
                    "Per planned sample: the target missed and the ink outside the target "
                    "nearest to it, left and right of its direction of travel.",
                    AssessmentSampleTable().Fields()));
  return s;
}

// ---------------------------------------------------------------------------
// Validation

bool TypeMatches(const std::string& dtype, const h5::TypeInfo& type) {
  using C = h5::TypeInfo::Class;
  if (dtype == "float64" || dtype == "float32") return type.type_class == C::kFloat;
  if (dtype == "string") return type.type_class == C::kString;
  if (dtype == "compound") return type.type_class == C::kCompound;
  if (dtype == "uint8" || dtype == "uint32" || dtype == "int32" || dtype == "int64") {
    return type.type_class == C::kInteger;
  }
  return false;
}

// Concrete paths matching a pattern with "<k>" components (numbered
// children) or "<name>" components (any child) that exist in the file.
// Non-numbered children where numbered ones are expected are reported.
std::vector<std::string> Expand(const h5::File& file, const std::string& pattern,
                                std::vector<ValidationIssue>& issues) {
  std::vector<std::string> current = {""};
  std::stringstream parts(pattern);
  std::string part;
  static const std::regex kNumber("^(0|[1-9][0-9]*)$");
  std::vector<std::string> components;
  while (std::getline(parts, part, '/')) {
    if (!part.empty()) components.push_back(part);
  }
  for (std::size_t c = 0; c < components.size(); ++c) {
    std::vector<std::string> next;
    for (const std::string& prefix : current) {
      if (components[c] != "<k>" && components[c] != "<name>") {
        next.push_back(prefix + "/" + components[c]);
        continue;
      }
      const std::string parent = prefix.empty() ? "/" : prefix;
      if (!file.IsGroup(parent)) continue;
      for (const std::string& child : file.OpenGroup(parent).Children()) {
        if (components[c] == "<name>" || std::regex_match(child, kNumber)) {
          next.push_back(prefix + "/" + child);
        } else if (c + 1 == components.size()) {
          issues.push_back({ValidationIssue::Severity::kError, prefix + "/" + child,
                            "expected a numbered child (0, 1, ...) here"});
        }
      }
    }
    current = std::move(next);
  }
  if (components.empty()) return {"/"};
  return current;
}

std::string Parent(const std::string& path) {
  const auto slash = path.rfind('/');
  return slash == 0 || slash == std::string::npos ? "/" : path.substr(0, slash);
}

std::string ShapeString(const h5::Shape& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + (shape.size() == 1 ? ",)" : ")");
}

std::string SymbolicShapeString(const std::vector<std::string>& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + shape[i];
  return s + (shape.size() == 1 ? ",)" : ")");
}

class Validator {
 public:
  Validator(const h5::File& file, FileKind kind, ValidationReport& report)
      : file_(file), kind_(kind), report_(report) {}

  void Run() {
    for (const SchemaEntry& entry : SchemaEntries(kind_)) CheckEntry(entry);
    FindUndocumented();
    CrossChecks();
    CheckContentHash();
  }

 private:
  void Error(const std::string& path, const std::string& message) {
    report_.issues.push_back({ValidationIssue::Severity::kError, path, message});
  }
  void Warning(const std::string& path, const std::string& message) {
    report_.issues.push_back({ValidationIssue::Severity::kWarning, path, message});
  }

  // An entry is checked wherever its parent exists (an attribute: wherever
  // its object exists); "<k>" components expand to the numbered children.
  void CheckEntry(const SchemaEntry& entry) {
    std::vector<ValidationIssue> expand_issues;
    const std::vector<std::string> paths = Expand(file_, entry.path, expand_issues);
    if (entry.kind != Kind::kAttribute) {
      for (auto& issue : expand_issues) report_.issues.push_back(issue);
    }
    for (const std::string& path : paths) {
      const std::string parent = entry.kind == Kind::kAttribute ? path : Parent(path);
      if (parent == "/" || file_.Exists(parent)) Check(entry, path);
    }
  }

  void Check(const SchemaEntry& entry, const std::string& path) {
    documented_.insert(path);
    switch (entry.kind) {
      case Kind::kGroup:
        if (!file_.Exists(path)) {
          if (entry.required) Error(path, "missing group");
        } else if (!file_.IsGroup(path)) {
          Error(path, "expected a group");
        }
        break;
      case Kind::kAttribute: CheckAttribute(entry, path); break;
      case Kind::kDataset: CheckDataset(entry, path); break;
    }
  }

  void CheckAttribute(const SchemaEntry& entry, const std::string& path) {
    if (!file_.Exists(path)) return;
    const h5::Object* object = nullptr;
    h5::Group group;
    h5::Dataset dataset;
    if (file_.IsGroup(path)) {
      group = path == "/" ? file_.OpenGroup("/") : file_.OpenGroup(path);
      object = &group;
    } else {
      dataset = file_.OpenDataset(path);
      object = &dataset;
    }
    if (!object->HasAttribute(entry.attribute)) {
      if (entry.required) Error(path, "missing attribute '" + entry.attribute + "'");
      return;
    }
    const h5::TypeInfo type = object->AttributeType(entry.attribute);
    if (!TypeMatches(entry.dtype, type)) {
      Error(path, "attribute '" + entry.attribute + "' is " + type.ToString() + ", expected " +
                      entry.dtype);
    }
  }

  bool Bind(const std::string& symbol, std::uint64_t value, const std::string& path,
            std::size_t axis) {
    if (symbol == "*") return true;
    if (std::all_of(symbol.begin(), symbol.end(), ::isdigit)) {
      if (std::stoull(symbol) == value) return true;
      Error(path, "dimension " + std::to_string(axis) + " is " + std::to_string(value) +
                      ", expected " + symbol);
      return false;
    }
    // "S<k>" is bound once per numbered group: its size may differ from one
    // group to the next, not between the datasets of one group.
    const std::string key = symbol.size() > 3 && symbol.compare(symbol.size() - 3, 3, "<k>") == 0
                                ? symbol + "@" + Parent(path)
                                : symbol;
    auto [it, inserted] = symbols_.emplace(key, std::make_pair(value, path));
    if (inserted || it->second.first == value) return true;
    Error(path, "dimension " + std::to_string(axis) + " is " + std::to_string(value) +
                    ", but " + symbol + " = " + std::to_string(it->second.first) + " (from " +
                    it->second.second + ")");
    return false;
  }

  void CheckDataset(const SchemaEntry& entry, const std::string& path) {
    if (!file_.Exists(path)) {
      if (entry.required) Error(path, "missing dataset");
      return;
    }
    if (!file_.IsDataset(path)) {
      Error(path, "expected a dataset");
      return;
    }
    const h5::Dataset dataset = file_.OpenDataset(path);
    const h5::TypeInfo type = dataset.type();
    if (!TypeMatches(entry.dtype, type)) {
      Error(path, "type is " + type.ToString() + ", expected " + entry.dtype);
      return;
    }
    const h5::Shape shape = dataset.shape();
    // A trailing "*" axis of an image is optional: (H, W) or (H, W, 3).
    std::vector<std::string> expected = entry.shape;
    if (expected.size() == 3 && expected[2] == "*" && shape.size() == 2) expected.pop_back();
    if (expected.size() == 3 && expected[2] == "*" && shape.size() == 3 && shape[2] != 3) {
      Error(path, "shape " + ShapeString(shape) + ": an image has 1 or 3 channels");
    }
    if (shape.size() != expected.size()) {
      Error(path, "shape " + ShapeString(shape) + ", expected " +
                      SymbolicShapeString(entry.shape));
    } else {
      for (std::size_t i = 0; i < shape.size(); ++i) Bind(expected[i], shape[i], path, i);
    }
    if (entry.dtype == "compound") {
      CheckFields(entry, dataset, type, path);
    } else if (entry.dtype != "string") {
      if (!dataset.HasAttribute("units")) {
        Error(path, "missing attribute 'units' (expected '" + entry.units + "')");
      } else if (dataset.AttributeType("units").type_class != h5::TypeInfo::Class::kString) {
        Error(path, "attribute 'units' is not a string");
      } else if (const std::string units = dataset.GetStringsAttribute("units").front();
                 units != entry.units) {
        Error(path, "units are '" + units + "', expected '" + entry.units + "'");
      }
    }
  }

  void CheckFields(const SchemaEntry& entry, const h5::Dataset& dataset,
                   const h5::TypeInfo& type, const std::string& path) {
    std::vector<std::string> units;
    if (dataset.HasAttribute("units")) {
      units = dataset.GetStringsAttribute("units");
      if (units.size() != type.field_names.size()) {
        Error(path, "attribute 'units' has " + std::to_string(units.size()) +
                        " entries for " + std::to_string(type.field_names.size()) + " fields");
        units.clear();
      }
    } else {
      Error(path, "missing attribute 'units' (one entry per field)");
    }
    for (const FieldSpec& field : entry.fields) {
      const auto it = std::find(type.field_names.begin(), type.field_names.end(), field.name);
      if (it == type.field_names.end()) {
        if (field.required) Error(path, "missing field '" + field.name + "'");
        continue;
      }
      const std::size_t i = static_cast<std::size_t>(it - type.field_names.begin());
      if (!TypeMatches(field.dtype, type.field_types[i])) {
        Error(path, "field '" + field.name + "' is " + type.field_types[i].ToString() +
                        ", expected " + field.dtype);
      }
      if (!units.empty() && units[i] != field.units) {
        Error(path, "field '" + field.name + "' has units '" + units[i] + "', expected '" +
                        field.units + "'");
      }
    }
  }

  void FindUndocumented() {
    std::vector<std::string> all = file_.GroupPathsRecursive();
    const std::vector<std::string> datasets = file_.DatasetPathsRecursive();
    all.insert(all.end(), datasets.begin(), datasets.end());
    for (const std::string& path : all) {
      if (!documented_.count(path)) {
        Warning(path, "not described by the schema (written by another tool?)");
      }
    }
  }

  void CrossChecks() {
    if (kind_ == FileKind::kSession) {
      SessionCrossChecks();
    } else {
      ModelCrossChecks();
    }
  }

  void SessionCrossChecks() {
    if (!file_.IsDataset("/plan/strokes")) return;
    try {
      const h5::Dataset strokes = file_.OpenDataset("/plan/strokes");
      const h5::TypeInfo type = strokes.type();
      auto has = [&](const char* f) {
        return std::find(type.field_names.begin(), type.field_names.end(), f) !=
               type.field_names.end();
      };
      if (has("stroke")) {
        const auto index = strokes.ReadIntField("stroke");
        for (std::size_t i = 0; i < index.size(); ++i) {
          if (index[i] != static_cast<std::int64_t>(i)) {
            Error("/plan/strokes", "row " + std::to_string(i) + " has stroke number " +
                                       std::to_string(index[i]) + "; strokes are numbered 0..N-1");
            break;
          }
        }
      }
      if (has("sheet")) {
        const auto sheet = strokes.ReadIntField("sheet");
        for (std::size_t i = 0; i < sheet.size(); ++i) {
          if (!file_.IsGroup("/plan/sheets/" + std::to_string(sheet[i]))) {
            Error("/plan/strokes", "stroke " + std::to_string(i) + " is on sheet " +
                                       std::to_string(sheet[i]) + ", which /plan/sheets lacks");
            break;
          }
        }
      }
      for (const char* field : {"inclination_deg", "pressure_mm", "x_mm", "y_mm",
                                "direction_deg", "length_mm"}) {
        if (!has(field)) continue;
        const auto values = strokes.ReadDoubleField(field);
        for (std::size_t i = 0; i < values.size(); ++i) {
          if (!std::isfinite(values[i])) {
            Error("/plan/strokes", "stroke " + std::to_string(i) + ": " + field +
                                       " is not a finite number");
            break;
          }
        }
      }
      if (file_.IsDataset("/footprints/final/source")) {
        const auto source = file_.OpenDataset("/footprints/final/source").ReadStrings();
        for (std::size_t i = 0; i < source.size(); ++i) {
          try {
            StringToFootprintSource(source[i]);
          } catch (const brushlab::Error& e) {
            Error("/footprints/final/source", "stroke " + std::to_string(i) + ": " + e.what());
            break;
          }
        }
      }
    } catch (const brushlab::Error& e) {
      Error("/plan/strokes", e.what());
    }
  }

  void ModelCrossChecks() {
    if (!file_.IsGroup("/model") || !file_.IsDataset("/model/coefficients")) return;
    try {
      const h5::Group m = file_.OpenGroup("/model");
      if (!m.HasAttribute("order_d") || !m.HasAttribute("order_theta")) return;
      const std::int64_t od = m.GetIntAttribute("order_d");
      const std::int64_t ot = m.GetIntAttribute("order_theta");
      if (od < 0 || ot < 0) {
        Error("/model", "orders must be >= 0");
        return;
      }
      const h5::Shape shape = m.OpenDataset("coefficients").shape();
      const std::uint64_t p = static_cast<std::uint64_t>((od + 1) * (ot + 1));
      if (shape.size() == 2 && shape[1] != p) {
        Error("/model/coefficients",
              "has " + std::to_string(shape[1]) + " columns, but orders (" + std::to_string(od) +
                  ", " + std::to_string(ot) + ") need " + std::to_string(p));
      }
    } catch (const brushlab::Error& e) {
      Error("/model", e.what());
    }
  }

  void CheckContentHash() {
    if (!file_.HasAttribute("content_sha256")) return;
    try {
      const std::string stored = file_.GetStringAttribute("content_sha256");
      const std::string actual = ComputeContentHash(file_);
      if (stored != actual) {
        Error("/", "content_sha256 does not match the data: the file was changed outside "
                   "brushlab or is damaged");
      }
    } catch (const brushlab::Error& e) {
      Error("/", std::string("cannot read all data: ") + e.what());
    }
  }

  const h5::File& file_;
  FileKind kind_;
  ValidationReport& report_;
  std::map<std::string, std::pair<std::uint64_t, std::string>> symbols_;
  std::set<std::string> documented_;
};

void AppendEntryTable(std::ostringstream& out, FileKind kind) {
  const auto& entries = SchemaEntries(kind);
  out << "| path | kind | type | shape | units | required | meaning |\n";
  out << "| --- | --- | --- | --- | --- | --- | --- |\n";
  for (const SchemaEntry& e : entries) {
    std::string kind_text, path = "`" + e.path + "`";
    switch (e.kind) {
      case Kind::kGroup: kind_text = "group"; break;
      case Kind::kDataset: kind_text = e.dtype == "compound" ? "table" : "dataset"; break;
      case Kind::kAttribute:
        kind_text = "attribute";
        path = "`" + e.path + "` @`" + e.attribute + "`";
        break;
    }
    const std::string shape = e.kind == Kind::kDataset ? SymbolicShapeString(e.shape) : "";
    const std::string units = e.kind == Kind::kDataset && e.dtype != "compound" &&
                                      e.dtype != "string"
                                  ? "`" + e.units + "`"
                                  : "";
    out << "| " << path << " | " << kind_text << " | " << e.dtype << " | " << shape << " | "
        << units << " | " << (e.required ? "yes" : "no") << " | " << e.description << " |\n";
  }
  for (const SchemaEntry& e : entries) {
    if (e.fields.empty()) continue;
    out << "\nFields of `" << e.path << "` (in this order; readers find them by name):\n\n";
    out << "| field | type | units | meaning |\n| --- | --- | --- | --- |\n";
    for (const FieldSpec& f : e.fields) {
      out << "| `" << f.name << "` | " << f.dtype << " | "
          << (f.units.empty() ? "" : "`" + f.units + "`") << " | " << f.description << " |\n";
    }
  }
}

}  // namespace

const std::vector<SchemaEntry>& SchemaEntries(FileKind kind) {
  static const std::vector<SchemaEntry> session = MakeSessionSchema();
  static const std::vector<SchemaEntry> model = MakeModelSchema();
  static const std::vector<SchemaEntry> plan = MakePlanSchema();
  switch (kind) {
    case FileKind::kSession: return session;
    case FileKind::kModel: return model;
    case FileKind::kPlan: return plan;
  }
  return plan;
}

std::string SchemaDocument() {
  std::ostringstream out;
  out << R"(# brushlab file schema

<!-- Generated by `brushlab dataset schema` from datasets/schema.cc; a test
     fails when this file and the code differ. Do not edit by hand. -->

brushlab keeps its data in HDF5 files that any HDF5 tool reads (h5py,
h5dump, HDFView) without brushlab code. Three kinds exist: **session files**
(`schema = brushlab.session`), **model files** (`schema = brushlab.model`)
and **plan files** (`schema = brushlab.plan`, written by `brushlab plan`).

## Conventions

- Frames (docs/design.md): the **sheet frame** is in mm, x to the right, y away
  from the operator, origin at the sheet's lower-left corner, seen from
  above. The **footprint frame** (u, v) is in mm, origin at the vertical
  projection of the tool point at the dwell position, +v the direction of
  travel, +u to the right of travel; vertices are numbered 1..8 clockwise
  from the tip (vertex 1, most negative v). In arrays, vertex k is at index
  k-1.
- Numbers start at 0: stroke n is row n of `/plan/strokes`, sheet k is
  `/plan/sheets/<k>`.
- Every numeric dataset has a string attribute `units` (`mm`, `deg`, `s`,
  `byte`, `1` for counts, indices, flags and dimensionless figures). A table
  (HDF5 compound dataset) has instead a string-array `units` with one entry
  per field, in field order (empty for text fields).
- Strings are variable-length UTF-8: h5py reads attributes as `str`,
  string datasets with `.asstr()`, and the text fields of a table as
  `bytes` to decode as UTF-8. The HDF5 image attributes (`CLASS`,
  `IMAGE_VERSION`, `IMAGE_SUBCLASS`, `INTERLACE_MODE`) are fixed-length
  ASCII, as the HDF5 image specification and `H5IMmake_image_24bit` write
  them.
- Arrays are row-major (C order), as numpy shows them; shapes below are in
  that order. Floats are little-endian IEEE float64, integers little-endian.
  Readers accept any integer width where an integer is listed and float32
  where float64 is (files written by other tools).
- Shape symbols: `N` = number of strokes (rows of `/plan/strokes`),
  `n_theta`, `n_d` = grid sizes, `L` = program lines, `R` = runs,
  `S` = training sessions (in a plan file: planned samples), `G` = the
  assessment's regions,
  `P` = (order_d+1)*(order_theta+1), `H`, `W` = image size, `*` = any.
  The same symbol means the same size everywhere in a file, except a
  symbol ending in `<k>` (`S<k>`, the samples of planned stroke k), which
  means the same size within one numbered group.
- "required" means required whenever the parent group exists; `<k>` stands
  for numbered children 0, 1, 2, ...
- NaN marks a missing value (a stroke with no footprint); it is never a
  guess.

## Versions and compatibility

`schema_version` grows when a reader of the previous version would misread
a file. Adding an optional group, dataset, attribute or table field does not
change it: readers find fields by name and ignore what they do not know
(`dataset validate` lists unknown objects as warnings). A file with a newer
`schema_version` than the reader's is refused with "written by a newer
brushlab: schema_version N > M".

## Safety

Every write makes the new version beside the file (`.NAME.tmp-*`), syncs it
to disk and renames it over the old one: a crash or `kill -9` at any moment
leaves the previous complete version or the new one. A writer holds an
exclusive lock on `.NAME.lock` beside the file (released by the kernel when
the writer exits or dies); a second writer is refused with the first one's
process id. `content_sha256` lets `dataset validate` detect a file changed
outside brushlab or damaged.

The review tool (`brushlab review`) saves each edit first in the session's
write-ahead journal `.NAME.journal` beside the file (one record per edit,
length and CRC-32 framed, synced to disk before the edit is answered; a torn
last record is ignored) and folds the journal into the file by the crash-safe
write above when edits pause. The root attribute `journal_sequence` is the
number of the last journal record folded in, so no record is folded twice.
Whatever opens the session for writing (any brushlab command, or the next
review) folds in a journal left by a killed writer first. Readers that only
read the file (`dataset info`, h5py) see a review edit once it is folded in.

## Session files (`brushlab.session`, version )"
      << kSessionSchemaVersion << ")\n\n";
  AppendEntryTable(out, FileKind::kSession);
  out << "\n## Model files (`brushlab.model`, version " << kModelSchemaVersion << ")\n\n";
  AppendEntryTable(out, FileKind::kModel);
  out << "\n## Plan files (`brushlab.plan`, version " << kPlanSchemaVersion << ")\n\n";
  out << "Written by `brushlab plan` (planner/plan_file.h): the planned trajectories of a\n"
         "passage, all in sheet millimetres, with no content hash. To redo the comparison:\n"
         "rasterise every `/strokes/<k>/outline` less its `holes` (the union of these\n"
         "regions is the target) and the convex hull of consecutive `footprints` of each\n"
         "stroke (the sweep), and compare areas.\n\n";
  AppendEntryTable(out, FileKind::kPlan);
  return out.str();
}

std::string ValidationIssue::ToString() const {
  return std::string(severity == Severity::kError ? "error" : "warning") + ": " + path + ": " +
         message;
}

int ValidationReport::NumErrors() const {
  return static_cast<int>(std::count_if(issues.begin(), issues.end(), [](const auto& i) {
    return i.severity == ValidationIssue::Severity::kError;
  }));
}

int ValidationReport::NumWarnings() const {
  return static_cast<int>(issues.size()) - NumErrors();
}

std::string ValidationReport::BriefReport() const {
  std::ostringstream out;
  out << file << ": ";
  if (!readable) {
    out << "not readable";
  } else {
    out << FileKindToString(kind) << " v" << schema_version << ", ";
    out << (NumErrors() == 0 ? "valid" : "INVALID") << " (" << NumErrors() << " errors, "
        << NumWarnings() << " warnings)";
  }
  return out.str();
}

ValidationReport ValidateFile(const std::string& path) {
  ValidationReport report;
  report.file = path;
  try {
    CheckReadableHdf5(path);
    const h5::File file = h5::File::Open(path, h5::File::Access::kReadOnly);
    report.kind = ReadFileKind(file, path);
    report.schema_version = CheckHeader(file, report.kind, path);
    report.readable = true;
    Validator(file, report.kind, report).Run();
    if (report.kind == FileKind::kSession) {
      const std::size_t unfolded = UnfoldedJournalRecords(path, file).size();
      if (unfolded > 0) {
        report.issues.push_back({ValidationIssue::Severity::kWarning, "/", UnfoldedJournalMessage(path, unfolded)});
      }
    }
  } catch (const Error& e) {
    report.issues.push_back({ValidationIssue::Severity::kError, "/", e.what()});
  }
  return report;
}

}  // namespace brushlab
