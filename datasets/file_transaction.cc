#include "datasets/file_transaction.h"

#include <fcntl.h>
#include <stdio.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string_view>
#include <vector>

#include "datasets/error.h"
#include "datasets/provenance.h"

namespace brushlab {
namespace {

namespace fs = std::filesystem;

std::string Folder(const std::string& path) {
  const fs::path parent = fs::path(path).parent_path();
  return parent.empty() ? "." : parent.string();
}

std::string Sidecar(const std::string& path, const std::string& suffix) {
  const fs::path p(path);
  return (fs::path(Folder(path)) / ("." + p.filename().string() + suffix)).string();
}

std::string TemporaryPrefix(const std::string& path) { return Sidecar(path, ".tmp-"); }

void FsyncPath(const std::string& path, bool directory) {
  const int fd = ::open(path.c_str(), (directory ? O_DIRECTORY : 0) | O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw Error(path + ": cannot open to sync: " + std::strerror(errno));
  const int status = ::fsync(fd);
  const int saved = errno;
  ::close(fd);
  if (status != 0) throw Error(path + ": cannot sync to disk: " + std::strerror(saved));
}

// Copies what is left of `in` to `out` in the kernel, without bringing the
// bytes through this process (or sharing the blocks, where the file system
// can). Returns 0 when done, the errno of a failure, or -1 when the kernel
// refuses such a copy here (another file system, an old kernel): then the
// offsets tell how far it went.
int KernelCopy(int in, int out) {
  for (;;) {
    const ssize_t n = ::copy_file_range(in, nullptr, out, nullptr, std::size_t{1} << 30, 0);
    if (n > 0) continue;
    if (n == 0) return 0;
    if (errno == EXDEV || errno == ENOSYS || errno == EOPNOTSUPP || errno == EINVAL) return -1;
    return errno;
  }
}

// Copies what is left of `in` to `out` through a buffer; 0 or an errno.
int BufferedCopy(int in, int out) {
  std::vector<char> buffer(1 << 20);
  for (;;) {
    const ssize_t n = ::read(in, buffer.data(), buffer.size());
    if (n < 0) return errno;
    if (n == 0) return 0;
    for (ssize_t done = 0; done < n;) {
      const ssize_t w = ::write(out, buffer.data() + done, static_cast<std::size_t>(n - done));
      if (w < 0) return errno;
      done += w;
    }
  }
}

// Copies `from` to the new file `to` (O_EXCL), reporting a full disk as such.
void CopyFile(const std::string& from, const std::string& to) {
  const int in = ::open(from.c_str(), O_RDONLY | O_CLOEXEC);
  if (in < 0) throw Error(from + ": cannot read: " + std::strerror(errno));
  const int out = ::open(to.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (out < 0) {
    const int saved = errno;
    ::close(in);
    throw Error(Folder(to) + ": cannot write a new file here: " + std::strerror(saved));
  }
  int failure = KernelCopy(in, out);
  if (failure < 0) failure = BufferedCopy(in, out);
  // The disk starts on the copy now, while the edit runs: the fsync that
  // ends the transaction then waits for little more than the edit's pages.
  if (failure == 0) ::sync_file_range(out, 0, 0, SYNC_FILE_RANGE_WRITE);
  ::close(in);
  if (::close(out) != 0 && failure == 0) failure = errno;
  if (failure != 0) {
    ::unlink(to.c_str());
    throw Error(Folder(to) + ": cannot write a copy of " + from + ": " + std::strerror(failure));
  }
}

// rename(2) that refuses to replace an existing file (for creation).
void RenameNoReplace(const std::string& from, const std::string& to) {
  if (::renameat2(AT_FDCWD, from.c_str(), AT_FDCWD, to.c_str(), RENAME_NOREPLACE) == 0) return;
  if (errno == EEXIST) throw Error(to + ": exists already; brushlab does not overwrite it");
  if (errno != EINVAL && errno != ENOSYS) {
    throw Error(to + ": cannot create: " + std::strerror(errno));
  }
  // Filesystems without RENAME_NOREPLACE: link(2) also refuses to replace.
  if (::link(from.c_str(), to.c_str()) != 0) {
    if (errno == EEXIST) throw Error(to + ": exists already; brushlab does not overwrite it");
    throw Error(to + ": cannot create: " + std::strerror(errno));
  }
  ::unlink(from.c_str());
}

std::string RandomSuffix() {
  std::random_device device;
  std::uniform_int_distribution<unsigned> digit(0, 35);
  std::string s;
  for (int i = 0; i < 8; ++i) s += "0123456789abcdefghijklmnopqrstuvwxyz"[digit(device)];
  return s;
}

}  // namespace

WriteLock WriteLock::Acquire(const std::string& path) {
  WriteLock lock;
  lock.path_ = Sidecar(path, ".lock");
  // The lock file usually exists already (every write leaves it), and then
  // opening it succeeds in a folder that is not writable: check the folder
  // itself, so that a writer is refused before any work, not at its first
  // commit.
  if (::faccessat(AT_FDCWD, Folder(path).c_str(), W_OK, AT_EACCESS) != 0) {
    throw Error(path + ": cannot write in folder " + Folder(path) + ": " + std::strerror(errno));
  }
  lock.fd_ = ::open(lock.path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock.fd_ < 0) {
    throw Error(path + ": cannot write in folder " + Folder(path) + ": " + std::strerror(errno));
  }
  if (::flock(lock.fd_, LOCK_EX | LOCK_NB) != 0) {
    char holder[256] = {0};
    const ssize_t n = ::pread(lock.fd_, holder, sizeof(holder) - 1, 0);
    std::string who = n > 0 ? std::string(holder, static_cast<std::size_t>(n)) : "unknown";
    while (!who.empty() && (who.back() == '\n' || who.back() == ' ')) who.pop_back();
    throw Error(path + ": is being written by another brushlab process (" + who +
                "); wait for it to finish or stop it");
  }
  const std::string holder =
      "pid " + std::to_string(::getpid()) + " since " + UtcNowIso8601() + "\n";
  if (::ftruncate(lock.fd_, 0) == 0) {
    [[maybe_unused]] const ssize_t written = ::pwrite(lock.fd_, holder.data(), holder.size(), 0);
  }
  return lock;
}

WriteLock::~WriteLock() {
  if (fd_ >= 0) ::close(fd_);  // closing releases the flock
}

WriteLock::WriteLock(WriteLock&& other) noexcept : path_(std::move(other.path_)), fd_(other.fd_) {
  other.fd_ = -1;
}

WriteLock& WriteLock::operator=(WriteLock&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    path_ = std::move(other.path_);
    fd_ = other.fd_;
    other.fd_ = -1;
  }
  return *this;
}

void RemoveStaleTemporaries(const std::string& path, const WriteLock& lock) {
  THROW_CHECK_MSG(lock.held() && lock.path() == Sidecar(path, ".lock"), "lock not held on " + path);
  const std::string prefix = fs::path(TemporaryPrefix(path)).filename().string();
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(Folder(path), error)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) == 0) fs::remove(entry.path(), error);
  }
}

void WriteTransaction(const std::string& path, const WriteLock& lock,
                      const std::function<void(h5::File&)>& edit,
                      const TransactionOptions& options) {
  THROW_CHECK_MSG(lock.held() && lock.path() == Sidecar(path, ".lock"), "lock not held on " + path);
  if (options.create && fs::exists(path)) {
    throw Error(path + ": exists already; brushlab does not overwrite it");
  }
  if (!options.create && !fs::exists(path)) throw Error(path + ": no such file");
  const std::string temporary =
      TemporaryPrefix(path) + std::to_string(::getpid()) + "-" + RandomSuffix();
  try {
    if (!options.create) CopyFile(path, temporary);
    h5::File file = options.create ? h5::File::Create(temporary)
                                   : h5::File::Open(temporary, h5::File::Access::kReadWrite);
    edit(file);
    if (options.finalize) options.finalize(file);
    file.Close();
    FsyncPath(temporary, false);
    if (options.create) {
      RenameNoReplace(temporary, path);
    } else if (::rename(temporary.c_str(), path.c_str()) != 0) {
      throw Error(path + ": cannot replace: " + std::strerror(errno));
    }
    FsyncPath(Folder(path), true);
  } catch (const Error& e) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    // Name the user's file, not the hidden temporary one.
    std::string message = e.what();
    for (std::size_t at; (at = message.find(temporary)) != std::string::npos;) {
      message.replace(at, temporary.size(), path);
    }
    throw Error(message);
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
}

void WriteTextFileAtomically(const std::string& path, const std::string& text) {
  const std::string temporary = path + ".partial";
  {
    std::ofstream out(temporary, std::ios::binary);
    if (!out) throw Error(path + ": cannot write");
    out << text;
    out.flush();
    if (!out) {
      out.close();
      std::filesystem::remove(temporary);
      throw Error(path + ": write failed (disk full?)");
    }
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) {
    std::filesystem::remove(temporary);
    throw Error(path + ": cannot replace: " + error.message());
  }
}

}  // namespace brushlab
