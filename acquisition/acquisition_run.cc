#include "acquisition/acquisition_run.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <regex>
#include <sstream>

#include "acquisition/commit_cost.h"
#include "datasets/error.h"
#include "datasets/provenance.h"

namespace brushlab {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

std::string Describe(std::size_t index, const ProgramLineRecord& line) {
  return "line " + std::to_string(index + 1) + " '" + line.text + "'" +
         (line.stroke >= 0 ? " (stroke " + std::to_string(line.stroke) + ")" : "");
}

// The text a line goes out as. A line with code goes without its comments
// and spaces: GRBL drops them anyway, and in its 128-byte receive buffer
// they would leave room for one line only ("G93 G1 X... (sample 17: d 8.920
// ...)" is about 100 bytes, 59 without), which is waiting for each `ok`
// again. A comment-only
// line (a block's title, "(stroke 12: ..., sheet 0)") goes as it is, so that
// a controller's log (and the virtual robot) sees which stroke follows;
// one longer than the buffer goes empty (GRBL answers an empty line `ok`).
std::string SendableText(const std::string& text, int rx_buffer_bytes) {
  std::string code;
  int depth = 0;
  for (char c : text) {
    if (c == ';' && depth == 0) break;
    if (c == '(') ++depth;
    else if (c == ')' && depth > 0) --depth;
    else if (depth == 0 && !std::isspace(static_cast<unsigned char>(c))) code += c;
  }
  if (!code.empty()) return code;
  return static_cast<int>(text.size()) + 1 <= rx_buffer_bytes ? text : "";
}

// A line the controller refused with error:N.
class RefusedLine : public Error {
 public:
  explicit RefusedLine(const std::string& message) : Error(message) {}
};

// The operator said no at a pause or a resume question.
class Declined : public Error {
 public:
  Declined(const std::string& message, std::string record)
      : Error(message), record(std::move(record)) {}
  std::string record;
};

class SessionStore : public RunRecordStore {
 public:
  explicit SessionStore(const std::string& path) : path_(path), writer_(path) {}
  const std::string& path() const override { return path_; }
  void Commit(const AcquisitionRecord& record) override {
    writer_.Commit([&](h5::File& file) { WriteAcquisition(file, record); });
  }

 private:
  std::string path_;
  SessionWriter writer_;
};

// One run, in stages: Prepare (the record), Connect, Resume (home, the
// preamble), Stream (the lines), Finish; Halt when it cannot go on.
class ProgramRunner {
 public:
  ProgramRunner(RunRecordStore& store, const ProgramJob& job,
                const std::vector<ProgramLineRecord>& program, const RunOptions& options)
      : store_(store), job_(job), fresh_program_(program), options_(options) {}

  RunSummary Run() {
    started_ = Clock::now();
    Prepare();
    if (record_.NumCompleted() + CountInterrupted() == job_.stroke_sheets.size()) {
      Finish("completed", "nothing left to draw");
      return summary_;
    }
    Connect();
    try {
      std::size_t begin = 0;
      if (options_.resume) {
        const std::optional<std::size_t> first = Resume();
        if (!first) {
          Finish("completed", "no pending stroke in the program");
          return summary_;
        }
        begin = *first;
      }
      PlanTimes(begin);
      streaming_started_ = LinkNow();
      streaming_ = true;
      Stream(begin);
      Drain();
    } catch (const OperatorStop&) {
      Halt("stopped", "stopped by the operator", "stopped by the operator");
    } catch (const Declined& e) {
      Finish("stopped", e.record);
      throw Error(e.what());
    } catch (const LostConnection& e) {
      LostLink(e.what());
    } catch (const RefusedLine& e) {
      Halt("controller error", e.what(), std::string("the controller refused ") + e.what());
    } catch (const ControllerFault& e) {
      const std::string outcome =
          e.kind == ControllerFault::Kind::kAlarm ? "alarm" : "controller error";
      const std::string message = std::string(e.what()) + " at " + Oldest();
      Halt(outcome, message, message);
    }
    try {
      if (const auto status = client_->QueryStatus(milliseconds(2000))) {
        record_.runs.back().last_position = status->position;
      }
    } catch (const Error&) {
      // The program is done; a last report that does not come changes nothing.
    }
    Finish("completed", "");
    return summary_;
  }

 private:
  // --- Prepare ---------------------------------------------------------------
  void Prepare() {
    const std::size_t num_strokes = job_.stroke_sheets.size();
    const std::string& path = store_.path();
    if (job_.existing) {
      record_ = *job_.existing;
      const bool touched =
          std::any_of(record_.strokes.begin(), record_.strokes.end(),
                      [](const auto& s) { return s.state != StrokeState::kPending; });
      if (!options_.resume && touched) {
        throw Error(path + ": " + std::to_string(record_.NumCompleted()) + " of " +
                    std::to_string(num_strokes) +
                    " strokes were completed by earlier runs; use --resume to continue "
                    "(no stroke is drawn twice)");
      }
      if (record_.strokes.size() != num_strokes) {
        throw Error(path + ": the record has " + std::to_string(record_.strokes.size()) +
                    " stroke rows for " + std::to_string(num_strokes) + " planned strokes");
      }
    } else {
      if (options_.resume) throw Error(path + ": nothing to resume: no run was made yet");
      record_.program = fresh_program_;
      record_.strokes.assign(num_strokes, StrokeRecord{});
    }
    for (const ProgramLineRecord& line : record_.program) {
      if (line.stroke >= static_cast<std::int32_t>(num_strokes)) {
        throw Error(path + ": the program names stroke " + std::to_string(line.stroke) +
                    " but the plan has " + std::to_string(num_strokes));
      }
    }
    summary_.total = num_strokes;
    summary_.completed_before = record_.NumCompleted();

    // Strokes a dead run left started may be half drawn: never draw them again.
    run_number_ = static_cast<std::int32_t>(record_.runs.size());
    for (StrokeRecord& s : record_.strokes) {
      if (s.state == StrokeState::kStarted) {
        s.state = StrokeState::kInterrupted;
        s.run = run_number_;
      }
    }
    if (!record_.runs.empty() && record_.runs.back().outcome == "running") {
      record_.runs.back().outcome = "connection lost";
      record_.runs.back().message = "the brushlab process running it died";
    }
    RunRecord run;
    run.run = run_number_;
    run.started_utc = UtcNowIso8601();
    run.robot = options_.robot;
    run.outcome = "running";
    run.resumed = options_.resume;
    record_.runs.push_back(run);
    Commit();
  }

  // --- Connect ---------------------------------------------------------------
  void Connect() {
    try {
      StreamOptions stream;
      stream.protocol = options_.protocol;
      stream.silence_s = options_.silence_timeout_s;
      RobotAddress address;
      if (options_.open_transport) {
        client_ = std::make_unique<GrblClient>(options_.open_transport(), stream);
      } else {
        address = ParseRobotAddress(options_.robot);
        ConnectOptions connect;
        connect.connect_timeout_s = options_.connect_timeout_s;
        client_ = std::make_unique<GrblClient>(OpenTransport(address, connect), stream);
      }
      for (const std::string& note : client_->transport().notes()) summary_.notes.push_back(note);
      const std::string greeting = client_->AwaitGreeting(
          milliseconds(static_cast<std::int64_t>(options_.connect_timeout_s * 1000)));
      if (address.kind == RobotAddress::Kind::kSerial && address.keep_dtr && !greeting.empty()) {
        summary_.notes.push_back(options_.robot + ": the controller greeted ('" + greeting +
                                 "') when the port was opened: it was reset (by DTR, see "
                                 "dtr=off), so its position may be lost");
      }
      int rx = options_.rx_buffer_bytes;
      if (rx <= 0) {
        rx = 128;
        const double wait_s = std::min(2.0, std::max(0.5, options_.connect_timeout_s));
        const auto status = client_->QueryStatus(milliseconds(static_cast<int>(wait_s * 1000)));
        if (status && status->state == "Idle" && status->free_rx_bytes > 1) {
          rx = status->free_rx_bytes;
        }
      }
      client_->set_rx_buffer_bytes(rx);
    } catch (const LostConnection& e) {
      Finish("connection lost", e.what());
      throw;
    } catch (const Error& e) {
      Finish(client_ ? "controller error" : "connection lost", e.what());
      throw;
    }
  }

  // --- Resume ----------------------------------------------------------------
  // Returns the index of the first pending stroke's first line, or nothing
  // when no stroke is pending.
  std::optional<std::size_t> Resume() {
    int first_stroke = -1;
    for (std::size_t i = 0; i < record_.program.size(); ++i) {
      const int s = record_.program[i].stroke;
      if (s >= 0 && record_.strokes[static_cast<std::size_t>(s)].state == StrokeState::kPending) {
        first_stroke = s;
        break;
      }
    }
    if (first_stroke < 0) return std::nullopt;
    const int sheet = job_.stroke_sheets[static_cast<std::size_t>(first_stroke)];
    Ask("Resuming at stroke " + std::to_string(first_stroke) + " on sheet " +
            std::to_string(sheet) + ": put sheet " + std::to_string(sheet) + " in place" +
            (options_.home_on_resume ? "; the robot will home first"
                                     : "; confirm the robot's position is known"),
        "the operator declined to resume", "resume cancelled by the operator");
    // The controller may still run what a lost link left in its buffers.
    const auto status = client_->AwaitStopped(
        milliseconds(static_cast<std::int64_t>(options_.silence_timeout_s * 1000)));
    if (!status || (status->state != "Idle" && status->state != "Alarm")) ResetController();
    if (options_.home_on_resume) {
      ExecuteOrThrow("$H");
    } else if (client_->last_status() && client_->last_status()->state == "Alarm") {
      ExecuteOrThrow("$X");
    }
    // The preamble: modal state, lift, inking; then the first pending
    // stroke's own lines (what lies between belongs to strokes already done).
    std::size_t preamble_end = 0;
    while (preamble_end < record_.program.size() && record_.program[preamble_end].stroke < 0) {
      ++preamble_end;
    }
    for (std::size_t i = 0; i < preamble_end; ++i) {
      if (!IsProgramPause(record_.program[i].text)) Send(i);
    }
    Drain();
    std::size_t begin = preamble_end;
    while (begin < record_.program.size() && record_.program[begin].stroke != first_stroke) ++begin;
    return begin;
  }

  // --- Stream ----------------------------------------------------------------
  void Stream(std::size_t begin) {
    for (std::size_t i = begin; i < record_.program.size(); ++i) {
      const ProgramLineRecord& line = record_.program[i];
      if (line.stroke >= 0) {
        StrokeRecord& s = record_.strokes[static_cast<std::size_t>(line.stroke)];
        if (s.state == StrokeState::kCompleted || s.state == StrokeState::kInterrupted) continue;
        if (s.state == StrokeState::kPending) {
          CheckStop();
          // Every line before the stroke acknowledged (the stroke before it
          // completed and recorded), then the stroke recorded as started.
          Drain();
          s.state = StrokeState::kStarted;
          s.run = run_number_;
          Commit();
        }
      } else {
        CheckStop();
      }
      if (IsProgramPause(line.text)) {
        // The controller holds at M0/M1 until cycle start.
        Drain();
        Send(i);
        Drain();
        const auto asked = LinkNow();
        Ask("Program pause at " + Describe(i, line), "the operator stopped at a program pause",
            "stopped by the operator at a program pause; run again with --resume");
        paused_ += LinkNow() - asked;
        client_->Resume();
        continue;
      }
      Send(i);
    }
  }

  void Send(std::size_t i) {
    const std::string text = SendableText(record_.program[i].text, client_->options().rx_buffer_bytes);
    while (!client_->CanSend(text)) Take(client_->AwaitAnswer(options_.stop));
    client_->SendLine(text, static_cast<std::int64_t>(i));
    last_sent_ = static_cast<std::int64_t>(i);
  }

  void Drain() {
    while (client_->lines_in_flight() > 0) Take(client_->AwaitAnswer(options_.stop));
  }

  void CheckStop() {
    if (options_.stop != nullptr && options_.stop->load()) throw OperatorStop();
  }

  // An answer to program line `answer.tag`.
  void Take(const LineAnswer& answer) {
    if (answer.tag < 0) return;
    const std::size_t i = static_cast<std::size_t>(answer.tag);
    const ProgramLineRecord& line = record_.program[i];
    if (answer.reply.kind == GrblReply::Kind::kError) {
      throw RefusedLine(Describe(i, line) + ": error:" + std::to_string(answer.reply.code) +
                        " (" + GrblErrorMessage(answer.reply.code) + ")");
    }
    record_.runs.back().last_acknowledged_line = static_cast<std::int64_t>(i);
    if (i < model_s_.size()) model_done_s_ += model_s_[i];
    if (!line.ends_stroke || line.stroke < 0) return;
    StrokeRecord& s = record_.strokes[static_cast<std::size_t>(line.stroke)];
    if (s.state != StrokeState::kStarted) return;
    s.state = StrokeState::kCompleted;
    s.completed_utc = UtcNowIso8601();
    if (client_->last_status()) record_.runs.back().last_position = client_->last_status()->position;
    Commit();
    ++summary_.completed_now;
    if (!pace_origin_.set) pace_origin_ = {true, Elapsed(), commit_s_, model_done_s_};
    if (options_.progress) options_.progress(Progress(i, line.stroke));
  }

  // --- Time left -------------------------------------------------------------
  // The model's time per line, and from each line to the end over the lines
  // this run will send.
  void PlanTimes(std::size_t begin) {
    std::vector<std::string> texts;
    for (const ProgramLineRecord& line : record_.program) texts.push_back(line.text);
    model_s_ = EstimateLineSeconds(texts, options_.motion);
    to_end_s_.assign(model_s_.size() + 1, 0.0);
    for (std::size_t i = model_s_.size(); i-- > 0;) {
      const int stroke = record_.program[i].stroke;
      const bool sent =
          i >= begin && (stroke < 0 || record_.strokes[static_cast<std::size_t>(stroke)].state ==
                                           StrokeState::kPending ||
                         record_.strokes[static_cast<std::size_t>(stroke)].state ==
                             StrokeState::kStarted);
      to_end_s_[i] = to_end_s_[i + 1] + (sent ? model_s_[i] : 0.0);
    }
  }

  // Streaming time without the operator's pauses, s.
  double Elapsed() const {
    return std::chrono::duration<double>(LinkNow() - streaming_started_ - paused_).count();
  }

  RunProgress Progress(std::size_t line, int stroke) const {
    RunProgress p;
    p.completed = record_.NumCompleted();
    p.total = job_.stroke_sheets.size();
    p.stroke = stroke;
    p.elapsed_s = Elapsed();
    p.commit_s = commit_s_;
    if (line + 1 < to_end_s_.size()) {
      p.model_seconds_left = to_end_s_[line + 1];
      // The pace counts from the first stroke this run completed: what came
      // before it (travel from a start the model does not know, homing, the
      // first inking) happens once.
      const double model_s = model_done_s_ - pace_origin_.model_s;
      const double machine_s =
          (p.elapsed_s - pace_origin_.elapsed_s) - (commit_s_ - pace_origin_.commit_s);
      p.seconds_left = pace_origin_.set && model_s > 0
                           ? p.model_seconds_left * std::max(0.0, machine_s) / model_s
                           : p.model_seconds_left;
      // Two commits per stroke still to draw, and the run's last one.
      std::size_t pending = 0;
      for (const StrokeRecord& s : record_.strokes) pending += s.state == StrokeState::kPending;
      p.seconds_left += commit_costs_.Predict(2 * pending + 1);
    }
    return p;
  }

  // --- Stops -----------------------------------------------------------------
  void Ask(const std::string& request, const std::string& record, const std::string& message) {
    if (options_.confirm && !options_.confirm(request)) throw Declined(message, record);
  }

  void ExecuteOrThrow(const std::string& text) {
    const GrblReply reply = client_->Execute(text, options_.stop);
    if (reply.kind == GrblReply::Kind::kError) {
      throw RefusedLine("'" + text + "': error:" + std::to_string(reply.code) + " (" +
                        GrblErrorMessage(reply.code) + ")");
    }
  }

  // Soft reset, then its greeting; alarms on the way (ALARM:3 for a reset
  // in motion) are expected.
  void ResetController() {
    for (const LineAnswer& answer : client_->TakeAnswered()) {
      if (answer.tag >= 0 && answer.reply.kind == GrblReply::Kind::kOk) Take(answer);
    }
    client_->SoftReset();
    client_->AwaitGreetingAfterReset(milliseconds(3000));
  }

  // The oldest line not yet acknowledged, for messages.
  std::string Oldest() const {
    const std::int64_t acknowledged = record_.runs.back().last_acknowledged_line;
    const std::size_t i = static_cast<std::size_t>(std::max<std::int64_t>(0, acknowledged + 1));
    if (i >= record_.program.size()) return "the end of the program";
    return Describe(i, record_.program[i]);
  }

  // Feed hold, standstill, soft reset, unlock, lift; records and throws.
  [[noreturn]] void Halt(const std::string& outcome, const std::string& record_message,
                         const std::string& message) {
    std::string lifted = "; the brush is lifted";
    try {
      client_->FeedHold();
      try {
        client_->AwaitStopped(milliseconds(5000));
      } catch (const ControllerFault&) {
        // An alarm halts the machine anyway.
      }
      ResetController();
      const auto status = client_->QueryStatus(milliseconds(1000));
      if (status && status->state == "Alarm") ExecuteOrThrow("$X");
      std::ostringstream lift;
      lift << "G91 G0 Z" << options_.lift_mm;
      ExecuteOrThrow(lift.str());
      ExecuteOrThrow("G90");
      // The lift's `ok` says only that it is planned: the brush is lifted,
      // and the machine's position worth recording, once it stands still.
      const auto after = client_->AwaitStopped(milliseconds(5000));
      if (after) record_.runs.back().last_position = after->position;
      if (!(after && after->IsStopped())) lifted = "; the brush's lift was sent but not seen to finish";
    } catch (const std::exception& e) {
      lifted = std::string("; the brush could not be lifted (") + e.what() + ")";
      if (client_->last_status()) record_.runs.back().last_position = client_->last_status()->position;
    }
    Finish(outcome, record_message + lifted);
    throw Error(message + lifted + "; run again with --resume to continue");
  }

  [[noreturn]] void LostLink(const std::string& what) {
    // A write can fail with answers already arrived and unread: a stroke
    // whose closing G4 was acknowledged is completed.
    client_->ReadArrived();
    for (const LineAnswer& answer : client_->TakeAnswered()) {
      if (answer.reply.kind != GrblReply::Kind::kOk) break;
      Take(answer);
    }
    record_.runs.back().last_position =
        client_->last_status() ? client_->last_status()->position : "";
    const std::string message = "connection lost: " + what + " at " + Oldest() +
                                (last_sent_ >= 0 ? " (lines up to " +
                                                       std::to_string(last_sent_ + 1) + " sent)"
                                                 : "") +
                                "; the robot's position is unknown";
    Finish("connection lost", message);
    throw Error(message + "; check the robot, then run again with --resume");
  }

  // --- Record ----------------------------------------------------------------
  // Durable on return. Once streaming, its cost is measured on the link's
  // clock for the time-left figure.
  void Commit() {
    const bool streaming = client_ != nullptr && streaming_;
    const auto before = streaming ? LinkNow() : Clock::time_point();
    store_.Commit(record_);
    if (streaming) {
      const double took = std::chrono::duration<double>(LinkNow() - before).count();
      commit_s_ += took;
      commit_costs_.Add(took);
    }
  }

  // The link's clock (virtual time on a simulated link), else the steady
  // clock.
  Clock::time_point LinkNow() const { return client_ ? client_->transport().Now() : Clock::now(); }

  std::size_t CountInterrupted() const {
    std::size_t n = 0;
    for (const auto& s : record_.strokes) n += s.state == StrokeState::kInterrupted;
    return n;
  }

  void Finish(const std::string& outcome, const std::string& message) {
    RunRecord& r = record_.runs.back();
    r.outcome = outcome;
    r.message = message;
    for (const std::string& note : summary_.notes) {
      r.message += (r.message.empty() ? "" : "; ") + note;
    }
    r.ended_utc = UtcNowIso8601();
    Commit();
    summary_.outcome = outcome;
    summary_.interrupted = CountInterrupted();
    summary_.seconds = std::chrono::duration<double>(Clock::now() - started_).count();
  }

  RunRecordStore& store_;
  const ProgramJob& job_;
  const std::vector<ProgramLineRecord>& fresh_program_;
  const RunOptions& options_;
  AcquisitionRecord record_;
  RunSummary summary_;
  std::int32_t run_number_ = 0;
  std::unique_ptr<GrblClient> client_;
  std::int64_t last_sent_ = -1;
  Clock::time_point started_, streaming_started_;
  bool streaming_ = false;
  Clock::duration paused_{0};
  std::vector<double> model_s_, to_end_s_;
  double model_done_s_ = 0.0;
  // The time of the commits since streaming began, s, in all and one by one
  // (for those still to come: they grow).
  double commit_s_ = 0.0;
  CommitCostTrend commit_costs_;
  // Elapsed, commit and model time at the first stroke this run completed.
  struct PaceOrigin {
    bool set = false;
    double elapsed_s = 0.0, commit_s = 0.0, model_s = 0.0;
  } pace_origin_;
};

}  // namespace

bool IsProgramPause(const std::string& line) {
  static const std::regex kPause(R"((^|[^A-Za-z0-9.])[Mm]0*[01]([^0-9.]|$))");
  // Only code outside comments counts.
  std::string code;
  int depth = 0;
  for (char c : line) {
    if (c == ';' && depth == 0) break;
    if (c == '(') ++depth;
    else if (c == ')' && depth > 0) --depth;
    else if (depth == 0) code += c;
  }
  return std::regex_search(code, kPause);
}

void RunOptions::Check() const {
  if (!(connect_timeout_s > 0)) throw Error("connect_timeout_s must be > 0");
  if (!(silence_timeout_s > 0)) throw Error("silence_timeout_s must be > 0");
  if (rx_buffer_bytes < 0 || rx_buffer_bytes == 1) {
    throw Error("rx_buffer_bytes must be 0 (ask the controller) or at least 2");
  }
  if (!(lift_mm > 0)) throw Error("lift_mm must be > 0");
  motion.Check();
}

std::string RunSummary::BriefReport() const {
  std::ostringstream out;
  out << outcome << ": " << completed_before + completed_now << " of " << total
      << " strokes completed (" << completed_now << " in this run";
  if (interrupted > 0) out << ", " << interrupted << " interrupted";
  out << "), " << static_cast<int>(seconds) << " s";
  return out.str();
}

RunSummary RunProgram(RunRecordStore& store, const ProgramJob& job,
                      const std::vector<ProgramLineRecord>& program, const RunOptions& options) {
  options.Check();
  return ProgramRunner(store, job, program, options).Run();
}

RunSummary RunAcquisition(const std::string& session_path,
                          const std::vector<ProgramLineRecord>& program,
                          const RunOptions& options) {
  options.Check();
  SessionStore store(session_path);
  ProgramJob job;
  {
    const h5::File file = OpenSessionFile(session_path);
    const Plan plan = ReadPlan(file);
    for (const PlannedStroke& s : plan.strokes) job.stroke_sheets.push_back(s.sheet);
    job.existing = ReadAcquisition(file);
  }
  return RunProgram(store, job, program, options);
}

}  // namespace brushlab
