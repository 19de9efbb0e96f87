#include "calibration/marker_lens_fit.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include <ceres/ceres.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "datasets/error.h"

namespace brushlab {
namespace {

using Point = std::array<double, 2>;

// Fewest inlier corners for a homography.
constexpr int kMinCorners = 8;
// Rounds of "fit, then take the corners within the threshold" before the
// inliers must have settled.
constexpr int kInlierRounds = 5;

// The lens terms: indices into (k1, k2, p1, p2) left free.
struct Candidate {
  std::string name;
  std::vector<int> free;
};

// The homography between normalised sheet coordinates and normalised ideal
// image coordinates (8 entries, the ninth 1) and the lens terms.
struct Model {
  std::array<double, 8> h{};
  std::array<double, 4> k{};
};

// Reprojection error of one corner: the sheet point through the homography
// and the lens to photo pixels, minus where it was detected.
struct CornerCost {
  double xs, ys;  // normalised sheet point
  double u, v;    // detected, photo px
  double f, cx, cy;

  template <typename T>
  bool operator()(const T* h, const T* k, T* residual) const {
    const T w = h[6] * xs + h[7] * ys + 1.0;
    const T x = (h[0] * xs + h[1] * ys + h[2]) / w;
    const T y = (h[3] * xs + h[4] * ys + h[5]) / w;
    const T r2 = x * x + y * y;
    const T radial = 1.0 + r2 * (k[0] + r2 * k[1]);
    const T xd = x * radial + 2.0 * k[2] * x * y + k[3] * (r2 + 2.0 * x * x);
    const T yd = y * radial + k[2] * (r2 + 2.0 * y * y) + 2.0 * k[3] * x * y;
    residual[0] = cx + f * xd - u;
    residual[1] = cy + f * yd - v;
    return true;
  }
};

class CornerProblem {
 public:
  CornerProblem(const std::vector<Point>& sheet_mm, const std::vector<Point>& photo_px,
                const CameraModel& base)
      : photo_px_(photo_px), base_(base) {
    double mx = 0, my = 0;
    for (const Point& p : sheet_mm) mx += p[0], my += p[1];
    mx /= sheet_mm.size();
    my /= sheet_mm.size();
    double spread = 0;
    for (const Point& p : sheet_mm) spread += std::hypot(p[0] - mx, p[1] - my);
    scale_ = std::max(1e-9, spread / sheet_mm.size());
    x0_ = mx;
    y0_ = my;
    for (const Point& p : sheet_mm) normalised_.push_back({(p[0] - x0_) / scale_, (p[1] - y0_) / scale_});
  }

  // A model from a homography sheet mm -> undistorted px, no lens.
  Model FromPixelHomography(const cv::Matx33d& image_from_sheet) const {
    const cv::Matx33d n = NormalisedFromPixel() * image_from_sheet * SheetFromNormalised();
    Model m;
    for (int i = 0; i < 8; ++i) m.h[i] = n.val[i] / n.val[8];
    return m;
  }

  cv::Matx33d PixelHomography(const Model& m) const {
    cv::Matx33d n;
    for (int i = 0; i < 8; ++i) n.val[i] = m.h[i];
    n.val[8] = 1.0;
    const cv::Matx33d h = NormalisedFromPixel().inv() * n * SheetFromNormalised().inv();
    return h * (1.0 / h.val[8]);
  }

  // Detected minus predicted, photo px.
  Point Residual(const Model& m, std::size_t i) const {
    const CornerCost cost = Cost(i);
    double r[2];
    cost(m.h.data(), m.k.data(), r);
    return {-r[0], -r[1]};
  }

  double SumOfSquares(const Model& m, const std::vector<int>& corners) const {
    double sum = 0;
    for (int i : corners) {
      const Point r = Residual(m, static_cast<std::size_t>(i));
      sum += r[0] * r[0] + r[1] * r[1];
    }
    return sum;
  }

  // Least squares (or Huber, scale `huber_px`, when > 0) over `corners` with
  // the terms of `candidate` free and the others 0.
  void Fit(const std::vector<int>& corners, const Candidate& candidate, double huber_px,
           Model* m) const {
    std::array<bool, 4> is_free{};
    for (int i : candidate.free) is_free[static_cast<std::size_t>(i)] = true;
    for (int i = 0; i < 4; ++i) {
      if (!is_free[i]) m->k[i] = 0.0;
    }
    ceres::Problem::Options problem_options;
    ceres::Problem problem(problem_options);
    for (int i : corners) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<CornerCost, 2, 8, 4>(new CornerCost(Cost(static_cast<std::size_t>(i)))),
          huber_px > 0 ? new ceres::HuberLoss(huber_px) : nullptr, m->h.data(), m->k.data());
    }
    std::vector<int> fixed;
    for (int i = 0; i < 4; ++i) {
      if (!is_free[i]) fixed.push_back(i);
    }
    if (fixed.size() == 4) {
      problem.SetParameterBlockConstant(m->k.data());
    } else if (!fixed.empty()) {
      problem.SetManifold(m->k.data(), new ceres::SubsetManifold(4, fixed));
    }
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::DENSE_QR;
    options.max_num_iterations = 100;
    options.function_tolerance = 1e-14;
    options.parameter_tolerance = 1e-14;
    options.gradient_tolerance = 1e-16;
    options.logging_type = ceres::SILENT;
    options.num_threads = 1;
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
  }

  CameraModel Camera(const Model& m) const {
    CameraModel camera = base_;
    camera.distortion = {m.k[0], m.k[1], m.k[2], m.k[3], 0.0};
    return camera;
  }

 private:
  CornerCost Cost(std::size_t i) const {
    return {normalised_[i][0], normalised_[i][1], photo_px_[i][0], photo_px_[i][1],
            base_.fx_px,       base_.cx_px,       base_.cy_px};
  }
  cv::Matx33d SheetFromNormalised() const { return {scale_, 0, x0_, 0, scale_, y0_, 0, 0, 1}; }
  cv::Matx33d NormalisedFromPixel() const {
    const double f = base_.fx_px;
    return {1 / f, 0, -base_.cx_px / f, 0, 1 / f, -base_.cy_px / f, 0, 0, 1};
  }

  std::vector<Point> normalised_;
  const std::vector<Point>& photo_px_;
  CameraModel base_;
  double x0_ = 0, y0_ = 0, scale_ = 1;
};

std::vector<cv::Point2f> ToFloat(const std::vector<Point>& points) {
  std::vector<cv::Point2f> out;
  for (const Point& p : points) out.emplace_back(static_cast<float>(p[0]), static_cast<float>(p[1]));
  return out;
}

std::array<double, 9> ToArray(const cv::Matx33d& h) {
  std::array<double, 9> a{};
  for (int i = 0; i < 9; ++i) a[static_cast<std::size_t>(i)] = h.val[i] / h.val[8];
  return a;
}

// The plain homography as the sheet has always had it: RANSAC within
// `threshold_px`, then least squares (and OpenCV's refinement) over its
// inliers. False when none fits.
bool PlainHomography(const std::vector<cv::Point2f>& sheet, const std::vector<cv::Point2f>& image,
                     double threshold_px, cv::Matx33d* h, std::vector<bool>* inlier) {
  std::vector<unsigned char> mask;
  cv::Mat found = cv::findHomography(sheet, image, cv::RANSAC, threshold_px, mask, 2000, 0.999);
  if (found.empty()) return false;
  std::vector<cv::Point2f> in_sheet, in_image;
  inlier->assign(sheet.size(), false);
  for (std::size_t i = 0; i < mask.size(); ++i) {
    if (mask[i]) {
      in_sheet.push_back(sheet[i]);
      in_image.push_back(image[i]);
      (*inlier)[i] = true;
    }
  }
  if (in_sheet.size() >= static_cast<std::size_t>(kMinCorners)) {
    const cv::Mat refined = cv::findHomography(in_sheet, in_image, 0);
    if (!refined.empty()) found = refined;
  }
  *h = cv::Matx33d(found);
  return true;
}

// Least squares over the inliers only (no RANSAC): the "before distortion"
// homography on the same corners.
cv::Matx33d LeastSquaresHomography(const std::vector<cv::Point2f>& sheet,
                                   const std::vector<cv::Point2f>& image,
                                   const std::vector<bool>& inlier) {
  std::vector<cv::Point2f> in_sheet, in_image;
  for (std::size_t i = 0; i < sheet.size(); ++i) {
    if (inlier[i]) {
      in_sheet.push_back(sheet[i]);
      in_image.push_back(image[i]);
    }
  }
  const cv::Mat h = cv::findHomography(in_sheet, in_image, 0);
  return h.empty() ? cv::Matx33d::eye() : cv::Matx33d(h);
}

Point Apply(const cv::Matx33d& h, const Point& p) {
  const cv::Vec3d q = h * cv::Vec3d(p[0], p[1], 1.0);
  return {q[0] / q[2], q[1] / q[2]};
}

std::vector<int> Within(const CornerProblem& problem, const Model& m, std::size_t n,
                        double threshold_px) {
  std::vector<int> out;
  for (std::size_t i = 0; i < n; ++i) {
    const Point r = problem.Residual(m, i);
    if (std::hypot(r[0], r[1]) < threshold_px) out.push_back(static_cast<int>(i));
  }
  return out;
}

// Fits `candidate` and takes the corners within the threshold, until they
// settle.
std::vector<int> FitWithInliers(const CornerProblem& problem, const Candidate& candidate,
                                std::size_t n, double threshold_px, std::vector<int> corners,
                                Model* m) {
  for (int round = 0; round < kInlierRounds; ++round) {
    problem.Fit(corners, candidate, 0.0, m);
    std::vector<int> next = Within(problem, *m, n, threshold_px);
    if (next == corners || static_cast<int>(next.size()) < kMinCorners) break;
    corners = std::move(next);
  }
  return corners;
}

}  // namespace

void LensFitOptions::Check() const {
  if (!(search_threshold_fraction > 0.0 && search_threshold_fraction < 0.1)) {
    throw Error("LensFitOptions: search_threshold_fraction must be in (0, 0.1)");
  }
  if (!(min_rms_gain_px >= 0.0)) throw Error("LensFitOptions: min_rms_gain_px must be >= 0");
}

bool FitSheetCamera(const std::vector<Point>& sheet_mm, const std::vector<Point>& photo_px,
                    int width_px, int height_px, const CameraModel& camera,
                    double inlier_threshold_px, const LensFitOptions& options, SheetCameraFit* fit) {
  options.Check();
  THROW_CHECK(sheet_mm.size() == photo_px.size());
  THROW_CHECK(inlier_threshold_px > 0.0);
  const std::size_t n = sheet_mm.size();
  if (n < static_cast<std::size_t>(kMinCorners)) return false;
  const std::vector<cv::Point2f> sheet = ToFloat(sheet_mm);
  const std::vector<cv::Point2f> image = ToFloat(photo_px);
  *fit = SheetCameraFit();
  cv::Matx33d image_from_sheet;  // to undistorted px
  std::vector<bool> inlier;
  CameraModel lens;
  lens.width_px = width_px;
  lens.height_px = height_px;

  if (camera.source == CameraModelSource::kFile) {
    // The corners undistorted by the calibrated camera; the homography in
    // undistorted pixels. A corner the model cannot undistort stays as it is
    // (RANSAC then leaves it out).
    std::vector<cv::Point2f> undistorted;
    for (const Point& p : photo_px) {
      double c = p[0], r = p[1];
      camera.Undistort(p[0], p[1], &c, &r);
      undistorted.emplace_back(static_cast<float>(c), static_cast<float>(r));
    }
    if (!PlainHomography(sheet, undistorted, inlier_threshold_px, &image_from_sheet, &inlier)) {
      return false;
    }
    lens = camera;
    fit->selection = "camera file " + camera.file_name;
  } else if (!options.self_calibrate) {
    if (!PlainHomography(sheet, image, inlier_threshold_px, &image_from_sheet, &inlier)) return false;
    fit->selection = "none (self-calibration off)";
  } else {
    // Inliers of a homography alone, widely; then the richest model, robustly.
    const double search_px =
        std::max(inlier_threshold_px,
                 options.search_threshold_fraction * std::hypot(width_px, height_px));
    cv::Matx33d first;
    std::vector<bool> first_inlier;
    if (!PlainHomography(sheet, image, search_px, &first, &first_inlier)) return false;
    std::vector<Candidate> candidates = {{"none", {}}, {"k1", {0}}};
    if (options.allow_k2) candidates.push_back({"k1 k2", {0, 1}});
    if (options.allow_tangential) candidates.push_back({"k1 p1 p2", {0, 2, 3}});
    if (options.allow_k2 && options.allow_tangential) candidates.push_back({"k1 k2 p1 p2", {0, 1, 2, 3}});
    const CornerProblem problem(sheet_mm, photo_px, NominalCameraModel(width_px, height_px));
    std::vector<int> corners;
    for (std::size_t i = 0; i < n; ++i) {
      if (first_inlier[i]) corners.push_back(static_cast<int>(i));
    }
    if (static_cast<int>(corners.size()) < kMinCorners) return false;
    Model richest = problem.FromPixelHomography(first);
    problem.Fit(corners, candidates.back(), 0.5 * inlier_threshold_px, &richest);
    corners = Within(problem, richest, n, inlier_threshold_px);
    if (static_cast<int>(corners.size()) < kMinCorners) return false;
    corners = FitWithInliers(problem, candidates.back(), n, inlier_threshold_px, corners, &richest);
    // Model selection on those corners.
    const double residuals = 2.0 * static_cast<double>(corners.size());
    std::size_t best = 0;
    double best_bic = 0.0;
    std::vector<Model> models(candidates.size(), richest);
    std::vector<double> rms(candidates.size(), 0.0);
    std::ostringstream selection;
    selection << std::fixed << std::setprecision(3);
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      const double parameters = 8.0 + static_cast<double>(candidates[c].free.size());
      if (residuals < parameters + 4.0) continue;
      problem.Fit(corners, candidates[c], 0.0, &models[c]);
      const double sum = problem.SumOfSquares(models[c], corners);
      rms[c] = std::sqrt(sum / corners.size());
      const double bic = residuals * std::log(std::max(sum, 1e-300) / residuals) +
                         parameters * std::log(residuals);
      selection << (c ? ", " : "") << candidates[c].name << " " << rms[c] << " px";
      if (c == 0 || bic < best_bic) {
        best = c;
        best_bic = bic;
      }
    }
    if (best > 0 && rms[0] - rms[best] < options.min_rms_gain_px) best = 0;
    selection << " -> " << candidates[best].name;
    fit->selection = selection.str();
    if (best == 0) {
      if (!PlainHomography(sheet, image, inlier_threshold_px, &image_from_sheet, &inlier)) {
        return false;
      }
    } else {
      Model chosen = models[best];
      corners = FitWithInliers(problem, candidates[best], n, inlier_threshold_px,
                               Within(problem, chosen, n, inlier_threshold_px), &chosen);
      if (static_cast<int>(corners.size()) < kMinCorners) return false;
      image_from_sheet = problem.PixelHomography(chosen);
      inlier.assign(n, false);
      for (int i : corners) inlier[static_cast<std::size_t>(i)] = true;
      lens = problem.Camera(chosen);
      lens.source = CameraModelSource::kSelf;
    }
  }

  fit->image_from_sheet = ToArray(image_from_sheet);
  fit->inlier = inlier;
  const cv::Matx33d before = LeastSquaresHomography(sheet, image, inlier);
  double sum = 0.0, sum_before = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    Point predicted = Apply(image_from_sheet, sheet_mm[i]);
    if (lens.HasDistortion()) lens.Distort(predicted[0], predicted[1], &predicted[0], &predicted[1]);
    const Point r = {photo_px[i][0] - predicted[0], photo_px[i][1] - predicted[1]};
    const Point plain = Apply(before, sheet_mm[i]);
    const double r_before = std::hypot(photo_px[i][0] - plain[0], photo_px[i][1] - plain[1]);
    fit->residual_px.push_back(r);
    fit->residual_before_distortion_px.push_back(r_before);
    if (inlier[i]) {
      sum += r[0] * r[0] + r[1] * r[1];
      sum_before += r_before * r_before;
      ++fit->num_inliers;
    }
  }
  fit->rms_px = fit->num_inliers ? std::sqrt(sum / fit->num_inliers) : 0.0;
  fit->rms_before_distortion_px = fit->num_inliers ? std::sqrt(sum_before / fit->num_inliers) : 0.0;
  if (lens.source == CameraModelSource::kNone) {
    // The plain homography is the model itself.
    fit->rms_before_distortion_px = fit->rms_px;
    for (std::size_t i = 0; i < n; ++i) {
      fit->residual_before_distortion_px[i] = std::hypot(fit->residual_px[i][0], fit->residual_px[i][1]);
    }
  }
  if (lens.source == CameraModelSource::kSelf) lens.rms_px = fit->rms_px;
  fit->camera = lens;
  return true;
}

}  // namespace brushlab
