#pragma once

// The time the record's commits will take, for the time-left figure. A
// session's commit grows slower as the session goes on (the file it
// rewrites grows): over the default grid the second half's commits take
// about twice the first half's. Their mean so far would then promise too
// little, which at a fast virtual robot is most of the time left; a
// least-squares line through the costs so far, by commit number, follows
// the growth.

#include <cstddef>

namespace brushlab {

class CommitCostTrend {
 public:
  // Records the next commit's cost, s.
  void Add(double seconds);

  int commits() const { return n_; }
  double total_s() const { return sum_t_; }

  // The predicted cost of the next `count` commits, s: the line's, with its
  // slope never below 0 (a cost that seemed to fall is taken as flat), or
  // the mean cost with fewer than kMinForTrend commits; 0 without any.
  double Predict(std::size_t count) const;

  // Fewer commits than this give no trend worth extrapolating.
  static constexpr int kMinForTrend = 4;

 private:
  int n_ = 0;
  // Sums over the commits k = 0..n-1 of t_k, k t_k (k itself is known).
  double sum_t_ = 0.0;
  double sum_kt_ = 0.0;
};

}  // namespace brushlab
