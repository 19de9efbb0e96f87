// report fit, report calibration.

#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <memory>

#include "calibration/calibrate_session.h"
#include "cli/commands.h"
#include "datasets/error.h"
#include "reports/calibration_report.h"
#include "reports/fit_report.h"

namespace brushlab::cli {
namespace {

struct ReportFitArgs {
  std::string model;
  std::vector<std::string> sessions;
  FitReportOptions options;
};

void RunReportFit(const ReportFitArgs& args) {
  const bool terminal = ::isatty(STDERR_FILENO) != 0;
  const FitReportSummary s = WriteFitReport(
      args.model, args.sessions, args.options,
      [&](std::size_t done, std::size_t total, const std::string& path) {
        if (!terminal) return;
        std::cerr << "\r[" << done << "/" << total << "] "
                  << std::filesystem::path(path).filename().string() << "\033[K" << std::flush;
        if (done == total) std::cerr << "\n";
      });
  for (const std::string& w : s.warnings) std::cerr << "brushlab: warning: " << w << "\n";
  std::cout << s.BriefReport() << "\n";
  std::cout << "wrote " << s.html_path << ", " << s.summary_path << ", " << s.residuals_path;
  if (!s.pdf_path.empty()) std::cout << ", " << s.pdf_path;
  std::cout << "\n";
}

struct ReportCalibrationArgs {
  std::string session;
  CalibrationReportOptions options;
  bool no_thumbnails = false;
};

void RunReportCalibration(ReportCalibrationArgs& args) {
  if (args.options.output_dir.empty()) {
    if (args.options.pdf) throw Error("--pdf needs a report folder (-o DIR)");
    std::cout << FormatCalibrationReport(args.session);
    return;
  }
  args.options.thumbnails = !args.no_thumbnails;
  const CalibrationReportSummary s = WriteCalibrationReport(args.session, args.options);
  for (const std::string& w : s.warnings) std::cerr << "brushlab: note: " << w << "\n";
  std::cout << s.BriefReport() << "\n";
  std::cout << "wrote " << s.html_path << ", " << s.summary_path;
  if (!s.pdf_path.empty()) std::cout << ", " << s.pdf_path;
  std::cout << "\n";
}

}  // namespace

void RegisterReportCommands(CLI::App& app) {
  CLI::App* report = nullptr;
  for (CLI::App* sub : app.get_subcommands([](CLI::App* a) { return a->get_name() == "report"; })) {
    report = sub;
  }
  if (report == nullptr) {
    report = app.add_subcommand("report", "Reports a person reads.");
    report->require_subcommand(1);
  }
  auto args = std::make_shared<ReportFitArgs>();
  CLI::App* fit = report->add_subcommand(
      "fit", "Fit-error report of a model: a self-contained HTML page with SVG figures, "
             "summary.json and residuals.csv.");
  fit->add_option("MODEL", args->model, "A model file.")->required();
  fit->add_option("SESSION_OR_DIR", args->sessions,
                  "Sessions to compare the model with (default: its training sessions, found by "
                  "id under the model file's folder); sessions not trained on are held-out data.");
  fit->add_option("-o,--output", args->options.output_dir,
                  "Report folder: index.html, summary.json, residuals.csv (report.pdf).")
      ->required();
  fit->add_flag("--pdf", args->options.pdf, "Also print the page to report.pdf (headless Chromium).");
  fit->add_option("--chromium", args->options.chromium,
                  "The Chromium to print with (default: $BRUSHLAB_CHROMIUM or chromium on PATH).");
  fit->add_option("--family-inclination", args->options.family_inclination_deg,
                  "Inclination (deg) of the footprint family over pressure (default: mid-range).");
  fit->add_option("--family-pressure", args->options.family_pressure_mm,
                  "Pressure (mm) of the footprint family over inclination (default: mid-range).");
  fit->add_option("--family-size", args->options.family_size, "Footprints per family.")
      ->capture_default_str();
  fit->add_flag("--strict", args->options.strict,
                "Sessions with another brush or grid than the first are an error.");
  fit->footer(
      "Examples:\n"
      "  brushlab report fit model.h5 -o report/            # against its training sessions\n"
      "  brushlab report fit model.h5 new.h5 -o held-out/   # against a session it never saw\n"
      "  brushlab report fit model.h5 -o report/ --pdf      # and report/report.pdf");
  fit->callback([args] { RunReportFit(*args); });

  auto cal = std::make_shared<ReportCalibrationArgs>();
  CLI::App* calibration = report->add_subcommand(
      "calibration",
      "Calibration report of a session: with -o, a self-contained HTML page with SVG figures "
      "(marker residuals per sheet, the grid by quality and flags, thumbnails of the flagged and "
      "missing footprints, dwell-position corrections, yield) and summary.json; without, as text.");
  calibration->add_option("SESSION", cal->session, "A calibrated session file.")->required();
  calibration->add_option("-o,--output", cal->options.output_dir,
                          "Report folder: index.html, summary.json (report.pdf); new, or holding "
                          "only an earlier report. Without it the report is printed as text.");
  calibration->add_flag("--pdf", cal->options.pdf, "Also print the page to report.pdf (headless Chromium).");
  calibration->add_option("--chromium", cal->options.chromium,
                          "The Chromium to print with (default: $BRUSHLAB_CHROMIUM or chromium on PATH).");
  calibration->add_flag("--no-thumbnails", cal->no_thumbnails,
                        "No thumbnails (a sheet calibrated with --no-top-view is then no error).");
  calibration->footer(
      "Examples:\n"
      "  brushlab report calibration s.h5                 # as text: homography, quality, what to review\n"
      "  brushlab report calibration s.h5 -o cal-report/  # the page: cal-report/index.html\n"
      "  brushlab report calibration s.h5 -o cal-report/ --pdf");
  calibration->callback([cal] { RunReportCalibration(*cal); });
}

}  // namespace brushlab::cli
