// fit, model show, model predict.

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "cli/commands.h"
#include "datasets/brushlab_file.h"
#include "datasets/error.h"
#include "datasets/model_file.h"
#include "datasets/provenance.h"
#include "modeling/footprint_model.h"
#include "modeling/model_io.h"
#include "modeling/model_selection.h"
#include "modeling/model_summary.h"
#include "modeling/outlier_review.h"
#include "modeling/prediction_io.h"
#include "modeling/robust_fit.h"
#include "modeling/session_fit.h"
#include "modeling/training_set.h"

namespace brushlab::cli {
namespace {

struct FitArgs {
  std::vector<std::string> inputs;
  std::string output;
  std::string order = "3,3";
  int cv_folds = 0;
  std::string cv_method = "kfold";
  std::string robust = "none";
  bool strict = false;
  bool pool_grids = false;
  bool force = false;
  bool flag_outliers = false;
  bool accept_changed = false;
  bool offset_at_model_order = false;
  bool offset_from_width_line = false;
  std::string notes;
};

// "M,N" -> (M, N).
std::pair<int, int> ParseOrder(const std::string& text) {
  int m = -1, n = -1;
  char comma = 0, extra = 0;
  std::istringstream in(text);
  if (!(in >> m >> comma >> n) || comma != ',' || (in >> extra) || m < 0 || n < 0 || m > 20 ||
      n > 20) {
    throw Error("--order '" + text + "': expected M,N (e.g. 3,3) with 0 <= M, N <= 20, or auto");
  }
  return {m, n};
}

void RunFit(const FitArgs& args) {
  namespace fs = std::filesystem;
  if (!args.force && fs::exists(args.output)) {
    throw Error(args.output + ": exists; choose another name or pass --force to replace it");
  }
  // Before the fit's work: --force replaces a model, never a session.
  if (fs::exists(args.output)) RefuseToReplaceOtherKind(args.output, "brushlab.model");
  const bool auto_order = args.order == "auto";
  std::pair<int, int> order{3, 3};
  if (!auto_order) order = ParseOrder(args.order);
  const RobustLoss loss = StringToRobustLoss(args.robust);
  if (args.flag_outliers && loss == RobustLoss::kNone) {
    throw CLI::ValidationError("--flag-outliers", "needs a robust fit (--robust huber or cauchy)");
  }
  CrossValidationOptions cv_options;
  cv_options.method = StringToCrossValidationMethod(args.cv_method);
  cv_options.folds = args.cv_folds > 0 ? args.cv_folds : 5;
  cv_options.Check();

  const std::vector<std::string> paths = ExpandSessionPaths(args.inputs);
  const bool terminal = ::isatty(STDERR_FILENO) != 0;
  TrainingSetOptions options;
  options.strict_brush = args.strict;
  options.strict_grid = !args.pool_grids;
  options.accept_changed_content = args.accept_changed;
  const TrainingSet set = ReadTrainingSet(
      paths, options, [&](std::size_t done, std::size_t total, const std::string& path) {
        if (!terminal) return;
        std::cerr << "\r[" << done << "/" << total << "] " << fs::path(path).filename().string()
                  << "\033[K" << std::flush;
        if (done == total) std::cerr << "\n";
      });
  for (const std::string& w : set.warnings) std::cerr << "brushlab: warning: " << w << "\n";
  for (const std::string& f : set.folded_journals) std::cout << f << "\n";
  for (const std::string& c : set.changed_content_accepted) {
    std::cerr << "brushlab: warning: " << c << " (--accept-changed; recorded in the model)\n";
  }
  std::cout << "read " << set.sessions.size() << " session(s): " << set.data.size()
            << " footprints used, " << set.rejected << " rejected, " << set.missing
            << " missing\n";

  SessionFitOptions fit_options;
  fit_options.order_d = order.first;
  fit_options.order_theta = order.second;
  fit_options.auto_order = auto_order;
  fit_options.cross_validate =
      args.cv_folds > 0 || cv_options.method == CrossValidationMethod::kLeaveOneSessionOut;
  fit_options.cv = cv_options;
  fit_options.loss = loss;
  fit_options.offset.enabled = !args.offset_at_model_order;
  if (args.offset_from_width_line) fit_options.offset.centre = OffsetCentre::kWidthLine;
  fit_options.notes = args.notes;
  SessionFit fit = FitTrainingSet(set, fit_options);
  if (fit.cv) std::cout << fit.cv->BriefReport() << "\n";
  ModelFileData& file = fit.file;
  const RobustFitSummary& robust = fit.robust;
  const bool flag = args.flag_outliers && !robust.outliers.empty();
  if (flag) file.model_id = NewUuid();
  // The model first: a review request names a model that exists, whatever
  // fails later.
  WriteModelFile(args.output, file, args.force);
  if (flag) {
    // The sessions change (a review request each): the model then records
    // the versions that hold the requests (their footprints are the ones it
    // was fitted on).
    SessionWriterOptions writer_options;
    writer_options.accept_changed_content = args.accept_changed;
    for (const FlaggedSession& f : FlagOutliersForReview(paths, robust.outliers, &file, writer_options)) {
      std::cout << f.path << ": " << f.outliers << " outlier(s) sent back to review ("
                << f.added << " new request(s) in /footprints/review_requests)\n";
    }
    WriteModelFile(args.output, file, /*replace=*/true);
  }

  std::cout << fit.BriefReport() << "\n";
  if (loss != RobustLoss::kNone) std::cout << FormatOutliers(file);
  std::cout << "wrote " << args.output << "\n";
}

void RunModelShow(const std::string& path) { std::cout << FormatModelFile(path, ReadModelFile(path)); }

std::pair<double, double> ParsePoint(const std::string& text) {
  double d = 0, t = 0;
  char comma = 0, extra = 0;
  std::istringstream in(text);
  if (!(in >> d >> comma >> t) || comma != ',' || (in >> extra) || !std::isfinite(d) ||
      !std::isfinite(t)) {
    throw Error("--at '" + text + "': expected PRESSURE_MM,INCLINATION_DEG (e.g. 5,20)");
  }
  return {d, t};
}

void RunModelPredict(const std::string& model_path, const std::vector<std::string>& at,
                     const std::string& points_path, const std::string& output) {
  if (at.empty() == points_path.empty()) throw Error("model predict: give either --at or --points");
  if (!points_path.empty() && output.empty()) throw Error("model predict: --points needs -o OUT.csv");
  const FootprintModel model = ModelFromFileData(ReadModelFile(model_path));
  PredictionPoints points;
  if (!at.empty()) {
    for (const std::string& a : at) {
      const auto [d, t] = ParsePoint(a);
      points.pressure_mm.push_back(d);
      points.inclination_deg.push_back(t);
    }
  } else {
    points = ReadPredictionPointsCsv(points_path);
  }
  EvaluateOptions options;
  options.derivatives = false;
  options.standard_errors = model.HasStandardErrors() && !at.empty();
  const ModelPrediction p = model.Evaluate(points.pressure_mm, points.inclination_deg, options);
  if (!at.empty()) {
    std::cout << FormatPredictions(points, p, options.standard_errors);
    return;
  }
  WritePredictionsCsv(output, points, p);
  std::cout << "wrote " << points.pressure_mm.size() << " predictions to " << output;
  if (p.NumOutOfRange() > 0) {
    std::cout << " (" << p.NumOutOfRange() << " outside the training range: extrapolated)";
  }
  std::cout << "\n";
}

}  // namespace

void RegisterModelCommands(CLI::App& app) {
  auto args = std::make_shared<FitArgs>();
  CLI::App* fit = app.add_subcommand(
      "fit", "Fit a footprint model from the final footprints of one or many sessions.");
  fit->add_option("SESSION_OR_DIR", args->inputs,
                  "Session files, or folders: every session file under them.")
      ->required();
  fit->add_option("-o,--output", args->output, "The model file to write.")->required();
  fit->add_option("--order", args->order,
                  "Orders M,N of pressure and inclination, or 'auto' (cross-validation: the "
                  "smallest order within one standard error of the best).")
      ->capture_default_str();
  fit->add_option("--cv", args->cv_folds,
                  "Cross-validate orders (1,1)..(5,5) with this many folds and store the curve "
                  "(with --order auto: default 5).");
  fit->add_option("--cv-method", args->cv_method, "kfold or loso (leave one session out).")
      ->capture_default_str();
  fit->add_option("--robust", args->robust, "none, huber or cauchy (Ceres; lists outliers).")
      ->capture_default_str();
  fit->add_flag("--offset-at-model-order", args->offset_at_model_order,
                "Fit the sideways offset (the centre of vertices 3 and 7) at the model's orders "
                "like every coordinate (by default at the orders cross-validation of the "
                "footprints' centres supports, at most the model's).");
  fit->add_flag("--offset-from-width-line", args->offset_from_width_line,
                "Take each footprint's centre across as the midpoint of vertices 3 and 7 alone (by "
                "default from the whole footprint: u1, u5 and the three pairs' midpoints, weighted by "
                "their scatter, each one's departure from it fitted at its own orders).");
  fit->add_flag("--strict", args->strict,
                "A session with another brush than the first is an error (otherwise a warning).");
  fit->add_flag("--pool-grids", args->pool_grids,
                "Fit sessions of different grids together over (d, theta), with a warning "
                "(without it, a session whose grid differs from the first's is an error).");
  fit->add_flag("--flag-outliers", args->flag_outliers,
                "With --robust: send each outlier back to review (a request in its session's "
                "/footprints/review_requests; no footprint is changed).");
  fit->add_flag("--force", args->force, "Replace MODEL if it exists and is a model file (atomically).");
  fit->add_flag("--accept-changed", args->accept_changed,
                "Fit on sessions whose data no longer match their content hash (changed outside "
                "brushlab) as they are, instead of refusing them; the model records it.");
  fit->add_option("--notes", args->notes, "Free text kept in the model.");
  fit->footer(
      "Examples:\n"
      "  brushlab fit s.h5 -o model.h5                        # order 3,3, least squares\n"
      "  brushlab fit archive/ -o model.h5 --order auto       # CV picks the order\n"
      "  brushlab fit archive/ -o model.h5 --robust cauchy --flag-outliers\n"
      "  brushlab report fit model.h5 -o report/              # the fit-error report");
  fit->callback([args] { RunFit(*args); });

  CLI::App* model = app.add_subcommand("model", "Inspect and use model files.");
  model->require_subcommand(1);
  auto show_file = std::make_shared<std::string>();
  CLI::App* show = model->add_subcommand("show", "Orders, training set and fit figures.");
  show->add_option("MODEL", *show_file, "A model file.")->required();
  show->footer("Example:\n  brushlab model show model.h5");
  show->callback([show_file] { RunModelShow(*show_file); });

  struct PredictArgs {
    std::string model;
    std::vector<std::string> at;
    std::string points;
    std::string output;
  };
  auto predict_args = std::make_shared<PredictArgs>();
  CLI::App* predict = model->add_subcommand(
      "predict", "The 8 predicted vertices at (d, theta): --at D,THETA or --points IN.csv.");
  predict->add_option("MODEL", predict_args->model, "A model file.")->required();
  predict->add_option("--at", predict_args->at, "PRESSURE_MM,INCLINATION_DEG (repeatable).");
  predict->add_option("--points", predict_args->points,
                      "CSV with columns pressure_mm, inclination_deg.");
  predict->add_option("-o,--output", predict_args->output,
                      "CSV: pressure_mm, inclination_deg, u1_mm, v1_mm, ..., u8_mm, v8_mm.");
  predict->footer(
      "Examples:\n"
      "  brushlab model predict model.h5 --at 5,20 --at 8,30\n"
      "  brushlab model predict model.h5 --points in.csv -o out.csv");
  predict->callback([predict_args] {
    RunModelPredict(predict_args->model, predict_args->at, predict_args->points,
                    predict_args->output);
  });
}

}  // namespace brushlab::cli
