#pragma once

// Session files (schema brushlab.session): one acquisition session, whole.
// docs/schema.md lists every group, dataset, shape, type and unit; this
// header is the C++ view of them. Frames and units follow docs/design.md: sheet
// frame in mm (x right, y away from the operator), footprint frame (u, v) in
// mm, angles in degrees. Stroke and sheet numbers start at 0.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "datasets/file_transaction.h"
#include "datasets/h5.h"
#include "datasets/record_table.h"

namespace brushlab {

// Free-text fields and ids kept as root attributes.
struct SessionMetadata {
  // RFC 4122 UUID, made when the session is created; never changes.
  std::string session_id;
  // ISO 8601 UTC; set when the file is first written.
  std::string created_utc;
  std::string software_version;
  std::string operator_name;
  std::string brush;
  std::string paper;
  std::string ink;
  std::string notes;
};

// The (inclination, pressure) grid the session measures.
struct Grid {
  std::vector<double> inclinations_deg;
  std::vector<double> pressures_mm;

  std::size_t size() const { return inclinations_deg.size() * pressures_mm.size(); }
};

// What a planned stroke is for. Every role is drawn the same way (a straight
// stroke ending in a dwell, with its reference line); a registration mark's
// body tells where the robot drew against the sheet's markers
// (calibration/sheet_registration.h), a grid stroke's footprint is the
// measurement.
enum class StrokeRole { kGrid = 0, kRegistration = 1 };
// "grid", "registration".
std::string StrokeRoleToString(StrokeRole role);
// Throws brushlab::Error naming the roles for another text.
StrokeRole StringToStrokeRole(const std::string& text);

// One test stroke, as planned. The dwell position (x_mm, y_mm) is where the
// tool point stops, in the sheet frame; the stroke starts length_mm before it
// along direction_deg (0 = +x, counter-clockwise).
struct PlannedStroke {
  std::int32_t stroke = 0;
  double inclination_deg = 0.0;
  double pressure_mm = 0.0;
  std::int32_t sheet = 0;
  double x_mm = 0.0;
  double y_mm = 0.0;
  double direction_deg = 90.0;
  double length_mm = 50.0;
  // Plans stored before roles were have only grid strokes.
  StrokeRole role = StrokeRole::kGrid;
};

// A square fiducial marker: centre and side in the sheet frame.
struct Marker {
  std::int32_t id = 0;
  double x_mm = 0.0;
  double y_mm = 0.0;
  double size_mm = 0.0;
};

struct SheetPlan {
  double width_mm = 0.0;
  double height_mm = 0.0;
  // OpenCV name of the marker dictionary, e.g. "DICT_4X4_50".
  std::string dictionary = "DICT_4X4_50";
  std::vector<Marker> markers;
};

struct Plan {
  Grid grid;
  std::vector<PlannedStroke> strokes;
  std::vector<SheetPlan> sheets;
  // The layout the plan was made with: numbers named with their unit
  // ("stroke_length_mm", "dwell_s", "reink_every_strokes"), kept as
  // attributes of /plan/layout so that a plan can be remade and explained.
  std::vector<std::pair<std::string, double>> layout;
};

// True when any stroke of `plan` is a registration mark (plans made before
// there were marks have none).
bool PlanHasRegistrationMarks(const Plan& plan);

// A raw photo, kept as the original file's bytes.
struct RawPhoto {
  std::int32_t sheet = 0;
  std::string file_name;
  // "image/png", "image/jpeg", "image/tiff".
  std::string mime_type;
  // SHA-256 of `bytes`, lower-case hex.
  std::string sha256;
  std::string imported_utc;
  std::vector<std::uint8_t> bytes;
};

// An 8-bit image, row-major: (height, width) or (height, width, 3) RGB.
struct Image8 {
  std::uint64_t height = 0;
  std::uint64_t width = 0;
  std::uint64_t channels = 1;
  std::vector<std::uint8_t> pixels;
};

// An image of that shape, its pixels zero, on huge pages where offered (a
// photo's pixels are tens of MB new to the process: datasets/huge_pages.h).
Image8 AllocateImage(std::uint64_t height, std::uint64_t width, std::uint64_t channels);

// The rectified top view of one sheet.
struct TopView {
  std::int32_t sheet = 0;
  double px_per_mm = 10.0;
  Image8 image;
};

// N footprints, 8 vertices each, in the footprint frame (u, v) in mm, row
// major as (N, 8, 2): vertices[(n * 8 + k) * 2 + 0] is u of vertex k+1 of
// stroke n. NaN where a stroke has no footprint.
struct AutoFootprints {
  std::vector<double> vertices_mm;
  // Per stroke, higher is better; NaN where missing.
  std::vector<double> quality;
  // Per stroke, a bit set of FootprintFlag; 0 = no flag.
  std::vector<std::uint32_t> flags;
  // Name of each flag bit, in bit order (stored with the flags).
  std::vector<std::string> flag_names;
  // Per stroke, why it was flagged, in words and figures, reasons separated
  // by "; "; "" when unflagged. Read as all "" from sessions written before
  // the reasons were stored; written as all "" when left empty.
  std::vector<std::string> flag_reasons;

  std::size_t size() const { return quality.size(); }
};

enum class FootprintSource { kAuto, kCorrected, kRejected, kMissing };
std::string FootprintSourceToString(FootprintSource source);
FootprintSource StringToFootprintSource(const std::string& text);

struct FinalFootprints {
  std::vector<double> vertices_mm;  // (N, 8, 2) as in AutoFootprints
  std::vector<FootprintSource> source;

  std::size_t size() const { return source.size(); }
};

// The robot program of a session and what became of it: which strokes were
// completed (acknowledged by the controller), by which run, and each run's
// outcome. Updated durably after every completed stroke.
struct ProgramLineRecord {
  std::string text;
  std::int32_t stroke = -1;  // the stroke the line belongs to, -1 none
  bool ends_stroke = false;  // its `ok` completes the stroke
};

// pending -> started (recorded before its first line is sent) -> completed
// (its ending line acknowledged). A run that resumes turns started strokes
// into interrupted ones: possibly half drawn, never drawn again.
enum class StrokeState { kPending, kStarted, kCompleted, kInterrupted };
std::string StrokeStateToString(StrokeState state);
StrokeState StringToStrokeState(const std::string& text);

struct StrokeRecord {
  StrokeState state = StrokeState::kPending;
  std::int32_t run = -1;      // the run that completed or interrupted it
  std::string completed_utc;  // ISO 8601 UTC, empty unless completed
};

struct RunRecord {
  std::int32_t run = 0;
  std::string started_utc;
  std::string ended_utc;
  std::string robot;    // the controller's address
  std::string outcome;  // running, completed, connection lost, controller error, stopped
  std::string message;  // what the controller or the link said
  // Index of the last program line the controller acknowledged, -1 none.
  std::int64_t last_acknowledged_line = -1;
  // The controller's last status report ("MPos:x,y,z,a,b,c"), "" if none.
  std::string last_position;
  bool resumed = false;
};

struct AcquisitionRecord {
  std::vector<ProgramLineRecord> program;
  std::vector<StrokeRecord> strokes;  // one per planned stroke
  std::vector<RunRecord> runs;

  std::size_t NumCompleted() const;
};

// The columns of /plan/strokes, /plan/sheets/<k>/markers and of the
// acquisition record's tables (a session's /acquisition, a plan file's
// /writing, a plan file's /program): written, read and documented from these.
const RecordTable<PlannedStroke>& PlannedStrokeTable();
const RecordTable<Marker>& MarkerTable();
const RecordTable<ProgramLineRecord>& ProgramLineTable();
const RecordTable<StrokeRecord>& StrokeRecordTable();
const RecordTable<RunRecord>& RunRecordTable();

// In a session at /acquisition; a plan file keeps the same record of its
// writing at /writing (docs/schema.md).
std::optional<AcquisitionRecord> ReadAcquisition(const h5::Group& root,
                                                 const std::string& group = "/acquisition");
void WriteAcquisition(const h5::Group& root, const AcquisitionRecord& record,
                      const std::string& group = "/acquisition");

// Reading and writing the parts of a session on an open file. Readers check
// presence, shapes and types and throw brushlab::Error naming the HDF5 path;
// writers replace what was there.
SessionMetadata ReadSessionMetadata(const h5::File& file);
void WriteSessionMetadata(const h5::File& file, const SessionMetadata& metadata);

Plan ReadPlan(const h5::Group& root);
void WritePlan(const h5::Group& root, const Plan& plan);

std::vector<RawPhoto> ReadRawPhotoIndex(const h5::Group& root);  // without bytes
RawPhoto ReadRawPhoto(const h5::Group& root, int index);
// Appends a photo, unless the session holds one of the same sheet with the
// same SHA-256 (a photo is stored once); returns its index under /photos.
int AddRawPhoto(const h5::Group& root, const RawPhoto& photo);

std::optional<TopView> ReadTopView(const h5::Group& root, int sheet);
void WriteTopView(const h5::Group& root, const TopView& view);

std::optional<AutoFootprints> ReadAutoFootprints(const h5::Group& root);
void WriteAutoFootprints(const h5::Group& root, const AutoFootprints& footprints);

std::optional<FinalFootprints> ReadFinalFootprints(const h5::Group& root);
void WriteFinalFootprints(const h5::Group& root, const FinalFootprints& footprints);

// Makes a new session file at `path` (never replacing one): metadata (a new
// session id when empty) and plan. Takes and releases the write lock.
SessionMetadata CreateSessionFile(const std::string& path, SessionMetadata metadata,
                                  const Plan& plan);

// Opens a session file read-only, after checking that it is one and that its
// schema version is one this build reads.
h5::File OpenSessionFile(const std::string& path);

// The one way to change a session: holds the write lock for its lifetime
// (an acquisition run, a review server) and applies each Commit as one
// crash-safe transaction (see file_transaction.h), stamping the header and
// the content hash.
//
// Small edits that must be saved faster than a commit (the review's) go to
// the session's write-ahead journal (session_journal.h) instead: Journal
// returns once the record is durable, and the next Commit or FoldJournal
// folds every pending record into the file, in order, in its transaction.
// Opening a SessionWriter first folds in whatever journal a killed writer
// left behind, so every writer (and every reader that opens one) starts from
// a session holding every saved edit. Read-only readers see journaled edits
// once they are folded in.
// Root attribute of a session: one line per time a writer was told to work
// on a file whose content_sha256 did not match its data (changed outside
// brushlab), with the time and both hashes.
inline constexpr char kChangedContentAttribute[] = "changed_content_accepted";

// "" when `file` holds the data its content_sha256 stamps (or
// has no hash), else what differs, with both hashes.
std::string ChangedContentNote(const h5::File& file);

struct SessionWriterOptions {
  // Work on a file whose data no longer match its content_sha256 (edited
  // outside brushlab) instead of refusing it; the first commit records it
  // (kChangedContentAttribute) and stamps the hash of the data as they are.
  bool accept_changed_content = false;
};

// What Commit does when the edit leaves every dataset as it was.
enum class IfUnchanged {
  // Writes the new version anyway (the edit may change attributes only).
  kWrite,
  // Leaves the file as it was, not rewritten: for edits whose attributes
  // follow their data (a calibration of the same photo, no corrections).
  kSkip,
};

class SessionWriter {
 public:
  // Refuses (brushlab::Error) a file whose content_sha256 does not match
  // its data unless options say to accept it.
  explicit SessionWriter(const std::string& path, const SessionWriterOptions& options = {});
  // Folds pending journal records in; on failure they stay in the journal
  // and are folded in by the next SessionWriter.
  ~SessionWriter();
  SessionWriter(SessionWriter&&) noexcept;
  SessionWriter& operator=(SessionWriter&&) noexcept;

  // Folds pending journal records in, then runs `edit`, in one transaction.
  // Safe to call while another thread calls Journal. Returns whether the
  // file was rewritten (see IfUnchanged; records folded in always are).
  bool Commit(const std::function<void(h5::File&)>& edit, IfUnchanged if_unchanged = IfUnchanged::kWrite);
  // Appends a record of `kind` (see RegisterJournalApplier) to the journal;
  // durable on return. Returns its sequence number. Throws brushlab::Error
  // (and the edit does not count) if the journal cannot be written.
  std::int64_t Journal(const std::string& kind, const std::string& payload);
  // Commits the pending journal records, if any.
  void FoldJournal();
  // Journaled records not yet folded into the file.
  std::size_t JournalPending() const;
  const std::string& path() const { return path_; }

 private:
  struct JournalState;
  void Replay();

  std::string path_;
  WriteLock lock_;
  std::unique_ptr<JournalState> journal_;
  // What the next commit records in kChangedContentAttribute; "" none.
  std::string accepted_change_;
};

}  // namespace brushlab
