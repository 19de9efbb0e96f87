// Crash safety and locking of session writes (datasets/file_transaction.h):
// a writer killed with SIGKILL at random instants, a second writer, a full
// disk and a read-only folder must never cost the file its last good
// version nor leave anything behind that blocks the next writer.
//
// Most checks run across processes, because what they test is per process:
// flock locks belong to an open file description (a second open in the same
// process would test nothing about another process), and resource limits and
// user ids must not leak into the test process.

#include <fcntl.h>
#include <grp.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "acquisition/grid_plan.h"
#include "datasets/error.h"
#include "datasets/schema.h"
#include "datasets/session.h"
#include "tests/crash_versions.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::IsEmpty;
using Clock = std::chrono::steady_clock;

// The user id and group id of `nobody`, which the read-only folder test
// runs as when the tests run as root (root ignores folder permissions).
constexpr uid_t kNobody = 65534;
// Exit code by which a child says the check cannot be made here.
constexpr int kCannotTestHere = 77;

std::string MakeSession(const std::string& path) {
  SessionMetadata metadata;
  metadata.operator_name = "crash_test";
  CreateSessionFile(path, metadata, MakeGridPlan(GridOptions(), LayoutOptions()));
  return path;
}

std::string ReadBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

// The temporaries that writes of `path` make beside it (".NAME.tmp-*").
std::vector<std::string> Temporaries(const std::string& path) {
  const std::string prefix = "." + fs::path(path).filename().string() + ".tmp-";
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(fs::path(path).parent_path())) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) == 0) names.push_back(name);
  }
  return names;
}

std::string Issues(const ValidationReport& report) {
  std::string text = report.BriefReport();
  for (const ValidationIssue& issue : report.issues) text += "\n  " + issue.ToString();
  return text;
}

std::int64_t VersionOf(const std::string& path) {
  return test::ReadCrashVersion(OpenSessionFile(path));
}

std::size_t NumPlannedStrokes(const std::string& path) {
  return ReadPlan(OpenSessionFile(path)).strokes.size();
}

std::string DescribeStatus(int status) {
  if (WIFEXITED(status)) return "exited with code " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return "killed by signal " + std::to_string(WTERMSIG(status));
  return "status " + std::to_string(status);
}

void WriteAll(int fd, const std::string& text) {
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    done += static_cast<std::size_t>(n);
  }
}

std::string ReadToEnd(int fd) {
  std::string text;
  char buffer[4096];
  for (;;) {
    const ssize_t n = ::read(fd, buffer, sizeof(buffer));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return text;
    text.append(buffer, static_cast<std::size_t>(n));
  }
}

struct ChildResult {
  // The child's exit code; -1 if it did not exit normally.
  int exit_code = -1;
  std::string status;
  // What the child reported.
  std::string message;
};

// Runs `body` in a forked child; its return value becomes the exit code and
// what it puts in `message` comes back through a pipe. An exception that
// escapes `body` is reported with exit code 101.
ChildResult RunInChild(const std::function<int(std::string* message)>& body) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) return {-1, "pipe failed", std::strerror(errno)};
  std::fflush(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) return {-1, "fork failed", std::strerror(errno)};
  if (pid == 0) {
    ::close(fds[0]);
    std::string message;
    int code = 101;
    try {
      code = body(&message);
    } catch (const std::exception& e) {
      message = std::string("unexpected exception: ") + e.what();
    }
    WriteAll(fds[1], message);
    // No exit handlers, no flush of stdio buffers copied from the parent.
    ::_exit(code);
  }
  ::close(fds[1]);
  ChildResult result;
  result.message = ReadToEnd(fds[0]);
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  result.status = DescribeStatus(status);
  return result;
}

// The message of the brushlab::Error that `action` throws; a test failure
// if it throws nothing or something else.
std::string ErrorMessageOf(const std::function<void()>& action) {
  try {
    action();
  } catch (const Error& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected brushlab::Error, got: " << e.what();
    return "";
  }
  ADD_FAILURE() << "expected brushlab::Error, nothing was thrown";
  return "";
}

// crash_writer running on a session, its stdout on a pipe: each line
// "committed K" it printed is a version brushlab acknowledged.
class CrashWriterProcess {
 public:
  explicit CrashWriterProcess(const std::string& path) {
    // Everything the child needs is made before fork: between fork and exec
    // only async-signal-safe calls are allowed.
    const std::string exe = CRASH_WRITER_EXE;
    const std::string count = "1000000";
    char* const argv[] = {const_cast<char*>(exe.c_str()), const_cast<char*>(path.c_str()),
                          const_cast<char*>(count.c_str()), nullptr};
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe failed");
    std::fflush(nullptr);
    pid_ = ::fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      ::dup2(fds[1], STDOUT_FILENO);
      ::execv(exe.c_str(), argv);
      ::_exit(127);
    }
    ::close(fds[1]);
    out_ = fds[0];
  }

  ~CrashWriterProcess() {
    if (pid_ > 0) KillAndReap();
    if (out_ >= 0) ::close(out_);
  }

  CrashWriterProcess(const CrashWriterProcess&) = delete;
  CrashWriterProcess& operator=(const CrashWriterProcess&) = delete;

  // Reads acknowledgments until `deadline`, or until the first one if
  // `stop_at_first`, or until the writer closes its stdout.
  void ReadUntil(Clock::time_point deadline, bool stop_at_first) {
    while (!eof_ && !(stop_at_first && !acknowledged_.empty())) {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
      if (left <= 0) return;
      pollfd fd = {out_, POLLIN, 0};
      const int ready = ::poll(&fd, 1, static_cast<int>(left));
      if (ready < 0 && errno == EINTR) continue;
      if (ready <= 0) return;
      ReadOnce();
    }
  }

  // SIGKILL, reap, then take in what it printed before it died. Returns the
  // wait status.
  int KillAndReap() {
    ::kill(pid_, SIGKILL);
    int status = 0;
    while (::waitpid(pid_, &status, 0) < 0 && errno == EINTR) {
    }
    pid_ = -1;
    while (!eof_) ReadOnce();
    return status;
  }

  const std::vector<std::int64_t>& acknowledged() const { return acknowledged_; }
  // Lines that were not "committed K".
  const std::vector<std::string>& other_lines() const { return other_lines_; }

 private:
  void ReadOnce() {
    char buffer[4096];
    const ssize_t n = ::read(out_, buffer, sizeof(buffer));
    if (n < 0 && errno == EINTR) return;
    if (n <= 0) {
      eof_ = true;
      return;
    }
    pending_.append(buffer, static_cast<std::size_t>(n));
    for (std::size_t end; (end = pending_.find('\n')) != std::string::npos;) {
      const std::string line = pending_.substr(0, end);
      pending_.erase(0, end + 1);
      long long version = 0;
      char rest = 0;
      if (std::sscanf(line.c_str(), "committed %lld%c", &version, &rest) == 1) {
        acknowledged_.push_back(version);
      } else {
        other_lines_.push_back(line);
      }
    }
  }

  pid_t pid_ = -1;
  int out_ = -1;
  bool eof_ = false;
  std::string pending_;
  std::vector<std::int64_t> acknowledged_;
  std::vector<std::string> other_lines_;
};

TEST(CrashTest, KillNineNeverBreaksTheFile) {
  constexpr int kRuns = 50;
  test::TempDir dir;
  const std::string path = MakeSession(dir.File("session.h5"));
  std::int64_t version = 0;  // what the file holds between runs
  int kills_inside_a_write = 0;
  std::uniform_int_distribution<int> delay_ms(0, 300);
  for (int run = 0; run < kRuns; ++run) {
    // Half the runs are killed at a random instant after their first
    // commit (inside or between later commits), half at a random instant
    // from their start (also while opening the writer or making version 1).
    const bool after_first_commit = test::Rng()() % 2 == 0;
    const auto delay = std::chrono::milliseconds(delay_ms(test::Rng()));
    SCOPED_TRACE("run " + std::to_string(run) + ", killed " + std::to_string(delay.count()) +
                 " ms after " + (after_first_commit ? "its first commit" : "its start"));

    CrashWriterProcess writer(path);
    if (after_first_commit) {
      writer.ReadUntil(Clock::now() + std::chrono::seconds(30), /*stop_at_first=*/true);
      ASSERT_FALSE(writer.acknowledged().empty()) << "crash_writer committed nothing in 30 s";
    }
    writer.ReadUntil(Clock::now() + delay, /*stop_at_first=*/false);
    const int status = writer.KillAndReap();
    // Anything but our SIGKILL means the writer failed on its own (its
    // stderr says why).
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << DescribeStatus(status);
    ASSERT_THAT(writer.other_lines(), IsEmpty());

    // Every run continues from what the file holds, so its acknowledgments
    // are the versions after it, in order: the previous run's acknowledged
    // versions all survived its kill.
    const std::vector<std::int64_t>& acknowledged = writer.acknowledged();
    for (std::size_t i = 0; i < acknowledged.size(); ++i) {
      ASSERT_EQ(acknowledged[i], version + 1 + static_cast<std::int64_t>(i));
    }
    const std::int64_t last_acknowledged = acknowledged.empty() ? version : acknowledged.back();

    const ValidationReport report = ValidateFile(path);
    ASSERT_TRUE(report.IsValid()) << Issues(report);
    std::int64_t now = -1;
    ASSERT_NO_THROW(now = VersionOf(path));
    // The kill may land after a commit's rename and before its "committed"
    // line: one unacknowledged version more, never one less.
    ASSERT_TRUE(now == last_acknowledged || now == last_acknowledged + 1)
        << "file holds version " << now << ", last acknowledged " << last_acknowledged;
    if (now >= 1) {
      ASSERT_EQ(ReadRawPhoto(OpenSessionFile(path), 0).bytes.size(), test::kCrashPhotoBytes);
    }

    if (!Temporaries(path).empty()) ++kills_inside_a_write;
    {
      // The dead writer's lock went with it, and the next writer clears the
      // half-written temporary it left.
      std::optional<SessionWriter> next;
      ASSERT_NO_THROW(next.emplace(path));
      ASSERT_THAT(Temporaries(path), IsEmpty());
    }
    version = now;
  }
  // Without kills inside a copy or an edit this test would prove little.
  EXPECT_GT(kills_inside_a_write, 0) << "no kill landed inside a write in " << kRuns << " runs";
  std::cout << "[   INFO   ] " << kRuns << " kills, " << kills_inside_a_write
            << " inside a write; the file reached version " << version << "\n";
}

TEST(CrashTest, SecondWriterIsRefused) {
  test::TempDir dir;
  const std::string path = MakeSession(dir.File("session.h5"));
  const std::size_t n = NumPlannedStrokes(path);
  const auto commit_version = [&](SessionWriter& writer, std::int64_t version) {
    writer.Commit([&](h5::File& file) {
      WriteAutoFootprints(file, test::CrashVersionFootprints(version, n));
    });
  };

  {
    SessionWriter holder(path);
    const ChildResult second = RunInChild([&](std::string* message) {
      try {
        SessionWriter writer(path);
        *message = "a second SessionWriter opened while another process holds one";
        return 1;
      } catch (const Error& e) {
        *message = e.what();
        return 0;
      }
    });
    ASSERT_EQ(second.exit_code, 0) << second.status << ": " << second.message;
    EXPECT_THAT(second.message, HasSubstr("being written by another brushlab process"));
    EXPECT_THAT(second.message, HasSubstr("(pid " + std::to_string(::getpid()) + " since"));
    EXPECT_THAT(second.message, HasSubstr(path));
    // The refused writer took nothing from the holder.
    ASSERT_NO_THROW(commit_version(holder, 1));
  }

  // Released when the holder is destroyed: another process takes it.
  const ChildResult after = RunInChild([&](std::string* message) {
    SessionWriter writer(path);
    commit_version(writer, 2);
    *message = "committed";
    return 0;
  });
  ASSERT_EQ(after.exit_code, 0) << after.status << ": " << after.message;
  EXPECT_EQ(VersionOf(path), 2);

  // The other way round: a child holds the writer, this process is refused
  // and named the child's pid; when the child is killed without a chance to
  // clean up, the kernel releases the lock.
  int ready[2];
  int release[2];
  ASSERT_EQ(::pipe2(ready, O_CLOEXEC), 0);
  ASSERT_EQ(::pipe2(release, O_CLOEXEC), 0);
  std::fflush(nullptr);
  const pid_t holder = ::fork();
  ASSERT_GE(holder, 0);
  if (holder == 0) {
    ::close(ready[0]);
    ::close(release[1]);
    try {
      SessionWriter writer(path);
      WriteAll(ready[1], "ready");
      ::close(ready[1]);
      char byte;
      while (::read(release[0], &byte, 1) < 0 && errno == EINTR) {
      }
    } catch (const std::exception& e) {
      WriteAll(ready[1], std::string("error: ") + e.what());
    }
    ::_exit(0);
  }
  ::close(ready[1]);
  ::close(release[0]);
  const std::string said = ReadToEnd(ready[0]);
  ::close(ready[0]);
  if (said == "ready") {
    const std::string message = ErrorMessageOf([&] { SessionWriter writer(path); });
    EXPECT_THAT(message, HasSubstr("being written by another brushlab process"));
    EXPECT_THAT(message, HasSubstr("(pid " + std::to_string(holder) + " since"));
  } else {
    ADD_FAILURE() << "the holding child could not open the writer: " << said;
  }
  ::kill(holder, SIGKILL);
  int status = 0;
  while (::waitpid(holder, &status, 0) < 0 && errno == EINTR) {
  }
  ::close(release[1]);
  std::optional<SessionWriter> writer;
  ASSERT_NO_THROW(writer.emplace(path));
  ASSERT_NO_THROW(commit_version(*writer, 3));
  EXPECT_EQ(VersionOf(path), 3);
}

TEST(CrashTest, FullDiskLeavesTheOldFile) {
  test::TempDir dir;
  const std::string path = MakeSession(dir.File("session.h5"));
  const std::size_t n = NumPlannedStrokes(path);
  const RawPhoto photo = test::CrashPhoto();
  {
    // Some MB, so that a limit below the file's size stops the copy midway.
    SessionWriter writer(path);
    writer.Commit([&](h5::File& file) {
      AddRawPhoto(file, photo);
      WriteAutoFootprints(file, test::CrashVersionFootprints(1, n));
    });
  }
  const std::string before = ReadBytes(path);
  ASSERT_GT(before.size(), test::kCrashPhotoBytes);

  struct Case {
    std::string what;
    // RLIMIT_FSIZE of the writing child, bytes: writes beyond it fail with
    // EFBIG, as they would with ENOSPC on a full disk.
    std::size_t limit;
    // Whether the edit adds a second multi-MB photo.
    bool large_edit;
  };
  const std::vector<Case> cases = {
      {"the copy of the current version fails", before.size() / 2, false},
      {"a large edit of the copy fails", before.size() + (64 << 10), true},
      // The footprints are small enough to sit in HDF5's buffers until the
      // file is flushed: the failure shows up when the copy is closed.
      {"a small edit fails when the copy is flushed", before.size(), false},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.what);
    const ChildResult result = RunInChild([&](std::string* message) {
      ::signal(SIGXFSZ, SIG_IGN);
      const rlimit limit = {c.limit, c.limit};
      if (::setrlimit(RLIMIT_FSIZE, &limit) != 0) {
        *message = std::string("setrlimit: ") + std::strerror(errno);
        return 3;
      }
      try {
        SessionWriter writer(path);
        writer.Commit([&](h5::File& file) {
          if (c.large_edit) {
            // Another photo (the same one is stored once).
            RawPhoto other = photo;
            other.bytes.back() ^= 1;
            other.sha256.clear();
            AddRawPhoto(file, other);
          }
          const AutoFootprints footprints = test::CrashVersionFootprints(2, n);
          WriteAutoFootprints(file, footprints);
          // New data beside the replaced footprints, so that the copy must
          // grow even if HDF5 reuses the space the old ones leave.
          WriteFinalFootprints(file, {footprints.vertices_mm,
                                      std::vector<FootprintSource>(n, FootprintSource::kAuto)});
        });
        *message = "the commit succeeded beyond the file size limit";
        return 1;
      } catch (const Error& e) {
        *message = e.what();
        return 0;
      }
    });
    ASSERT_EQ(result.exit_code, 0) << result.status << ": " << result.message;
    // Says where and why, whichever step failed: the user must learn that
    // the disk is full.
    EXPECT_THAT(result.message, HasSubstr(dir.path().string()));
    EXPECT_THAT(result.message, HasSubstr(std::strerror(EFBIG)));

    // Compared as a whole, printed only as sizes: the file is MBs.
    const std::string after = ReadBytes(path);
    EXPECT_TRUE(after == before) << "the file changed: " << before.size() << " bytes before, "
                                 << after.size() << " after";
    const ValidationReport report = ValidateFile(path);
    EXPECT_TRUE(report.IsValid()) << Issues(report);
    EXPECT_EQ(VersionOf(path), 1);
    EXPECT_THAT(Temporaries(path), IsEmpty());
  }
}

TEST(CrashTest, ReadOnlyFolder) {
  test::TempDir dir;
  const std::string folder = dir.path().string();
  const std::string path = MakeSession(dir.File("existing.h5"));
  const std::string new_path = dir.File("new.h5");
  const Plan plan = MakeGridPlan(GridOptions(), LayoutOptions());
  const std::string before = ReadBytes(path);

  // Root writes in any folder whatever its mode, so as root the attempts run
  // as nobody, in a folder that nobody owns, holding files nobody owns (the
  // session and the lock file its creation left): a user who made their own
  // folder read-only.
  const bool as_root = ::geteuid() == 0;
  if (as_root) {
    for (const fs::path& p : {fs::path(folder), fs::path(path),
                              fs::path(folder) / ".existing.h5.lock"}) {
      ASSERT_EQ(::chown(p.c_str(), kNobody, kNobody), 0) << p << ": " << std::strerror(errno);
    }
  }
  ASSERT_EQ(::chmod(folder.c_str(), 0555), 0) << std::strerror(errno);

  // One line per attempt: name, then "ok", "error" (brushlab::Error) or
  // "other" (any other exception), then the message.
  const ChildResult result = RunInChild([&](std::string* message) {
    if (as_root && (::setgroups(0, nullptr) != 0 || ::setgid(kNobody) != 0 ||
                    ::setuid(kNobody) != 0)) {
      *message = std::string("cannot drop root privileges to uid 65534: ") + std::strerror(errno);
      return kCannotTestHere;
    }
    const std::string probe = folder + "/probe";
    const int fd = ::open(probe.c_str(), O_WRONLY | O_CREAT | O_EXCL, 0644);
    if (fd >= 0) {
      ::close(fd);
      ::unlink(probe.c_str());
      *message = "the folder stays writable after chmod 0555 (a capability, or a filesystem "
                 "that ignores modes)";
      return kCannotTestHere;
    }
    if (::access(path.c_str(), R_OK) != 0) {
      *message = path + ": not readable here: " + std::strerror(errno);
      return kCannotTestHere;
    }
    const auto attempt = [&](const std::string& name, const std::function<void()>& action) {
      std::string outcome;
      try {
        action();
        outcome = "ok\t";
      } catch (const Error& e) {
        outcome = std::string("error\t") + e.what();
      } catch (const std::exception& e) {
        outcome = std::string("other\t") + e.what();
      }
      for (char& ch : outcome) ch = ch == '\n' ? ' ' : ch;
      *message += name + "\t" + outcome + "\n";
    };
    attempt("create", [&] { CreateSessionFile(new_path, SessionMetadata(), plan); });
    attempt("writer", [&] {
      SessionWriter writer(path);
      // Opened although it cannot write: say what the first commit does.
      attempt("commit", [&] { writer.Commit([](h5::File&) {}); });
    });
    return 0;
  });
  if (result.exit_code == kCannotTestHere) GTEST_SKIP() << result.message;
  ASSERT_EQ(result.exit_code, 0) << result.status << ": " << result.message;

  std::map<std::string, std::pair<std::string, std::string>> outcomes;
  std::istringstream lines(result.message);
  for (std::string line; std::getline(lines, line);) {
    const std::size_t a = line.find('\t');
    const std::size_t b = line.find('\t', a + 1);
    ASSERT_NE(b, std::string::npos) << line;
    outcomes[line.substr(0, a)] = {line.substr(a + 1, b - a - 1), line.substr(b + 1)};
  }
  SCOPED_TRACE("attempts as " + std::string(as_root ? "nobody" : "this user") + ":\n" +
               result.message);
  ASSERT_EQ(outcomes.count("create"), 1u);
  ASSERT_EQ(outcomes.count("writer"), 1u);
  EXPECT_EQ(outcomes["create"].first, "error");
  EXPECT_THAT(outcomes["create"].second, HasSubstr(folder));
  // Refused when opened, not at its first commit: an acquisition run must
  // not start the robot on a session it cannot save.
  EXPECT_EQ(outcomes["writer"].first, "error");
  EXPECT_THAT(outcomes["writer"].second, HasSubstr(folder));

  EXPECT_FALSE(fs::exists(new_path));
  EXPECT_TRUE(ReadBytes(path) == before) << path << " changed";
  EXPECT_THAT(Temporaries(path), IsEmpty());
  const ValidationReport report = ValidateFile(path);
  EXPECT_TRUE(report.IsValid()) << Issues(report);
}

}  // namespace
}  // namespace brushlab
