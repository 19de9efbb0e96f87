#include "datasets/summary.h"

#include <cmath>
#include <iomanip>
#include <optional>
#include <set>
#include <sstream>

#include "datasets/brushlab_file.h"
#include "datasets/error.h"
#include "datasets/session_journal.h"

namespace brushlab {
namespace {

std::string Range(const std::vector<double>& values, const char* unit) {
  std::ostringstream out;
  out << std::setprecision(6);
  if (values.empty()) return "none";
  out << values.size() << " (" << values.front();
  if (values.size() > 1) out << ".." << values.back();
  out << " " << unit << ")";
  return out.str();
}

std::string OrDash(const std::string& text) { return text.empty() ? "-" : text; }

}  // namespace

SessionSummary SummarizeSession(const std::string& path) {
  const h5::File file = OpenSessionFile(path);
  SessionSummary s;
  s.file = path;
  s.schema_version = file.GetIntAttribute("schema_version");
  if (file.HasAttribute("content_sha256")) s.content_sha256 = file.GetStringAttribute("content_sha256");
  if (file.HasAttribute("modified_utc")) s.modified_utc = file.GetStringAttribute("modified_utc");
  s.metadata = ReadSessionMetadata(file);
  s.journal_unfolded = UnfoldedJournalRecords(path, file).size();
  const Plan plan = ReadPlan(file);
  s.grid = plan.grid;
  s.strokes = plan.strokes.size();
  // A mark's footprint is no measurement of the brush: the footprints'
  // counts are the grid's.
  std::vector<bool> grid_row(plan.strokes.size());
  for (std::size_t n = 0; n < plan.strokes.size(); ++n) {
    grid_row[n] = plan.strokes[n].role == StrokeRole::kGrid;
    s.registration_marks += !grid_row[n];
  }
  const auto is_grid = [&](std::size_t n) { return n >= grid_row.size() || grid_row[n]; };
  s.sheets = plan.sheets;

  if (const auto acquisition = ReadAcquisition(file)) {
    s.acquired = true;
    s.strokes_completed = acquisition->NumCompleted();
    for (const StrokeRecord& r : acquisition->strokes) {
      s.strokes_interrupted += r.state == StrokeState::kInterrupted;
    }
    s.runs = acquisition->runs.size();
    if (!acquisition->runs.empty()) {
      const RunRecord& last = acquisition->runs.back();
      s.last_run_outcome = last.outcome + (last.message.empty() ? "" : ": " + last.message);
    }
  }
  const std::vector<RawPhoto> photos = ReadRawPhotoIndex(file);
  s.photos = photos.size();
  std::set<int> photographed;
  for (const RawPhoto& p : photos) photographed.insert(p.sheet);
  s.sheets_photographed = photographed.size();
  for (std::size_t k = 0; k < plan.sheets.size(); ++k) {
    if (file.IsDataset("/calibration/sheets/" + std::to_string(k) + "/top_view")) {
      ++s.sheets_rectified;
    }
  }
  if (const auto automatic = ReadAutoFootprints(file)) {
    s.auto_extracted = true;
    for (std::size_t n = 0; n < automatic->size(); ++n) {
      if (!is_grid(n)) continue;
      if (std::isfinite(automatic->vertices_mm[n * 16])) ++s.auto_found;
      if (automatic->flags[n] != 0) ++s.auto_flagged;
    }
  }
  if (const auto final_footprints = ReadFinalFootprints(file)) {
    s.final_built = true;
    for (std::size_t n = 0; n < final_footprints->source.size(); ++n) {
      if (!is_grid(n)) continue;
      switch (final_footprints->source[n]) {
        case FootprintSource::kAuto: ++s.final_auto; break;
        case FootprintSource::kCorrected: ++s.final_corrected; break;
        case FootprintSource::kRejected: ++s.final_rejected; break;
        case FootprintSource::kMissing: ++s.final_missing; break;
      }
    }
  }
  return s;
}

std::string FormatSessionSummary(const SessionSummary& s) {
  std::ostringstream out;
  const std::size_t num_sheets = s.sheets.size();
  out << s.file << ": brushlab session (schema v" << s.schema_version << ")\n";
  out << "  session id   " << s.metadata.session_id << "\n";
  out << "  created      " << OrDash(s.metadata.created_utc) << "  modified "
      << OrDash(s.modified_utc) << "  by " << OrDash(s.metadata.software_version) << "\n";
  out << "  operator     " << OrDash(s.metadata.operator_name) << "\n";
  out << "  brush        " << OrDash(s.metadata.brush) << "\n";
  out << "  paper, ink   " << OrDash(s.metadata.paper) << ", " << OrDash(s.metadata.ink) << "\n";
  if (!s.metadata.notes.empty()) out << "  notes        " << s.metadata.notes << "\n";
  out << "  grid         " << Range(s.grid.inclinations_deg, "deg") << " inclinations x "
      << Range(s.grid.pressures_mm, "mm") << " pressures = " << s.grid.size() << "\n";
  out << "  strokes      " << s.strokes << " planned on " << num_sheets << " sheet"
      << (num_sheets == 1 ? "" : "s");
  if (num_sheets > 0) {
    out << " (" << s.sheets.front().width_mm << " x " << s.sheets.front().height_mm << " mm, "
        << s.sheets.front().markers.size() << " markers each, " << s.sheets.front().dictionary
        << ")";
  }
  const std::size_t grid_strokes = s.strokes - s.registration_marks;
  if (s.registration_marks > 0) {
    out << ": " << grid_strokes << " grid strokes, " << s.registration_marks << " registration marks";
  } else {
    out << ": no registration marks";
  }
  out << "\n  stages\n";
  out << "    plan              done\n";
  if (s.acquired) {
    out << "    acquisition       " << s.strokes_completed << " of " << s.strokes
        << " strokes completed";
    if (s.strokes_interrupted > 0) out << ", " << s.strokes_interrupted << " interrupted";
    out << " in " << s.runs << " run" << (s.runs == 1 ? "" : "s") << " (last: "
        << s.last_run_outcome << ")\n";
  } else {
    out << "    acquisition       not run\n";
  }
  out << "    photos            " << s.photos << " photo" << (s.photos == 1 ? "" : "s") << ", "
      << s.sheets_photographed << " of " << num_sheets << " sheets\n";
  out << "    top views         " << s.sheets_rectified << " of " << num_sheets << " sheets\n";
  if (s.auto_extracted) {
    out << "    auto footprints   " << s.auto_found << " of " << grid_strokes << " found, "
        << s.auto_flagged << " flagged\n";
  } else {
    out << "    auto footprints   not extracted\n";
  }
  if (s.final_built) {
    out << "    final footprints  " << s.final_auto << " auto, " << s.final_corrected
        << " corrected, " << s.final_rejected << " rejected, " << s.final_missing
        << " missing\n";
  } else {
    out << "    final footprints  not built\n";
  }
  out << "  content      sha256 " << OrDash(s.content_sha256) << "\n";
  if (s.journal_unfolded > 0) out << "  journal      " << UnfoldedJournalMessage(s.file, s.journal_unfolded) << "\n";
  return out.str();
}

std::string FormatModelSummary(const std::string& path, const ModelFileData& m) {
  std::ostringstream out;
  out << path << ": brushlab model\n";
  out << "  model id     " << m.model_id << "\n";
  out << "  created      " << OrDash(m.created_utc) << "  by " << OrDash(m.software_version)
      << "\n";
  out << "  brush        " << OrDash(m.brush) << "\n";
  out << "  orders       d^" << m.order_d << " x theta^" << m.order_theta << " ("
      << m.num_terms() << " terms per coordinate)\n";
  out << "  range        pressure " << m.pressure_min_mm << ".." << m.pressure_max_mm
      << " mm, inclination " << m.inclination_min_deg << ".." << m.inclination_max_deg
      << " deg\n";
  out << "  training     " << m.footprints << " footprints from " << m.training.size()
      << " session" << (m.training.size() == 1 ? "" : "s") << "\n";
  for (const TrainingSession& t : m.training) {
    out << "    " << t.session_id << "  " << t.footprints << " footprints  " << t.file_name
        << "\n";
  }
  double worst = 0.0;
  for (double r : m.rms_mm) worst = std::max(worst, std::isfinite(r) ? r : 0.0);
  out << "  fit          rank " << m.rank << ", condition " << m.condition_number
      << ", worst coordinate RMS " << worst << " mm\n";
  return out.str();
}

PlanSummary SummarizePlan(const std::string& path) {
  const h5::File file = OpenBrushlabFile(path, FileKind::kPlan);
  PlanSummary s;
  s.file = path;
  s.schema_version = file.GetIntAttribute("schema_version");
  auto text = [&](const char* name) {
    return file.HasAttribute(name) ? file.GetStringAttribute(name) : std::string();
  };
  s.plan_id = text("plan_id");
  s.created_utc = text("created_utc");
  s.text = text("text");
  s.character_source = text("character_source");
  s.method = text("method");
  s.model_file = text("model_file");
  s.model_id = text("model_id");
  if (file.HasAttribute("samples_out_of_range")) {
    s.samples_out_of_range = file.GetIntAttribute("samples_out_of_range");
  }
  if (file.IsDataset("/characters")) {
    s.characters = PlanCharacterTable().Read(file.OpenDataset("/characters")).size();
  }
  const h5::Group strokes = file.OpenGroup("/strokes");
  s.strokes = static_cast<std::size_t>(strokes.GetIntAttribute("count"));
  for (std::size_t k = 0; k < s.strokes; ++k) {
    const std::string samples = std::to_string(k) + "/arc_mm";
    if (!strokes.IsDataset(samples)) throw Error(strokes.Where() + "/" + samples + ": missing");
    s.samples += strokes.OpenDataset(samples).num_elements();
    const std::string dwell = std::to_string(k) + "/dwell_s";
    if (strokes.IsDataset(dwell)) {
      for (double v : strokes.OpenDataset(dwell).Read<double>()) {
        s.pauses += v > 0.0;
        s.pause_s += v > 0.0 ? v : 0.0;
      }
    }
  }
  if (file.IsGroup("/options")) {
    const h5::Group options = file.OpenGroup("/options");
    for (const std::string& name : options.AttributeNames()) {
      s.options.emplace_back(name, options.GetDoubleAttribute(name));
    }
  }
  if (file.IsDataset("/figures")) s.figures = PlanFiguresTable().Read(file.OpenDataset("/figures"));
  if (file.IsDataset("/program")) s.program_lines = file.OpenDataset("/program").num_elements();
  if (file.IsGroup("/sheet")) {
    const h5::Group sheet = file.OpenGroup("/sheet");
    s.has_sheet = true;
    s.sheet_width_mm = sheet.GetDoubleAttribute("width_mm");
    s.sheet_height_mm = sheet.GetDoubleAttribute("height_mm");
  }
  s.writing = ReadAcquisition(file, "/writing");
  return s;
}

std::string FormatPlanGestures(const std::vector<std::pair<std::string, double>>& options,
                               std::size_t pauses, double pause_s) {
  const auto value = [&](const char* name) -> std::optional<double> {
    for (const auto& [n, v] : options) {
      if (n == name) return v;
    }
    return std::nullopt;
  };
  const std::optional<double> turn = value("corner_turn");
  const std::optional<double> flick = value("hook_flick_mm");
  const std::optional<double> pause = value("corner_pause_s");
  const std::optional<double> vary = value("vary_inclination");
  if (!turn && !flick && !pause && !vary) return "not recorded";
  std::ostringstream out;
  out << std::setprecision(3) << std::defaultfloat;
  out << "corner " << (turn.value_or(0.0) != 0.0 ? "turn" : "lift");
  if (flick.value_or(0.0) > 0.0) {
    out << ", hook flick within " << *flick << " mm";
  } else {
    out << ", no hook flick";
  }
  if (pause.value_or(0.0) > 0.0 || pauses > 0) {
    out << ", corner pause " << pause.value_or(0.0) << " s at " << pauses << " sample"
        << (pauses == 1 ? "" : "s") << " (" << std::fixed << std::setprecision(1) << pause_s
        << " s)" << std::defaultfloat << std::setprecision(3);
  } else {
    out << ", no corner pause";
  }
  if (vary.value_or(0.0) != 0.0) {
    out << ", inclination varied";
    if (const std::optional<double> max = value("max_inclination_deg")) out << " up to " << *max << " deg";
  } else {
    out << ", no inclination gesture";
  }
  return out.str();
}

std::string FormatPlanSummary(const PlanSummary& s) {
  std::ostringstream out;
  out << std::setprecision(3) << std::fixed;
  out << s.file << ": brushlab plan (schema version " << s.schema_version << ")\n";
  out << "  plan id      " << OrDash(s.plan_id) << "\n";
  out << "  created      " << OrDash(s.created_utc) << "\n";
  out << "  text         " << OrDash(s.text) << " (" << OrDash(s.character_source) << ")\n";
  out << "  model        " << OrDash(s.model_file) << " (" << OrDash(s.model_id) << ")\n";
  out << "  method       " << OrDash(s.method) << "\n";
  out << "  strokes      " << s.strokes << " planned for " << s.characters << " character"
      << (s.characters == 1 ? "" : "s") << ", " << s.samples << " samples, "
      << s.samples_out_of_range << " outside the model's training range\n";
  out << "  gestures     " << FormatPlanGestures(s.options, s.pauses, s.pause_s) << "\n";
  if (s.has_sheet) {
    out << "  sheet        " << s.sheet_width_mm << " x " << s.sheet_height_mm << " mm\n";
  }
  for (const PlanFiguresRecord& f : s.figures) {
    out << "  check        " << f.kind << " (" << OrDash(f.method) << ", brush "
        << OrDash(f.brush) << "): coverage " << f.coverage << ", outlying " << f.outlying
        << ", IoU " << f.iou << "\n";
  }
  out << "  program      " << s.program_lines << " lines\n";
  if (s.writing) {
    out << "  writing      " << s.writing->NumCompleted() << " of " << s.writing->strokes.size()
        << " strokes written in " << s.writing->runs.size() << " run"
        << (s.writing->runs.size() == 1 ? "" : "s");
    if (!s.writing->runs.empty()) out << " (last: " << s.writing->runs.back().outcome << ")";
    out << "\n";
  } else {
    out << "  writing      not written\n";
  }
  return out.str();
}

std::string DescribeFile(const std::string& path) {
  CheckReadableHdf5(path);
  FileKind kind;
  {
    const h5::File file = h5::File::Open(path, h5::File::Access::kReadOnly);
    kind = ReadFileKind(file, path);
  }
  switch (kind) {
    case FileKind::kModel: return FormatModelSummary(path, ReadModelFile(path));
    case FileKind::kPlan: return FormatPlanSummary(SummarizePlan(path));
    case FileKind::kSession: break;
  }
  return FormatSessionSummary(SummarizeSession(path));
}

}  // namespace brushlab
