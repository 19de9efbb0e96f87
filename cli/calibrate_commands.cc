// calibrate (one photo or a folder), calibrate evaluate, correct.

#include <iomanip>
#include <iostream>
#include <memory>

#include "calibration/calibrate_session.h"
#include "calibration/corrections.h"
#include "cli/commands.h"
#include "datasets/error.h"
#include "datasets/session.h"

namespace brushlab::cli {
namespace {

struct CalibrateArgs {
  std::string session;
  int sheet = -1;
  std::string image;
  std::string all_dir;
  std::string camera_file;
  CalibrateOptions options;
  bool no_top_view = false;
  bool no_lens_fit = false;
  bool accept_changed = false;
  bool timing = false;
};

void RunCalibrate(CalibrateArgs& args) {
  if (args.all_dir.empty() == args.image.empty()) {
    throw Error("give either --sheet K --image PHOTO or --all DIR");
  }
  if (!args.image.empty() && args.sheet < 0) throw Error("--image needs --sheet K");
  args.options.write_top_view = !args.no_top_view;
  args.options.homography.lens.self_calibrate = !args.no_lens_fit;
  if (!args.camera_file.empty()) args.options.homography.camera = ReadCameraFile(args.camera_file);
  std::vector<std::pair<int, std::string>> photos;
  if (!args.image.empty()) {
    photos.emplace_back(args.sheet, args.image);
  } else {
    photos = FindSheetPhotos(args.all_dir);
  }
  double total = 0;
  const std::vector<SheetCalibrationSummary> sheets = CalibrateSessionPhotos(
      args.session, SessionWriterOptions{args.accept_changed}, photos, args.options, [&](const SheetCalibrationSummary& s) {
        std::cout << s.BriefReport() << std::endl;
        total += s.total_s;
      });
  std::cout << std::fixed << std::setprecision(3) << photos.size() << " photos calibrated in "
            << total << " s\n";
  if (args.timing) std::cout << FormatCalibrationTiming(sheets, CurrentProcessUsage());
}

struct EvaluateArgs {
  std::string session;
  std::string truth;
  double bad_mm = 0.5;
};

void RunEvaluate(const EvaluateArgs& args) {
  const EvaluationSummary s = EvaluateAgainstTruth(args.session, args.truth, args.bad_mm);
  std::cout << s.BriefReport() << "\n";
  std::cout << s.footprints.SilentBadReport();
}

struct CorrectArgs {
  std::string session;
  std::string apply;
  std::string operator_name = "operator";
  bool accept_changed = false;
};

void RunCorrect(const CorrectArgs& args) {
  const std::vector<Correction> corrections = ReadCorrectionsCsv(args.apply);
  SessionWriter writer(args.session, SessionWriterOptions{args.accept_changed});
  CorrectionSummary summary;
  const bool written = writer.Commit(
      [&](h5::File& file) { summary = ApplyCorrections(file, corrections, args.operator_name); }, IfUnchanged::kSkip);
  std::cout << summary.BriefReport() << (written ? "" : "; nothing changed: the session was left as it was") << "\n";
}

}  // namespace

void RegisterCalibrateCommands(CLI::App& app) {
  auto args = std::make_shared<CalibrateArgs>();
  CLI::App* calibrate = app.add_subcommand(
      "calibrate", "Homography and automatic footprints from sheet photos, into the session.");
  calibrate->add_option("SESSION", args->session, "The session file.");
  calibrate->add_option("--sheet", args->sheet, "The sheet the photo shows (with --image).");
  calibrate->add_option("--image", args->image, "A photo (PNG, JPEG, TIFF) of sheet --sheet.");
  calibrate->add_option("--all", args->all_dir, "A folder of photos named sheet-K.jpg/.png/.tif.");
  calibrate->add_option("--top-view-px-per-mm", args->options.top_view.px_per_mm,
                        "Resolution of the stored top view.")
      ->capture_default_str();
  calibrate->add_flag("--no-top-view", args->no_top_view, "Do not store the rectified top view.");
  calibrate->add_option("--camera", args->camera_file,
                        "A camera file (brushlab camera calibrate): its lens is taken out of "
                        "the photos, none is fitted to the markers.");
  calibrate->add_flag("--no-lens-fit", args->no_lens_fit,
                      "Fit no lens to the markers (a plain homography) when no --camera is given; "
                      "by default a lens is kept only where the marker corners show one.");
  calibrate->add_flag("--timing", args->timing,
                      "Print where the time went (each stage's wall time, the extraction's parts in CPU "
                      "time) and the process's CPU time and peak memory against the decoded RGB photo.");
  calibrate->add_flag("--accept-changed", args->accept_changed,
                      "Work on a session whose data no longer match its content hash (changed "
                      "outside brushlab) as it is, instead of refusing it; recorded in the file.");
  calibrate->add_option("--max-rms-px", args->options.homography.max_rms_px,
                        "Largest acceptable homography reprojection RMS, px.")
      ->capture_default_str();
  calibrate->add_option("--max-pixels", args->options.decode.max_pixels,
                        "Refuse photos with more pixels than this.")
      ->capture_default_str();
  calibrate->add_flag("--across-from-plan", args->options.extraction.across_from_plan,
                      "Put the footprint frame's origin across the stroke on the planned path "
                      "instead of the stroke body's measured centre line (for a robot placed "
                      "exactly across: an asymmetric brush then keeps its offset).");
  calibrate->add_option("--repeatability-mm", args->options.registration.repeatability_prior_mm,
                        "The robot's repeatability across a stroke, mm, if known: pooled with the "
                        "scatter the registration marks show (and used alone when a sheet has too "
                        "few marks to show it); by default the figure the session recorded "
                        "(session new --robot-repeatability-mm), else the marks' own scatter.");
  calibrate->add_flag("!--registered-path-across", args->options.registration.across_origin.enabled,
                      "On a registered sheet, keep each footprint's origin across on the registered "
                      "tool path (by default it is moved towards the stroke's body by the robot's "
                      "scatter: the body shows where the robot truly drew).");
  calibrate->add_flag("!--no-refine-flagged", args->options.extraction.refine_flagged,
                      "Keep the outline tracing's irregular_outline flags as they are (by default "
                      "a flagged outline is refined by a model of its pixels and given back where "
                      "the model explains it all round).");
  calibrate->add_flag("--bridge-narrow-bands", args->options.extraction.outline.bridge_narrow_bands,
                      "Where the band of body beside a footprint is narrower than a few blurs "
                      "(behind its widest part), bridge the outline there by a cubic through the "
                      "outline measured either side, instead of the edge found in the band.");
  calibrate->footer(
      "Examples:\n"
      "  brushlab calibrate s.h5 --sheet 0 --image sheet-0.jpg\n"
      "  brushlab calibrate s.h5 --all photos/\n"
      "  brushlab calibrate s.h5 --all photos/ --camera camera.yaml\n"
      "  brushlab calibrate s.h5 --all photos/ --repeatability-mm 0.02   # the robot's known figure\n"
      "  brushlab calibrate s.h5 --sheet 0 --image sheet-0.jpg --timing   # stages, CPU, peak memory\n"
      "  brushlab calibrate evaluate s.h5 --truth photos/truth.csv");
  calibrate->callback([args, calibrate] {
    if (calibrate->get_subcommands().empty()) {
      if (args->session.empty()) throw CLI::RequiredError("SESSION");
      RunCalibrate(*args);
    }
  });

  auto eval = std::make_shared<EvaluateArgs>();
  CLI::App* evaluate = calibrate->add_subcommand(
      "evaluate", "Accuracy of the automatic footprints against the virtual robot's truth.csv.");
  evaluate->add_option("SESSION", eval->session, "The calibrated session file.")->required();
  evaluate->add_option("--truth", eval->truth, "truth.csv written with the photos.")->required();
  evaluate->add_option("--bad-mm", eval->bad_mm, "A footprint worse than this must be flagged.")
      ->capture_default_str();
  evaluate->callback([eval] { RunEvaluate(*eval); });
  AddCalibrateBenchmark(calibrate);

  auto corr = std::make_shared<CorrectArgs>();
  CLI::App* correct = app.add_subcommand(
      "correct", "Apply manual vertex corrections from a CSV file and rebuild /footprints/final.");
  correct->add_option("SESSION", corr->session, "The session file.")->required();
  correct->add_option("--apply", corr->apply,
                      "CSV with columns stroke,vertex,u_mm,v_mm,note (vertex 0 rejects).")
      ->required();
  correct->add_option("--operator", corr->operator_name, "Who corrects.")->capture_default_str();
  correct->add_flag("--accept-changed", corr->accept_changed,
                    "Work on a session whose data no longer match its content hash (changed outside "
                    "brushlab) as it is, instead of refusing it; recorded in the file.");
  correct->footer("Example:\n  brushlab correct s.h5 --apply fixes.csv --operator Lam");
  correct->callback([corr] { RunCorrect(*corr); });
}

}  // namespace brushlab::cli
