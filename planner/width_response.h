#pragma once

// How the brush that wrote a sheet widens with the planned footprint,
// measured on the sheet (`plan refine`): over every measured sample, the
// width error the photo showed (ink minus target, mm) against the width the
// model predicted there, a straight line
//     error = offset + slope (model width - mean model width),
// fitted robustly (Huber weights, iteratively reweighted least squares),
// with standard errors that treat each stroke as one cluster (the errors of
// neighbouring samples are smoothed along the stroke and are not
// independent). The true brush's width is then about the model's width
// plus that line: its derivative is (1 + slope) times the model's, and the
// line says how much of each sample's error the brush repeats wherever it
// is that wide, apart from what is local to the sample.

#include <string>
#include <vector>

namespace brushlab {

struct WidthResponseOptions {
  // Huber's constant, in robust standard deviations of the residuals
  // (1.4826 MAD): 1.345 keeps 95 % of least squares' efficiency on normal
  // errors and bounds the pull of a blob at a corner.
  double huber_k = 1.345;
  int max_iterations = 20;
  // The fit is used only with at least this many samples over at least
  // this many strokes (fewer say nothing about the brush as a whole).
  int min_samples = 20;
  int min_clusters = 2;

  void Check() const;
};

struct WidthResponseSample {
  double model_width_mm = 0.0;
  double width_error_mm = 0.0;
  // The stroke it belongs to (samples of one cluster are correlated).
  int cluster = 0;
};

struct WidthResponse {
  bool fitted = false;
  int samples = 0;
  int clusters = 0;
  double mean_model_width_mm = 0.0;
  double offset_mm = 0.0;
  double slope = 0.0;
  // Cluster-robust standard errors.
  double offset_se_mm = 0.0;
  double slope_se = 0.0;
  // Robust standard deviation of the residuals about the line, mm.
  double residual_sigma_mm = 0.0;

  // The error the line predicts at a model width (0 when not fitted).
  double Predict(double model_width_mm) const {
    return fitted ? offset_mm + slope * (model_width_mm - mean_model_width_mm) : 0.0;
  }
  std::string BriefReport() const;
};

WidthResponse FitWidthResponse(const std::vector<WidthResponseSample>& samples,
                               const WidthResponseOptions& options);

}  // namespace brushlab
