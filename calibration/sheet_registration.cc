#include "calibration/sheet_registration.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <map>
#include <memory>
#include <set>
#include <numbers>
#include <sstream>
#include <tuple>

#include <Eigen/Dense>
#include <ceres/ceres.h>

#include "datasets/error.h"
#include "datasets/statistics.h"

namespace brushlab {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRad = std::numbers::pi / 180.0;
// Parameters of sheet_from_robot: tx, ty (mm), angle (rad), scale_x - 1,
// scale_y - 1.
constexpr int kTransformParameters = 5;
// The paper's level of a profile: this quantile of its samples (the body
// and a neighbour's ink take less than the rest).
constexpr double kPaperQuantile = 0.8;
// The least darkening of a body below the paper, as a fraction of the paper.
constexpr double kMinContrast = 0.15;
// Fits and rejections until the marks used settle (they settle in two or
// three: a mark comes back at most once the scatter is known).
constexpr int kMaxRejectionPasses = 6;
// The coarse placement's search (CoarsePlacement): steps of its first
// level (a mark's body is about 1.5 mm wide: a step of 1 mm keeps a sample
// on it), and of its second about the best of the first, mm and deg; the
// largest turn of a sheet laid by hand it tries, deg.
constexpr double kCoarseStepMm = 1.0;
constexpr double kCoarseStepDeg = 0.2;
constexpr double kFineStepMm = 0.25;
constexpr double kFineStepDeg = 0.05;
constexpr double kCoarseMaxTurnDeg = 1.6;
// How far short of a marker's square a mark's profile stops, mm: its black
// border blurred in the photo.
constexpr double kMarkerMarginMm = 1.0;

// The grey level at a sheet point: through the homography, then the lens.
class PhotoSampler {
 public:
  PhotoSampler(const Image8& gray, const SheetHomography& h)
      : gray_(gray), h_(h), distorted_(h.camera.HasDistortion()) {}
  double At(double x_mm, double y_mm) const {
    const std::array<double, 9>& m = h_.image_from_sheet;
    const double w = m[6] * x_mm + m[7] * y_mm + m[8];
    double col = (m[0] * x_mm + m[1] * y_mm + m[2]) / w;
    double row = (m[3] * x_mm + m[4] * y_mm + m[5]) / w;
    if (distorted_) h_.camera.Distort(col, row, &col, &row);
    const double c0 = std::floor(col), r0 = std::floor(row);
    if (!(c0 >= 0 && r0 >= 0 && c0 + 1 < static_cast<double>(gray_.width) &&
          r0 + 1 < static_cast<double>(gray_.height))) {
      return kNaN;
    }
    const std::size_t c = static_cast<std::size_t>(c0), r = static_cast<std::size_t>(r0);
    const double fc = col - c0, fr = row - r0;
    const auto p = [&](std::size_t rr, std::size_t cc) {
      return static_cast<double>(gray_.pixels[rr * gray_.width + cc]);
    };
    return (1 - fr) * ((1 - fc) * p(r, c) + fc * p(r, c + 1)) +
           fr * ((1 - fc) * p(r + 1, c) + fc * p(r + 1, c + 1));
  }

 private:
  const Image8& gray_;
  const SheetHomography& h_;
  // Asked once, not per sample (the coarse placement reads millions).
  bool distorted_;
};

// The planned path of a mark in the robot frame: its start, unit direction.
struct Path {
  double x0 = 0, y0 = 0, ex = 1, ey = 0, length = 0;
};
Path PathOf(const PlannedStroke& s) {
  Path p;
  p.ex = std::cos(s.direction_deg * kRad);
  p.ey = std::sin(s.direction_deg * kRad);
  p.x0 = s.x_mm - s.length_mm * p.ex;
  p.y0 = s.y_mm - s.length_mm * p.ey;
  p.length = s.length_mm;
  return p;
}

// The body's centre along one profile q0 + t n, t in [-half, half]: the
// half-level crossings (between the paper and the run's inside) of the dark
// run chosen (nearest t = 0 when `nearest`, else the darkest by area).
// False when none fits.
bool ProfileCentre(const PhotoSampler& photo, double qx, double qy, double nx, double ny, double t_lo,
                   double t_hi, bool nearest, const RegistrationOptions& o, double* t_centre) {
  const double dt = 1.0 / o.profile_samples_per_mm;
  const int n = static_cast<int>(std::ceil((t_hi - t_lo) / dt)) + 1;
  std::vector<double> g(static_cast<std::size_t>(n)), t(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    t[i] = t_lo + i * dt;
    g[i] = photo.At(qx + t[i] * nx, qy + t[i] * ny);
    if (!std::isfinite(g[i])) return false;
  }
  const double paper = LowerQuantile(g, kPaperQuantile);
  const double darkest = *std::min_element(g.begin(), g.end());
  if (!(paper - darkest > kMinContrast * paper)) return false;
  // Runs below the half level between the paper and the darkest sample.
  const double first_level = 0.5 * (paper + darkest);
  struct Run {
    int a, b;
    double area;
  };
  std::vector<Run> runs;
  for (int i = 0; i < n;) {
    if (g[i] >= first_level) {
      ++i;
      continue;
    }
    Run r{i, i, 0.0};
    while (r.b + 1 < n && g[r.b + 1] < first_level) ++r.b;
    for (int k = r.a; k <= r.b; ++k) r.area += paper - g[k];
    runs.push_back(r);
    i = r.b + 1;
  }
  if (runs.empty()) return false;
  const auto distance = [&](const Run& r) {
    if (t[r.a] <= 0 && t[r.b] >= 0) return 0.0;
    return std::min(std::abs(t[r.a]), std::abs(t[r.b]));
  };
  const Run run = *std::min_element(runs.begin(), runs.end(), [&](const Run& x, const Run& y) {
    return nearest ? distance(x) < distance(y) : x.area > y.area;
  });
  if (run.a == 0 || run.b == n - 1) return false;
  // The run's inside: the median of its middle half.
  std::vector<double> inside;
  const int quarter = (run.b - run.a) / 4;
  for (int k = run.a + quarter; k <= run.b - quarter; ++k) inside.push_back(g[k]);
  const double level = 0.5 * (paper + UpperMedian(inside));
  int a = run.a, b = run.b;
  while (a > 0 && g[a - 1] < level) --a;
  while (a < b && g[a] >= level) ++a;
  while (b < n - 1 && g[b + 1] < level) ++b;
  while (b > a && g[b] >= level) --b;
  if (a == 0 || b == n - 1 || g[a] >= level || g[b] >= level) return false;
  const double left = t[a - 1] + (level - g[a - 1]) / (g[a] - g[a - 1]) * dt;
  const double right = t[b] + (g[b] - level) / (g[b] - g[b + 1]) * dt;
  const double width = right - left;
  if (!(width >= o.min_body_width_mm && width <= o.max_body_width_mm)) return false;
  *t_centre = 0.5 * (left + right);
  return true;
}

// The profile q + t n, t in [-half, half], cut short of every marker (its
// square widened by kMarkerMarginMm): a marker's black cells are runs as
// dark as a mark's body. False when q itself lies on a marker.
bool ClipAtMarkers(const std::vector<Marker>& markers, double qx, double qy, double nx, double ny, double half,
                   double* t_lo, double* t_hi) {
  *t_lo = -half;
  *t_hi = half;
  for (const Marker& m : markers) {
    const double h = 0.5 * m.size_mm + kMarkerMarginMm;
    // The slabs |x - m.x| <= h and |y - m.y| <= h along the line.
    double enter = -std::numeric_limits<double>::infinity(), leave = -enter;
    for (const auto& [q, d, c] : {std::tuple{qx, nx, m.x_mm}, std::tuple{qy, ny, m.y_mm}}) {
      if (std::abs(d) < 1e-12) {
        if (std::abs(q - c) > h) enter = leave = kNaN;
        continue;
      }
      const double a = (c - h - q) / d, b = (c + h - q) / d;
      enter = std::max(enter, std::min(a, b));
      leave = std::min(leave, std::max(a, b));
    }
    if (!(enter <= leave)) continue;  // the line misses it (NaN included)
    if (enter <= 0.0 && leave >= 0.0) return false;
    if (enter > 0.0) *t_hi = std::min(*t_hi, enter);
    if (leave < 0.0) *t_lo = std::max(*t_lo, leave);
  }
  return true;
}

// sheet_from_robot with the parameters p (kTransformParameters) about the
// centre (cx, cy), and the right-hand normal of direction (ex, ey) through it.
template <typename T>
void Transform(const T* p, double cx, double cy, const T& x, const T& y, T* out_x, T* out_y) {
  using std::cos;
  using std::sin;
  const T c = cos(p[2]), s = sin(p[2]);
  const T dx = (T(1.0) + p[3]) * (x - cx), dy = (T(1.0) + p[4]) * (y - cy);
  *out_x = cx + p[0] + c * dx - s * dy;
  *out_y = cy + p[1] + s * dx + c * dy;
}
template <typename T>
void RightNormal(const T* p, double ex, double ey, T* nx, T* ny) {
  using std::cos;
  using std::sin;
  using std::sqrt;
  const T c = cos(p[2]), s = sin(p[2]);
  const T dx = (T(1.0) + p[3]) * ex, dy = (T(1.0) + p[4]) * ey;
  const T rx = c * dx - s * dy, ry = s * dx + c * dy;
  const T norm = sqrt(rx * rx + ry * ry);
  *nx = ry / norm;
  *ny = -rx / norm;
}

// One mark's residuals, each profile's divided by sqrt(profiles): the
// block's squared norm is the mark's mean squared residual, so every mark
// weighs as one observation and the robust loss acts per mark.
struct MarkCost {
  Path path;
  double cx, cy;
  const MarkMeasurement* mark;
  template <typename T>
  bool operator()(T const* const* parameters, T* residuals) const {
    const T* p = parameters[0];
    const T offset = parameters[1][0];
    const double weight = 1.0 / std::sqrt(static_cast<double>(mark->along_mm.size()));
    for (std::size_t k = 0; k < mark->along_mm.size(); ++k) {
      const double s = mark->along_mm[k];
      T px, py, nx, ny;
      Transform(p, cx, cy, T(path.x0 + s * path.ex), T(path.y0 + s * path.ey), &px, &py);
      RightNormal(p, path.ex, path.ey, &nx, &ny);
      residuals[k] = weight * ((mark->centre_x_mm[k] - px) * nx + (mark->centre_y_mm[k] - py) * ny - offset);
    }
    return true;
  }
};

// The residuals of one mark (not weighted), for its median.
std::vector<double> MarkResiduals(const MarkCost& cost, const double* p, double offset) {
  std::vector<double> r(cost.mark->along_mm.size());
  const double* blocks[2] = {p, &offset};
  cost(blocks, r.data());
  const double weight = 1.0 / std::sqrt(static_cast<double>(r.size()));
  for (double& x : r) x /= weight;
  return r;
}

// What a mark's residual (its profiles' median) may be by its measurement
// alone: the profiles' robust scatter over the square root of their number,
// with the robot's repeatability across the stroke, mm.
double ExpectedMarkScatter(const std::vector<double>& profile_residuals, double repeatability_mm) {
  if (profile_residuals.empty()) return repeatability_mm;
  const double sigma = RobustSigma(profile_residuals, UpperMedian(profile_residuals));
  const double of_median = sigma / std::sqrt(static_cast<double>(profile_residuals.size()));
  return std::sqrt(of_median * of_median + repeatability_mm * repeatability_mm);
}

int DirectionIndex(double direction_deg) {
  const double d = std::fmod(std::fmod(direction_deg, 360.0) + 360.0, 360.0);
  return static_cast<int>(std::lround(d / 90.0)) % 4;
}

std::string Num(double value, int precision = 3) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(precision) << value;
  return out.str();
}

struct FitResult {
  double p[kTransformParameters] = {0, 0, 0, 0, 0};
  double offset = 0;
  bool converged = false;
};

// Solves for the transform and the offset over the marks with `use` set.
FitResult Solve(const std::vector<MarkCost>& costs, const std::vector<bool>& use, const FitResult& start,
                const RegistrationOptions& o) {
  FitResult fit = start;
  ceres::Problem problem;
  for (std::size_t j = 0; j < costs.size(); ++j) {
    if (!use[j]) continue;
    auto* function = new ceres::DynamicAutoDiffCostFunction<MarkCost, 8>(new MarkCost(costs[j]));
    function->AddParameterBlock(kTransformParameters);
    function->AddParameterBlock(1);
    function->SetNumResiduals(static_cast<int>(costs[j].mark->along_mm.size()));
    // Cauchy on the mark's mean squared residual, at scale loss_scale_mm.
    problem.AddResidualBlock(function, new ceres::CauchyLoss(o.loss_scale_mm), fit.p, &fit.offset);
  }
  if (problem.NumResidualBlocks() == 0) return fit;
  if (!o.estimate_scale) {
    problem.SetManifold(fit.p, new ceres::SubsetManifold(kTransformParameters, {3, 4}));
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 100;
  options.function_tolerance = 1e-12;
  options.parameter_tolerance = 1e-12;
  options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  fit.converged = summary.IsSolutionUsable();
  return fit;
}

// The standard errors of the parameters from the used marks' residual
// blocks: (J^T J)^-1 scaled by their mean squared norm per degree of freedom.
void Uncertainty(const std::vector<MarkCost>& costs, const std::vector<bool>& use, const FitResult& fit,
                 const RegistrationOptions& o, SheetRegistration* r) {
  std::vector<int> free = {0, 1, 2};
  if (o.estimate_scale) free = {0, 1, 2, 3, 4};
  const int np = static_cast<int>(free.size()) + 1;
  Eigen::MatrixXd jtj = Eigen::MatrixXd::Zero(np, np);
  double sum_squares = 0.0;
  int marks = 0;
  for (std::size_t j = 0; j < costs.size(); ++j) {
    if (!use[j]) continue;
    const int n = static_cast<int>(costs[j].mark->along_mm.size());
    ceres::DynamicAutoDiffCostFunction<MarkCost, 8> function(new MarkCost(costs[j]));
    function.AddParameterBlock(kTransformParameters);
    function.AddParameterBlock(1);
    function.SetNumResiduals(n);
    std::vector<double> residuals(static_cast<std::size_t>(n));
    std::vector<double> jp(static_cast<std::size_t>(n * kTransformParameters)), jo(static_cast<std::size_t>(n));
    const double* blocks[2] = {fit.p, &fit.offset};
    double* jacobians[2] = {jp.data(), jo.data()};
    function.Evaluate(blocks, residuals.data(), jacobians);
    for (int k = 0; k < n; ++k) {
      Eigen::VectorXd row(np);
      for (int f = 0; f < static_cast<int>(free.size()); ++f) row[f] = jp[k * kTransformParameters + free[f]];
      row[np - 1] = jo[k];
      jtj += row * row.transpose();
      sum_squares += residuals[k] * residuals[k];
    }
    ++marks;
  }
  const int dof = std::max(1, marks - np);
  const double variance = sum_squares / dof;
  const Eigen::MatrixXd covariance = variance * jtj.completeOrthogonalDecomposition().pseudoInverse();
  r->sigma_tx_mm = std::sqrt(covariance(0, 0));
  r->sigma_ty_mm = std::sqrt(covariance(1, 1));
  r->sigma_angle_deg = std::sqrt(covariance(2, 2)) / kRad;
  if (o.estimate_scale) {
    r->sigma_scale_x = std::sqrt(covariance(3, 3));
    r->sigma_scale_y = std::sqrt(covariance(4, 4));
  }
  r->sigma_mark_offset_mm = std::sqrt(covariance(np - 1, np - 1));
}

// Measures each mark's body along its path as `predict` puts it.
std::vector<MarkMeasurement> MeasureMarks(const PhotoSampler& photo, const SheetPlan& sheet,
                                          const std::vector<PlannedStroke>& marks,
                                          const SheetRegistration* predict, double half, bool nearest,
                                          const RegistrationOptions& o) {
  std::vector<MarkMeasurement> out;
  for (const PlannedStroke& s : marks) {
    MarkMeasurement m;
    m.stroke = s.stroke;
    m.direction_deg = s.direction_deg;
    const Path path = PathOf(s);
    std::vector<double> across;
    for (double along = o.profile_start_fraction * path.length; along <= o.profile_end_fraction * path.length + 1e-9;
         along += o.profile_step_mm) {
      ++m.profiles;
      double qx = path.x0 + along * path.ex, qy = path.y0 + along * path.ey;
      double heading = s.direction_deg;
      if (predict != nullptr) {
        predict->Apply(qx, qy, &qx, &qy);
        heading = predict->ApplyToHeading(heading);
      }
      const double nx = std::sin(heading * kRad), ny = -std::cos(heading * kRad);
      double t = 0.0, t_lo = 0.0, t_hi = 0.0;
      if (!ClipAtMarkers(sheet.markers, qx, qy, nx, ny, half, &t_lo, &t_hi)) continue;
      if (!ProfileCentre(photo, qx, qy, nx, ny, t_lo, t_hi, nearest, o, &t)) continue;
      ++m.found;
      m.along_mm.push_back(along);
      m.centre_x_mm.push_back(qx + t * nx);
      m.centre_y_mm.push_back(qy + t * ny);
      // Across from the planned path, robot frame taken as the sheet's.
      const double px = path.x0 + along * path.ex, py = path.y0 + along * path.ey;
      across.push_back((qx + t * nx - px) * std::sin(s.direction_deg * kRad) -
                       (qy + t * ny - py) * std::cos(s.direction_deg * kRad));
    }
    m.across_mm = across.empty() ? kNaN : UpperMedian(across);
    m.residual_mm = kNaN;
    out.push_back(std::move(m));
  }
  return out;
}

// sheet_from_robot to about a quarter of a millimetre before any mark is
// measured: the rigid placement (shift within search_half_width_mm, turn
// within kCoarseMaxTurnDeg) that puts the profiled parts of the marks'
// planned paths on the most ink, searched on a grid and then on a finer
// one about its best. Points on a marker do not count.
SheetRegistration CoarsePlacement(const PhotoSampler& photo, const SheetPlan& sheet,
                                  const std::vector<PlannedStroke>& marks, const RegistrationOptions& o) {
  std::vector<std::pair<double, double>> points;
  for (const PlannedStroke& s : marks) {
    const Path p = PathOf(s);
    for (double along = o.profile_start_fraction * p.length; along <= o.profile_end_fraction * p.length + 1e-9;
         along += o.profile_step_mm) {
      points.emplace_back(p.x0 + along * p.ex, p.y0 + along * p.ey);
    }
  }
  SheetRegistration r;
  r.status = RegistrationStatus::kRegistered;
  r.centre_x_mm = 0.5 * sheet.width_mm;
  r.centre_y_mm = 0.5 * sheet.height_mm;
  const auto on_marker = [&](double x, double y) {
    for (const Marker& m : sheet.markers) {
      const double h = 0.5 * m.size_mm + kMarkerMarginMm;
      if (std::abs(x - m.x_mm) <= h && std::abs(y - m.y_mm) <= h) return true;
    }
    return false;
  };
  // Mean darkness (255 less the grey level) over the points placed by (tx, ty, angle).
  const auto score = [&](double tx, double ty, double angle_deg) {
    const double c = std::cos(angle_deg * kRad), sn = std::sin(angle_deg * kRad);
    double sum = 0.0;
    int n = 0;
    for (const auto& [x, y] : points) {
      const double dx = x - r.centre_x_mm, dy = y - r.centre_y_mm;
      const double px = r.centre_x_mm + tx + c * dx - sn * dy, py = r.centre_y_mm + ty + sn * dx + c * dy;
      if (on_marker(px, py)) continue;
      const double g = photo.At(px, py);
      if (!std::isfinite(g)) continue;
      sum += 255.0 - g;
      ++n;
    }
    return n > 0 ? sum / n : -1.0;
  };
  double best = -2.0, best_tx = 0.0, best_ty = 0.0, best_angle = 0.0;
  const auto search = [&](double tx0, double ty0, double a0, double half_mm, double step_mm, double half_deg,
                          double step_deg) {
    const int nt = static_cast<int>(std::lround(half_mm / step_mm)), na = static_cast<int>(std::lround(half_deg / step_deg));
    double tx1 = tx0, ty1 = ty0, a1 = a0;
    for (int i = -nt; i <= nt; ++i) {
      for (int j = -nt; j <= nt; ++j) {
        for (int k = -na; k <= na; ++k) {
          const double v = score(tx0 + i * step_mm, ty0 + j * step_mm, a0 + k * step_deg);
          if (v > best) best = v, tx1 = tx0 + i * step_mm, ty1 = ty0 + j * step_mm, a1 = a0 + k * step_deg;
        }
      }
    }
    best_tx = tx1, best_ty = ty1, best_angle = a1;
  };
  search(0.0, 0.0, 0.0, o.search_half_width_mm, kCoarseStepMm, kCoarseMaxTurnDeg, kCoarseStepDeg);
  search(best_tx, best_ty, best_angle, kCoarseStepMm, kFineStepMm, kCoarseStepDeg, kFineStepDeg);
  r.tx_mm = best_tx;
  r.ty_mm = best_ty;
  r.angle_deg = best_angle;
  return r;
}

// The robot's scatter across a stroke: from the used marks' residuals
// (`robust`: 1.4826 times their median absolute value, for a first fit
// before any mark is rejected; else their RMS; for the parameters fitted,
// each mark's own measurement scatter taken out), pooled with the prior.
struct Scatter {
  double sigma_mm = kNaN;
  std::string source;
  double marks_sigma_mm = kNaN;
  double measurement_mm = 0.0;
};
Scatter EstimateScatter(const std::vector<MarkCost>& costs, const std::vector<bool>& use, const FitResult& fit,
                        int parameters, bool robust, const RegistrationOptions& o) {
  std::vector<double> magnitudes, measurement;
  double measurement_squares = 0.0;
  for (std::size_t j = 0; j < costs.size(); ++j) {
    if (!use[j]) continue;
    const std::vector<double> profiles = MarkResiduals(costs[j], fit.p, fit.offset);
    magnitudes.push_back(std::abs(UpperMedian(profiles)));
    const double m = ExpectedMarkScatter(profiles, 0.0);
    measurement.push_back(m);
    measurement_squares += m * m;
  }
  Scatter out;
  const int n = static_cast<int>(magnitudes.size());
  if (n > 0) out.measurement_mm = UpperMedian(measurement);
  const int dof = n - parameters;
  double marks_variance = kNaN;
  if (dof >= o.min_scatter_dof) {
    double sum_squares = 0.0;
    for (double m : magnitudes) sum_squares += m * m;
    const double s = robust ? 1.4826 * UpperMedian(magnitudes) * std::sqrt(static_cast<double>(n) / dof)
                            : std::sqrt(sum_squares / dof);
    marks_variance = std::max(0.0, s * s - measurement_squares / n);
    out.marks_sigma_mm = std::sqrt(marks_variance);
  }
  const double prior = o.repeatability_prior_mm;
  if (std::isfinite(prior) && std::isfinite(marks_variance)) {
    out.sigma_mm = std::sqrt((o.prior_weight_marks * prior * prior + dof * marks_variance) /
                             (o.prior_weight_marks + dof));
    out.source = "marks and prior";
  } else if (std::isfinite(prior)) {
    out.sigma_mm = prior;
    out.source = "prior";
  } else {
    out.sigma_mm = out.marks_sigma_mm;
    out.source = "marks";
  }
  return out;
}

// Why the marks are not rigid ("" when they are): fitted with a scale per
// axis as well, one that is well beyond its standard error and moves the
// sheet's edge by more than max_scale_effect_mm.
std::string NotRigid(const std::vector<MarkCost>& costs, const std::vector<bool>& use, const FitResult& rigid,
                     const SheetPlan& sheet, const RegistrationOptions& o) {
  // The scales need marks beyond their parameters to be told from scatter.
  const int used = static_cast<int>(std::count(use.begin(), use.end(), true));
  if (used - 6 < o.min_scatter_dof) return "";
  RegistrationOptions scaled = o;
  scaled.estimate_scale = true;
  const FitResult fit = Solve(costs, use, rigid, scaled);
  if (!fit.converged) return "";
  SheetRegistration r;
  Uncertainty(costs, use, fit, scaled, &r);
  const double half[2] = {0.5 * sheet.width_mm, 0.5 * sheet.height_mm};
  const double sigma[2] = {r.sigma_scale_x, r.sigma_scale_y};
  for (int axis = 0; axis < 2; ++axis) {
    const double excess = fit.p[3 + axis];
    const double effect = std::abs(excess) * half[axis];
    if (std::abs(excess) > o.scale_sigmas * sigma[axis] && effect > o.max_scale_effect_mm) {
      std::ostringstream out;
      out << std::fixed << std::setprecision(5) << "the marks are not rigid: they fit a scale of "
          << 1.0 + fit.p[3] << " x " << 1.0 + fit.p[4] << " (+- " << r.sigma_scale_x << ", " << r.sigma_scale_y
          << "), " << std::setprecision(3) << effect << " mm at the sheet's " << (axis == 0 ? "side" : "top")
          << " edge (a stretched or cockled sheet, a machine whose steps are off)";
      return out.str();
    }
  }
  return "";
}

// kRegistered or kPlaced, with the reason: a footprint's origin across from
// the registered path is off by the robot's scatter and the transform's
// error (over the sheet); from the body's centre line, by the brush's
// offset (at the marks' pressure and inclination) and the measurement.
void ChooseOrigin(const SheetPlan& sheet, const RegistrationOptions& o, SheetRegistration* r) {
  const double spread_sq = (sheet.width_mm * sheet.width_mm + sheet.height_mm * sheet.height_mm) / 12.0;
  const double angle = r->sigma_angle_deg * kRad;
  const double transform =
      std::sqrt(r->sigma_tx_mm * r->sigma_tx_mm + r->sigma_ty_mm * r->sigma_ty_mm + angle * angle * spread_sq);
  r->path_error_mm = std::hypot(r->robot_scatter_mm, transform);
  r->centre_line_error_mm =
      std::sqrt(r->mark_offset_mm * r->mark_offset_mm + r->measurement_scatter_mm * r->measurement_scatter_mm +
                o.centre_line_sigma_mm * o.centre_line_sigma_mm);
  std::ostringstream out;
  out << std::fixed << std::setprecision(3);
  if (r->path_error_mm <= r->centre_line_error_mm) {
    r->status = RegistrationStatus::kRegistered;
    out << "origin at the registered tool point: off by " << r->path_error_mm << " mm (the robot's scatter "
        << r->robot_scatter_mm << " mm from the " << r->robot_scatter_source << ", the transform's "
        << transform << " mm), the body's centre line by " << r->centre_line_error_mm
        << " mm (the brush's offset " << r->mark_offset_mm << " mm)";
  } else {
    r->status = RegistrationStatus::kPlaced;
    out << "origin across at the body's centre line: off by " << r->centre_line_error_mm
        << " mm (the brush's offset " << r->mark_offset_mm << " mm, the measurement's "
        << r->measurement_scatter_mm << " mm), the registered tool point by " << r->path_error_mm
        << " mm (the robot's scatter " << r->robot_scatter_mm << " mm from the " << r->robot_scatter_source
        << ")";
  }
  r->reason = out.str();
}

}  // namespace

void RegistrationOptions::Check() const {
  const auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      throw Error(std::string("RegistrationOptions: ") + name + " must be > 0");
    }
  };
  positive(search_half_width_mm, "search_half_width_mm");
  positive(profile_step_mm, "profile_step_mm");
  positive(profile_samples_per_mm, "profile_samples_per_mm");
  positive(min_body_width_mm, "min_body_width_mm");
  positive(refine_half_width_mm, "refine_half_width_mm");
  positive(loss_scale_mm, "loss_scale_mm");
  positive(max_mark_residual_mm, "max_mark_residual_mm");
  positive(max_rms_mm, "max_rms_mm");
  positive(rejection_factor, "rejection_factor");
  positive(agreement_factor, "agreement_factor");
  if (!(std::isnan(repeatability_prior_mm) || (repeatability_prior_mm >= 0.0 && std::isfinite(repeatability_prior_mm)))) {
    throw Error("RegistrationOptions: repeatability_prior_mm must be >= 0 (or NaN: unknown)");
  }
  if (!(prior_weight_marks >= 0.0) || !std::isfinite(prior_weight_marks)) {
    throw Error("RegistrationOptions: prior_weight_marks must be >= 0");
  }
  if (min_scatter_dof < 1) throw Error("RegistrationOptions: min_scatter_dof must be >= 1");
  positive(max_scatter_mm, "max_scatter_mm");
  positive(scale_sigmas, "scale_sigmas");
  positive(max_scale_effect_mm, "max_scale_effect_mm");
  if (!(centre_line_sigma_mm >= 0.0) || !std::isfinite(centre_line_sigma_mm)) {
    throw Error("RegistrationOptions: centre_line_sigma_mm must be >= 0");
  }
  if (!(profile_start_fraction >= 0.0 && profile_start_fraction < profile_end_fraction &&
        profile_end_fraction <= 1.0)) {
    throw Error("RegistrationOptions: need 0 <= profile_start_fraction < profile_end_fraction <= 1");
  }
  if (!(max_body_width_mm > min_body_width_mm)) {
    throw Error("RegistrationOptions: max_body_width_mm must be > min_body_width_mm");
  }
  if (!(min_profile_fraction >= 0.0 && min_profile_fraction <= 1.0)) {
    throw Error("RegistrationOptions: min_profile_fraction must be in [0, 1]");
  }
  if (!(max_rejected_fraction >= 0.0 && max_rejected_fraction < 1.0)) {
    throw Error("RegistrationOptions: max_rejected_fraction must be in [0, 1)");
  }
  if (min_marks_per_direction < 1) throw Error("RegistrationOptions: min_marks_per_direction must be >= 1");
  across_origin.Check();
}

std::string RegistrationStatusToString(RegistrationStatus status) {
  switch (status) {
    case RegistrationStatus::kNoMarks: return "no_marks";
    case RegistrationStatus::kRegistered: return "registered";
    case RegistrationStatus::kFallback: return "fallback";
    case RegistrationStatus::kPlaced: return "placed";
  }
  return "no_marks";
}

RegistrationStatus StringToRegistrationStatus(const std::string& text) {
  if (text == "no_marks") return RegistrationStatus::kNoMarks;
  if (text == "registered") return RegistrationStatus::kRegistered;
  if (text == "fallback") return RegistrationStatus::kFallback;
  if (text == "placed") return RegistrationStatus::kPlaced;
  throw Error("unknown registration status '" + text + "' (no_marks, registered, fallback or placed)");
}

std::array<double, 9> SheetRegistration::Matrix() const {
  if (!IsUsable()) return {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const double c = std::cos(angle_deg * kRad), s = std::sin(angle_deg * kRad);
  const double a = c * scale_x, b = -s * scale_y, d = s * scale_x, e = c * scale_y;
  return {a, b, centre_x_mm + tx_mm - a * centre_x_mm - b * centre_y_mm,
          d, e, centre_y_mm + ty_mm - d * centre_x_mm - e * centre_y_mm,
          0, 0, 1};
}

void SheetRegistration::Apply(double x_robot, double y_robot, double* x_sheet, double* y_sheet) const {
  const std::array<double, 9> m = Matrix();
  const double x = m[0] * x_robot + m[1] * y_robot + m[2];
  const double y = m[3] * x_robot + m[4] * y_robot + m[5];
  *x_sheet = x;
  *y_sheet = y;
}

double SheetRegistration::ApplyToHeading(double heading_deg) const {
  if (!IsUsable()) return heading_deg;
  const std::array<double, 9> m = Matrix();
  const double ex = std::cos(heading_deg * kRad), ey = std::sin(heading_deg * kRad);
  const double dx = m[0] * ex + m[1] * ey, dy = m[3] * ex + m[4] * ey;
  // Kept near the input (no wrap), so that 90 stays about 90.
  return heading_deg + std::remainder(std::atan2(dy, dx) / kRad - heading_deg, 360.0);
}

PlannedStroke SheetRegistration::Register(const PlannedStroke& stroke) const {
  PlannedStroke out = stroke;
  Apply(stroke.x_mm, stroke.y_mm, &out.x_mm, &out.y_mm);
  out.direction_deg = ApplyToHeading(stroke.direction_deg);
  return out;
}

std::string SheetRegistration::BriefReport() const {
  std::ostringstream out;
  if (status == RegistrationStatus::kNoMarks) return reason;
  if (status == RegistrationStatus::kFallback) {
    return "not registered (" + std::to_string(marks_found) + "/" + std::to_string(marks_planned) +
           " marks found): " + reason;
  }
  out << std::fixed << std::setprecision(3) << (OriginFromPath() ? "registered" : "placed") << " from "
      << marks_used << "/" << marks_planned << " marks: sheet_from_robot " << tx_mm << ", " << ty_mm << " mm, " << angle_deg << " deg (+- "
      << sigma_tx_mm << ", " << sigma_ty_mm << " mm, " << std::setprecision(4) << sigma_angle_deg
      << " deg)";
  if (sigma_scale_x > 0.0 || sigma_scale_y > 0.0) {
    out << std::setprecision(5) << ", scale " << scale_x << " x " << scale_y;
  }
  out << std::setprecision(3) << ", RMS " << rms_mm << " mm; the brush's offset at the marks "
      << mark_offset_mm << " mm (+- " << sigma_mark_offset_mm << "); the robot's scatter across "
      << robot_scatter_mm << " mm (" << robot_scatter_source << "); " << reason;
  return out.str();
}

SheetRegistration FitSheetRegistration(const SheetPlan& sheet, const std::vector<PlannedStroke>& strokes,
                                       std::vector<MarkMeasurement> marks, const RegistrationOptions& o) {
  o.Check();
  SheetRegistration r;
  r.centre_x_mm = 0.5 * sheet.width_mm;
  r.centre_y_mm = 0.5 * sheet.height_mm;
  std::map<int, const PlannedStroke*> planned;
  for (const PlannedStroke& s : strokes) {
    if (s.role == StrokeRole::kRegistration) planned[s.stroke] = &s;
  }
  r.marks_planned = static_cast<int>(planned.size());
  if (planned.empty()) {
    r.status = RegistrationStatus::kNoMarks;
    r.reason = "no registration marks on this sheet in the plan: each footprint's origin across is "
               "its body's centre line";
    return r;
  }
  std::vector<MarkCost> costs;
  std::vector<bool> use;
  std::set<int> directions_planned;
  for (MarkMeasurement& m : marks) {
    const auto it = planned.find(m.stroke);
    THROW_CHECK_MSG(it != planned.end(), "a measured mark is one of the plan's marks");
    directions_planned.insert(DirectionIndex(it->second->direction_deg));
    const bool found = !m.along_mm.empty() && m.found >= o.min_profile_fraction * m.profiles;
    if (!found) m.why = "its body was found on " + std::to_string(m.found) + " of " + std::to_string(m.profiles) + " profiles";
    r.marks_found += found;
    costs.push_back({PathOf(*it->second), r.centre_x_mm, r.centre_y_mm, &m});
    use.push_back(found);
  }
  r.status = RegistrationStatus::kFallback;
  const auto direction_counts = [&]() {
    std::array<int, 4> count{};
    for (std::size_t j = 0; j < marks.size(); ++j) {
      if (use[j]) ++count[static_cast<std::size_t>(DirectionIndex(marks[j].direction_deg))];
    }
    return count;
  };
  const auto enough = [&](std::string* why) {
    const std::array<int, 4> count = direction_counts();
    std::ostringstream text;
    text << "marks used by direction 0/90/180/270 deg: " << count[0] << "/" << count[1] << "/" << count[2]
         << "/" << count[3];
    bool ok = true;
    for (int d : directions_planned) ok = ok && count[static_cast<std::size_t>(d)] >= o.min_marks_per_direction;
    // Both axes, and both ways along one of them (the offset apart from the shift).
    const bool x_axis = count[0] + count[2] > 0, y_axis = count[1] + count[3] > 0;
    const bool opposite = (count[0] > 0 && count[2] > 0) || (count[1] > 0 && count[3] > 0);
    ok = ok && x_axis && y_axis && opposite;
    *why = text.str();
    return ok;
  };
  std::string why;
  if (!enough(&why)) {
    r.reason = "too few registration marks found (" + why + ")";
    r.marks = std::move(marks);
    return r;
  }
  // The robot's scatter, first robustly from every mark found (a wrong one
  // cannot inflate it); the marks far beyond it and beyond what their own
  // measurement explains rejected, and the fit repeated with the loss at
  // the scatter, the scatter now from the kept marks' RMS (the median of a
  // few marks' residuals is a noisy figure), until the marks used no
  // longer change: a mark rejected against a first, narrow estimate comes
  // back when the refit says the robot scatters that much. The first fit's loss is as wide as a robot
  // may scatter, so that no subset of the marks captures it.
  const int parameters = (o.estimate_scale ? 5 : 3) + 1;
  const std::vector<bool> found = use;
  RegistrationOptions fitting = o;
  fitting.loss_scale_mm = std::max(o.loss_scale_mm, o.max_scatter_mm);
  FitResult fit;
  Scatter scatter;
  int rejected = 0;
  for (int pass = 0; pass < kMaxRejectionPasses; ++pass) {
    fit = Solve(costs, use, fit, fitting);
    scatter = EstimateScatter(costs, use, fit, parameters, pass == 0, o);
    std::vector<bool> next = found;
    rejected = 0;
    for (std::size_t j = 0; j < costs.size(); ++j) {
      if (!found[j]) continue;
      const std::vector<double> profiles = MarkResiduals(costs[j], fit.p, fit.offset);
      const double residual = std::abs(UpperMedian(profiles));
      const double expected = std::hypot(ExpectedMarkScatter(profiles, 0.0), scatter.sigma_mm);
      const double limit = std::max(o.max_mark_residual_mm, o.rejection_factor * expected);
      marks[j].why.clear();
      if (residual > limit) {
        next[j] = false;
        ++rejected;
        marks[j].why = "its residual " + Num(residual) + " mm is over " + Num(limit) + " mm";
      }
    }
    if (std::isfinite(scatter.sigma_mm)) {
      fitting.loss_scale_mm = std::max(o.loss_scale_mm, 2.0 * scatter.sigma_mm);
    }
    if (next == use && pass > 0) break;
    use = next;
  }
  fit = Solve(costs, use, fit, fitting);
  scatter = EstimateScatter(costs, use, fit, parameters, false, o);
  r.robot_scatter_mm = scatter.sigma_mm;
  r.robot_scatter_source = scatter.source;
  r.marks_scatter_mm = scatter.marks_sigma_mm;
  r.measurement_scatter_mm = scatter.measurement_mm;
  double sum = 0.0, expected = 0.0;
  for (std::size_t j = 0; j < costs.size(); ++j) {
    if (marks[j].along_mm.empty()) continue;
    const std::vector<double> profiles = MarkResiduals(costs[j], fit.p, fit.offset);
    marks[j].residual_mm = UpperMedian(profiles);
    marks[j].used = use[j];
    if (use[j]) {
      sum += marks[j].residual_mm * marks[j].residual_mm;
      const double e = std::hypot(ExpectedMarkScatter(profiles, 0.0), scatter.sigma_mm);
      expected += e * e;
      ++r.marks_used;
    }
  }
  r.rms_mm = r.marks_used > 0 ? std::sqrt(sum / r.marks_used) : kNaN;
  r.expected_rms_mm = r.marks_used > 0 ? std::sqrt(expected / r.marks_used) : kNaN;
  const double max_rms = std::max(o.max_rms_mm, o.agreement_factor * r.expected_rms_mm);
  // The scatter the residuals' RMS says, beside the robust estimate: marks
  // wrong each by their own amount have tails no robot's scatter has.
  const double rms_scatter =
      r.marks_used > 0
          ? std::sqrt(std::max(0.0, r.rms_mm * r.rms_mm -
                                        scatter.measurement_mm * scatter.measurement_mm))
          : kNaN;
  r.tx_mm = fit.p[0];
  r.ty_mm = fit.p[1];
  r.angle_deg = fit.p[2] / kRad;
  r.scale_x = 1.0 + fit.p[3];
  r.scale_y = 1.0 + fit.p[4];
  r.mark_offset_mm = fit.offset;
  Uncertainty(costs, use, fit, o, &r);
  const bool agree = enough(&why);
  const std::string not_rigid = agree && fit.converged && !o.estimate_scale
                                    ? NotRigid(costs, use, fit, sheet, o)
                                    : std::string();
  r.marks = std::move(marks);
  if (!fit.converged) {
    r.reason = "the fit of the marks did not converge";
  } else if (!agree) {
    r.reason = "too few registration marks agree (" + why + "; " + std::to_string(rejected) + " rejected)";
  } else if (rejected > o.max_rejected_fraction * r.marks_found) {
    r.reason = "the marks disagree: " + std::to_string(rejected) + " of " + std::to_string(r.marks_found) +
               " found are far from the transform of the others";
  } else if (!std::isfinite(scatter.sigma_mm)) {
    r.reason = "too few marks (" + std::to_string(r.marks_used) +
               ") to estimate the robot's scatter across a stroke, and no repeatability given";
  } else if (!(std::max(scatter.sigma_mm, rms_scatter) <= o.max_scatter_mm)) {
    r.reason = "the marks disagree: they scatter " + Num(std::max(scatter.sigma_mm, rms_scatter)) +
               " mm across, over the " + Num(o.max_scatter_mm) + " mm a robot may";
  } else if (!(r.rms_mm <= max_rms)) {
    r.reason = "the marks disagree: their residuals' RMS " + Num(r.rms_mm) + " mm is over " + Num(max_rms) +
               " mm (not rigid within their uncertainty: their measurement and the robot's scatter " +
               Num(scatter.sigma_mm) + " mm explain " + Num(r.expected_rms_mm) + " mm)";
  } else if (!not_rigid.empty()) {
    r.reason = not_rigid;
  } else {
    ChooseOrigin(sheet, o, &r);
  }
  return r;
}

bool ChooseAlongOrigin(const std::vector<double>& reference_along_mm, const RegistrationOptions& o,
                       SheetRegistration* r) {
  if (!r->OriginFromPath()) return false;
  std::vector<double> along;
  for (double v : reference_along_mm) {
    if (std::isfinite(v)) along.push_back(v);
  }
  if (static_cast<int>(along.size()) < o.min_along_lines) return false;
  r->along_scatter_mm = RobustSigma(along, UpperMedian(along));
  const double limit = std::max(o.min_along_scatter_mm, o.along_scatter_factor * r->path_error_mm);
  r->along_from_reference = r->along_scatter_mm > limit;
  r->reason += "; along, " + std::string(r->along_from_reference ? "each footprint's reference line" : "the registered dwell") +
               ": the reference lines scatter " + Num(r->along_scatter_mm) + " mm along (limit " + Num(limit) + " mm)";
  return r->along_from_reference;
}

SheetRegistration RegisterSheet(const Image8& gray, const SheetHomography& homography, const SheetPlan& sheet,
                                const std::vector<PlannedStroke>& strokes, const RegistrationOptions& o) {
  o.Check();
  std::vector<PlannedStroke> marks;
  for (const PlannedStroke& s : strokes) {
    if (s.role == StrokeRole::kRegistration) marks.push_back(s);
  }
  const PhotoSampler photo(gray, homography);
  // First where the marks' ink lies as a whole (their paths moved and
  // turned as one: marks side by side, their reference lines and the dwell
  // footprints, which a wide search across each mark alone may take for its
  // body, do not line up with the others); then, twice, along the lines
  // the placement predicts, the run nearest each.
  const SheetRegistration coarse = CoarsePlacement(photo, sheet, marks, o);
  SheetRegistration first = FitSheetRegistration(
      sheet, strokes, MeasureMarks(photo, sheet, marks, &coarse, o.refine_half_width_mm, true, o), o);
  if (!first.IsUsable()) return first;
  SheetRegistration second =
      FitSheetRegistration(sheet, strokes, MeasureMarks(photo, sheet, marks, &first, o.refine_half_width_mm, true, o), o);
  return second;
}

}  // namespace brushlab
