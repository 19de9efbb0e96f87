#include "datasets/session_journal.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <mutex>

#include "datasets/error.h"
#include "datasets/file_transaction.h"

namespace brushlab {
namespace {

namespace fs = std::filesystem;

// Bodies larger than this are taken for a corrupt length.
constexpr std::uint32_t kMaxBodyBytes = 16u << 20;

std::uint32_t Crc32(const char* data, std::size_t size) {
  static const std::array<std::uint32_t, 256> table = [] {
    std::array<std::uint32_t, 256> t{};
    for (std::uint32_t i = 0; i < 256; ++i) {
      std::uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  std::uint32_t crc = 0xFFFFFFFFu;
  for (std::size_t i = 0; i < size; ++i) {
    crc = table[(crc ^ static_cast<unsigned char>(data[i])) & 0xFFu] ^ (crc >> 8);
  }
  return crc ^ 0xFFFFFFFFu;
}

void PutU32(std::string& out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFFu));
}
void PutU64(std::string& out, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFFu));
}
void PutBytes(std::string& out, const std::string& bytes) {
  PutU32(out, static_cast<std::uint32_t>(bytes.size()));
  out += bytes;
}

// Reads little-endian fields from a byte range; false once it runs out.
struct Reader {
  const char* p;
  std::size_t left;
  bool U32(std::uint32_t* v) {
    if (left < 4) return false;
    *v = 0;
    for (int i = 0; i < 4; ++i) *v |= static_cast<std::uint32_t>(static_cast<unsigned char>(p[i])) << (8 * i);
    p += 4, left -= 4;
    return true;
  }
  bool U64(std::uint64_t* v) {
    if (left < 8) return false;
    *v = 0;
    for (int i = 0; i < 8; ++i) *v |= static_cast<std::uint64_t>(static_cast<unsigned char>(p[i])) << (8 * i);
    p += 8, left -= 8;
    return true;
  }
  bool Bytes(std::string* out) {
    std::uint32_t n = 0;
    if (!U32(&n) || n > left) return false;
    out->assign(p, n);
    p += n, left -= n;
    return true;
  }
};

std::string Folder(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? "." : parent.string();
}

void SyncFolder(const std::string& path) {
  const std::string folder = Folder(path);
  const int fd = ::open(folder.c_str(), O_DIRECTORY | O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw Error(folder + ": cannot open to sync: " + std::strerror(errno));
  const int status = ::fsync(fd);
  const int saved = errno;
  ::close(fd);
  if (status != 0) throw Error(folder + ": cannot sync to disk: " + std::strerror(saved));
}

std::mutex& AppliersMutex() {
  static std::mutex mutex;
  return mutex;
}
std::map<std::string, JournalApplier>& Appliers() {
  static std::map<std::string, JournalApplier> appliers;
  return appliers;
}

std::map<std::string, JournalBatchApplier>& BatchAppliers() {
  static std::map<std::string, JournalBatchApplier> appliers;
  return appliers;
}

}  // namespace

std::string JournalPath(const std::string& given_path) {
  // Beside the file itself, as its lock (a link and its target share both).
  const std::string session_path = ResolveWritePath(given_path);
  const fs::path p(session_path);
  return (fs::path(Folder(session_path)) / ("." + p.filename().string() + ".journal")).string();
}

std::string EncodeJournalRecord(const JournalRecord& record) {
  std::string body;
  PutU64(body, static_cast<std::uint64_t>(record.sequence));
  PutBytes(body, record.session_id);
  PutBytes(body, record.kind);
  body += record.payload;
  std::string out;
  PutU32(out, static_cast<std::uint32_t>(body.size()));
  PutU32(out, Crc32(body.data(), body.size()));
  return out + body;
}

namespace {
// The complete records of `bytes`, and where the first torn or missing one
// starts.
std::vector<JournalRecord> ParseJournal(const std::string& bytes, std::size_t* end) {
  std::vector<JournalRecord> records;
  Reader file{bytes.data(), bytes.size()};
  *end = 0;
  for (;;) {
    std::uint32_t length = 0, crc = 0;
    if (!file.U32(&length) || !file.U32(&crc)) break;
    if (length > kMaxBodyBytes || length > file.left) break;
    if (Crc32(file.p, length) != crc) break;
    Reader body{file.p, length};
    file.p += length, file.left -= length;
    JournalRecord r;
    std::uint64_t sequence = 0;
    if (!body.U64(&sequence) || !body.Bytes(&r.session_id) || !body.Bytes(&r.kind)) break;
    r.sequence = static_cast<std::int64_t>(sequence);
    r.payload.assign(body.p, body.left);
    records.push_back(std::move(r));
    *end = bytes.size() - file.left;
  }
  return records;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot read: " + std::strerror(errno));
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error(path + ": cannot read: " + std::strerror(errno));
  return bytes;
}

// The journal grows by zero-filled blocks of this size, synced once, so that
// an append overwrites allocated zeros and its fdatasync has no metadata to
// commit (it does not wait behind a large file being written elsewhere on
// the same file system, such as a session commit).
constexpr std::size_t kGrowBytes = 1 << 20;
}  // namespace

std::vector<JournalRecord> ReadJournal(const std::string& journal_path) {
  std::error_code error;
  if (!fs::exists(journal_path, error)) return {};
  std::size_t end = 0;
  return ParseJournal(ReadAll(journal_path), &end);
}

JournalFile JournalFile::Open(const std::string& journal_path) {
  std::error_code error;
  const bool existed = fs::exists(journal_path, error);
  JournalFile journal;
  journal.path_ = journal_path;
  if (existed) {
    std::size_t end = 0;
    const std::string bytes = ReadAll(journal_path);
    ParseJournal(bytes, &end);
    journal.end_ = end;
    journal.capacity_ = bytes.size();
  }
  journal.fd_ = ::open(journal_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (journal.fd_ < 0) {
    throw Error(journal_path + ": cannot open the session's journal: " + std::strerror(errno));
  }
  if (!existed) {
    journal.Grow(kGrowBytes);
    SyncFolder(journal_path);
  }
  return journal;
}

void JournalFile::Grow(std::size_t at_least) {
  const std::size_t grow = std::max(kGrowBytes, at_least);
  const std::string zeros(grow, '\0');
  std::size_t done = 0;
  while (done < grow) {
    const ssize_t n = ::pwrite(fd_, zeros.data() + done, grow - done, static_cast<off_t>(capacity_ + done));
    if (n < 0) {
      if (errno == EINTR) continue;
      throw Error(path_ + ": cannot grow the session's journal: " + std::strerror(errno));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd_) != 0) throw Error(path_ + ": cannot sync to disk: " + std::strerror(errno));
  capacity_ += grow;
}

JournalFile::~JournalFile() {
  if (fd_ >= 0) ::close(fd_);
}

JournalFile::JournalFile(JournalFile&& other) noexcept
    : path_(std::move(other.path_)), fd_(other.fd_), end_(other.end_), capacity_(other.capacity_) {
  other.fd_ = -1;
}

JournalFile& JournalFile::operator=(JournalFile&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(other.path_);
    fd_ = other.fd_;
    end_ = other.end_;
    capacity_ = other.capacity_;
    other.fd_ = -1;
  }
  return *this;
}

void JournalFile::Append(const JournalRecord& record) {
  if (fd_ < 0) throw Error(path_ + ": the session's journal is not open");
  const std::string bytes = EncodeJournalRecord(record);
  // Zeros after the record (as the reader's end mark) are always allocated.
  if (end_ + bytes.size() + 8 > capacity_) Grow(bytes.size() + 8);
  std::size_t done = 0;
  int failure = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::pwrite(fd_, bytes.data() + done, bytes.size() - done, static_cast<off_t>(end_ + done));
    if (n < 0) {
      if (errno == EINTR) continue;
      failure = errno;
      break;
    }
    done += static_cast<std::size_t>(n);
  }
  if (failure == 0 && ::fdatasync(fd_) != 0) failure = errno;
  if (failure != 0) {
    // Zero the partial record again, so that it cannot be taken for one.
    const std::string zeros(bytes.size(), '\0');
    if (::pwrite(fd_, zeros.data(), zeros.size(), static_cast<off_t>(end_)) >= 0) ::fdatasync(fd_);
    throw Error(path_ + ": cannot save the edit in the session's journal: " + std::strerror(failure));
  }
  end_ += bytes.size();
}

void RemoveJournal(const std::string& journal_path) {
  if (::unlink(journal_path.c_str()) != 0) {
    if (errno == ENOENT) return;
    throw Error(journal_path + ": cannot remove the session's journal: " + std::strerror(errno));
  }
  SyncFolder(journal_path);
}

void RegisterJournalApplier(const std::string& kind, JournalApplier apply) {
  const std::lock_guard<std::mutex> hold(AppliersMutex());
  Appliers()[kind] = std::move(apply);
}

void RegisterJournalBatchApplier(const std::string& kind, JournalBatchApplier apply) {
  const std::lock_guard<std::mutex> hold(AppliersMutex());
  BatchAppliers()[kind] = std::move(apply);
}

void ApplyJournalRecords(h5::File& file, const std::vector<JournalRecord>& records) {
  for (std::size_t first = 0; first < records.size();) {
    const std::string& kind = records[first].kind;
    std::size_t end = first;
    while (end < records.size() && records[end].kind == kind) ++end;
    JournalApplier apply;
    JournalBatchApplier apply_batch;
    {
      const std::lock_guard<std::mutex> hold(AppliersMutex());
      if (const auto it = BatchAppliers().find(kind); it != BatchAppliers().end()) apply_batch = it->second;
      if (const auto it = Appliers().find(kind); it != Appliers().end()) apply = it->second;
    }
    if (!apply && !apply_batch) {
      throw Error("its journal holds edits of kind '" + kind +
                  "' that this program cannot fold in; open the session with brushlab first");
    }
    const auto where = [&](std::size_t i) {
      return "journal record " + std::to_string(records[i].sequence) + ": ";
    };
    if (apply_batch) {
      std::vector<std::string> payloads;
      for (std::size_t i = first; i < end; ++i) payloads.push_back(records[i].payload);
      try {
        apply_batch(file, payloads);
      } catch (const Error& e) {
        throw Error(where(first) + "(to " + std::to_string(records[end - 1].sequence) + "): " + e.what());
      }
    } else {
      for (std::size_t i = first; i < end; ++i) {
        try {
          apply(file, records[i].payload);
        } catch (const Error& e) {
          throw Error(where(i) + e.what());
        }
      }
    }
    first = end;
  }
}

void ApplyJournalRecord(h5::File& file, const JournalRecord& record) { ApplyJournalRecords(file, {record}); }

std::string UnfoldedJournalMessage(const std::string& session_path, std::size_t count) {
  return std::to_string(count) + " saved review edit" + (count == 1 ? "" : "s") + " in " +
         JournalPath(session_path) + (count == 1 ? " is" : " are") +
         " not folded into the file yet (a review server was stopped before it folded them in, "
         "or is running); readers of the file alone miss them: the next brushlab command that "
         "writes the session (brushlab review, or `brushlab fit`, which folds them first) folds them in";
}

std::vector<JournalRecord> UnfoldedJournalRecords(const std::string& session_path, const h5::File& session) {
  const std::string journal = JournalPath(session_path);
  std::error_code error;
  if (!fs::exists(journal, error)) return {};
  const std::int64_t folded =
      session.HasAttribute(kJournalSequenceAttribute) ? session.GetIntAttribute(kJournalSequenceAttribute) : 0;
  const std::string id = session.HasAttribute("session_id") ? session.GetStringAttribute("session_id") : "";
  std::vector<JournalRecord> out;
  for (JournalRecord& r : ReadJournal(journal)) {
    if (r.sequence > folded && r.session_id == id) out.push_back(std::move(r));
  }
  return out;
}

}  // namespace brushlab
