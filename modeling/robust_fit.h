#pragma once

// Robust fitting of the footprint model with Ceres: a footprint that was
// mis-extracted (a wrong tip, a blot) should not drag the model. The loss
// acts on each footprint as a whole: its 16 residuals, each divided by the
// coordinate's robust scale (1.4826 × MAD of the least-squares residuals,
// re-estimated once from the robust fit), give its mean squared
// standardised residual e^2, and Huber or Cauchy of e^2 (scale in robust
// sigmas) down-weights large e. Footprints whose e stays above
// outlier_threshold are listed as outliers: they are reported, never
// silently dropped (the session can flag them for review).

#include <cstdint>
#include <string>
#include <vector>

#include "modeling/footprint_model.h"

namespace brushlab {

enum class RobustLoss { kNone, kHuber, kCauchy };
std::string RobustLossToString(RobustLoss loss);  // "none", "huber", "cauchy"
RobustLoss StringToRobustLoss(const std::string& text);

struct RobustFitOptions {
  RobustLoss loss = RobustLoss::kHuber;
  // Where the loss turns from quadratic, in robust sigmas of a footprint's
  // RMS standardised residual e (clean footprints have e ≈ 1), > 0.
  double loss_scale = 2.0;
  // A footprint with e above this after the robust fit is an outlier, > 0.
  double outlier_threshold = 3.5;
  // Ceres iterations per pass, >= 1.
  int max_iterations = 50;

  void Check() const;
};

struct Outlier {
  // Row in the data, its session index and stroke (-1 if unknown).
  std::size_t index = 0;
  int session = -1;
  int stroke = -1;
  // RMS residual over its 16 coordinates, mm, and e (robust sigmas).
  double rms_residual_mm = 0.0;
  double standardized = 0.0;
};

struct RobustFitSummary {
  RobustLoss loss = RobustLoss::kHuber;
  // The ordinary least-squares fit the robust one starts from.
  FitSummary least_squares;
  // The robust fit's figures on all footprints (rms) and its rank/condition.
  FitSummary robust;
  // Robust scale per coordinate, mm (16).
  std::vector<double> scale_mm;
  int iterations = 0;
  bool converged = false;
  std::vector<Outlier> outliers;

  bool IsUsable() const { return converged && robust.rank == robust.num_terms; }
  std::string BriefReport() const;
};

// Throws brushlab::Error as FitFootprintModel does. The returned model
// carries standard errors from the final weighted design and the robust
// scales.
FootprintModel RobustFitFootprintModel(const FootprintData& data, const FitOptions& fit_options,
                                       const RobustFitOptions& options,
                                       RobustFitSummary* summary = nullptr);

}  // namespace brushlab
