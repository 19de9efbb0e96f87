#pragma once

// The Ceres cost of one footprint in the robust fit (modeling/robust_fit.cc),
// in its own header so that its analytic Jacobian can be checked against
// numerical differentiation (ceres::GradientChecker) in the tests. Include
// only where Ceres is needed: it is heavy.

#include <ceres/ceres.h>

#include <array>
#include <vector>

namespace brushlab::internal {

// 16 residuals r_c = (y_c - phi · a_c) / (4 sigma_c), c = 0..15, over 16
// parameter blocks a_c of size P (the coefficients of coordinate c). The
// 1/4 = 1/sqrt(16) makes the squared norm the footprint's mean squared
// standardised residual, so that the loss scale is in robust sigmas.
class FootprintResidual : public ceres::CostFunction {
 public:
  FootprintResidual(std::vector<double> phi, const std::array<double, 16>& y,
                    const std::array<double, 16>& sigma)
      : phi_(std::move(phi)), y_(y) {
    for (int c = 0; c < 16; ++c) weight_[c] = 1.0 / (4.0 * sigma[c]);
    set_num_residuals(16);
    for (int c = 0; c < 16; ++c) mutable_parameter_block_sizes()->push_back(static_cast<int>(phi_.size()));
  }

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const int p = static_cast<int>(phi_.size());
    for (int c = 0; c < 16; ++c) {
      double f = 0.0;
      for (int k = 0; k < p; ++k) f += phi_[k] * parameters[c][k];
      residuals[c] = (y_[c] - f) * weight_[c];
    }
    if (jacobians == nullptr) return true;
    for (int c = 0; c < 16; ++c) {
      if (jacobians[c] == nullptr) continue;
      // Row-major (16, P): only row c depends on block c.
      std::fill(jacobians[c], jacobians[c] + 16 * p, 0.0);
      for (int k = 0; k < p; ++k) jacobians[c][c * p + k] = -phi_[k] * weight_[c];
    }
    return true;
  }

 private:
  std::vector<double> phi_;
  std::array<double, 16> y_;
  std::array<double, 16> weight_;
};

}  // namespace brushlab::internal
