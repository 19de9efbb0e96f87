#include "datasets/statistics.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>

namespace brushlab {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// q (n - 1) for q clamped to [0, 1].
double Rank(const std::vector<double>& sorted, double q) {
  return std::clamp(q, 0.0, 1.0) * static_cast<double>(sorted.size() - 1);
}

}  // namespace

double Median(std::vector<double> values) {
  if (values.empty()) return kNaN;
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  double median = *mid;
  // nth_element leaves the lower half before mid: its largest is the other middle value.
  if (values.size() % 2 == 0) median = 0.5 * (median + *std::max_element(values.begin(), mid));
  return median;
}

// The k-th smallest (0-based, k < n) of `values`, reordering them.
template <typename T>
double NthSmallestInPlace(std::vector<T>& values, std::size_t k) {
  const auto nth = values.begin() + static_cast<std::ptrdiff_t>(k);
  std::nth_element(values.begin(), nth, values.end());
  return static_cast<double>(*nth);
}

template <typename T>
double UpperMedianInPlace(std::vector<T>& values) {
  if (values.empty()) return kNaN;
  return NthSmallestInPlace(values, values.size() / 2);
}

template <typename T>
double PercentOrderStatisticInPlace(std::vector<T>& values, int percent) {
  if (values.empty()) return kNaN;
  const auto p = static_cast<std::size_t>(std::clamp(percent, 0, 100));
  return NthSmallestInPlace(values, std::min(values.size() - 1, values.size() * p / 100));
}

template double UpperMedianInPlace(std::vector<float>& values);
template double UpperMedianInPlace(std::vector<double>& values);
template double PercentOrderStatisticInPlace(std::vector<float>& values, int percent);
template double PercentOrderStatisticInPlace(std::vector<double>& values, int percent);

double UpperMedian(std::vector<double> values) { return UpperMedianInPlace(values); }

double RobustSigma(const std::vector<double>& values, double centre) {
  std::vector<double> deviations;
  deviations.reserve(values.size());
  for (double v : values) deviations.push_back(std::abs(v - centre));
  return 1.4826 * UpperMedianInPlace(deviations);
}

double PercentOrderStatistic(std::vector<double> values, int percent) {
  return PercentOrderStatisticInPlace(values, percent);
}

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  return values[std::min(values.size() - 1, static_cast<std::size_t>(Rank(values, q) + 0.5))];
}

double LowerQuantile(std::vector<double> values, double q) {
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  return values[static_cast<std::size_t>(Rank(values, q))];
}

double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return kNaN;
  std::sort(values.begin(), values.end());
  const double rank = Rank(values, p / 100.0);
  const std::size_t lo = static_cast<std::size_t>(std::floor(rank));
  const std::size_t hi = std::min(values.size() - 1, lo + 1);
  return values[lo] + (rank - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

}  // namespace brushlab
