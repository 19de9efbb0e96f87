#pragma once

// The write-ahead journal of a session: small edits made durable in a few
// milliseconds, before they are folded into the session file by the next
// crash-safe commit (SessionWriter, datasets/session.h).
//
// The journal is the sidecar file ".NAME.journal" beside the session (next
// to ".NAME.lock"), written only by the holder of the session's write lock.
// It is a sequence of records, each
//
//   u32 body length | u32 CRC-32 of the body | body
//   body = i64 sequence | u32 n | session id (n bytes) | u32 n | kind | payload
//
// (integers little-endian), then zeros: the file grows by zero-filled,
// synced blocks, and a record overwrites zeros with one write made durable
// by fdatasync. A kill -9 or power loss during the write leaves a torn last
// record, which fails its length or checksum and is ignored with everything
// after it: an edit counts as saved once Append returned.
//
// Sequence numbers grow by one per record over the session's life; the
// session records the last one folded in (root attribute `journal_sequence`),
// so folding the same record twice is impossible and a journal left by a
// killed writer is replayed exactly once.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "datasets/h5.h"

namespace brushlab {

// Root attribute of a session: the sequence number of the last journal
// record folded into it (absent: none yet).
inline constexpr char kJournalSequenceAttribute[] = "journal_sequence";

struct JournalRecord {
  std::int64_t sequence = 0;
  // The session_id of the session the record belongs to.
  std::string session_id;
  // Which registered applier folds it in (e.g. "corrections").
  std::string kind;
  std::string payload;
};

// The journal beside the session at `session_path`: ".NAME.journal".
std::string JournalPath(const std::string& session_path);

// The complete records of a journal, in file order; stops at the first torn
// or corrupt record. A missing file has none. Throws brushlab::Error only if
// the file exists and cannot be read.
std::vector<JournalRecord> ReadJournal(const std::string& journal_path);

// An open journal, appended to. Move-only; closed on destruction.
class JournalFile {
 public:
  // Opens `journal_path` for appending after its complete records (over a
  // torn one), creating it (and syncing the folder) if missing. Throws
  // brushlab::Error naming the file.
  static JournalFile Open(const std::string& journal_path);

  JournalFile() = default;
  ~JournalFile();
  JournalFile(JournalFile&& other) noexcept;
  JournalFile& operator=(JournalFile&& other) noexcept;
  JournalFile(const JournalFile&) = delete;
  JournalFile& operator=(const JournalFile&) = delete;

  // Appends one record; durable on return (fdatasync). On failure throws
  // brushlab::Error and the record does not count (a partial write is cut
  // off again where possible, and is a torn tail otherwise).
  void Append(const JournalRecord& record);
  bool is_open() const { return fd_ >= 0; }

 private:
  // Appends `at_least` zero bytes (or more) and syncs the file.
  void Grow(std::size_t at_least);

  std::string path_;
  int fd_ = -1;
  // Where the next record goes, and the file's size (zeros after end_).
  std::size_t end_ = 0;
  std::size_t capacity_ = 0;
};

// Removes the journal (if any) and syncs the folder.
void RemoveJournal(const std::string& journal_path);

// How records of one kind are folded into a session: `apply` edits the file
// being committed. Registered once per process by the module that makes the
// records (calibration registers "corrections").
using JournalApplier = std::function<void(h5::File& file, const std::string& payload)>;
void RegisterJournalApplier(const std::string& kind, JournalApplier apply);

// Folds many records of one kind in one go (one read and one write of what
// they change, however many there are); preferred over the applier of one
// record when both are registered.
using JournalBatchApplier = std::function<void(h5::File& file, const std::vector<std::string>& payloads)>;
void RegisterJournalBatchApplier(const std::string& kind, JournalBatchApplier apply);

// Folds records into `file`, in order: each run of records of one kind by
// its batch applier, else one by one. Throws brushlab::Error naming the
// record if no applier of its kind is registered in this program or one
// fails.
void ApplyJournalRecords(h5::File& file, const std::vector<JournalRecord>& records);
void ApplyJournalRecord(h5::File& file, const JournalRecord& record);

// The records of the journal beside `session_path` that `session` (that
// file, open) does not hold yet: what a reader of the file alone misses.
std::vector<JournalRecord> UnfoldedJournalRecords(const std::string& session_path, const h5::File& session);

// What a reader says of `count` such records: where they are, that the
// file lacks them, and what folds them in.
std::string UnfoldedJournalMessage(const std::string& session_path, std::size_t count);

// The record's bytes as stored (for tests that tear a record).
std::string EncodeJournalRecord(const JournalRecord& record);

}  // namespace brushlab
