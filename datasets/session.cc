#include "datasets/session.h"

#include <algorithm>
#include <cstdint>
#include <cmath>
#include <filesystem>
#include <initializer_list>
#include <mutex>

#include "datasets/brushlab_file.h"
#include "datasets/error.h"
#include "datasets/huge_pages.h"
#include "datasets/provenance.h"
#include "datasets/session_journal.h"

namespace brushlab {
namespace {

constexpr const char* kMetadataFields[][2] = {
    {"operator", "operator_name"}, {"brush", "brush"}, {"paper", "paper"},
    {"ink", "ink"},                {"notes", "notes"},
};

std::string* MetadataField(SessionMetadata& m, const std::string& member) {
  if (member == "operator_name") return &m.operator_name;
  if (member == "brush") return &m.brush;
  if (member == "paper") return &m.paper;
  if (member == "ink") return &m.ink;
  return &m.notes;
}

// Reads a numeric dataset and checks its shape against `expected` (0 = any).
template <typename T>
std::vector<T> ReadChecked(const h5::Group& root, const std::string& path,
                           const std::vector<std::uint64_t>& expected) {
  const h5::Dataset dataset = root.OpenDataset(path);
  const h5::Shape shape = dataset.shape();
  bool ok = shape.size() == expected.size();
  for (std::size_t i = 0; ok && i < shape.size(); ++i) {
    ok = expected[i] == 0 || expected[i] == shape[i];
  }
  if (!ok) {
    std::string want, got;
    for (auto d : expected) want += (want.empty() ? "" : ", ") + (d ? std::to_string(d) : "*");
    for (auto d : shape) got += (got.empty() ? "" : ", ") + std::to_string(d);
    throw Error(dataset.Where() + ": shape (" + got + "), expected (" + want + ")");
  }
  return dataset.Read<T>();
}

std::string SheetPath(int sheet) { return "/plan/sheets/" + std::to_string(sheet); }

// The enum value whose name is `text`, or an error listing the names.
template <typename Enum>
Enum ParseEnum(const std::string& text, std::initializer_list<Enum> values,
               std::string (*to_string)(Enum), const char* what) {
  std::string names;
  for (Enum value : values) {
    if (to_string(value) == text) return value;
    names += (names.empty() ? "" : ", ") + to_string(value);
  }
  throw Error("unknown " + std::string(what) + " '" + text + "' (expected " + names + ")");
}

}  // namespace

Image8 AllocateImage(std::uint64_t height, std::uint64_t width, std::uint64_t channels) {
  Image8 image;
  image.height = height;
  image.width = width;
  image.channels = channels;
  image.pixels = LargeVector<std::uint8_t>(height * width * channels);
  return image;
}

std::string FootprintSourceToString(FootprintSource source) {
  switch (source) {
    case FootprintSource::kAuto: return "auto";
    case FootprintSource::kCorrected: return "corrected";
    case FootprintSource::kRejected: return "rejected";
    case FootprintSource::kMissing: return "missing";
  }
  return "?";
}

FootprintSource StringToFootprintSource(const std::string& text) {
  return ParseEnum(text, {FootprintSource::kAuto, FootprintSource::kCorrected,
                          FootprintSource::kRejected, FootprintSource::kMissing},
                   FootprintSourceToString, "footprint source");
}

SessionMetadata ReadSessionMetadata(const h5::File& file) {
  SessionMetadata m;
  auto get = [&](const char* name) {
    return file.HasAttribute(name) ? file.GetStringAttribute(name) : std::string();
  };
  m.session_id = get("session_id");
  m.created_utc = get("created_utc");
  m.software_version = get("software_version");
  for (const auto& [attribute, member] : kMetadataFields) {
    *MetadataField(m, member) = get(attribute);
  }
  return m;
}

void WriteSessionMetadata(const h5::File& file, const SessionMetadata& metadata) {
  THROW_CHECK(!metadata.session_id.empty());
  file.SetAttribute("session_id", metadata.session_id);
  if (!metadata.created_utc.empty()) file.SetAttribute("created_utc", metadata.created_utc);
  SessionMetadata copy = metadata;
  for (const auto& [attribute, member] : kMetadataFields) {
    file.SetAttribute(attribute, *MetadataField(copy, member));
  }
}

std::string StrokeRoleToString(StrokeRole role) {
  return role == StrokeRole::kRegistration ? "registration" : "grid";
}

StrokeRole StringToStrokeRole(const std::string& text) {
  if (text == "grid") return StrokeRole::kGrid;
  if (text == "registration") return StrokeRole::kRegistration;
  throw Error("unknown stroke role '" + text + "' (grid or registration)");
}

bool PlanHasRegistrationMarks(const Plan& plan) {
  return std::any_of(plan.strokes.begin(), plan.strokes.end(),
                     [](const PlannedStroke& s) { return s.role == StrokeRole::kRegistration; });
}

const RecordTable<PlannedStroke>& PlannedStrokeTable() {
  using S = PlannedStroke;
  static const RecordTable<S> table({
      MakeColumn("stroke", &S::stroke, "1", "Stroke number 0..N-1 (row index)."),
      MakeColumn("inclination_deg", &S::inclination_deg, "deg", "Inclination of the brush."),
      MakeColumn("pressure_mm", &S::pressure_mm, "mm", "Pressure (insertion depth)."),
      MakeColumn("sheet", &S::sheet, "1",
                 "Sheet the stroke is drawn on (a child of /plan/sheets)."),
      MakeColumn("x_mm", &S::x_mm, "mm", "Dwell position, sheet frame."),
      MakeColumn("y_mm", &S::y_mm, "mm", "Dwell position, sheet frame."),
      MakeColumn("direction_deg", &S::direction_deg, "deg",
                 "Direction of travel, 0 = +x, counter-clockwise seen from above."),
      MakeColumn("length_mm", &S::length_mm, "mm", "Stroke length, start to dwell position."),
      MakeColumn<std::string, S>(
          "role", "",
          "`grid`: a test stroke of the grid, its footprint measured; `registration`: a "
          "registration mark, drawn like any other stroke (straight, with its reference line), "
          "whose body's centre line tells where the robot drew against the sheet's markers "
          "(`/calibration/sheets/<k>/sheet_from_robot`). Marks come in pairs drawn in opposite "
          "directions, so that a brush's own sideways offset cancels between them, and in two "
          "perpendicular directions. Absent in plans made before marks: every row a grid "
          "stroke.",
          [](const S& r) { return StrokeRoleToString(r.role); },
          [](S& r, std::string text) { r.role = StringToStrokeRole(text); }, false),
  });
  return table;
}

const RecordTable<Marker>& MarkerTable() {
  static const RecordTable<Marker> table({
      MakeColumn("id", &Marker::id, "1", "Marker id in the dictionary."),
      MakeColumn("x_mm", &Marker::x_mm, "mm", "Marker centre, sheet frame."),
      MakeColumn("y_mm", &Marker::y_mm, "mm", "Marker centre, sheet frame."),
      MakeColumn("size_mm", &Marker::size_mm, "mm", "Marker side (outer black square)."),
  });
  return table;
}

const RecordTable<ProgramLineRecord>& ProgramLineTable() {
  using L = ProgramLineRecord;
  static const RecordTable<L> table({
      MakeColumn("text", &L::text, "", "The G-code line as sent."),
      MakeColumn("stroke", &L::stroke, "1", "Stroke the line belongs to, -1 none."),
      MakeColumn("ends_stroke", &L::ends_stroke, "1",
                 "1 if the controller's `ok` to this line completes the stroke (a G4 after all "
                 "of the stroke's motion)."),
  });
  return table;
}

const RecordTable<StrokeRecord>& StrokeRecordTable() {
  using R = StrokeRecord;
  static const RecordTable<R> table({
      MakeRowNumberColumn<R>("stroke", "Stroke number (row of /plan/strokes)."),
      MakeColumn<std::string, R>(
          "state", "",
          "`pending`, `started` (its first line was sent), `completed` (its ending line "
          "acknowledged), or `interrupted` (started, never acknowledged, found so by a "
          "resuming run: possibly half drawn, never redrawn).",
          [](const R& r) { return StrokeStateToString(r.state); },
          [](R& r, std::string text) { r.state = StringToStrokeState(text); }),
      MakeColumn("run", &R::run, "1",
                 "Run (row of /acquisition/runs) that completed or interrupted it, -1 none."),
      MakeColumn("completed_utc", &R::completed_utc, "", "ISO 8601 UTC time of completion."),
  });
  return table;
}

const RecordTable<RunRecord>& RunRecordTable() {
  using R = RunRecord;
  static const RecordTable<R> table({
      MakeColumn("run", &R::run, "1", "Run number 0, 1, ..."),
      MakeColumn("started_utc", &R::started_utc, "", "ISO 8601 UTC."),
      MakeColumn("ended_utc", &R::ended_utc, "", "ISO 8601 UTC; empty while running."),
      MakeColumn("robot", &R::robot, "", "The controller's address."),
      MakeColumn("outcome", &R::outcome, "",
                 "`running`, `completed`, `connection lost`, `controller error`, `alarm`, "
                 "`stopped`."),
      MakeColumn("message", &R::message, "", "What the controller or the link said."),
      MakeColumn("last_acknowledged_line", &R::last_acknowledged_line, "1",
                 "Row of /acquisition/program last acknowledged, -1 none."),
      MakeColumn("last_position", &R::last_position, "",
                 "The controller's last status report position, e.g. `MPos:...`."),
      MakeColumn("resumed", &R::resumed, "1", "1 if the run resumed an earlier one."),
  });
  return table;
}

Plan ReadPlan(const h5::Group& root) {
  Plan plan;
  plan.grid.inclinations_deg = ReadChecked<double>(root, "/plan/grid/inclinations_deg", {0});
  plan.grid.pressures_mm = ReadChecked<double>(root, "/plan/grid/pressures_mm", {0});

  const h5::Dataset strokes = root.OpenDataset("/plan/strokes");
  plan.strokes = PlannedStrokeTable().Read(strokes);

  const h5::Group sheets = root.OpenGroup("/plan/sheets");
  const std::size_t num_sheets = sheets.Children().size();
  for (std::size_t k = 0; k < num_sheets; ++k) {
    const std::string path = SheetPath(static_cast<int>(k));
    if (!root.IsGroup(path)) {
      throw Error(sheets.Where() + ": sheets must be numbered 0.." +
                  std::to_string(num_sheets - 1) + "; " + path + " is missing");
    }
    const h5::Group group = root.OpenGroup(path);
    SheetPlan sheet_plan;
    sheet_plan.width_mm = group.GetDoubleAttribute("width_mm");
    sheet_plan.height_mm = group.GetDoubleAttribute("height_mm");
    const h5::Dataset markers = group.OpenDataset("markers");
    sheet_plan.dictionary = markers.GetStringAttribute("dictionary");
    sheet_plan.markers = MarkerTable().Read(markers);
    plan.sheets.push_back(std::move(sheet_plan));
  }

  if (root.IsGroup("/plan/layout")) {
    const h5::Group layout = root.OpenGroup("/plan/layout");
    for (const std::string& name : layout.AttributeNames()) {
      plan.layout.emplace_back(name, layout.GetDoubleAttribute(name));
    }
  }
  return plan;
}

void WritePlan(const h5::Group& root, const Plan& plan) {
  if (root.Exists("/plan")) root.Remove("/plan");
  const h5::Group group = root.CreateGroup("/plan");
  group.Write<double>("grid/inclinations_deg", {plan.grid.inclinations_deg.size()},
                      plan.grid.inclinations_deg, "deg");
  group.Write<double>("grid/pressures_mm", {plan.grid.pressures_mm.size()},
                      plan.grid.pressures_mm, "mm");

  PlannedStrokeTable().Write(group, "strokes", plan.strokes);

  const h5::Group sheets = group.CreateGroup("sheets");
  for (std::size_t k = 0; k < plan.sheets.size(); ++k) {
    const SheetPlan& sheet_plan = plan.sheets[k];
    const h5::Group sheet_group = sheets.CreateGroup(std::to_string(k));
    sheet_group.SetAttribute("width_mm", sheet_plan.width_mm);
    sheet_group.SetAttribute("height_mm", sheet_plan.height_mm);
    MarkerTable()
        .Write(sheet_group, "markers", sheet_plan.markers)
        .SetAttribute("dictionary", sheet_plan.dictionary);
  }

  const h5::Group layout = group.CreateGroup("layout");
  for (const auto& [name, value] : plan.layout) layout.SetAttribute(name, value);
}

std::vector<RawPhoto> ReadRawPhotoIndex(const h5::Group& root) {
  std::vector<RawPhoto> photos;
  if (!root.IsGroup("/photos")) return photos;
  const std::size_t n = root.OpenGroup("/photos").Children().size();
  for (std::size_t i = 0; i < n; ++i) {
    const std::string path = "/photos/" + std::to_string(i);
    const h5::Dataset dataset = root.OpenDataset(path);
    RawPhoto photo;
    photo.sheet = static_cast<std::int32_t>(dataset.GetIntAttribute("sheet"));
    photo.file_name = dataset.GetStringAttribute("file_name");
    photo.mime_type = dataset.GetStringAttribute("mime_type");
    photo.sha256 = dataset.GetStringAttribute("sha256");
    photo.imported_utc = dataset.GetStringAttribute("imported_utc");
    photos.push_back(std::move(photo));
  }
  return photos;
}

RawPhoto ReadRawPhoto(const h5::Group& root, int index) {
  std::vector<RawPhoto> photos = ReadRawPhotoIndex(root);
  if (index < 0 || static_cast<std::size_t>(index) >= photos.size()) {
    throw Error(root.file_name() + ":/photos: no photo " + std::to_string(index) + " (there are " +
                std::to_string(photos.size()) + ")");
  }
  RawPhoto photo = std::move(photos[static_cast<std::size_t>(index)]);
  const h5::Dataset dataset = root.OpenDataset("/photos/" + std::to_string(index));
  photo.bytes = dataset.Read<std::uint8_t>();
  if (Sha256Hex(photo.bytes.data(), photo.bytes.size()) != photo.sha256) {
    throw Error(dataset.Where() + ": bytes do not match their sha256: the photo is damaged");
  }
  return photo;
}

int AddRawPhoto(const h5::Group& root, const RawPhoto& photo) {
  const std::string sha256 = photo.sha256.empty() ? Sha256Hex(photo.bytes.data(), photo.bytes.size()) : photo.sha256;
  // A photo is stored once: calibrating the same photo again refers to it.
  const std::vector<RawPhoto> stored = ReadRawPhotoIndex(root);
  for (std::size_t i = 0; i < stored.size(); ++i) {
    if (stored[i].sha256 == sha256 && stored[i].sheet == photo.sheet) return static_cast<int>(i);
  }
  const h5::Group photos = root.OpenOrCreateGroup("/photos");
  const int index = static_cast<int>(photos.Children().size());
  h5::StorageOptions storage;
  storage.chunk = {1 << 20};  // already compressed formats: chunked, not deflated
  const h5::Dataset dataset = photos.Write<std::uint8_t>(
      std::to_string(index), {photo.bytes.size()}, photo.bytes, "byte", storage);
  dataset.SetAttribute("sheet", static_cast<std::int64_t>(photo.sheet));
  dataset.SetAttribute("file_name", photo.file_name);
  dataset.SetAttribute("mime_type", photo.mime_type);
  dataset.SetAttribute("sha256", sha256);
  dataset.SetAttribute("imported_utc",
                       photo.imported_utc.empty() ? UtcNowIso8601() : photo.imported_utc);
  return index;
}

std::optional<TopView> ReadTopView(const h5::Group& root, int sheet) {
  const std::string path = "/calibration/sheets/" + std::to_string(sheet) + "/top_view";
  if (!root.IsDataset(path)) return std::nullopt;
  const h5::Dataset dataset = root.OpenDataset(path);
  const h5::Shape shape = dataset.shape();
  if (shape.size() != 2 && !(shape.size() == 3 && shape[2] == 3)) {
    throw Error(dataset.Where() + ": expected an image of shape (H, W) or (H, W, 3)");
  }
  TopView view;
  view.sheet = sheet;
  view.px_per_mm = dataset.GetDoubleAttribute("px_per_mm");
  view.image.height = shape[0];
  view.image.width = shape[1];
  view.image.channels = shape.size() == 3 ? 3 : 1;
  view.image.pixels = dataset.Read<std::uint8_t>();
  return view;
}

void WriteTopView(const h5::Group& root, const TopView& view) {
  const Image8& image = view.image;
  THROW_CHECK(image.channels == 1 || image.channels == 3);
  THROW_CHECK(image.pixels.size() == image.height * image.width * image.channels);
  const h5::Group group =
      root.OpenOrCreateGroup("/calibration/sheets/" + std::to_string(view.sheet));
  h5::Shape shape = {image.height, image.width};
  if (image.channels == 3) shape.push_back(3);
  group.WriteImage("top_view", shape, image.pixels).SetAttribute("px_per_mm", view.px_per_mm);
}

std::optional<AutoFootprints> ReadAutoFootprints(const h5::Group& root) {
  if (!root.IsGroup("/footprints/auto")) return std::nullopt;
  AutoFootprints f;
  f.quality = ReadChecked<double>(root, "/footprints/auto/quality", {0});
  const std::uint64_t n = f.quality.size();
  f.vertices_mm = ReadChecked<double>(root, "/footprints/auto/vertices", {n, 8, 2});
  f.flags = ReadChecked<std::uint32_t>(root, "/footprints/auto/flags", {n});
  const h5::Dataset flags = root.OpenDataset("/footprints/auto/flags");
  if (flags.HasAttribute("flag_names")) f.flag_names = flags.GetStringsAttribute("flag_names");
  // Optional: sessions calibrated before the reasons were stored lack it.
  if (root.Exists("/footprints/auto/flag_reasons")) {
    if (!root.IsDataset("/footprints/auto/flag_reasons")) {
      throw Error(root.file_name() + ":/footprints/auto/flag_reasons: expected a dataset");
    }
    const h5::Dataset reasons = root.OpenDataset("/footprints/auto/flag_reasons");
    if (reasons.shape() != h5::Shape{n}) {
      throw Error(reasons.Where() + ": expected shape (" + std::to_string(n) + ",), one per stroke");
    }
    f.flag_reasons = reasons.ReadStrings();
  } else {
    f.flag_reasons.assign(n, "");
  }
  return f;
}

void WriteAutoFootprints(const h5::Group& root, const AutoFootprints& f) {
  const std::uint64_t n = f.quality.size();
  THROW_CHECK(f.vertices_mm.size() == n * 16 && f.flags.size() == n);
  THROW_CHECK(f.flag_reasons.empty() || f.flag_reasons.size() == n);
  const h5::Group group = root.OpenOrCreateGroup("/footprints/auto");
  group.Write<double>("vertices", {n, 8, 2}, f.vertices_mm, "mm");
  group.Write<double>("quality", {n}, f.quality, "1");
  group.Write<std::uint32_t>("flags", {n}, f.flags, "1").SetAttribute("flag_names", f.flag_names);
  // Always written, so that no reasons of an earlier calibration outlive it.
  group.WriteStrings("flag_reasons",
                     f.flag_reasons.empty() ? std::vector<std::string>(n) : f.flag_reasons);
}

std::optional<FinalFootprints> ReadFinalFootprints(const h5::Group& root) {
  if (!root.IsGroup("/footprints/final")) return std::nullopt;
  FinalFootprints f;
  const h5::Dataset source = root.OpenDataset("/footprints/final/source");
  for (const std::string& s : source.ReadStrings()) {
    try {
      f.source.push_back(StringToFootprintSource(s));
    } catch (const Error& e) {
      throw Error(source.Where() + ": " + e.what());
    }
  }
  f.vertices_mm =
      ReadChecked<double>(root, "/footprints/final/vertices", {f.source.size(), 8, 2});
  return f;
}

void WriteFinalFootprints(const h5::Group& root, const FinalFootprints& f) {
  const std::uint64_t n = f.source.size();
  THROW_CHECK(f.vertices_mm.size() == n * 16);
  const h5::Group group = root.OpenOrCreateGroup("/footprints/final");
  group.Write<double>("vertices", {n, 8, 2}, f.vertices_mm, "mm");
  std::vector<std::string> source;
  for (auto s : f.source) source.push_back(FootprintSourceToString(s));
  group.WriteStrings("source", source);
}

std::string StrokeStateToString(StrokeState state) {
  switch (state) {
    case StrokeState::kPending: return "pending";
    case StrokeState::kStarted: return "started";
    case StrokeState::kCompleted: return "completed";
    case StrokeState::kInterrupted: return "interrupted";
  }
  return "?";
}

StrokeState StringToStrokeState(const std::string& text) {
  return ParseEnum(text, {StrokeState::kPending, StrokeState::kStarted, StrokeState::kCompleted,
                          StrokeState::kInterrupted},
                   StrokeStateToString, "stroke state");
}

std::size_t AcquisitionRecord::NumCompleted() const {
  return static_cast<std::size_t>(std::count_if(strokes.begin(), strokes.end(), [](const auto& s) {
    return s.state == StrokeState::kCompleted;
  }));
}

std::optional<AcquisitionRecord> ReadAcquisition(const h5::Group& root, const std::string& group) {
  if (!root.IsGroup(group)) return std::nullopt;
  AcquisitionRecord record;
  record.program = ProgramLineTable().Read(root.OpenDataset(group + "/program"));
  record.strokes = StrokeRecordTable().Read(root.OpenDataset(group + "/strokes"));
  record.runs = RunRecordTable().Read(root.OpenDataset(group + "/runs"));
  return record;
}

namespace {
bool SameProgram(const std::vector<ProgramLineRecord>& a, const std::vector<ProgramLineRecord>& b) {
  const auto same = [](const ProgramLineRecord& x, const ProgramLineRecord& y) {
    return x.text == y.text && x.stroke == y.stroke && x.ends_stroke == y.ends_stroke;
  };
  return std::equal(a.begin(), a.end(), b.begin(), b.end(), same);
}
}  // namespace

void WriteAcquisition(const h5::Group& root, const AcquisitionRecord& record,
                      const std::string& path) {
  const h5::Group group = root.OpenOrCreateGroup(path);
  // A run commits at every stroke, its program unchanged: rewritten each
  // time, its thousands of lines would leave their old copy behind as dead
  // space (HDF5 does not reuse the space freed in an earlier opening), about
  // 0.6 MB a stroke, and every later commit copies the whole file.
  const bool program_stored = group.IsDataset("program") &&
                              SameProgram(ProgramLineTable().Read(group.OpenDataset("program")), record.program);
  if (!program_stored) ProgramLineTable().Write(group, "program", record.program);
  StrokeRecordTable().Write(group, "strokes", record.strokes);
  RunRecordTable().Write(group, "runs", record.runs);
}

SessionMetadata CreateSessionFile(const std::string& path, SessionMetadata metadata,
                                  const Plan& plan) {
  if (metadata.session_id.empty()) metadata.session_id = NewUuid();
  if (metadata.created_utc.empty()) metadata.created_utc = UtcNowIso8601();
  const WriteLock lock = WriteLock::Acquire(path);
  TransactionOptions options;
  options.create = true;
  options.finalize = [](h5::File& file) {
    StampHeader(file, FileKind::kSession);
    return true;
  };
  WriteTransaction(
      path, lock,
      [&](h5::File& file) {
        WriteSessionMetadata(file, metadata);
        WritePlan(file, plan);
      },
      options);
  return metadata;
}

h5::File OpenSessionFile(const std::string& path) {
  return OpenBrushlabFile(path, FileKind::kSession);
}

namespace {
// Checks the file before taking its lock, so that a wrong path leaves nothing.
WriteLock LockExistingSession(const std::string& path) {
  OpenSessionFile(path);
  return WriteLock::Acquire(path);
}
}  // namespace

std::string ChangedContentNote(const h5::File& file) {
  if (!file.HasAttribute("content_sha256")) return "";
  const std::string stored = file.GetStringAttribute("content_sha256");
  const std::string actual = ComputeContentHash(file);
  if (stored == actual) return "";
  return "content_sha256 " + stored + " did not match the data (" + actual + ")";
}

struct SessionWriter::JournalState {
  // Held for the whole of a Commit; taken before `mutex` when both are.
  std::mutex commit_mutex;
  // Guards the members below.
  mutable std::mutex mutex;
  std::string journal_path;
  JournalFile file;
  // Journaled, not yet in the session file, in sequence order.
  std::vector<JournalRecord> pending;
  std::string session_id;
  std::int64_t next_sequence = 1;
};

namespace {
std::int64_t FoldedSequence(const h5::File& file) {
  return file.HasAttribute(kJournalSequenceAttribute) ? file.GetIntAttribute(kJournalSequenceAttribute) : 0;
}
}  // namespace

SessionWriter::SessionWriter(const std::string& path, const SessionWriterOptions& options)
    : path_(path), lock_(LockExistingSession(path)), journal_(std::make_unique<JournalState>()) {
  RemoveStaleTemporaries(path, lock_);
  {
    const h5::File file = OpenSessionFile(path_);
    // A session whose plan cannot be read is refused naming what is wrong
    // with it, before its hash is looked at.
    ReadPlan(file);
    const std::string changed = ChangedContentNote(file);
    if (!changed.empty()) {
      if (!options.accept_changed_content) {
        throw Error(path_ + ": " + changed + ": the file was changed outside brushlab (or is damaged) "
                    "since brushlab last wrote it; check it (brushlab dataset validate) and pass "
                    "--accept-changed to work on it as it is (recorded in the file)");
      }
      accepted_change_ = UtcNowIso8601() + ": " + changed + "; accepted as it was";
    }
  }
  journal_->journal_path = JournalPath(path);
  Replay();
}

SessionWriter::~SessionWriter() {
  if (!journal_) return;
  try {
    FoldJournal();
  } catch (const std::exception&) {
    // The records stay in the journal; the next SessionWriter folds them in.
  }
}

SessionWriter::SessionWriter(SessionWriter&&) noexcept = default;
SessionWriter& SessionWriter::operator=(SessionWriter&&) noexcept = default;

void SessionWriter::Replay() {
  JournalState& j = *journal_;
  std::int64_t last = 0;
  {
    const h5::File file = OpenSessionFile(path_);
    j.session_id = ReadSessionMetadata(file).session_id;
    last = FoldedSequence(file);
  }
  std::error_code error;
  if (std::filesystem::exists(j.journal_path, error)) {
    for (const JournalRecord& r : ReadJournal(j.journal_path)) {
      if (r.session_id != j.session_id) {
        throw Error(path_ + ": " + j.journal_path + " holds edits of another session (" +
                    r.session_id + "); move it away");
      }
      if (r.sequence <= last) continue;
      j.pending.push_back(r);
      last = r.sequence;
    }
    if (j.pending.empty()) RemoveJournal(j.journal_path);
  }
  j.next_sequence = last + 1;
  FoldJournal();
  // An accepted change is recorded by the first commit, which also stamps
  // the hash of the data as it is.
  if (!accepted_change_.empty()) Commit([](h5::File&) {});
}

bool SessionWriter::Commit(const std::function<void(h5::File&)>& edit, IfUnchanged if_unchanged) {
  JournalState& j = *journal_;
  const std::lock_guard<std::mutex> committing(j.commit_mutex);
  std::vector<JournalRecord> batch;
  {
    const std::lock_guard<std::mutex> hold(j.mutex);
    batch = j.pending;
  }
  const bool must_write = !batch.empty() || !accepted_change_.empty() || if_unchanged == IfUnchanged::kWrite;
  std::string hash_before;
  TransactionOptions options;
  options.finalize = [&](h5::File& file) {
    return StampHeader(file, FileKind::kSession) != hash_before || must_write;
  };
  const bool written = WriteTransaction(
      path_, lock_,
      [&](h5::File& file) {
        if (file.HasAttribute("content_sha256")) hash_before = file.GetStringAttribute("content_sha256");
        if (!accepted_change_.empty()) {
          std::string history =
              file.HasAttribute(kChangedContentAttribute) ? file.GetStringAttribute(kChangedContentAttribute) + "\n" : "";
          file.SetAttribute(kChangedContentAttribute, history + accepted_change_);
        }
        try {
          ApplyJournalRecords(file, batch);
        } catch (const Error& e) {
          throw Error(path_ + ": " + e.what());
        }
        if (!batch.empty()) file.SetAttribute(kJournalSequenceAttribute, batch.back().sequence);
        edit(file);
      },
      options);
  accepted_change_.clear();
  if (batch.empty()) return written;
  const std::lock_guard<std::mutex> hold(j.mutex);
  const std::int64_t folded = batch.back().sequence;
  j.pending.erase(std::remove_if(j.pending.begin(), j.pending.end(),
                                 [&](const JournalRecord& r) { return r.sequence <= folded; }),
                  j.pending.end());
  if (j.pending.empty()) {
    // Everything is in the file: the journal goes (a crash before this
    // leaves records that the sequence number marks as folded).
    j.file = JournalFile();
    RemoveJournal(j.journal_path);
  }
  return written;
}

std::int64_t SessionWriter::Journal(const std::string& kind, const std::string& payload) {
  JournalState& j = *journal_;
  const std::lock_guard<std::mutex> hold(j.mutex);
  if (!j.file.is_open()) j.file = JournalFile::Open(j.journal_path);
  JournalRecord record{j.next_sequence, j.session_id, kind, payload};
  j.file.Append(record);
  ++j.next_sequence;
  j.pending.push_back(std::move(record));
  return j.pending.back().sequence;
}

void SessionWriter::FoldJournal() {
  if (JournalPending() == 0) return;
  Commit([](h5::File&) {});
}

std::size_t SessionWriter::JournalPending() const {
  const std::lock_guard<std::mutex> hold(journal_->mutex);
  return journal_->pending.size();
}

}  // namespace brushlab
