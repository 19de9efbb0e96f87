// brushlab: the command line of the calligraphy lab's workbench.
//
// Exit codes: 0 success, 1 a problem with the input or the run (one line on
// stderr saying what and where), 2 wrong usage.

#include <malloc.h>

#include <CLI/CLI.hpp>

#include <iostream>

#include "brushlab_version.h"
#include "cli/commands.h"
#include "datasets/error.h"
#include "datasets/hdf5_exit.h"

namespace {
// Errors are printed as one line, whatever a library below put in them.
std::string OneLine(std::string text) {
  for (char& c : text) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return text;
}
}  // namespace

int main(int argc, char** argv) {
  // Calibration works through many large per-stroke images: keep freed
  // blocks for reuse instead of handing each back to the kernel (and
  // faulting its pages in again for the next stroke).
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  // One arena for every thread: the extraction's second worker reuses the
  // blocks the marker detection freed instead of faulting in an arena of
  // its own (peak memory of a 24 MP sheet's calibration 179 -> 164 MB).
  mallopt(M_ARENA_MAX, 1);
  brushlab::h5::SkipHdf5CleanupAtExit();
  CLI::App app{"brushlab: footprint acquisition, calibration, modelling and trajectory planning "
               "for a robotic Chinese calligraphy lab."};
  app.set_version_flag("--version", std::string("brushlab ") + BRUSHLAB_VERSION);
  app.require_subcommand(1);
  app.footer(
      "Examples:\n"
      "  brushlab demo                                # the whole job on the virtual robot\n"
      "  brushlab session new s.h5 --operator Lam     # a session for the default grid\n"
      "  brushlab dataset info s.h5                   # what is in a file\n"
      "  brushlab dataset validate s.h5 model.h5      # check files, exit 1 on any problem\n"
      "  brushlab plan 永 --model model.h5 -o yong.h5  # trajectories for a character\n"
      "Run 'brushlab COMMAND --help' for a command's options.");
  brushlab::cli::RegisterDatasetCommands(app);
  brushlab::cli::RegisterAcquireCommands(app);
  brushlab::cli::RegisterRobotCommands(app);
  brushlab::cli::RegisterModelCommands(app);
  brushlab::cli::RegisterCalibrateCommands(app);
  brushlab::cli::RegisterCameraCommands(app);
  brushlab::cli::RegisterReviewCommand(app);
  brushlab::cli::RegisterReportCommands(app);
  brushlab::cli::RegisterDemoCommand(app);
  brushlab::cli::RegisterPlanCommands(app);
  brushlab::cli::RegisterAssessCommand(app);
  brushlab::cli::RegisterRefineCommand(app);

  // A command that does not exist is wrong usage, whatever follows it
  // (CLI11 would print the main help for `brushlab nosuchcommand --help`
  // and exit 0: a script could not tell).
  if (argc > 1 && argv[1][0] != '-' &&
      app.get_subcommands([&](CLI::App* a) { return a->check_name(argv[1]); }).empty()) {
    std::cerr << "brushlab: unknown command '" << argv[1] << "'\nRun 'brushlab --help' for the commands.\n";
    return 2;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << "brushlab: " << e.what() << "\nRun 'brushlab --help' for usage.\n";
    return 2;
  } catch (const brushlab::cli::ExitCode& e) {
    return e.code;
  } catch (const brushlab::Error& e) {
    std::cerr << "brushlab: error: " << OneLine(e.what()) << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "brushlab: internal error: " << OneLine(e.what()) << "\n";
    return 1;
  }
  return 0;
}
