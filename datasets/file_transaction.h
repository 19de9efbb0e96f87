#pragma once

// Crash-safe writes of HDF5 files, and the lock that keeps a second process
// from writing the same file.
//
// A write never modifies the file in place: the new version is made in a
// temporary file beside it (a copy of the current version, edited), flushed
// and fsync'ed, then renamed over the old one, and the folder is fsync'ed. A
// kill -9 at any instant leaves either the previous version or the new one.
// Readers need no lock: they always see a complete file. A symbolic link is
// written through: its target gets the new version (and the lock is taken
// beside the target), and the new version keeps the old one's mode and
// group.

#include <functional>
#include <string>

#include "datasets/h5.h"

namespace brushlab {

// An exclusive advisory lock (flock) on the sidecar file ".NAME.lock" next to
// `path`. The kernel releases it when the holder dies, so a crash never leaves
// a stale lock. Move-only; released on destruction.
class WriteLock {
 public:
  // Throws brushlab::Error if another process holds the lock (naming its pid
  // and since when) or the folder is not writable.
  static WriteLock Acquire(const std::string& path);

  WriteLock() = default;
  ~WriteLock();
  WriteLock(WriteLock&& other) noexcept;
  WriteLock& operator=(WriteLock&& other) noexcept;
  WriteLock(const WriteLock&) = delete;
  WriteLock& operator=(const WriteLock&) = delete;

  const std::string& path() const { return path_; }
  bool held() const { return fd_ >= 0; }

 private:
  std::string path_;
  int fd_ = -1;
};

struct TransactionOptions {
  // Create a new file: fails if `path` exists (never overwrites).
  bool create = false;
  // Called on the edited file after the edit, before it is closed (the
  // session layer stamps its content hash here). Returns false when the new
  // version holds nothing the old one did not: then it is discarded and the
  // file is left as it was (not even rewritten).
  std::function<bool(h5::File&)> finalize;
};

// Writes a new version of `path`: `edit` gets a writable file holding the
// current version (or an empty file with `create`). The new version replaces
// `path` only if `edit` and every write succeeded; otherwise the temporary
// file is removed, `path` is untouched and the error is rethrown. `lock` must
// be held on `path`. Returns whether `path` was replaced (see finalize).
bool WriteTransaction(const std::string& path, const WriteLock& lock,
                      const std::function<void(h5::File&)>& edit,
                      const TransactionOptions& options = {});

// The file a write of `path` changes: a symbolic link's final target, else
// `path` itself. Throws brushlab::Error for a link to nothing.
std::string ResolveWritePath(const std::string& path);

// Removes temporary files that a killed writer left beside `path`. Needs the
// lock, so that no live writer's file is removed.
void RemoveStaleTemporaries(const std::string& path, const WriteLock& lock);

// Writes `text` to `path` (a report page, a program, a CSV) through a
// temporary beside it and a rename: a reader sees the old file or the whole
// new one, never half. Throws brushlab::Error naming `path`.
void WriteTextFileAtomically(const std::string& path, const std::string& text);

}  // namespace brushlab
