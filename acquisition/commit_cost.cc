#include "acquisition/commit_cost.h"

#include <algorithm>

namespace brushlab {

void CommitCostTrend::Add(double seconds) {
  sum_t_ += seconds;
  sum_kt_ += static_cast<double>(n_) * seconds;
  ++n_;
}

double CommitCostTrend::Predict(std::size_t count) const {
  if (n_ == 0 || count == 0) return 0.0;
  const double n = n_;
  const double mean_t = sum_t_ / n;
  const double m = static_cast<double>(count);
  if (n_ < kMinForTrend) return m * mean_t;
  // Least squares t = a + b k over k = 0..n-1: mean k = (n-1)/2,
  // Σ (k - mean k)^2 = n (n^2 - 1) / 12.
  const double mean_k = (n - 1.0) / 2.0;
  const double sxx = n * (n * n - 1.0) / 12.0;
  const double sxy = sum_kt_ - n * mean_k * mean_t;
  const double slope = std::max(0.0, sxy / sxx);
  // Σ over k = n..n+m-1 of mean_t + slope (k - mean_k).
  const double sum_k = m * n + m * (m - 1.0) / 2.0;
  return m * mean_t + slope * (sum_k - m * mean_k);
}

}  // namespace brushlab
