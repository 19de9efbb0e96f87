#pragma once

// The order statistics the lab's figures are made of, one definition each,
// so that a median or a 95th percentile means the same in every report,
// benchmark and estimator. Each takes its values by copy (it reorders them;
// the *InPlace variants reorder the caller's) and returns NaN for no values.

#include <vector>

namespace brushlab {

// The median; for an even count the mean of the two middle values.
double Median(std::vector<double> values);

// The upper of the two middle values for an even count (the order statistic
// at n / 2, 0-based): always a measured value, found in linear time. What the
// robust scales (1.4826 × MAD) of the extraction and registration use.
double UpperMedian(std::vector<double> values);

// The robust standard deviation of normally scattered values: 1.4826 times
// the UpperMedian of their absolute deviations from `centre` (usually their
// own UpperMedian, which the caller has at hand).
double RobustSigma(const std::vector<double>& values, double centre);

// The q-quantile (q in [0, 1], clamped) as a measured value: the order
// statistic at q (n - 1) rounded to the nearest, halves up.
double Quantile(std::vector<double> values, double q);

// The q-quantile (q in [0, 1], clamped) as the order statistic at
// q (n - 1) rounded down: never above the values' upper part.
double LowerQuantile(std::vector<double> values, double q);

// The order statistic at floor(n p / 100), 0-based (p an integer percent,
// clamped to [0, 100]; the index to n - 1): a measured value found in
// linear time. Where the extraction's paper and body levels start among a
// patch's pixels.
double PercentOrderStatistic(std::vector<double> values, int percent);

// UpperMedian and PercentOrderStatistic in place, for a hot path's own
// scratch buffer of float or double values (no copy): the same definitions;
// `values` is left reordered.
template <typename T>
double UpperMedianInPlace(std::vector<T>& values);
template <typename T>
double PercentOrderStatisticInPlace(std::vector<T>& values, int percent);

// The p-th percentile (p in [0, 100], clamped) as numpy.percentile computes
// it by default: linear interpolation between the order statistics around
// p / 100 (n - 1).
double Percentile(std::vector<double> values, double p);

}  // namespace brushlab
