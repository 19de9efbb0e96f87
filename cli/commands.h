#pragma once

// The subcommands of `brushlab`, one Register* per area. Each adds its
// subcommands to the app and runs them through the libraries; no algorithm
// lives in the CLI.

#include <CLI/CLI.hpp>

namespace brushlab::cli {

void RegisterDatasetCommands(CLI::App& app);  // session new, dataset info/validate/schema
void RegisterDemoCommand(CLI::App& app);      // demo
void RegisterAcquireCommands(CLI::App& app);  // acquire export
void RegisterModelCommands(CLI::App& app);    // fit, model show/predict
// acquire run, robot sim; after RegisterAcquireCommands (it adds to `acquire`).
void RegisterRobotCommands(CLI::App& app);
// calibrate, calibrate evaluate, correct, report calibration.
void RegisterCalibrateCommands(CLI::App& app);
// `calibrate benchmark` (cli/calibrate_benchmark.cc), under `calibrate`.
void AddCalibrateBenchmark(CLI::App* calibrate);
void RegisterReviewCommand(CLI::App& app);  // review
// camera board, camera calibrate (cli/camera_commands.cc).
void RegisterCameraCommands(CLI::App& app);
// `robot sim` and `robot evaluate` (cli/robot_sim_command.cc,
// cli/robot_evaluate_command.cc), under `robot`.
void AddRobotSimCommand(CLI::App* robot);
void AddRobotEvaluateCommand(CLI::App* robot);
// plan, report plan (cli/plan_commands.cc), plan evaluate.
void RegisterPlanCommands(CLI::App& app);
// `plan evaluate` (cli/plan_evaluate_command.cc), under `plan`.
void AddPlanEvaluateCommand(CLI::App* plan);
// `plan evaluate-offset` (cli/plan_offset_command.cc), under `plan`.
void AddPlanOffsetEvaluateCommand(CLI::App* plan);
void RegisterReportCommands(CLI::App& app);  // report fit
// assess, assess evaluate (cli/assess_command.cc).
void RegisterAssessCommand(CLI::App& app);
// plan refine (cli/refine_command.cc); after RegisterPlanCommands.
void RegisterRefineCommand(CLI::App& app);

// Thrown by a command to end with an exit code without an error message
// (e.g. `dataset validate` found problems and has printed them).
struct ExitCode {
  int code;
};

}  // namespace brushlab::cli
