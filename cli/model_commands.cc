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
#include "modeling/sideways_offset.h"
#include "modeling/model_selection.h"
#include "modeling/outlier_review.h"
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
    for (const FlaggedSession& f : RequestReviewOfOutliers(paths, robust.outliers, file.model_id, writer_options)) {
      for (std::size_t s = 0; s < paths.size(); ++s) {
        if (paths[s] == f.path) file.training[s].content_sha256 = f.content_sha256;
      }
      std::cout << f.path << ": " << f.outliers << " outlier(s) sent back to review ("
                << f.added << " new request(s) in /footprints/review_requests)\n";
    }
    WriteModelFile(args.output, file, /*replace=*/true);
  }

  std::cout << fit.BriefReport() << "\n";
  if (loss != RobustLoss::kNone) {
    for (const auto& o : file.outliers) {
      std::cout << "  outlier: session " << o.session_id << " stroke " << o.stroke << ": RMS "
                << std::setprecision(3) << o.rms_residual_mm << " mm (" << o.standardized
                << " sigma)\n";
    }
  }
  std::cout << "wrote " << args.output << "\n";
}

void RunModelShow(const std::string& path) {
  const ModelFileData m = ReadModelFile(path);
  std::ostringstream out;
  out << std::fixed;
  out << path << ": brushlab model " << m.model_id << "\n";
  out << "  created " << m.created_utc << " by " << m.software_version << "\n";
  out << "  brush: " << (m.brush.empty() ? "(not given)" : m.brush) << "\n";
  out << "  orders (d, theta): (" << m.order_d << ", " << m.order_theta << "), " << m.num_terms()
      << " terms, fitted by " << m.fit_method << "\n";
  out << std::setprecision(3) << "  training range: pressure " << m.pressure_min_mm << ".."
      << m.pressure_max_mm << " mm, inclination " << m.inclination_min_deg << ".."
      << m.inclination_max_deg << " deg\n";
  out << "  fit: " << m.footprints << " footprints, rank " << m.rank << ", condition "
      << std::setprecision(1) << m.condition_number << "\n";
  out << "  " << ModelSidewaysOffsetOverRange(ModelFromFileData(m)).BriefReport() << "\n";
  const auto& names = ModelCoordinateNames();
  out << std::setprecision(4) << "  RMS residual (mm):";
  for (std::size_t c = 0; c < m.rms_mm.size(); ++c) {
    out << (c % 8 == 0 ? "\n    " : " ") << names[c] << "=" << m.rms_mm[c];
  }
  out << "\n";
  if (!m.sigma_mm.empty()) {
    out << "  residual sigma (mm):";
    for (std::size_t c = 0; c < m.sigma_mm.size(); ++c) {
      out << (c % 8 == 0 ? "\n    " : " ") << names[c] << "=" << m.sigma_mm[c];
    }
    out << "\n";
  }
  out << "  training set: " << m.training.size() << " session(s)\n";
  if (!m.changed_content_accepted.empty()) {
    out << "  fitted on sessions changed outside brushlab (--accept-changed):\n    " << m.changed_content_accepted
        << "\n";
  }
  for (const TrainingSession& s : m.training) {
    out << "    " << s.session_id << "  " << s.file_name << "  " << s.footprints
        << " footprints  sha256 " << s.content_sha256.substr(0, 16) << "\n";
  }
  if (!m.cross_validation.empty()) {
    out << "  cross-validation (" << m.cv_method << ", " << m.cv_folds
        << " folds): RMS held-out error, mm\n";
    for (const auto& row : m.cross_validation) {
      out << "    (" << row.order_d << ", " << row.order_theta << ")  " << row.rms_mm << " ± "
          << row.standard_error_mm
          << ((row.order_d == m.order_d && row.order_theta == m.order_theta) ? "  <- fitted" : "")
          << "\n";
    }
  }
  if (!m.outliers.empty()) {
    out << "  outliers: " << m.outliers.size() << "\n";
    for (const auto& o : m.outliers) {
      out << "    session " << o.session_id << " stroke " << o.stroke << ": RMS "
          << o.rms_residual_mm << " mm (" << std::setprecision(1) << o.standardized
          << " sigma)\n" << std::setprecision(4);
    }
  }
  std::cout << out.str();
}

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

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) {
    while (!field.empty() && (field.back() == '\r' || field.back() == ' ')) field.pop_back();
    while (!field.empty() && field.front() == ' ') field.erase(field.begin());
    fields.push_back(field);
  }
  return fields;
}

void ReadPointsCsv(const std::string& path, std::vector<double>* d, std::vector<double>* t) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open");
  std::string line;
  if (!std::getline(in, line)) throw Error(path + ": empty; expected a header line");
  const std::vector<std::string> header = SplitCsv(line);
  int col_d = -1, col_t = -1;
  for (std::size_t i = 0; i < header.size(); ++i) {
    if (header[i] == "pressure_mm") col_d = static_cast<int>(i);
    if (header[i] == "inclination_deg") col_t = static_cast<int>(i);
  }
  if (col_d < 0 || col_t < 0) {
    throw Error(path + ": line 1: needs columns pressure_mm and inclination_deg");
  }
  int number = 1;
  while (std::getline(in, line)) {
    ++number;
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> fields = SplitCsv(line);
    auto value = [&](int col) {
      if (static_cast<std::size_t>(col) >= fields.size()) {
        throw Error(path + ": line " + std::to_string(number) + ": too few columns");
      }
      std::size_t used = 0;
      double v = 0;
      try {
        v = std::stod(fields[static_cast<std::size_t>(col)], &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used == 0 || used != fields[static_cast<std::size_t>(col)].size() || !std::isfinite(v)) {
        throw Error(path + ": line " + std::to_string(number) + ": '" +
                    fields[static_cast<std::size_t>(col)] + "' is not a finite number");
      }
      return v;
    };
    d->push_back(value(col_d));
    t->push_back(value(col_t));
  }
}

void RunModelPredict(const std::string& model_path, const std::vector<std::string>& at,
                     const std::string& points, const std::string& output) {
  if (at.empty() == points.empty()) throw Error("model predict: give either --at or --points");
  if (!points.empty() && output.empty()) throw Error("model predict: --points needs -o OUT.csv");
  const FootprintModel model = ModelFromFileData(ReadModelFile(model_path));
  std::vector<double> d, t;
  if (!at.empty()) {
    for (const std::string& a : at) {
      const auto [pd, pt] = ParsePoint(a);
      d.push_back(pd);
      t.push_back(pt);
    }
  } else {
    ReadPointsCsv(points, &d, &t);
  }
  EvaluateOptions options;
  options.derivatives = false;
  options.standard_errors = model.HasStandardErrors() && !at.empty();
  const ModelPrediction p = model.Evaluate(d, t, options);
  if (!at.empty()) {
    std::ostringstream out;
    out << std::fixed << std::setprecision(4);
    for (std::size_t k = 0; k < d.size(); ++k) {
      out << "d = " << d[k] << " mm, theta = " << t[k] << " deg"
          << (p.out_of_range[k] ? "  (outside the training range: extrapolated)" : "") << "\n";
      out << "  vertex    u_mm      v_mm" << (options.standard_errors ? "   se_u_mm  se_v_mm" : "")
          << "\n";
      for (int v = 0; v < 8; ++v) {
        const Eigen::Index row = static_cast<Eigen::Index>(k);
        out << "  " << v + 1 << "  " << std::setw(9) << p.coordinates_mm(row, 2 * v) << " "
            << std::setw(9) << p.coordinates_mm(row, 2 * v + 1);
        if (options.standard_errors) {
          out << "  " << std::setw(8) << p.standard_error_mm(row, 2 * v) << " " << std::setw(8)
              << p.standard_error_mm(row, 2 * v + 1);
        }
        out << "\n";
      }
    }
    std::cout << out.str();
    return;
  }
  // Written beside the target and renamed: never a half-written OUT.csv.
  const std::string temporary = output + ".partial";
  {
    std::ofstream out(temporary);
    if (!out) throw Error(output + ": cannot write");
    out << "pressure_mm,inclination_deg";
    for (const std::string& name : ModelCoordinateNames()) out << "," << name;
    out << "\n" << std::setprecision(10);
    for (std::size_t k = 0; k < d.size(); ++k) {
      out << d[k] << "," << t[k];
      for (int c = 0; c < 16; ++c) out << "," << p.coordinates_mm(static_cast<Eigen::Index>(k), c);
      out << "\n";
    }
    out.flush();
    if (!out) {
      std::filesystem::remove(temporary);
      throw Error(output + ": write failed");
    }
  }
  std::filesystem::rename(temporary, output);
  std::cout << "wrote " << d.size() << " predictions to " << output;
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
