// session new, dataset info, dataset validate, dataset schema.

#include <algorithm>
#include <iostream>
#include <map>
#include <memory>

#include "acquisition/grid_plan.h"
#include "datasets/error.h"
#include "cli/commands.h"
#include "datasets/schema.h"
#include "datasets/session.h"
#include "datasets/summary.h"

namespace brushlab::cli {
namespace {

struct SessionNewArgs {
  std::string file;
  std::string inclinations = "5:50:5";
  std::string pressures = "1:15:1";
  SessionMetadata metadata;
  std::string dictionary = LayoutOptions().marker_dictionary;
  std::map<std::string, double> layout;
  std::string layout_file;
};

std::string Dashed(std::string name) {
  std::replace(name.begin(), name.end(), '_', '-');
  return name;
}

std::string Underscored(std::string name) {
  std::replace(name.begin(), name.end(), '-', '_');
  return name;
}

// Applies a TOML/INI layout file: every key names an option of `session new`
// (with - or _); options given on the command line win over the file.
void ApplyLayoutFile(const CLI::App& command, SessionNewArgs& args) {
  std::vector<CLI::ConfigItem> items;
  try {
    items = CLI::ConfigTOML().from_file(args.layout_file);
  } catch (const CLI::Error& e) {
    throw Error(args.layout_file + ": cannot read the layout file: " + e.what());
  }
  for (const CLI::ConfigItem& item : items) {
    const std::string key = Underscored(item.name);
    if (item.inputs.size() != 1) {
      throw Error(args.layout_file + ": '" + item.name + "' needs exactly one value");
    }
    const std::string& value = item.inputs.front();
    const CLI::Option* option = command.get_option_no_throw("--" + Dashed(key));
    if (option == nullptr || key == "layout") {
      throw Error(args.layout_file + ": unknown option '" + item.name + "'");
    }
    if (option->count() > 0) continue;
    if (args.layout.count(key)) {
      try {
        std::size_t used = 0;
        args.layout[key] = std::stod(value, &used);
        if (used != value.size()) throw std::invalid_argument(value);
      } catch (const std::exception&) {
        throw Error(args.layout_file + ": '" + item.name + "' = '" + value + "' is not a number");
      }
    } else if (key == "inclinations_deg") {
      args.inclinations = value;
    } else if (key == "pressures_mm") {
      args.pressures = value;
    } else if (key == "marker_dictionary") {
      args.dictionary = value;
    } else {
      throw Error(args.layout_file + ": '" + item.name + "' cannot be set in a layout file");
    }
  }
}

void RunSessionNew(const CLI::App& command, SessionNewArgs& args) {
  if (!args.layout_file.empty()) ApplyLayoutFile(command, args);
  GridOptions grid;
  grid.inclinations_deg = ParseValueList(args.inclinations, "--inclinations-deg");
  grid.pressures_mm = ParseValueList(args.pressures, "--pressures-mm");
  LayoutOptions layout = LayoutOptions::FromNamedValues({args.layout.begin(), args.layout.end()});
  layout.marker_dictionary = args.dictionary;
  const Plan plan = MakeGridPlan(grid, layout);
  CreateSessionFile(args.file, args.metadata, plan);
  std::cout << FormatSessionSummary(SummarizeSession(args.file));
}

void RunDatasetValidate(const std::vector<std::string>& files, bool quiet_warnings) {
  int failed = 0;
  for (const std::string& file : files) {
    const ValidationReport report = ValidateFile(file);
    std::cout << report.BriefReport() << "\n";
    for (const ValidationIssue& issue : report.issues) {
      if (quiet_warnings && issue.severity == ValidationIssue::Severity::kWarning) continue;
      std::cout << "  " << issue.ToString() << "\n";
    }
    if (!report.IsValid()) ++failed;
  }
  if (failed > 0) {
    std::cerr << "brushlab: " << failed << " of " << files.size() << " file"
              << (files.size() == 1 ? "" : "s") << " failed validation\n";
    throw ExitCode{1};
  }
}

}  // namespace

void RegisterDatasetCommands(CLI::App& app) {
  // --- session new ---------------------------------------------------------
  CLI::App* session = app.add_subcommand("session", "Create acquisition sessions.");
  session->require_subcommand(1);
  auto args = std::make_shared<SessionNewArgs>();
  CLI::App* create = session->add_subcommand(
      "new", "Create a session file for a calibration grid, laid out on sheets.");
  create->add_option("FILE", args->file, "The new session file (never overwritten).")
      ->required();
  create
      ->add_option("--inclinations-deg", args->inclinations,
                   "Inclinations, START:STOP:STEP or a list A,B,C (deg).")
      ->capture_default_str();
  create
      ->add_option("--pressures-mm", args->pressures,
                   "Pressures (insertion depths), START:STOP:STEP or A,B,C (mm).")
      ->capture_default_str();
  create->add_option("--operator", args->metadata.operator_name, "Who runs the session.");
  create->add_option("--brush", args->metadata.brush, "The brush (free text).");
  create->add_option("--paper", args->metadata.paper, "The paper (free text).");
  create->add_option("--ink", args->metadata.ink, "The ink (free text).");
  create->add_option("--notes", args->metadata.notes, "Anything else worth keeping.");
  create->add_option("--marker-dictionary", args->dictionary, "OpenCV aruco dictionary.")
      ->capture_default_str();
  for (const auto& [name, value] : LayoutOptions().ToNamedValues()) {
    args->layout[name] = value;
    create->add_option("--" + Dashed(name), args->layout[name], "Layout: " + name + ".")
        ->capture_default_str()
        ->group("Layout");
  }
  create->add_option("--layout", args->layout_file,
                      "A TOML/INI file setting the grid or layout options by name "
                      "(sheet-width-mm = 297); the command line wins.");
  create->footer(
      "Examples:\n"
      "  brushlab session new s.h5 --operator Lam --brush 'wolf hair #3'\n"
      "  brushlab session new small.h5 --inclinations-deg 10,20,30 --pressures-mm 2:10:2\n"
      "  brushlab session new a4.h5 --sheet-width-mm 297 --sheet-height-mm 210\n"
      "  brushlab session new s.h5 --layout lab-layout.toml\n"
      "  brushlab session new s.h5 --robot-repeatability-mm 0.02   # the robot's known figure");
  create->callback([create, args] { RunSessionNew(*create, *args); });

  // --- dataset ------------------------------------------------------------
  CLI::App* dataset = app.add_subcommand("dataset", "See and check session, model and plan files.");
  dataset->require_subcommand(1);

  auto info_file = std::make_shared<std::string>();
  CLI::App* info = dataset->add_subcommand(
      "info", "What a file holds: grid, sheets, stages done and counts (or a model's fit, a plan's strokes and checks).");
  info->add_option("FILE", *info_file, "A session, model or plan file.")->required();
  info->footer("Examples:\n  brushlab dataset info session.h5\n  brushlab dataset info plan.h5");
  info->callback([info_file] { std::cout << DescribeFile(*info_file); });

  auto validate_files = std::make_shared<std::vector<std::string>>();
  auto errors_only = std::make_shared<bool>(false);
  CLI::App* validate = dataset->add_subcommand(
      "validate", "Check files against the schema; list every problem; exit 1 if any.");
  validate->add_option("FILE", *validate_files, "Session, model or plan files.")->required();
  validate->add_flag("--errors-only", *errors_only, "Do not list warnings.");
  validate->footer("Example:\n  brushlab dataset validate archive/*.h5");
  validate->callback(
      [validate_files, errors_only] { RunDatasetValidate(*validate_files, *errors_only); });

  CLI::App* schema = dataset->add_subcommand(
      "schema", "Print the schema document (docs/schema.md) of session, model and plan files.");
  schema->footer("Example:\n  brushlab dataset schema > schema.md");
  schema->callback([] { std::cout << SchemaDocument(); });
}

}  // namespace brushlab::cli
