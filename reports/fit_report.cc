#include "reports/fit_report.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <tuple>

#include "brushlab_version.h"
#include "datasets/error.h"
#include "datasets/file_transaction.h"
#include "datasets/h5.h"
#include "datasets/session.h"
#include "datasets/statistics.h"
#include "modeling/footprint_model.h"
#include "modeling/model_io.h"
#include "reports/html_page.h"
#include "reports/svg_plot.h"

namespace brushlab {
namespace {

namespace fs = std::filesystem;
using svg::Escape;
using svg::Number;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Everything the page, the summary and the CSV are made from.
struct ReportData {
  std::string model_path;
  ModelFileData model;
  FootprintModel fitted;
  TrainingSet set;
  std::vector<std::string> session_paths;
  // Per session of `set`: whether it is one of the model's training
  // sessions, and whether its content hash still matches the recorded one.
  std::vector<bool> in_training;
  std::vector<bool> hash_matches;
  ModelPrediction prediction;   // at the data's (d, θ), with standard errors
  CoordinateMatrix residual;    // measured - predicted, (N, 16)
  Eigen::MatrixXd distance;     // |measured - predicted| per vertex, (N, 8)
  std::vector<bool> outlier;    // per footprint: listed in the model's outliers
  // The heat maps' axes: distinct pressures and inclinations of the data.
  std::vector<double> pressures;
  std::vector<double> inclinations;
  // Per vertex: mean and max standard error of the predicted position at
  // the data's (d, θ), mm (NaN without covariance).
  std::vector<double> se_mean;
  std::vector<double> se_max;
  double family_inclination_deg = kNaN;
  double family_pressure_mm = kNaN;
  int family_size = 5;
  // Top of the error heat maps' shared colour scale, mm: the 99th
  // percentile of the cells, so that one blot does not turn every other
  // cell dark; cells above it saturate (their tooltips give the value).
  double error_colour_max_mm = 1.0;
  bool error_colour_saturates = false;
  FitReportSummary summary;
};

ErrorFigures Figures(const std::vector<double>& absolute) {
  ErrorFigures f;
  double ss = 0.0;
  for (double a : absolute) {
    ss += a * a;
    f.max_mm = std::max(f.max_mm, a);
  }
  f.rms_mm = absolute.empty() ? kNaN : std::sqrt(ss / static_cast<double>(absolute.size()));
  f.p95_mm = Percentile(absolute, 95.0);
  return f;
}

// Sorted distinct values (exact: plan values are set by the grid).
std::vector<double> Distinct(const std::vector<double>& values) {
  std::vector<double> v = values;
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
  return v;
}

std::size_t IndexOf(const std::vector<double>& sorted, double value) {
  return static_cast<std::size_t>(std::lower_bound(sorted.begin(), sorted.end(), value) -
                                  sorted.begin());
}

// The value of `sorted` nearest `target` (NaN: nearest the middle).
double Nearest(const std::vector<double>& sorted, double target) {
  if (sorted.empty()) return kNaN;
  if (!std::isfinite(target)) target = 0.5 * (sorted.front() + sorted.back());
  double best = sorted.front();
  for (double v : sorted) {
    if (std::abs(v - target) < std::abs(best - target)) best = v;
  }
  return best;
}

// `count` values of `sorted`, evenly spread, ends included.
std::vector<double> Spread(const std::vector<double>& sorted, int count) {
  if (static_cast<int>(sorted.size()) <= count) return sorted;
  std::vector<double> out;
  for (int k = 0; k < count; ++k) {
    const std::size_t i = static_cast<std::size_t>(
        std::lround(static_cast<double>(k) * static_cast<double>(sorted.size() - 1) /
                    static_cast<double>(count - 1)));
    if (out.empty() || out.back() != sorted[i]) out.push_back(sorted[i]);
  }
  return out;
}

std::string VertexName(int v) { return "vertex " + std::to_string(v + 1); }

// ---------------------------------------------------------------------------
// Computation

ReportData Compute(const std::string& model_path, const std::vector<std::string>& sessions,
                   const FitReportOptions& options, const TrainingProgress& progress) {
  ReportData r;
  r.model_path = model_path;
  r.model = ReadModelFile(model_path);
  r.fitted = ModelFromFileData(r.model);
  r.summary.sideways_offset = ModelSidewaysOffsetOverRange(r.fitted);
  r.session_paths = sessions.empty() ? FindTrainingSessions(model_path, r.model)
                                     : ExpandSessionPaths(sessions);
  TrainingSetOptions read;
  read.strict_brush = options.strict;
  read.strict_grid = options.strict;
  r.set = ReadTrainingSet(r.session_paths, read, progress);
  FitReportSummary& s = r.summary;
  s.warnings = r.set.warnings;
  s.grids_pooled = r.set.GridsDiffer();
  std::map<std::string, const TrainingSession*> training;
  for (const TrainingSession& t : r.model.training) training[t.session_id] = &t;
  for (const TrainingSession& session : r.set.sessions) {
    const auto it = training.find(session.session_id);
    r.in_training.push_back(it != training.end());
    const bool matches = it != training.end() &&
                         it->second->content_sha256 == session.content_sha256;
    r.hash_matches.push_back(matches);
    if (it == training.end()) {
      s.warnings.push_back(session.file_name + ": not in the model's training set (held-out "
                           "data: its errors are prediction errors)");
    } else if (!matches) {
      s.warnings.push_back(session.file_name + ": changed since the fit (content hash differs "
                           "from the one the model recorded)");
    }
  }
  if (!r.model.brush.empty() && !r.set.brush.empty() && r.model.brush != r.set.brush) {
    s.warnings.push_back("the sessions' brush '" + r.set.brush + "' differs from the model's '" +
                         r.model.brush + "'");
  }

  const FootprintData& data = r.set.data;
  const Eigen::Index n = static_cast<Eigen::Index>(data.size());
  EvaluateOptions evaluate;
  evaluate.derivatives = false;
  evaluate.standard_errors = true;
  r.prediction = r.fitted.Evaluate(data.pressure_mm, data.inclination_deg, evaluate);
  r.residual = data.coordinates_mm - r.prediction.coordinates_mm;
  r.distance.resize(n, 8);
  for (Eigen::Index k = 0; k < n; ++k) {
    for (int v = 0; v < 8; ++v) r.distance(k, v) = std::hypot(r.residual(k, 2 * v), r.residual(k, 2 * v + 1));
  }
  std::set<std::pair<std::string, std::int64_t>> outliers;
  for (const auto& o : r.model.outliers) outliers.emplace(o.session_id, o.stroke);
  r.outlier.resize(static_cast<std::size_t>(n));
  for (std::size_t k = 0; k < data.size(); ++k) {
    const std::string& id = r.set.sessions[static_cast<std::size_t>(data.session[k])].session_id;
    r.outlier[k] = outliers.count({id, data.stroke[k]}) > 0;
  }
  r.pressures = Distinct(data.pressure_mm);
  r.inclinations = Distinct(data.inclination_deg);
  {
    std::map<std::tuple<double, double, int>, std::pair<double, int>> cells;
    for (std::size_t k = 0; k < data.size(); ++k) {
      for (int v = 0; v < 8; ++v) {
        auto& c = cells[{data.pressure_mm[k], data.inclination_deg[k], v}];
        c.first += r.distance(static_cast<Eigen::Index>(k), v) * r.distance(static_cast<Eigen::Index>(k), v);
        c.second += 1;
      }
    }
    std::vector<double> rms;
    for (const auto& [key, c] : cells) rms.push_back(std::sqrt(c.first / c.second));
    const double top = Percentile(rms, 99.0);
    const double hi = rms.empty() ? 0.0 : *std::max_element(rms.begin(), rms.end());
    r.error_colour_max_mm = top > 0 ? top : 1e-9;
    r.error_colour_saturates = hi > top * (1 + 1e-9);
  }
  r.family_inclination_deg = options.family_inclination_deg;
  r.family_pressure_mm = options.family_pressure_mm;
  r.family_size = options.family_size;
  r.se_mean.assign(8, kNaN);
  r.se_max.assign(8, kNaN);
  if (r.fitted.HasStandardErrors() && n > 0) {
    const CoordinateMatrix& se = r.prediction.standard_error_mm;
    for (int v = 0; v < 8; ++v) {
      double sum = 0.0, worst = 0.0;
      for (Eigen::Index k = 0; k < n; ++k) {
        const double e = std::hypot(se(k, 2 * v), se(k, 2 * v + 1));
        sum += e;
        worst = std::max(worst, e);
      }
      r.se_mean[static_cast<std::size_t>(v)] = sum / static_cast<double>(n);
      r.se_max[static_cast<std::size_t>(v)] = worst;
    }
  }

  s.sessions = static_cast<std::int64_t>(r.set.sessions.size());
  s.footprints = n;
  s.out_of_range = static_cast<std::int64_t>(r.prediction.NumOutOfRange());
  s.total_rms_mm = std::sqrt(r.residual.squaredNorm() / static_cast<double>(16 * n));
  for (int c = 0; c < 16; ++c) {
    std::vector<double> a(static_cast<std::size_t>(n));
    for (Eigen::Index k = 0; k < n; ++k) a[static_cast<std::size_t>(k)] = std::abs(r.residual(k, c));
    s.coordinates.push_back(Figures(a));
  }
  for (int v = 0; v < 8; ++v) {
    std::vector<double> a(r.distance.col(v).data(), r.distance.col(v).data() + n);
    s.vertices.push_back(Figures(a));
  }
  if (s.grids_pooled) {
    s.warnings.push_back("sessions of different grids pooled: the heat maps show the union of "
                         "their (d, θ); cells without data are grey");
  }
  if (s.out_of_range > 0) {
    s.warnings.push_back(std::to_string(s.out_of_range) +
                         " footprint(s) outside the model's training range (extrapolated)");
  }
  return r;
}

// ---------------------------------------------------------------------------
// Figures

std::string ErrorHeatMap(const ReportData& r, int vertex) {
  const std::size_t nx = r.pressures.size(), ny = r.inclinations.size();
  std::vector<double> sum(nx * ny, 0.0), count(nx * ny, 0.0);
  const FootprintData& data = r.set.data;
  for (std::size_t k = 0; k < data.size(); ++k) {
    const std::size_t i = IndexOf(r.pressures, data.pressure_mm[k]);
    const std::size_t j = IndexOf(r.inclinations, data.inclination_deg[k]);
    const double d = r.distance(static_cast<Eigen::Index>(k), vertex);
    sum[j * nx + i] += d * d;
    count[j * nx + i] += 1.0;
  }
  svg::HeatMap map;
  map.title = VertexName(vertex) + ": RMS error";
  map.x_label = "d (mm)";
  map.y_label = "θ (deg)";
  map.value_label = "mm";
  map.saturates = r.error_colour_saturates;
  map.x = r.pressures;
  map.y = r.inclinations;
  map.values.resize(nx * ny);
  for (std::size_t c = 0; c < nx * ny; ++c) {
    map.values[c] = count[c] > 0 ? std::sqrt(sum[c] / count[c]) : kNaN;
  }
  map.min = 0.0;
  map.max = r.error_colour_max_mm;
  map.width = 280;
  map.height = 220;
  return svg::RenderHeatMap(map);
}

// A model quantity over a regular grid of the training range.
struct FineGrid {
  std::vector<double> d, t;
  ModelPrediction prediction;
};

FineGrid Fine(const ReportData& r, int steps) {
  FineGrid g;
  const VariableRange& pd = r.fitted.pressure_range_mm();
  const VariableRange& pt = r.fitted.inclination_range_deg();
  for (int i = 0; i < steps; ++i) {
    g.d.push_back(pd.min + (pd.max - pd.min) * i / (steps - 1));
    g.t.push_back(pt.min + (pt.max - pt.min) * i / (steps - 1));
  }
  std::vector<double> qd, qt;
  for (double t : g.t) {
    for (double d : g.d) {
      qd.push_back(d);
      qt.push_back(t);
    }
  }
  EvaluateOptions options;
  options.derivatives = false;
  options.standard_errors = r.fitted.HasStandardErrors();
  g.prediction = r.fitted.Evaluate(qd, qt, options);
  return g;
}

// Paper Fig. 6: distance of a vertex from the footprint centre (midpoint
// of vertices 3 and 7), as the model predicts it.
std::string CentreDistanceMap(const FineGrid& g, int vertex) {
  svg::HeatMap map;
  map.title = VertexName(vertex) + ": distance from centre";
  map.x_label = "d (mm)";
  map.y_label = "θ (deg)";
  map.value_label = "mm";
  map.x = g.d;
  map.y = g.t;
  const CoordinateMatrix& p = g.prediction.coordinates_mm;
  for (Eigen::Index k = 0; k < p.rows(); ++k) {
    const double cu = 0.5 * (p(k, 4) + p(k, 12)), cv = 0.5 * (p(k, 5) + p(k, 13));
    map.values.push_back(std::hypot(p(k, 2 * vertex) - cu, p(k, 2 * vertex + 1) - cv));
  }
  const auto [lo, hi] = std::minmax_element(map.values.begin(), map.values.end());
  for (double t : svg::NiceTicks(*lo, *hi, 5)) {
    if (t > *lo && t < *hi) map.contours.push_back(t);
  }
  map.width = 280;
  map.height = 220;
  map.precision = 2;
  return svg::RenderHeatMap(map);
}

std::string StandardErrorMap(const FineGrid& g) {
  svg::HeatMap map;
  map.title = "standard error of the predicted vertex, worst of 8";
  map.x_label = "d (mm)";
  map.y_label = "θ (deg)";
  map.value_label = "mm";
  map.x = g.d;
  map.y = g.t;
  const CoordinateMatrix& se = g.prediction.standard_error_mm;
  for (Eigen::Index k = 0; k < se.rows(); ++k) {
    double worst = 0.0;
    for (int v = 0; v < 8; ++v) worst = std::max(worst, std::hypot(se(k, 2 * v), se(k, 2 * v + 1)));
    map.values.push_back(worst);
  }
  map.width = 360;
  map.height = 260;
  map.precision = 4;
  return svg::RenderHeatMap(map);
}

// Footprints (measured dashed with their vertices, predicted solid), one
// panel per (d, θ), all at one scale; +v (travel) up, +u right.
std::string FootprintPanels(const ReportData& r, const std::vector<std::pair<double, double>>& at,
                            const std::vector<std::vector<std::size_t>>& measured,
                            const std::string& title, const std::string& id_prefix) {
  const double panel_w = 130, panel_h = 190, top = 36;
  const double width = std::max(260.0, panel_w * static_cast<double>(at.size()) + 20);
  std::vector<double> qd, qt;
  for (const auto& [d, t] : at) {
    qd.push_back(d);
    qt.push_back(t);
  }
  EvaluateOptions options;
  options.derivatives = false;
  const ModelPrediction predicted = r.fitted.Evaluate(qd, qt, options);
  double extent = 1.0;
  auto grow = [&](const auto& row) {
    for (int c = 0; c < 16; ++c) extent = std::max(extent, std::abs(row(c)));
  };
  for (std::size_t p = 0; p < at.size(); ++p) {
    grow(predicted.coordinates_mm.row(static_cast<Eigen::Index>(p)));
    for (std::size_t k : measured[p]) grow(r.set.data.coordinates_mm.row(static_cast<Eigen::Index>(k)));
  }
  const double scale = 0.5 * (panel_w - 14) / (1.08 * extent);  // px per mm
  svg::Figure figure(width, panel_h + top + 26, title);
  figure.Text(0.5 * width, 14, title, "middle", 12, "font-weight=\"bold\"");
  for (std::size_t p = 0; p < at.size(); ++p) {
    const double cx = 10 + panel_w * (static_cast<double>(p) + 0.5);
    const double cy = top + 0.5 * panel_h;
    const std::string panel = "data-d=\"" + Number(at[p].first, 3) + "\" data-theta=\"" +
                              Number(at[p].second, 3) + "\"";
    figure.Rect(cx - 0.5 * panel_w + 3, top, panel_w - 6, panel_h, "#fafafa",
                "stroke=\"#ddd\" class=\"panel\" " + panel);
    figure.Line(cx - 4, cy, cx + 4, cy, "#999");
    figure.Line(cx, cy - 4, cx, cy + 4, "#999");
    auto polygon = [&](const auto& row) {
      std::vector<svg::Point> points;
      for (int v = 0; v < 8; ++v) points.push_back({cx + scale * row(2 * v), cy - scale * row(2 * v + 1)});
      return points;
    };
    for (std::size_t k : measured[p]) {
      const auto row = r.set.data.coordinates_mm.row(static_cast<Eigen::Index>(k));
      const std::vector<svg::Point> points = polygon(row);
      figure.Polyline(points, "#1f77b4", 1.2, true,
                      "stroke-dasharray=\"3 2\" class=\"measured\" " + panel +
                          " data-stroke=\"" + std::to_string(r.set.data.stroke[k]) + "\"");
      for (const svg::Point& q : points) figure.Circle(q.first, q.second, 1.8, "#1f77b4", "class=\"measured-vertex\"");
    }
    figure.Polyline(polygon(predicted.coordinates_mm.row(static_cast<Eigen::Index>(p))), "#d62728",
                    1.6, true, "class=\"predicted\" " + panel);
    figure.Text(cx, top + panel_h + 14,
                "d " + Number(at[p].first, 1) + " mm, θ " + Number(at[p].second, 1) + "°",
                "middle", 10);
    if (!id_prefix.empty() && measured[p].empty()) figure.Text(cx, top + 14, "no measurement", "middle", 9);
  }
  figure.Line(width - 120, top + panel_h + 22, width - 104, top + panel_h + 22, "#1f77b4", 1.2,
              "stroke-dasharray=\"3 2\"");
  figure.Text(width - 100, top + panel_h + 25, "measured", "start", 9);
  figure.Line(width - 55, top + panel_h + 22, width - 39, top + panel_h + 22, "#d62728", 1.6);
  figure.Text(width - 35, top + panel_h + 25, "model", "start", 9);
  figure.Line(14, top + panel_h + 22, 14 + 5 * scale, top + panel_h + 22, "#333", 2.0);
  figure.Text(18 + 5 * scale, top + panel_h + 25, "5 mm", "start", 9);
  return figure.ToString();
}

// Footprints of the data at exactly (d, θ).
std::vector<std::size_t> At(const FootprintData& data, double d, double t) {
  std::vector<std::size_t> rows;
  for (std::size_t k = 0; k < data.size(); ++k) {
    if (data.pressure_mm[k] == d && data.inclination_deg[k] == t) rows.push_back(k);
  }
  return rows;
}

std::string CrossValidationChart(const ModelFileData& m, double* threshold) {
  svg::LineChart chart;
  chart.title = "cross-validation (" + m.cv_method + ", " + std::to_string(m.cv_folds) +
                " folds): held-out RMS error";
  chart.x_label = "order in d (m)";
  chart.y_label = "RMS error (mm)";
  chart.log_y = true;
  std::map<std::int64_t, svg::Series> by_theta;
  const ModelFileData::CrossValidationRow* best = nullptr;
  for (const auto& row : m.cross_validation) {
    svg::Series& s = by_theta[row.order_theta];
    s.name = "n = " + std::to_string(row.order_theta);
    s.x.push_back(static_cast<double>(row.order_d));
    s.y.push_back(std::isfinite(row.rms_mm) ? row.rms_mm : kNaN);
    s.error.push_back(std::isfinite(row.standard_error_mm) ? row.standard_error_mm : kNaN);
    if (std::isfinite(row.rms_mm) && (best == nullptr || row.rms_mm < best->rms_mm)) best = &row;
  }
  for (auto& [n, s] : by_theta) chart.series.push_back(s);
  *threshold = kNaN;
  if (best != nullptr) {
    *threshold = best->rms_mm + best->standard_error_mm;
    chart.reference_y = *threshold;
    chart.reference_label = "best + 1 SE";
  }
  for (const auto& row : m.cross_validation) {
    if (row.order_d == m.order_d && row.order_theta == m.order_theta && std::isfinite(row.rms_mm)) {
      chart.highlights.push_back({static_cast<double>(row.order_d), row.rms_mm});
    }
  }
  chart.highlight_label = "fitted (" + std::to_string(m.order_d) + ", " +
                          std::to_string(m.order_theta) + ")";
  return svg::RenderLineChart(chart);
}

std::string VertexRmsChart(const FitReportSummary& s) {
  svg::BarChart chart;
  chart.title = "RMS error per vertex and coordinate";
  chart.y_label = "RMS (mm)";
  chart.series_names = {"u", "v", "distance"};
  chart.values.assign(3, {});
  for (int v = 0; v < 8; ++v) {
    chart.categories.push_back(std::to_string(v + 1));
    chart.values[0].push_back(s.coordinates[static_cast<std::size_t>(2 * v)].rms_mm);
    chart.values[1].push_back(s.coordinates[static_cast<std::size_t>(2 * v + 1)].rms_mm);
    chart.values[2].push_back(s.vertices[static_cast<std::size_t>(v)].rms_mm);
  }
  return svg::RenderBarChart(chart);
}

// ---------------------------------------------------------------------------
// Files

std::string FootprintAnchor(int session, int stroke) {
  return "fp-" + std::to_string(session) + "-" + std::to_string(stroke);
}

std::string Html(const ReportData& r) {
  const ModelFileData& m = r.model;
  const FitReportSummary& s = r.summary;
  const FootprintData& data = r.set.data;
  const auto& names = ModelCoordinateNames();
  std::ostringstream h;
  h << html::PageStart("Fit-error report: " + fs::path(r.model_path).filename().string());
  h << "<h1>Fit-error report: " << Escape(fs::path(r.model_path).filename().string()) << "</h1>\n";
  h << "<p>Model <code>" << Escape(m.model_id) << "</code>, orders (d, θ) = (<span id=\"order-d\">"
    << m.order_d << "</span>, <span id=\"order-theta\">" << m.order_theta << "</span>), "
    << m.num_terms() << " terms, fitted by " << Escape(m.fit_method) << " on " << m.footprints
    << " footprints. This report compares it with <span id=\"footprints\">" << s.footprints
    << "</span> footprints of <span id=\"sessions\">" << s.sessions
    << "</span> session(s). Overall RMS error <b><span id=\"total-rms\" data-value=\""
    << svg::Exact(s.total_rms_mm) << "\">" << Number(s.total_rms_mm, 4)
    << "</span> mm</b>. Errors are measured minus predicted vertex positions in the footprint "
       "frame (u right of travel, v along travel), mm.</p>\n";
  if (!s.warnings.empty()) {
    h << "<ul class=\"warn\" id=\"warnings\">\n";
    for (const std::string& w : s.warnings) h << "<li>" << Escape(w) << "</li>\n";
    h << "</ul>\n";
  }
  h << "<p>Contents: <a href=\"#errors\">errors per vertex</a> · <a href=\"#heatmaps\">error over "
       "the grid</a> · <a href=\"#footprints-fig\">measured and predicted footprints</a> · <a "
       "href=\"#centre\">distance from the centre</a> · <a href=\"#cv\">cross-validation</a> · <a "
       "href=\"#uncertainty\">uncertainty</a> · <a href=\"#outliers\">outliers</a> · <a "
       "href=\"#training\">training set and provenance</a>. Data: <a "
       "href=\"summary.json\">summary.json</a>, <a href=\"residuals.csv\">residuals.csv</a>.</p>\n";

  h << "<p id=\"sideways-offset\">The model's " << Escape(s.sideways_offset.BriefReport())
    << " over its training range: where the footprint stands across the stroke from the tool point "
       "(a brush printing beside its axis; the planner compensates it).</p>\n";
  h << "<h2 id=\"errors\">Errors per vertex and coordinate</h2>\n";
  h << "<table id=\"error-table\">\n<tr><th>vertex</th><th>u RMS</th><th>u max</th><th>u 95%</th>"
       "<th>v RMS</th><th>v max</th><th>v 95%</th><th>distance RMS</th><th>distance max</th>"
       "<th>distance 95%</th></tr>\n";
  for (int v = 0; v < 8; ++v) {
    h << "<tr><td>" << v + 1 << "</td>";
    for (int c : {2 * v, 2 * v + 1}) {
      const ErrorFigures& f = s.coordinates[static_cast<std::size_t>(c)];
      const std::string n = names[static_cast<std::size_t>(c)];
      h << html::NumberCell(f.rms_mm, 4, "rms-" + n) << html::NumberCell(f.max_mm, 4, "max-" + n)
        << html::NumberCell(f.p95_mm, 4, "p95-" + n);
    }
    const ErrorFigures& f = s.vertices[static_cast<std::size_t>(v)];
    const std::string n = "vertex" + std::to_string(v + 1);
    h << html::NumberCell(f.rms_mm, 4, "rms-" + n) << html::NumberCell(f.max_mm, 4, "max-" + n)
      << html::NumberCell(f.p95_mm, 4, "p95-" + n) << "</tr>\n";
  }
  h << "</table>\n<p>All in mm. u, v: |measured − predicted| of the coordinate; distance: between "
       "the measured and the predicted vertex. 95%: the 95th percentile.</p>\n";
  h << "<div class=\"figures\" id=\"vertex-rms\">" << VertexRmsChart(s) << "</div>\n";

  h << "<h2 id=\"heatmaps\">Error over the grid</h2>\n<p>RMS distance between measured and "
       "predicted vertex at each (d, θ) of the data ("
    << r.pressures.size() << " pressures × " << r.inclinations.size()
    << " inclinations), one colour scale for all vertices"
    << (r.error_colour_saturates ? " (cells above " + Number(r.error_colour_max_mm, 3) +
                                       " mm, the 99th percentile, saturate)"
                                 : std::string())
    << ".</p>\n<div class=\"figures\" "
       "id=\"error-maps\">\n";
  for (int v = 0; v < 8; ++v) h << ErrorHeatMap(r, v);
  h << "</div>\n";

  h << "<h2 id=\"footprints-fig\">Measured and predicted footprints</h2>\n<p>As in the paper's "
       "Fig. 5: a family over pressure at one inclination and one over inclination at one "
       "pressure. Measured footprints dashed with their vertices (every session's footprint at "
       "that (d, θ)), the model solid; the cross marks the tool point.</p>\n";
  const double family_t = Nearest(r.inclinations, r.family_inclination_deg);
  const double family_d = Nearest(r.pressures, r.family_pressure_mm);
  for (int family = 0; family < 2; ++family) {
    std::vector<std::pair<double, double>> at;
    std::vector<std::vector<std::size_t>> measured;
    const std::vector<double> values =
        Spread(family == 0 ? r.pressures : r.inclinations, r.family_size);
    for (double x : values) {
      const double d = family == 0 ? x : family_d;
      const double t = family == 0 ? family_t : x;
      at.push_back({d, t});
      measured.push_back(At(data, d, t));
    }
    const std::string title = family == 0
                                  ? "over pressure at θ = " + Number(family_t, 1) + "°"
                                  : "over inclination at d = " + Number(family_d, 1) + " mm";
    h << "<div class=\"figures\" id=\"" << (family == 0 ? "family-pressure" : "family-inclination")
      << "\">" << FootprintPanels(r, at, measured, title, "family") << "</div>\n";
  }

  const FineGrid fine = Fine(r, 21);
  h << "<h2 id=\"centre\">Distance of each vertex from the footprint centre</h2>\n<p>As in the "
       "paper's Fig. 6, from the model over its training range (centre = midpoint of vertices 3 "
       "and 7), with contour lines.</p>\n<div class=\"figures\" id=\"centre-maps\">\n";
  for (int v = 0; v < 8; ++v) h << CentreDistanceMap(fine, v);
  h << "</div>\n";

  h << "<h2 id=\"cv\">Cross-validation</h2>\n";
  if (m.cross_validation.empty()) {
    h << "<p id=\"cv-none\">The model file holds no cross-validation (fit with <code>--cv 5</code> or "
         "<code>--order auto</code>).</p>\n";
  } else {
    double threshold = kNaN;
    const std::string chart = CrossValidationChart(m, &threshold);
    h << "<p>Held-out RMS error of each order (m, n) tried, ± its standard error over the folds. "
         "<code>--order auto</code> takes the order with the fewest terms within one standard "
         "error of the best (dashed line, <span id=\"cv-threshold\" data-value=\""
      << svg::Exact(threshold) << "\">" << Number(threshold, 4)
      << "</span> mm); the fitted order is circled.</p>\n<div class=\"figures\" id=\"cv-curve\">"
      << chart << "</div>\n";
  }

  h << "<h2 id=\"uncertainty\">Uncertainty of the prediction</h2>\n";
  if (!r.fitted.HasStandardErrors()) {
    h << "<p>The model file holds no covariance: no standard errors.</p>\n";
  } else {
    h << "<p>Standard error of the predicted vertex position, σ·sqrt(φᵀ(XᵀX)⁻¹φ) per coordinate "
         "(σ the residual standard deviation, or the robust scale of a robust fit), at the "
         "footprints of this report and over the training range.</p>\n"
         "<table id=\"se-table\"><tr><th>vertex</th><th>mean SE (mm)</th><th>max SE (mm)</th>"
         "</tr>\n";
    for (int v = 0; v < 8; ++v) {
      h << "<tr><td>" << v + 1 << "</td>"
        << html::NumberCell(r.se_mean[static_cast<std::size_t>(v)], 5, "se-mean-vertex" + std::to_string(v + 1))
        << html::NumberCell(r.se_max[static_cast<std::size_t>(v)], 5, "se-max-vertex" + std::to_string(v + 1))
        << "</tr>\n";
    }
    h << "</table>\n<div class=\"figures\" id=\"se-map\">" << StandardErrorMap(fine) << "</div>\n";
  }

  h << "<h2 id=\"outliers\">Outliers</h2>\n";
  if (m.outliers.empty()) {
    h << "<p id=\"outliers-none\">The model lists no outliers"
      << (m.fit_method == "least_squares" ? " (a robust fit, <code>--robust huber</code>, lists them)"
                                          : "")
      << ".</p>\n";
  } else {
    h << "<p>Footprints whose residual stayed large in the robust fit (kept, down-weighted; "
         "<code>brushlab fit --flag-outliers</code> sends them back to review).</p>\n"
         "<table id=\"outlier-table\"><tr><th>session</th><th>stroke</th><th>d (mm)</th>"
         "<th>θ (deg)</th><th>RMS residual (mm)</th><th>robust sigmas</th></tr>\n";
    std::map<std::string, int> session_index;
    for (std::size_t i = 0; i < r.set.sessions.size(); ++i) {
      session_index[r.set.sessions[i].session_id] = static_cast<int>(i);
    }
    std::vector<std::pair<std::pair<double, double>, std::pair<int, int>>> panels;
    for (const auto& o : m.outliers) {
      const auto it = session_index.find(o.session_id);
      std::string where = Escape(o.session_id);
      double d = kNaN, t = kNaN;
      std::string stroke = std::to_string(o.stroke);
      if (it != session_index.end()) {
        where = Escape(r.set.sessions[static_cast<std::size_t>(it->second)].file_name);
        for (std::size_t k = 0; k < data.size(); ++k) {
          if (data.session[k] == it->second && data.stroke[k] == o.stroke) {
            d = data.pressure_mm[k];
            t = data.inclination_deg[k];
            panels.push_back({{d, t}, {it->second, static_cast<int>(o.stroke)}});
            stroke = "<a href=\"#" + FootprintAnchor(it->second, static_cast<int>(o.stroke)) +
                     "\">" + stroke + "</a>";
          }
        }
      }
      h << "<tr class=\"outlier\"><td>" << where << "</td><td>" << stroke << "</td>"
        << html::NumberCell(d, 1) << html::NumberCell(t, 1) << html::NumberCell(o.rms_residual_mm, 4) << html::NumberCell(o.standardized, 1)
        << "</tr>\n";
    }
    h << "</table>\n<div class=\"figures\">\n";
    for (const auto& [dt, which] : panels) {
      std::vector<std::size_t> rows;
      for (std::size_t k = 0; k < data.size(); ++k) {
        if (data.session[k] == which.first && data.stroke[k] == which.second) rows.push_back(k);
      }
      h << "<div id=\"" << FootprintAnchor(which.first, which.second) << "\">"
        << FootprintPanels(r, {dt}, {rows},
                           r.set.sessions[static_cast<std::size_t>(which.first)].file_name +
                               " stroke " + std::to_string(which.second),
                           "")
        << "</div>\n";
    }
    h << "</div>\n";
  }

  h << "<h2 id=\"training\">Training set and provenance</h2>\n<table id=\"model-table\">\n";
  auto row = [&](const std::string& k, const std::string& v) {
    h << "<tr><th>" << Escape(k) << "</th><td>" << Escape(v) << "</td></tr>\n";
  };
  row("model file", fs::path(r.model_path).filename().string());
  row("model id", m.model_id);
  row("created", m.created_utc + " by " + m.software_version);
  row("brush", m.brush.empty() ? "(not given)" : m.brush);
  row("fit", m.fit_method + ", orders (" + std::to_string(m.order_d) + ", " +
                 std::to_string(m.order_theta) + "), rank " + std::to_string(m.rank) +
                 ", condition number " + Number(m.condition_number, 1));
  row("training range", "d " + Number(m.pressure_min_mm, 2) + ".." + Number(m.pressure_max_mm, 2) +
                            " mm, θ " + Number(m.inclination_min_deg, 2) + ".." +
                            Number(m.inclination_max_deg, 2) + " deg");
  row("footprints fitted", std::to_string(m.footprints));
  if (!m.notes.empty()) row("notes", m.notes);
  row("report made by", std::string("brushlab ") + BRUSHLAB_VERSION);
  h << "</table>\n<table id=\"session-table\"><tr><th>session file</th><th>session id</th>"
       "<th>grid</th><th>footprints</th><th>in training set</th><th>content SHA-256</th></tr>\n";
  for (std::size_t i = 0; i < r.set.sessions.size(); ++i) {
    const TrainingSession& t = r.set.sessions[i];
    h << "<tr class=\"session\"><td>" << Escape(t.file_name) << "</td><td><code>"
      << Escape(t.session_id) << "</code></td><td>" << Escape(DescribeGrid(r.set.grids[i]))
      << "</td><td class=\"num\">" << t.footprints << "</td><td>"
      << (r.in_training[i] ? (r.hash_matches[i] ? "yes" : "yes, changed since") : "no")
      << "</td><td><code>" << Escape(t.content_sha256.substr(0, 16)) << "…</code></td></tr>\n";
  }
  h << "</table>\n<p>" << r.set.rejected << " footprint(s) rejected and " << r.set.missing
    << " missing in these sessions were left out.</p>\n" << html::PageEnd();
  return h.str();
}

nlohmann::ordered_json Json(const ReportData& r, double cv_threshold) {
  using nlohmann::ordered_json;
  const ModelFileData& m = r.model;
  const FitReportSummary& s = r.summary;
  auto number = [](double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr); };
  ordered_json j;
  j["schema"] = "brushlab.fit_report";
  j["schema_version"] = 1;
  j["software_version"] = std::string("brushlab ") + BRUSHLAB_VERSION;
  j["model"] = {{"file", fs::path(r.model_path).filename().string()},
                {"model_id", m.model_id},
                {"created_utc", m.created_utc},
                {"software_version", m.software_version},
                {"brush", m.brush},
                {"fit_method", m.fit_method},
                {"order_d", m.order_d},
                {"order_theta", m.order_theta},
                {"terms", m.num_terms()},
                {"pressure_range_mm", {m.pressure_min_mm, m.pressure_max_mm}},
                {"inclination_range_deg", {m.inclination_min_deg, m.inclination_max_deg}},
                {"rank", m.rank},
                {"condition_number", number(m.condition_number)},
                {"footprints_fitted", m.footprints}};
  std::int64_t in_training = 0;
  for (std::size_t k = 0; k < r.set.data.size(); ++k) {
    in_training += r.in_training[static_cast<std::size_t>(r.set.data.session[k])] ? 1 : 0;
  }
  j["data"] = {{"sessions", s.sessions},
               {"footprints", s.footprints},
               {"footprints_in_training_sessions", in_training},
               {"rejected", r.set.rejected},
               {"missing", r.set.missing},
               {"out_of_range", s.out_of_range},
               {"grids_pooled", s.grids_pooled},
               {"pressures_mm", r.pressures},
               {"inclinations_deg", r.inclinations}};
  ordered_json coordinates = ordered_json::array(), vertices = ordered_json::array();
  const auto& names = ModelCoordinateNames();
  for (int c = 0; c < 16; ++c) {
    const ErrorFigures& f = s.coordinates[static_cast<std::size_t>(c)];
    coordinates.push_back({{"name", names[static_cast<std::size_t>(c)]},
                           {"rms_mm", number(f.rms_mm)},
                           {"max_mm", number(f.max_mm)},
                           {"p95_mm", number(f.p95_mm)}});
  }
  for (int v = 0; v < 8; ++v) {
    const ErrorFigures& f = s.vertices[static_cast<std::size_t>(v)];
    vertices.push_back({{"vertex", v + 1},
                        {"rms_mm", number(f.rms_mm)},
                        {"max_mm", number(f.max_mm)},
                        {"p95_mm", number(f.p95_mm)},
                        {"mean_standard_error_mm", number(r.se_mean[static_cast<std::size_t>(v)])},
                        {"max_standard_error_mm", number(r.se_max[static_cast<std::size_t>(v)])}});
  }
  j["sideways_offset"] = {{"min_mm", number(s.sideways_offset.min_mm)},
                          {"max_mm", number(s.sideways_offset.max_mm)},
                          {"mean_mm", number(s.sideways_offset.mean_mm)},
                          {"points", s.sideways_offset.points}};
  j["errors"] = {{"total_rms_mm", number(s.total_rms_mm)},
                 {"percentile", "95th, linear interpolation (numpy.percentile default)"},
                 {"coordinates", coordinates},
                 {"vertices", vertices}};
  ordered_json cv = ordered_json::array();
  for (const auto& row : m.cross_validation) {
    cv.push_back({{"order_d", row.order_d},
                  {"order_theta", row.order_theta},
                  {"rms_mm", number(row.rms_mm)},
                  {"standard_error_mm", number(row.standard_error_mm)}});
  }
  j["cross_validation"] = {{"method", m.cv_method},
                           {"folds", m.cv_folds},
                           {"threshold_mm", number(cv_threshold)},
                           {"fitted", {m.order_d, m.order_theta}},
                           {"orders", cv}};
  std::map<std::string, std::size_t> index;
  for (std::size_t i = 0; i < r.set.sessions.size(); ++i) index[r.set.sessions[i].session_id] = i;
  ordered_json outliers = ordered_json::array();
  for (const auto& o : m.outliers) {
    const auto it = index.find(o.session_id);
    outliers.push_back({{"session_id", o.session_id},
                        {"session_file", it == index.end() ? std::string() : r.set.sessions[it->second].file_name},
                        {"stroke", o.stroke},
                        {"rms_residual_mm", number(o.rms_residual_mm)},
                        {"standardized", number(o.standardized)}});
  }
  j["outliers"] = outliers;
  ordered_json sessions = ordered_json::array();
  for (std::size_t i = 0; i < r.set.sessions.size(); ++i) {
    const TrainingSession& t = r.set.sessions[i];
    sessions.push_back({{"session_id", t.session_id},
                        {"file_name", t.file_name},
                        {"content_sha256", t.content_sha256},
                        {"footprints", t.footprints},
                        {"grid", DescribeGrid(r.set.grids[i])},
                        {"in_training_set", static_cast<bool>(r.in_training[i])},
                        {"unchanged_since_fit", static_cast<bool>(r.hash_matches[i])}});
  }
  j["sessions"] = sessions;
  ordered_json training = ordered_json::array();
  for (const TrainingSession& t : m.training) {
    training.push_back({{"session_id", t.session_id},
                        {"file_name", t.file_name},
                        {"content_sha256", t.content_sha256},
                        {"footprints", t.footprints}});
  }
  j["training_set"] = training;
  j["warnings"] = s.warnings;
  return j;
}

std::string ResidualsCsv(const ReportData& r) {
  const FootprintData& data = r.set.data;
  std::ostringstream out;
  out << "session_id,session_file,stroke,pressure_mm,inclination_deg,vertex,measured_u_mm,"
         "measured_v_mm,predicted_u_mm,predicted_v_mm,residual_u_mm,residual_v_mm,residual_mm,"
         "se_u_mm,se_v_mm,outlier,out_of_range,in_training_set\n";
  out.precision(12);
  const bool se = r.prediction.standard_error_mm.rows() == static_cast<Eigen::Index>(data.size());
  for (std::size_t k = 0; k < data.size(); ++k) {
    const Eigen::Index row = static_cast<Eigen::Index>(k);
    const std::size_t session = static_cast<std::size_t>(data.session[k]);
    const TrainingSession& t = r.set.sessions[session];
    for (int v = 0; v < 8; ++v) {
      std::string file = t.file_name;
      if (file.find_first_of(",\"\n") != std::string::npos) {
        std::string quoted = "\"";
        for (char c : file) quoted += c == '"' ? std::string("\"\"") : std::string(1, c);
        file = quoted + "\"";
      }
      out << t.session_id << "," << file << "," << data.stroke[k] << "," << data.pressure_mm[k]
          << "," << data.inclination_deg[k] << "," << v + 1 << ","
          << data.coordinates_mm(row, 2 * v) << "," << data.coordinates_mm(row, 2 * v + 1) << ","
          << r.prediction.coordinates_mm(row, 2 * v) << ","
          << r.prediction.coordinates_mm(row, 2 * v + 1) << "," << r.residual(row, 2 * v) << ","
          << r.residual(row, 2 * v + 1) << "," << r.distance(row, v) << ",";
      if (se) {
        out << r.prediction.standard_error_mm(row, 2 * v) << ","
            << r.prediction.standard_error_mm(row, 2 * v + 1);
      } else {
        out << "nan,nan";
      }
      out << "," << (r.outlier[k] ? 1 : 0) << "," << (r.prediction.out_of_range[k] ? 1 : 0) << ","
          << (r.in_training[session] ? 1 : 0) << "\n";
    }
  }
  return out.str();
}

}  // namespace

FitReportSummary WriteFitReport(const std::string& model_path,
                                const std::vector<std::string>& sessions,
                                const FitReportOptions& options,
                                const TrainingProgress& progress) {
  options.Check();
  ReportData r = Compute(model_path, sessions, options, progress);
  std::error_code error;
  fs::create_directories(options.output_dir, error);
  if (error) throw Error(options.output_dir + ": cannot create the report folder: " + error.message());
  FitReportSummary& s = r.summary;
  const fs::path dir(options.output_dir);
  s.html_path = (dir / "index.html").string();
  s.summary_path = (dir / "summary.json").string();
  s.residuals_path = (dir / "residuals.csv").string();
  double threshold = kNaN;
  if (!r.model.cross_validation.empty()) CrossValidationChart(r.model, &threshold);
  WriteTextFileAtomically(s.residuals_path, ResidualsCsv(r));
  WriteTextFileAtomically(s.summary_path, Json(r, threshold).dump(2) + "\n");
  WriteTextFileAtomically(s.html_path, Html(r));
  if (options.pdf) {
    s.pdf_path = (dir / "report.pdf").string();
    PrintHtmlToPdf(s.html_path, s.pdf_path, options.chromium);
  }
  return s;
}

void FitReportOptions::Check() const {
  if (output_dir.empty()) throw Error("fit report: no output folder (-o DIR)");
  if (family_size < 2) throw Error("fit report: family_size must be >= 2");
}

std::string FitReportSummary::BriefReport() const {
  std::ostringstream out;
  out << "fit report: " << sessions << " session(s), " << footprints << " footprints, RMS "
      << Number(total_rms_mm, 4) << " mm, worst vertex RMS ";
  double worst = 0.0;
  int which = 0;
  for (std::size_t v = 0; v < vertices.size(); ++v) {
    if (vertices[v].rms_mm > worst) {
      worst = vertices[v].rms_mm;
      which = static_cast<int>(v) + 1;
    }
  }
  out << Number(worst, 4) << " mm (vertex " << which << ")";
  if (out_of_range > 0) out << ", " << out_of_range << " extrapolated";
  if (!warnings.empty()) out << ", " << warnings.size() << " warning(s)";
  out << "; " << sideways_offset.BriefReport();
  return out.str();
}

std::vector<std::string> FindTrainingSessions(const std::string& model_path,
                                              const ModelFileData& model) {
  const fs::path folder = fs::absolute(model_path).parent_path();
  std::map<std::string, std::string> found;  // session id -> path
  std::error_code error;
  for (auto it = fs::recursive_directory_iterator(folder, error);
       !error && it != fs::recursive_directory_iterator(); it.increment(error)) {
    if (!it->is_regular_file()) continue;
    const std::string ext = it->path().extension().string();
    if (ext != ".h5" && ext != ".hdf5") continue;
    try {
      const h5::File file = OpenSessionFile(it->path().string());
      const std::string id = file.GetStringAttribute("session_id");
      const std::string path = it->path().lexically_relative(fs::current_path()).string();
      if (!found.count(id) || path < found[id]) found[id] = path.empty() ? it->path().string() : path;
    } catch (const std::exception&) {
      // Not a session (a model, another file): not a candidate.
    }
  }
  std::vector<std::string> paths, missing;
  for (const TrainingSession& t : model.training) {
    const auto it = found.find(t.session_id);
    if (it == found.end()) {
      missing.push_back(t.file_name + " (" + t.session_id + ")");
    } else {
      paths.push_back(it->second);
    }
  }
  if (!missing.empty()) {
    std::string list;
    for (const std::string& m : missing) list += (list.empty() ? "" : ", ") + m;
    throw Error(model_path + ": training session(s) not found under " + folder.string() + ": " +
                list + "; name the session files: brushlab report fit MODEL SESSIONS... -o DIR");
  }
  if (paths.empty()) throw Error(model_path + ": the model records no training sessions");
  return paths;
}

}  // namespace brushlab
