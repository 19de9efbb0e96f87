#include "acquisition/acquisition_run.h"

#include <algorithm>
#include <chrono>
#include <regex>
#include <sstream>

#include "acquisition/grbl.h"
#include "datasets/error.h"
#include "datasets/provenance.h"

namespace brushlab {
namespace {

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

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

std::string Describe(std::size_t index, const ProgramLineRecord& line) {
  return "line " + std::to_string(index + 1) + " '" + line.text + "'" +
         (line.stroke >= 0 ? " (stroke " + std::to_string(line.stroke) + ")" : "");
}

}  // namespace

std::string RunSummary::BriefReport() const {
  std::ostringstream out;
  out << outcome << ": " << completed_before + completed_now << " of " << total
      << " strokes completed (" << completed_now << " in this run";
  if (interrupted > 0) out << ", " << interrupted << " interrupted";
  out << "), " << static_cast<int>(seconds) << " s";
  return out.str();
}

RunSummary RunAcquisition(const std::string& session_path,
                          const std::vector<ProgramLineRecord>& fresh_program,
                          const RunOptions& options) {
  const auto started = Clock::now();
  SessionWriter writer(session_path);
  Plan plan;
  std::optional<AcquisitionRecord> existing;
  {
    const h5::File file = OpenSessionFile(session_path);
    plan = ReadPlan(file);
    existing = ReadAcquisition(file);
  }
  const std::size_t num_strokes = plan.strokes.size();
  AcquisitionRecord record;
  if (existing) {
    record = *existing;
    const bool touched = std::any_of(record.strokes.begin(), record.strokes.end(),
                                     [](const auto& s) { return s.state != StrokeState::kPending; });
    if (!options.resume && touched) {
      throw Error(session_path + ": " + std::to_string(record.NumCompleted()) + " of " +
                  std::to_string(num_strokes) +
                  " strokes were completed by earlier runs; use --resume to continue "
                  "(no stroke is drawn twice)");
    }
    if (record.strokes.size() != num_strokes) {
      throw Error(session_path + ":/acquisition/strokes: " +
                  std::to_string(record.strokes.size()) + " rows for " +
                  std::to_string(num_strokes) + " planned strokes");
    }
  } else {
    if (options.resume) throw Error(session_path + ": nothing to resume: no run was made yet");
    record.program = fresh_program;
    record.strokes.assign(num_strokes, StrokeRecord{});
  }
  for (const ProgramLineRecord& line : record.program) {
    if (line.stroke >= static_cast<std::int32_t>(num_strokes)) {
      throw Error(session_path + ": the program names stroke " + std::to_string(line.stroke) +
                  " but the plan has " + std::to_string(num_strokes));
    }
  }

  RunSummary summary;
  summary.total = num_strokes;
  summary.completed_before = record.NumCompleted();

  // Strokes a dead run left started may be half drawn: never draw them again.
  const std::int32_t run_number = static_cast<std::int32_t>(record.runs.size());
  for (StrokeRecord& s : record.strokes) {
    if (s.state == StrokeState::kStarted) {
      s.state = StrokeState::kInterrupted;
      s.run = run_number;
    }
  }
  if (!record.runs.empty() && record.runs.back().outcome == "running") {
    record.runs.back().outcome = "connection lost";
    record.runs.back().message = "the brushlab process running it died";
  }
  RunRecord run;
  run.run = run_number;
  run.started_utc = UtcNowIso8601();
  run.robot = options.robot;
  run.outcome = "running";
  run.resumed = options.resume;
  record.runs.push_back(run);
  const auto commit = [&] {
    writer.Commit([&](h5::File& file) { WriteAcquisition(file, record); });
  };
  const auto count_interrupted = [&] {
    std::size_t n = 0;
    for (const auto& s : record.strokes) n += s.state == StrokeState::kInterrupted;
    return n;
  };
  // Ends the run with `outcome`, recorded, and the error to throw.
  const auto finish = [&](const std::string& outcome, const std::string& message) {
    RunRecord& r = record.runs.back();
    r.outcome = outcome;
    r.message = message;
    r.ended_utc = UtcNowIso8601();
    commit();
    summary.outcome = outcome;
    summary.interrupted = count_interrupted();
    summary.seconds = std::chrono::duration<double>(Clock::now() - started).count();
  };
  commit();

  if (record.NumCompleted() + count_interrupted() == num_strokes) {
    finish("completed", "nothing left to draw");
    return summary;
  }

  std::unique_ptr<GrblClient> client;
  try {
    ConnectOptions connect;
    connect.connect_timeout_s = options.connect_timeout_s;
    client = std::make_unique<GrblClient>(OpenTransport(ParseRobotAddress(options.robot), connect));
    client->AwaitGreeting(milliseconds(static_cast<int>(options.connect_timeout_s * 1000)));
  } catch (const Error& e) {
    finish("connection lost", e.what());
    throw;
  }

  const milliseconds silence(static_cast<int>(options.silence_timeout_s * 1000));
  // Ctrl-C: feed hold at once, then a soft reset to drop the queue, unlock,
  // and lift the brush; the stroke under way stays started (interrupted on
  // resume).
  const auto stop_now = [&] {
    client->FeedHold();
    client->QueryStatus(milliseconds(2000));
    client->SoftReset();
    client->AwaitGreeting(milliseconds(2000));
    try {
      client->Send("$X", silence);
      client->Send("G91 G0 Z10", silence);
      client->Send("G90", silence);
    } catch (const Error&) {
      // Best effort: the record below says where the run stopped.
    }
    if (const auto status = client->QueryStatus(milliseconds(1000))) {
      record.runs.back().last_position = status->position;
    }
    finish("stopped", "stopped by the operator");
    throw Error("stopped by the operator; the brush is lifted; run again with --resume to "
                "continue");
  };
  const auto send = [&](std::size_t index, const ProgramLineRecord& line) {
    GrblReply reply;
    try {
      reply = client->Send(line.text, silence, milliseconds(1000), options.stop);
    } catch (const OperatorStop&) {
      stop_now();
    } catch (const LostConnection& e) {
      record.runs.back().last_position =
          client->last_status() ? client->last_status()->position : "";
      const std::string message = "connection lost: " + std::string(e.what()) + " at " +
                                  Describe(index, line) + "; the robot's position is unknown";
      finish("connection lost", message);
      throw Error(message + "; check the robot, then run again with --resume");
    } catch (const Error& e) {
      finish("controller error", e.what());
      throw;
    }
    if (reply.kind == GrblReply::Kind::kError) {
      const std::string message = Describe(index, line) + ": error:" +
                                  std::to_string(reply.code) + " (" +
                                  GrblErrorMessage(reply.code) + ")";
      finish("controller error", message);
      throw Error("the controller refused " + message);
    }
    if (reply.kind == GrblReply::Kind::kAlarm) {
      const std::string message = Describe(index, line) + ": ALARM:" +
                                  std::to_string(reply.code) + " (" +
                                  GrblAlarmMessage(reply.code) + ")";
      finish("alarm", message);
      throw Error("the controller raised an alarm at " + message);
    }
  };
  const auto check_stop = [&] {
    if (options.stop != nullptr && options.stop->load()) stop_now();
  };

  // First resumable stroke, and where its lines start.
  std::size_t begin = 0;
  if (options.resume) {
    int first_stroke = -1;
    for (std::size_t i = 0; i < record.program.size(); ++i) {
      const int s = record.program[i].stroke;
      if (s >= 0 && record.strokes[static_cast<std::size_t>(s)].state == StrokeState::kPending) {
        first_stroke = s;
        break;
      }
    }
    if (first_stroke < 0) {
      finish("completed", "no pending stroke in the program");
      return summary;
    }
    const int sheet = plan.strokes[static_cast<std::size_t>(first_stroke)].sheet;
    if (options.confirm &&
        !options.confirm("Resuming at stroke " + std::to_string(first_stroke) + " on sheet " +
                         std::to_string(sheet) + ": put sheet " + std::to_string(sheet) +
                         " in place" +
                         (options.home_on_resume ? "; the robot will home first"
                                                 : "; confirm the robot's position is known"))) {
      finish("stopped", "the operator declined to resume");
      throw Error("resume cancelled by the operator");
    }
    // Re-home, then the program's preamble: modal state, lift, inking.
    if (options.home_on_resume) send(0, {"$H", -1, false});
    std::size_t preamble_end = 0;
    while (preamble_end < record.program.size() && record.program[preamble_end].stroke < 0) {
      ++preamble_end;
    }
    for (std::size_t i = 0; i < preamble_end; ++i) {
      if (!IsProgramPause(record.program[i].text)) send(i, record.program[i]);
    }
    // Continue with the first pending stroke's own lines: what lies between
    // (inking, sheet pauses) belongs to strokes already done.
    begin = preamble_end;
    while (begin < record.program.size() && record.program[begin].stroke != first_stroke) ++begin;
  }

  std::vector<double> stroke_seconds;
  auto stroke_started = Clock::now();
  for (std::size_t i = begin; i < record.program.size(); ++i) {
    const ProgramLineRecord& line = record.program[i];
    if (line.stroke >= 0) {
      StrokeRecord& s = record.strokes[static_cast<std::size_t>(line.stroke)];
      if (s.state == StrokeState::kCompleted || s.state == StrokeState::kInterrupted) continue;
      if (s.state == StrokeState::kPending) {
        check_stop();
        s.state = StrokeState::kStarted;
        s.run = run_number;
        commit();
        stroke_started = Clock::now();
      }
    } else {
      check_stop();
    }
    send(i, line);
    record.runs.back().last_acknowledged_line = static_cast<std::int64_t>(i);
    if (IsProgramPause(line.text)) {
      // The controller holds at M0/M1 until cycle start.
      if (options.confirm && !options.confirm("Program pause at " + Describe(i, line))) {
        finish("stopped", "the operator stopped at a program pause");
        throw Error("stopped by the operator at a program pause; run again with --resume");
      }
      client->Resume();
    }
    if (line.ends_stroke && line.stroke >= 0) {
      StrokeRecord& s = record.strokes[static_cast<std::size_t>(line.stroke)];
      s.state = StrokeState::kCompleted;
      s.completed_utc = UtcNowIso8601();
      if (client->last_status()) record.runs.back().last_position = client->last_status()->position;
      commit();
      ++summary.completed_now;
      stroke_seconds.push_back(std::chrono::duration<double>(Clock::now() - stroke_started).count());
      if (options.progress) {
        RunProgress progress;
        progress.completed = record.NumCompleted();
        progress.total = num_strokes;
        progress.stroke = line.stroke;
        double mean = 0;
        for (double t : stroke_seconds) mean += t;
        mean /= static_cast<double>(stroke_seconds.size());
        progress.seconds_left =
            mean * static_cast<double>(num_strokes - record.NumCompleted() - count_interrupted());
        options.progress(progress);
      }
    }
  }
  if (const auto status = client->QueryStatus(milliseconds(2000))) {
    record.runs.back().last_position = status->position;
  }
  finish("completed", "");
  return summary;
}

}  // namespace brushlab
