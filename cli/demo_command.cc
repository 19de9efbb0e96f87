// demo: the whole job on the virtual robot, end to end. It grows with each
// capability; today it plans the default grid into a new session file and
// shows what the file holds.

#include <filesystem>
#include <iostream>

#include "acquisition/grid_plan.h"
#include "cli/commands.h"
#include "datasets/error.h"
#include "datasets/schema.h"
#include "datasets/session.h"
#include "datasets/summary.h"

namespace brushlab::cli {
namespace {

namespace fs = std::filesystem;

void RunDemo(const std::string& out_dir) {
  std::error_code error;
  fs::create_directories(out_dir, error);
  if (error) throw Error(out_dir + ": cannot create the output folder: " + error.message());
  const std::string session = (fs::path(out_dir) / "demo-session.h5").string();
  // The demo's own previous output is replaced; nothing else is touched.
  fs::remove(session, error);

  std::cout << "[1/2] planning the default grid into " << session << "\n";
  SessionMetadata metadata;
  metadata.operator_name = "demo";
  metadata.brush = "virtual brush";
  metadata.paper = "virtual paper";
  metadata.ink = "virtual ink";
  metadata.notes = "made by brushlab demo";
  CreateSessionFile(session, metadata, MakeGridPlan(GridOptions(), LayoutOptions()));
  std::cout << FormatSessionSummary(SummarizeSession(session));

  std::cout << "[2/2] validating\n";
  const ValidationReport report = ValidateFile(session);
  std::cout << report.BriefReport() << "\n";
  for (const ValidationIssue& issue : report.issues) std::cout << "  " << issue.ToString() << "\n";
  if (!report.IsValid()) throw Error(session + ": the demo's session does not validate");
  std::cout << "demo output in " << out_dir << "\n";
}

}  // namespace

void RegisterDemoCommand(CLI::App& app) {
  auto out_dir = std::make_shared<std::string>("demo-output");
  CLI::App* demo = app.add_subcommand(
      "demo", "Run the lab's whole job on the virtual robot and leave the results in a folder.");
  demo->add_option("--out", *out_dir, "Output folder (the demo replaces its own files there).")
      ->capture_default_str();
  demo->footer("Example:\n  brushlab demo --out /tmp/brushlab-demo");
  demo->callback([out_dir] { RunDemo(*out_dir); });
}

}  // namespace brushlab::cli
