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

// Gives the new version the mode and group of the one it replaces (a copy
// is made with the writer's umask and primary group). A group the writer is
// not in cannot be given: the file then keeps the writer's.
void KeepModeAndGroup(const struct stat& original, const std::string& path) {
  if (::chown(path.c_str(), static_cast<uid_t>(-1), original.st_gid) != 0 && errno != EPERM) {
    throw Error(path + ": cannot keep the file's group: " + std::strerror(errno));
  }
  if (::chmod(path.c_str(), original.st_mode & 07777) != 0) {
    throw Error(path + ": cannot keep the file's mode: " + std::strerror(errno));
  }
}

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

// Asks the kernel to start writing `path`'s dirty pages to disk, without
// waiting (advisory: a failure only leaves the work to the fsync).
void StartWriteback(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return;
  ::sync_file_range(fd, 0, 0, SYNC_FILE_RANGE_WRITE);
  ::close(fd);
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

std::string ResolveWritePath(const std::string& path) {
  std::error_code error;
  if (!fs::is_symlink(path, error)) return path;
  const fs::path target = fs::canonical(path, error);
  if (error) throw Error(path + ": a symbolic link to a file that does not exist (" + error.message() + ")");
  return target.string();
}

WriteLock WriteLock::Acquire(const std::string& given_path) {
  // Beside the file itself, so that a link and its target share one lock.
  const std::string path = ResolveWritePath(given_path);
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
    // The holder writes its line just after taking the lock: a refusal in
    // between waits a moment for it rather than naming nobody.
    std::string who;
    for (int attempt = 0; attempt < 50; ++attempt) {
      char holder[256] = {0};
      const ssize_t n = ::pread(lock.fd_, holder, sizeof(holder) - 1, 0);
      who = n > 0 ? std::string(holder, static_cast<std::size_t>(n)) : "";
      if (who.find('\n') != std::string::npos) break;
      ::usleep(2000);
    }
    while (!who.empty() && (who.back() == '\n' || who.back() == ' ')) who.pop_back();
    throw Error(given_path + ": is being written by another brushlab process (" +
                (who.empty() ? std::string("its process id is not recorded") : who) +
                "); wait for it to finish or stop it");
  }
  // The new line over the old one, then the rest cut: the file never reads
  // empty, and a complete line ends with its newline.
  const std::string holder =
      "pid " + std::to_string(::getpid()) + " since " + UtcNowIso8601() + "\n";
  if (::pwrite(lock.fd_, holder.data(), holder.size(), 0) == static_cast<ssize_t>(holder.size())) {
    [[maybe_unused]] const int cut = ::ftruncate(lock.fd_, static_cast<off_t>(holder.size()));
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

void RemoveStaleTemporaries(const std::string& given_path, const WriteLock& lock) {
  const std::string path = ResolveWritePath(given_path);
  THROW_CHECK_MSG(lock.held() && lock.path() == Sidecar(path, ".lock"), "lock not held on " + path);
  const std::string prefix = fs::path(TemporaryPrefix(path)).filename().string();
  std::error_code error;
  for (const auto& entry : fs::directory_iterator(Folder(path), error)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) == 0) fs::remove(entry.path(), error);
  }
}

bool WriteTransaction(const std::string& given_path, const WriteLock& lock,
                      const std::function<void(h5::File&)>& edit,
                      const TransactionOptions& options) {
  // A symbolic link stays one: the new version replaces its target.
  const std::string path = options.create ? given_path : ResolveWritePath(given_path);
  THROW_CHECK_MSG(lock.held() && lock.path() == Sidecar(path, ".lock"), "lock not held on " + path);
  if (options.create && fs::exists(path)) {
    throw Error(given_path + ": exists already; brushlab does not overwrite it");
  }
  struct stat original {};
  if (!options.create) {
    if (::stat(path.c_str(), &original) != 0) throw Error(given_path + ": no such file");
    if (!S_ISREG(original.st_mode)) throw Error(given_path + ": not a regular file");
  }
  const std::string temporary =
      TemporaryPrefix(path) + std::to_string(::getpid()) + "-" + RandomSuffix();
  try {
    if (!options.create) CopyFile(path, temporary);
    h5::File file = options.create ? h5::File::Create(temporary)
                                   : h5::File::Open(temporary, h5::File::Access::kReadWrite);
    edit(file);
    // The disk starts on what the edit wrote (the photo, the top view's
    // chunks) while the finalize reads it back for the content hash: the
    // fsync that ends the transaction then waits for less.
    StartWriteback(temporary);
    const bool changed = options.finalize ? options.finalize(file) : true;
    file.Close();
    if (!changed) {
      std::error_code ignored;
      fs::remove(temporary, ignored);
      return false;
    }
    if (!options.create) KeepModeAndGroup(original, temporary);
    FsyncPath(temporary, false);
    if (options.create) {
      RenameNoReplace(temporary, path);
    } else if (::rename(temporary.c_str(), path.c_str()) != 0) {
      throw Error(given_path + ": cannot replace: " + std::strerror(errno));
    }
    FsyncPath(Folder(path), true);
  } catch (const Error& e) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    // Name the user's file, not the hidden temporary one.
    std::string message = e.what();
    for (std::size_t at; (at = message.find(temporary)) != std::string::npos;) {
      message.replace(at, temporary.size(), given_path);
    }
    throw Error(message);
  } catch (...) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    throw;
  }
  return true;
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
