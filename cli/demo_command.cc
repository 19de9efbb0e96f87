// demo: the whole job on the virtual robot, end to end. It grows with each
// capability; today: plan the default grid into a new session, start the
// virtual robot on loopback, run the acquisition against it, calibrate the
// photos, fit the footprint model from the session's final footprints and
// write its fit-error report, plan 永 with the model, write it with the
// virtual robot and compare with the target; it leaves the session, the sheet
// photos, the robot's ground truth, the model, the reports and the plan in
// the output folder.

#include <atomic>
#include <filesystem>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "acquisition/acquisition_run.h"
#include "acquisition/virtual/brush_profile.h"
#include "acquisition/grid_plan.h"
#include "acquisition/motion.h"
#include "acquisition/virtual/sheet_placement.h"
#include "acquisition/virtual/virtual_robot.h"
#include "acquisition/virtual/virtual_robot_server.h"
#include "calibration/calibrate_session.h"
#include "cli/commands.h"
#include "datasets/error.h"
#include "datasets/model_file.h"
#include "datasets/schema.h"
#include "datasets/session.h"
#include "datasets/summary.h"
#include "modeling/model_io.h"
#include "modeling/session_fit.h"
#include "modeling/training_set.h"
#include "planner/evaluation.h"
#include "planner/plan_file.h"
#include "planner/plan_job.h"
#include "reports/fit_report.h"
#include "reports/plan_report.h"

namespace brushlab::cli {
namespace {

namespace fs = std::filesystem;

struct DemoArgs {
  std::string out_dir = "demo-output";
  std::string brush = "fresh";
  double time_scale = 0.0;
  PhotoOptions photo;
  std::vector<std::string> sheet_placements;
  double repeatability_mm = 0.0;
  int registration_marks = LayoutOptions().registration_marks;
};

void RunDemo(const DemoArgs& args) {
  std::error_code error;
  fs::create_directories(args.out_dir, error);
  if (error) throw Error(args.out_dir + ": cannot create the output folder: " + error.message());
  const std::string session = (fs::path(args.out_dir) / "demo-session.h5").string();
  const std::string photos = (fs::path(args.out_dir) / "photos").string();
  // The demo's own previous output is replaced; nothing else is touched.
  fs::remove(session, error);
  fs::remove_all(photos, error);

  std::cout << "[1/6] planning the default grid into " << session << "\n";
  SessionMetadata metadata;
  metadata.operator_name = "demo";
  metadata.brush = "virtual brush '" + args.brush + "'";
  metadata.paper = "virtual paper";
  metadata.ink = "virtual ink";
  metadata.notes = "made by brushlab demo";
  LayoutOptions layout;
  layout.registration_marks = args.registration_marks;
  const Plan plan = MakeGridPlan(GridOptions(), layout);
  CreateSessionFile(session, metadata, plan);

  std::cout << "[2/6] drawing the grid with the virtual robot over loopback\n";
  const BrushProfile profile = LoadBrushProfile(args.brush);
  VirtualControllerOptions controller_options = ControllerOptionsFor(plan, profile);
  controller_options.repeatability_sigma_mm = args.repeatability_mm;
  controller_options.sheet_placements =
      ParseSheetPlacements(args.sheet_placements, static_cast<int>(plan.sheets.size()));
  controller_options.Check();
  VirtualRobotOptions robot;
  robot.time_scale = args.time_scale;
  robot.controller = controller_options;
  VirtualRobotServer server(robot, VirtualRobotTransport::kTcp, [&](const VirtualController& drawn) {
    std::cout << "      photographing " << drawn.ink().size() << " sheets\n";
    for (const std::string& file :
         WriteSheetPhotosAndTruth(drawn, plan.sheets, profile, args.photo, photos)) {
      std::cout << "      wrote " << file << "\n";
    }
  });
  RunOptions options;
  options.robot = server.address();
  std::size_t last_shown = 0;
  options.progress = [&](const RunProgress& p) {
    if (p.completed == p.total || p.completed >= last_shown + 25) {
      std::cout << "      " << p.completed << "/" << p.total << " strokes\n";
      last_shown = p.completed;
    }
  };
  const RunSummary summary = RunAcquisition(session, ToProgramRecords(MakeRobotProgram(plan)), options);
  // The robot photographs when the program ends (M2); give it the time.
  server.Stop();
  std::cout << "      " << summary.BriefReport() << "\n";

  std::cout << "[3/6] calibrating the photos\n";
  {
    SessionWriter writer(session);
    CalibrateSheetPhotos(writer, FindSheetPhotos(photos), CalibrateOptions(),
                         [](const SheetCalibrationSummary& s) {
                           std::cout << "      " << s.BriefReport() << "\n";
                         });
  }
  std::cout << "      against the robot's truth: "
            << EvaluateAgainstTruth(session, (fs::path(photos) / "truth.csv").string()).BriefReport()
            << "\n";

  std::cout << "[4/6] the session\n";
  std::cout << FormatSessionSummary(SummarizeSession(session));
  const ValidationReport report = ValidateFile(session);
  std::cout << report.BriefReport() << "\n";
  for (const ValidationIssue& issue : report.issues) std::cout << "  " << issue.ToString() << "\n";
  if (!report.IsValid()) throw Error(session + ": the demo's session does not validate");

  // A robust fit: footprints the calibration got wrong are down-weighted and
  // listed as outliers instead of bending the model.
  std::cout << "[5/6] fitting the footprint model (order 3,3, robust Cauchy loss) and writing "
               "the fit report\n";
  const std::string model = (fs::path(args.out_dir) / "demo-model.h5").string();
  const std::string report_dir = (fs::path(args.out_dir) / "fit-report").string();
  fs::remove(model, error);
  fs::remove_all(report_dir, error);
  // Every step must succeed: a failed fit is the demo's failure (exit 1),
  // not a plan quietly left out.
  std::string report_page;
  {
    const TrainingSet set = ReadTrainingSet({session});
    std::cout << "      " << set.data.size() << " footprints used, " << set.rejected
              << " rejected, " << set.missing << " missing\n";
    SessionFitOptions fit_options;
    fit_options.loss = RobustLoss::kCauchy;
    fit_options.cross_validate = true;
    fit_options.notes = "made by brushlab demo";
    SessionFit fit;
    try {
      fit = FitTrainingSet(set, fit_options);
    } catch (const Error& e) {
      throw Error(std::string("demo: no model could be fitted from the calibrated session, so no plan: ") + e.what());
    }
    WriteModelFile(model, fit.file);
    std::cout << "      " << fit.BriefReport() << "\n";
    FitReportOptions report_options;
    report_options.output_dir = report_dir;
    const FitReportSummary fit_report = WriteFitReport(model, {session}, report_options);
    std::cout << "      " << fit_report.BriefReport() << "\n";
    report_page = fit_report.html_path;
  }
  std::cout << "[6/6] planning 永 with that model, writing it with the virtual robot, comparing "
               "with the target\n";
  PlanRequest request;
  request.text = "永";
  request.model_path = model;
  PlanJobOptions plan_options;
  plan_options.check.robot_brush = args.brush;
  plan_options.output = (fs::path(args.out_dir) / "yong-plan.h5").string();
  plan_options.replace = true;
  fs::remove(plan_options.output, error);
  const PlanJobSummary yong = RunPlanJob(request, plan_options);
  const std::string yong_report = (fs::path(args.out_dir) / "yong-report").string();
  WritePlanReport(ReadPlanFile(yong.plan_file), yong.plan_file, yong_report);
  std::cout << "      simulated (model footprints): " << yong.simulated.BriefReport() << "\n";
  if (yong.written) {
    std::cout << "      written by the virtual robot: " << yong.written->BriefReport() << "\n";
  }
  std::cout << "      wrote " << yong.plan_file << " and " << yong_report << "/index.html\n";
  std::cout << "demo output in " << args.out_dir << ": " << fs::path(session).filename().string()
            << ", photos/sheet-*.jpg, photos/truth.csv, demo-model.h5, fit-report/, yong-plan.h5, yong-report/\n";
  std::cout << "fit report: " << report_page << "\n";
  std::cout << "review and correct its footprints in a browser: brushlab review " << session << "\n";
}

}  // namespace

void RegisterDemoCommand(CLI::App& app) {
  auto args = std::make_shared<DemoArgs>();
  CLI::App* demo = app.add_subcommand(
      "demo", "Run the lab's whole job on the virtual robot and leave the results in a folder.");
  demo->add_option("--out", args->out_dir, "Output folder (the demo replaces its own files there).")
      ->capture_default_str();
  demo->add_option("--brush", args->brush, "The virtual robot's brush: fresh, worn, or a JSON file.")
      ->capture_default_str();
  demo->add_option("--time-scale", args->time_scale,
                   "Simulated robot time: 1 = real time (about an hour), 0 = instant.")
      ->capture_default_str();
  demo->add_option("--width-px", args->photo.width_px, "Photo width.")->capture_default_str();
  demo->add_option("--height-px", args->photo.height_px, "Photo height.")->capture_default_str();
  demo->add_option("--sheet-placement", args->sheet_placements,
                   "DX,DY,DEG: the virtual robot's sheets laid off and turned (as robot sim "
                   "--sheet-placement; once for all sheets or once per sheet).");
  demo->add_option("--repeatability", args->repeatability_mm,
                   "The virtual robot's repeatability, mm (as robot sim --repeatability).")
      ->capture_default_str();
  demo->add_option("--registration-marks", args->registration_marks,
                   "1: the plan's registration marks (the footprint frame from the registered tool "
                   "path); 0: none, as sessions planned before them.")
      ->capture_default_str();
  demo->footer(
      "Examples:\n  brushlab demo --out /tmp/brushlab-demo\n  brushlab demo --brush worn\n"
      "  brushlab demo --registration-marks 0   # as a session planned without marks\n"
      "  brushlab demo --sheet-placement 1.2,-0.8,0.4 --repeatability 0.02 --brush bent.json");
  demo->callback([args] { RunDemo(*args); });
}

}  // namespace brushlab::cli
