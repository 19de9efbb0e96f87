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
// plan, plan evaluate.
void RegisterPlanCommands(CLI::App& app);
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
