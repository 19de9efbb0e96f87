#include "calibration/review/review_session.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <chrono>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <optional>
#include <set>

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "calibration/corrections.h"
#include "calibration/footprint_crop.h"
#include "imaging/photo_io.h"
#include "calibration/footprint_extraction.h"
#include "datasets/calibration_records.h"
#include "datasets/footprint.h"
#include "datasets/model_file.h"
#include "datasets/provenance.h"
#include "datasets/review_requests.h"
#include "datasets/session.h"
#include "modeling/footprint_model.h"
#include "modeling/model_io.h"

namespace brushlab {
namespace {

using Json = nlohmann::json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// What an operator has done to one stroke, replayed from the log: the
// vertices placed by hand and the latest verdict.
struct ManualState {
  std::map<int, Point2> moved;
  // "", "accepted", "flagged" or "rejected".
  std::string verdict;
  std::string note;
};

ManualState Replay(const std::vector<CorrectionRecord>& log, int stroke) {
  ManualState state;
  for (const CorrectionRecord& r : log) {
    if (r.stroke != stroke) continue;
    if (r.vertex >= 1 && r.vertex <= 8) {
      if (std::isfinite(r.new_u_mm) && std::isfinite(r.new_v_mm)) {
        state.moved[r.vertex] = {r.new_u_mm, r.new_v_mm};
      } else {
        state.moved.erase(r.vertex);
      }
      // Moving a vertex of a rejected footprint takes it back (as
      // BuildFinalFootprints does).
      if (state.verdict == "rejected") state.verdict.clear();
    } else if (r.vertex == kCodeReject) {
      state.verdict = "rejected";
      state.note = r.note;
    } else if (r.vertex == kCodeAccept) {
      state.verdict = "accepted";
      state.note = r.note;
    } else if (r.vertex == kCodeFlag) {
      state.verdict = "flagged";
      state.note = r.note;
    } else if (r.vertex == kCodeClearVerdict) {
      state.verdict.clear();
      state.note.clear();
    }
  }
  return state;
}

int VerdictCode(const std::string& verdict) {
  if (verdict == "accepted") return kCodeAccept;
  if (verdict == "flagged") return kCodeFlag;
  if (verdict == "rejected") return kCodeReject;
  if (verdict.empty()) return kCodeClearVerdict;
  throw Error("unknown verdict '" + verdict + "' (expected accepted, flagged, rejected or \"\")");
}

Json Point(double u, double v) {
  if (!std::isfinite(u) || !std::isfinite(v)) return nullptr;
  return Json::array({u, v});
}

Json Vertices(const std::vector<double>& vertices_mm, std::size_t stroke) {
  Json out = Json::array();
  for (std::size_t k = 0; k < 8; ++k) {
    out.push_back(Point(vertices_mm[(stroke * 8 + k) * 2], vertices_mm[(stroke * 8 + k) * 2 + 1]));
  }
  return out;
}

Json StateJson(const ManualState& state) {
  Json moved = Json::object();
  for (const auto& [k, p] : state.moved) moved[std::to_string(k)] = Json::array({p.u, p.v});
  return {{"moved", moved}, {"verdict", state.verdict}, {"note", state.note}};
}

ManualState StateFromJson(const Json& json) {
  if (!json.is_object()) throw Error("'state' must be an object");
  ManualState state;
  if (json.contains("moved")) {
    if (!json["moved"].is_object()) throw Error("'state.moved' must be an object");
    for (const auto& [key, value] : json["moved"].items()) {
      int k = 0;
      try {
        k = std::stoi(key);
      } catch (const std::exception&) {
        k = 0;
      }
      if (k < 1 || k > 8 || std::to_string(k) != key) throw Error("'state.moved' key '" + key + "' is not a vertex 1..8");
      if (!value.is_array() || value.size() != 2 || !value[0].is_number() || !value[1].is_number()) {
        throw Error("'state.moved." + key + "' must be [u_mm, v_mm]");
      }
      state.moved[k] = {value[0].get<double>(), value[1].get<double>()};
    }
  }
  if (json.contains("verdict")) {
    if (!json["verdict"].is_string()) throw Error("'state.verdict' must be a string");
    state.verdict = json["verdict"].get<std::string>();
    VerdictCode(state.verdict);
  }
  if (json.contains("note")) {
    if (!json["note"].is_string()) throw Error("'state.note' must be a string");
    state.note = json["note"].get<std::string>();
  }
  return state;
}

std::string ActionName(const CorrectionRecord& r) {
  switch (r.vertex) {
    case kCodeReject: return "reject";
    case kCodeAccept: return "accept";
    case kCodeFlag: return "flag";
    case kCodeClearVerdict: return "clear";
    default: break;
  }
  return std::isfinite(r.new_u_mm) ? "move" : "revert";
}

double NumberField(const Json& json, const char* name) {
  if (!json.contains(name) || !json[name].is_number()) {
    throw Error(std::string("'") + name + "' must be a number");
  }
  const double value = json[name].get<double>();
  if (!std::isfinite(value)) throw Error(std::string("'") + name + "' must be finite");
  return value;
}

// An integer field in lo..hi, checked before it is narrowed: JSON numbers
// beyond the type's range must not wrap into it ("vertex": 4294967299).
std::int64_t IntegerField(const Json& json, const char* name, std::int64_t lo, std::int64_t hi,
                          const std::string& what) {
  const std::string message = std::string("'") + name + "' must be " + what;
  if (!json.contains(name) || !json[name].is_number_integer()) throw Error(message);
  const Json& value = json[name];
  if (value.is_number_unsigned()) {
    const std::uint64_t u = value.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(hi) || static_cast<std::int64_t>(u) < lo) throw Error(message);
    return static_cast<std::int64_t>(u);
  }
  const std::int64_t i = value.get<std::int64_t>();
  if (i < lo || i > hi) throw Error(message);
  return i;
}

}  // namespace

void ReviewSessionOptions::Check() const {
  if (preview_max_px < 16) throw Error("preview_max_px must be >= 16");
  if (!(crop_px_per_mm > 0)) throw Error("crop_px_per_mm must be > 0");
  if (!(crop_margin_mm >= 0)) throw Error("crop_margin_mm must be >= 0");
  if (!(max_distance_mm > 0)) throw Error("max_distance_mm must be > 0");
  if (!(fold_idle_s >= 0)) throw Error("fold_idle_s must be >= 0");
  if (!(fold_max_delay_s >= fold_idle_s)) throw Error("fold_max_delay_s must be >= fold_idle_s");
}

struct ReviewSession::Impl {
  ReviewSessionOptions options;
  SessionWriter writer;
  std::string session_id;
  Plan plan;
  std::optional<AutoFootprints> automatic;
  std::vector<std::vector<Point2>> outlines;
  std::vector<CorrectionRecord> log;
  // Why a stroke was sent back to review (e.g. a model fit's outlier), by stroke.
  std::map<int, std::set<std::string>> requested;
  FinalFootprints final_footprints;
  // Measured dwell position per stroke (the footprint frame's origin), sheet
  // frame, mm; the planned one where none was measured.
  std::vector<double> origin_x_mm, origin_y_mm;
  std::map<int, TopView> top_views;
  std::map<int, std::vector<std::uint8_t>> previews;
  // (N, 16) prediction of the model, empty without one.
  std::vector<double> prediction_mm;
  std::string model_name;
  mutable std::mutex mutex;

  // The committer: folds the journal into the file when edits pause.
  using Clock = std::chrono::steady_clock;
  std::mutex fold_mutex;
  std::condition_variable fold_wake;
  bool stopping = false;
  // When the first pending and the latest edit were journaled.
  std::optional<Clock::time_point> first_pending, last_edit;
  std::thread committer;

  void Journaled() {
    {
      const std::lock_guard<std::mutex> hold(fold_mutex);
      const auto now = Clock::now();
      if (!first_pending) first_pending = now;
      last_edit = now;
    }
    fold_wake.notify_all();
  }

  void RunCommitter() {
    const auto idle = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.fold_idle_s));
    const auto longest = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(options.fold_max_delay_s));
    std::unique_lock<std::mutex> hold(fold_mutex);
    while (!stopping) {
      if (!first_pending) {
        fold_wake.wait(hold);
        continue;
      }
      const auto due = std::min(*last_edit + idle, *first_pending + longest);
      if (Clock::now() < due) {
        fold_wake.wait_until(hold, due);
        continue;
      }
      first_pending.reset();
      hold.unlock();
      try {
        writer.FoldJournal();
      } catch (const std::exception&) {
        // The edits stay in the journal (saved); tried again after the next
        // pause, and at the latest by the next SessionWriter.
      }
      hold.lock();
      if (!first_pending && writer.JournalPending() > 0) first_pending = last_edit = Clock::now();
    }
  }

  void StopCommitter() {
    {
      const std::lock_guard<std::mutex> hold(fold_mutex);
      stopping = true;
    }
    fold_wake.notify_all();
    if (committer.joinable()) committer.join();
  }

  Impl(const std::string& path, const ReviewSessionOptions& o)
      : options(o), writer(path, SessionWriterOptions{o.accept_changed_content}) {
    options.Check();
    const h5::File file = OpenSessionFile(path);
    session_id = ReadSessionMetadata(file).session_id;
    plan = ReadPlan(file);
    const std::size_t n = plan.strokes.size();
    automatic = ReadAutoFootprints(file);
    if (automatic && automatic->size() != n) {
      throw Error(path + ": /footprints/auto has " + std::to_string(automatic->size()) +
                  " footprints for a plan of " + std::to_string(n) + " strokes");
    }
    outlines = ReadOutlines(file, n);
    origin_x_mm.resize(n);
    origin_y_mm.resize(n);
    std::vector<StrokeFiguresRecord> figures;
    if (file.IsDataset("/footprints/auto/strokes")) {
      figures = StrokeFiguresTable().Read(file.OpenDataset("/footprints/auto/strokes"));
    }
    for (std::size_t i = 0; i < n; ++i) {
      const bool measured = i < figures.size() && std::isfinite(figures[i].dwell_x_mm) &&
                            std::isfinite(figures[i].dwell_y_mm);
      origin_x_mm[i] = measured ? figures[i].dwell_x_mm : plan.strokes[i].x_mm;
      origin_y_mm[i] = measured ? figures[i].dwell_y_mm : plan.strokes[i].y_mm;
    }
    for (std::size_t k = 0; k < plan.sheets.size(); ++k) {
      if (auto view = ReadTopView(file, static_cast<int>(k))) top_views[static_cast<int>(k)] = std::move(*view);
    }
    if (!options.model_path.empty()) {
      const FootprintModel model = ModelFromFileData(ReadModelFile(options.model_path));
      std::vector<double> d, theta;
      for (const PlannedStroke& s : plan.strokes) {
        d.push_back(s.pressure_mm);
        theta.push_back(s.inclination_deg);
      }
      EvaluateOptions eval;
      eval.derivatives = false;
      const ModelPrediction p = model.Evaluate(d, theta, eval);
      prediction_mm.resize(n * 16);
      for (std::size_t i = 0; i < n; ++i) {
        for (int c = 0; c < 16; ++c) prediction_mm[i * 16 + static_cast<std::size_t>(c)] = p.coordinates_mm(static_cast<Eigen::Index>(i), c);
      }
      model_name = std::filesystem::path(options.model_path).filename().string();
    }
    Reload(file);
    // The sheet previews are made once, here, so that the first page load
    // does not wait for them.
    for (const auto& [k, view] : top_views) previews[k] = MakePreview(view.image);
    committer = std::thread([this] { RunCommitter(); });
  }

  std::vector<std::uint8_t> MakePreview(const Image8& image) const {
    const cv::Mat full(static_cast<int>(image.height), static_cast<int>(image.width),
                       CV_8UC(static_cast<int>(image.channels)), const_cast<std::uint8_t*>(image.pixels.data()));
    const double w = static_cast<double>(image.width), h = static_cast<double>(image.height);
    const double scale = std::min(1.0, options.preview_max_px / std::max(w, h));
    const int cols = static_cast<int>(std::lround(w * scale)), rows = static_cast<int>(std::lround(h * scale));
    Image8 small = AllocateImage(static_cast<std::uint64_t>(rows), static_cast<std::uint64_t>(cols), image.channels);
    cv::Mat into(rows, cols, full.type(), small.pixels.data());
    cv::resize(full, into, into.size(), 0, 0, cv::INTER_AREA);
    return EncodeJpeg(small, 85);
  }

  void Reload(const h5::File& file) {
    log = ReadCorrectionLog(file);
    requested.clear();
    for (const ReviewRequest& r : ReadReviewRequests(file)) requested[r.stroke].insert(r.reason);
    if (automatic) final_footprints = BuildFinalFootprints(*automatic, outlines, log);
  }

  std::size_t Size() const { return plan.strokes.size(); }

  // A registration mark's footprint is no measurement of the brush: the
  // review lists, counts and edits the grid's footprints only.
  bool IsFootprint(std::size_t s) const { return plan.strokes[s].role == StrokeRole::kGrid; }

  void CheckStroke(int stroke) const {
    if (stroke < 0 || static_cast<std::size_t>(stroke) >= Size()) {
      throw ReviewNotFound("no stroke " + std::to_string(stroke) + " (the session has " +
                           std::to_string(Size()) + ")");
    }
    if (!IsFootprint(static_cast<std::size_t>(stroke))) {
      throw ReviewNotFound("stroke " + std::to_string(stroke) +
                           " is a registration mark, not a footprint to review");
    }
    if (!automatic) throw ReviewNotFound("the session has no automatic footprints yet");
  }

  long Revision(int stroke) const {
    return std::count_if(log.begin(), log.end(), [&](const CorrectionRecord& r) { return r.stroke == stroke; });
  }

  std::string Status(std::size_t s, const ManualState& state) const {
    const FootprintSource source = final_footprints.source[s];
    if (source == FootprintSource::kRejected) return "rejected";
    if (state.verdict == "flagged") return "flagged";
    if (source == FootprintSource::kCorrected) return "corrected";
    if (state.verdict == "accepted") return "accepted";
    return "to_review";
  }

  Json Summary(int stroke) const {
    const std::size_t s = static_cast<std::size_t>(stroke);
    const PlannedStroke& p = plan.strokes[s];
    const ManualState state = Replay(log, stroke);
    Json flags = Json::array();
    for (std::size_t b = 0; b < automatic->flag_names.size() && b < 32; ++b) {
      if (automatic->flags[s] & (1u << b)) flags.push_back(automatic->flag_names[b]);
    }
    // Requests to look again (a model's outlier) count as flags.
    if (const auto it = requested.find(stroke); it != requested.end()) {
      for (const std::string& reason : it->second) flags.push_back(reason);
    }
    Json j = {{"stroke", stroke},
              {"sheet", p.sheet},
              {"pressure_mm", p.pressure_mm},
              {"inclination_deg", p.inclination_deg},
              {"quality", std::isfinite(automatic->quality[s]) ? Json(automatic->quality[s]) : Json(nullptr)},
              {"flags", flags},
              // Why the automatic extraction raised its flags ("" if none,
              // or if the session was calibrated before reasons were stored).
              {"flag_reasons", s < automatic->flag_reasons.size() ? automatic->flag_reasons[s] : std::string()},
              {"source", FootprintSourceToString(final_footprints.source[s])},
              {"status", Status(s, state)},
              {"revision", Revision(stroke)},
              {"state", StateJson(state)},
              {"vertices", Vertices(final_footprints.vertices_mm, s)},
              {"auto_vertices", Vertices(automatic->vertices_mm, s)},
              {"to_sheet", {{"x_mm", origin_x_mm[s]}, {"y_mm", origin_y_mm[s]}, {"direction_deg", p.direction_deg}}}};
    j["prediction"] = prediction_mm.empty() ? Json(nullptr) : Vertices(prediction_mm, s);
    return j;
  }

  Json Counts() const {
    Json counts = {{"accepted", 0}, {"corrected", 0}, {"rejected", 0}, {"flagged", 0}, {"to_review", 0}};
    if (!automatic) return counts;
    for (std::size_t s = 0; s < Size(); ++s) {
      if (!IsFootprint(s)) continue;
      const std::string status = Status(s, Replay(log, static_cast<int>(s)));
      counts[status] = counts[status].get<int>() + 1;
    }
    return counts;
  }

  // The close-up's extent in the footprint frame.
  FootprintCropBox CropOf(int stroke) const {
    const std::size_t s = static_cast<std::size_t>(stroke);
    std::vector<Point2> points = outlines[s];
    // The automatic result only, so that the close-up stays put while the
    // footprint is edited.
    for (std::size_t k = 0; k < 8; ++k) {
      points.push_back({automatic->vertices_mm[(s * 8 + k) * 2], automatic->vertices_mm[(s * 8 + k) * 2 + 1]});
    }
    FootprintCropOptions crop;
    crop.margin_mm = options.crop_margin_mm;
    crop.px_per_mm = options.crop_px_per_mm;
    return FootprintCropBoxAround(points, crop);
  }
};

ReviewSession::ReviewSession(const std::string& session_path, const ReviewSessionOptions& options)
    : impl_(std::make_unique<Impl>(session_path, options)) {}

ReviewSession::~ReviewSession() {
  impl_->StopCommitter();
  try {
    impl_->writer.FoldJournal();
  } catch (const std::exception&) {
    // Saved in the journal; the next SessionWriter folds it in.
  }
}

void ReviewSession::FoldJournal() { impl_->writer.FoldJournal(); }

std::size_t ReviewSession::UnfoldedEdits() const { return impl_->writer.JournalPending(); }

const std::string& ReviewSession::path() const { return impl_->writer.path(); }

std::string ReviewSession::SessionJson() const {
  const std::lock_guard<std::mutex> hold(impl_->mutex);
  const Impl& m = *impl_;
  Json sheets = Json::array();
  for (std::size_t k = 0; k < m.plan.sheets.size(); ++k) {
    Json sheet = {{"sheet", k}, {"width_mm", m.plan.sheets[k].width_mm}, {"height_mm", m.plan.sheets[k].height_mm}};
    const auto it = m.top_views.find(static_cast<int>(k));
    sheet["has_top_view"] = it != m.top_views.end();
    if (it != m.top_views.end()) {
      const double w = static_cast<double>(it->second.image.width), h = static_cast<double>(it->second.image.height);
      const double scale = std::min(1.0, m.options.preview_max_px / std::max(w, h));
      sheet["preview_width"] = static_cast<int>(std::lround(w * scale));
      sheet["preview_height"] = static_cast<int>(std::lround(h * scale));
    }
    sheets.push_back(sheet);
  }
  Json out = {{"session", std::filesystem::path(path()).filename().string()},
              {"session_id", m.session_id},
              {"operator", m.options.operator_name},
              {"strokes", m.Size()},
              {"registration_marks", std::count_if(m.plan.strokes.begin(), m.plan.strokes.end(),
                                                   [](const PlannedStroke& p) {
                                                     return p.role != StrokeRole::kGrid;
                                                   })},
              {"calibrated", m.automatic.has_value()},
              {"model", m.model_name.empty() ? Json(nullptr) : Json(m.model_name)},
              {"sheets", sheets},
              {"counts", m.Counts()}};
  if (!m.automatic) {
    out["message"] = "This session has no automatic footprints yet: run `brushlab calibrate " +
                     std::filesystem::path(path()).filename().string() +
                     " --all PHOTOS/` first, then start `brushlab review` again.";
  }
  Json footprints = Json::array();
  if (m.automatic) {
    for (std::size_t s = 0; s < m.Size(); ++s) {
      if (m.IsFootprint(s)) footprints.push_back(m.Summary(static_cast<int>(s)));
    }
  }
  out["footprints"] = footprints;
  return out.dump();
}

std::string ReviewSession::FootprintJson(int stroke) const {
  const std::lock_guard<std::mutex> hold(impl_->mutex);
  const Impl& m = *impl_;
  m.CheckStroke(stroke);
  const std::size_t s = static_cast<std::size_t>(stroke);
  Json j = m.Summary(stroke);
  Json outline = Json::array();
  for (const Point2& p : m.outlines[s]) outline.push_back(Json::array({p.u, p.v}));
  j["outline"] = outline;
  const FootprintCropBox crop = m.CropOf(stroke);
  j["crop"] = {{"u_min", crop.u_min}, {"v_max", crop.v_max}, {"px_per_mm", crop.px_per_mm},
               {"width", crop.width}, {"height", crop.height},
               {"has_image", m.top_views.count(m.plan.strokes[s].sheet) > 0}};
  Json history = Json::array();
  for (std::size_t i = 0; i < m.log.size(); ++i) {
    const CorrectionRecord& r = m.log[i];
    if (r.stroke != stroke) continue;
    history.push_back({{"row", i}, {"action", ActionName(r)}, {"vertex", r.vertex},
                       {"old", Point(r.old_u_mm, r.old_v_mm)}, {"new", Point(r.new_u_mm, r.new_v_mm)},
                       {"operator", r.operator_name}, {"time_utc", r.time_utc}, {"note", r.note}});
  }
  j["history"] = history;
  j["counts"] = m.Counts();
  return j.dump();
}

std::string ReviewSession::Edit(int stroke, const std::string& request_json) {
  {
    const std::lock_guard<std::mutex> hold(impl_->mutex);
    Impl& m = *impl_;
    m.CheckStroke(stroke);
    Json request;
    try {
      request = Json::parse(request_json);
    } catch (const Json::exception& e) {
      throw Error(std::string("malformed request: ") + e.what());
    }
    if (!request.is_object()) throw Error("malformed request: expected a JSON object");
    if (!request.contains("action") || !request["action"].is_string()) {
      throw Error("'action' must be one of move, accept, reject, flag, clear, restore");
    }
    const long revision = static_cast<long>(
        IntegerField(request, "revision", 0, std::numeric_limits<std::int32_t>::max(),
                     "an integer >= 0 (the footprint's revision the edit was made on)"));
    const std::string action = request["action"].get<std::string>();
    std::string note;
    if (request.contains("note")) {
      if (!request["note"].is_string()) throw Error("'note' must be a string");
      note = request["note"].get<std::string>();
      if (note.size() > 2000) throw Error("'note' is longer than 2000 bytes");
    }
    const long current = m.Revision(stroke);
    if (revision != current) {
      throw ReviewConflict("footprint " + std::to_string(stroke) + " was changed elsewhere (revision " +
                           std::to_string(current) + ", the edit was made on " +
                           std::to_string(revision) + "); it has been reloaded");
    }
    const auto make = [&](int vertex, double u, double v, const std::string& text) {
      Correction c;
      c.stroke = stroke;
      c.vertex = vertex;
      c.u_mm = u;
      c.v_mm = v;
      c.note = text;
      c.origin = "review of stroke " + std::to_string(stroke);
      return c;
    };
    std::vector<Correction> corrections;
    if (action == "move") {
      const int vertex = static_cast<int>(IntegerField(request, "vertex", 1, 8, "an integer 1..8"));
      corrections.push_back(make(vertex, NumberField(request, "u_mm"),
                                 NumberField(request, "v_mm"), note));
    } else if (action == "accept") {
      corrections.push_back(make(kCodeAccept, kNaN, kNaN, note));
    } else if (action == "reject") {
      corrections.push_back(make(kCodeReject, kNaN, kNaN, note));
    } else if (action == "flag") {
      corrections.push_back(make(kCodeFlag, kNaN, kNaN, note));
    } else if (action == "clear") {
      corrections.push_back(make(kCodeClearVerdict, kNaN, kNaN, note));
    } else if (action == "restore") {
      if (!request.contains("state")) throw Error("'restore' needs 'state'");
      const ManualState target = StateFromJson(request["state"]);
      // The entries that turn the current state into the target: vertices
      // back to automatic, vertices placed, then the verdict.
      std::vector<CorrectionRecord> replay = m.log;
      const auto append = [&](const Correction& c) {
        corrections.push_back(c);
        CorrectionRecord r;
        r.stroke = c.stroke;
        r.vertex = c.vertex;
        r.new_u_mm = c.u_mm;
        r.new_v_mm = c.v_mm;
        r.note = c.note;
        replay.push_back(r);
      };
      const ManualState now = Replay(m.log, stroke);
      const std::string why = note.empty() ? "undo" : note;
      for (const auto& [k, p] : now.moved) {
        if (!target.moved.count(k)) append(make(k, kNaN, kNaN, why));
      }
      for (const auto& [k, p] : target.moved) {
        const auto it = now.moved.find(k);
        if (it == now.moved.end() || it->second.u != p.u || it->second.v != p.v) append(make(k, p.u, p.v, why));
      }
      const ManualState after = Replay(replay, stroke);
      if (after.verdict != target.verdict || after.note != target.note) {
        append(make(VerdictCode(target.verdict), kNaN, kNaN, target.note));
      }
    } else {
      throw Error("unknown action '" + action + "' (expected move, accept, reject, flag, clear, restore)");
    }
    if (!corrections.empty()) {
      // Checked and resolved against the log as the file will hold it (the
      // journaled edits included), saved in the journal, then shown.
      const std::vector<CorrectionRecord> records =
          ResolveCorrections(*m.automatic, m.outlines, m.log, corrections, m.options.operator_name,
                             m.options.max_distance_mm, UtcNowIso8601());
      JournalCorrectionRecords(m.writer, records);
      m.log.insert(m.log.end(), records.begin(), records.end());
      m.final_footprints = BuildFinalFootprints(*m.automatic, m.outlines, m.log);
      m.Journaled();
    }
  }
  return FootprintJson(stroke);
}

std::vector<std::uint8_t> ReviewSession::SheetPreviewJpeg(int sheet) const {
  const std::lock_guard<std::mutex> hold(impl_->mutex);
  const Impl& m = *impl_;
  const auto it = m.top_views.find(sheet);
  if (it == m.top_views.end()) throw ReviewNotFound("no top view of sheet " + std::to_string(sheet));
  const auto& cached = m.previews.at(sheet);
  return cached;
}

std::vector<std::uint8_t> ReviewSession::CropPng(int stroke) const {
  // Only the plan, the automatic footprints and the top views are read here,
  // which never change after construction: no lock, so that a close-up
  // being made never holds up an edit.
  const Impl& m = *impl_;
  m.CheckStroke(stroke);
  const std::size_t s = static_cast<std::size_t>(stroke);
  const PlannedStroke& p = m.plan.strokes[s];
  const auto it = m.top_views.find(p.sheet);
  if (it == m.top_views.end()) throw ReviewNotFound("no top view of sheet " + std::to_string(p.sheet));
  const TopView& view = it->second;
  const FootprintCropBox crop = m.CropOf(stroke);
  const Image8 image = CropTopView(view, m.plan.sheets[static_cast<std::size_t>(p.sheet)].height_mm,
                                   m.origin_x_mm[s], m.origin_y_mm[s], p.direction_deg, crop);
  return EncodePng(image, 1);
}

}  // namespace brushlab
