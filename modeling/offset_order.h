#pragma once

// The footprint model with its sideways offset at an order of its own.
//
// A brush's sideways offset moves the whole footprint across the stroke:
// every u by the same amount. The model states it as the u of the centre of
// vertices 3 and 7 (modeling/sideways_offset.h), and fitting each of the 16
// coordinates as its own bicubic fits that centre as a bicubic too: 16 terms
// resting, at the grid's corners, on the few footprints there, each
// footprint's centre off by its own vertices 3 and 7 (one side of the width
// line placed 0.1-0.4 mm off at times). Where the data do not support a
// bicubic offset the corners follow those few footprints.
//
// So the offset is split off and fitted at the orders the data support:
//   1. SplitSidewaysOffset: each footprint's centre c, and its shape: every
//      u less c, the v as they are. c is estimated from the whole
//      footprint, not from the width line alone: each of its five centre
//      estimates (u1, u5 and the midpoints of the pairs 2-8, 3-7, 4-6; all
//      the same u for a footprint symmetric about its centre line) weighted
//      by the inverse of its scatter measured over the data (CentreWeights),
//      so that the best measured carry it. Each estimate's departure from c
//      (zero for a symmetric brush, a smooth function of d and θ for a worn
//      or bent one) is kept beside;
//   2. ChooseOffsetOrders: the offset's orders (m', n') <= the shape's by
//      leave-one-out cross-validation over the centres, the fewest terms
//      within one standard error of the best (modeling/model_selection.h's
//      rule); each departure's orders the same way;
//   3. the shape fitted at the shape's orders, the offset at (m', n') and
//      each departure at its orders (with a robust loss: the centres' and
//      the width line's errors have long tails);
//   4. SmoothDepartures: in the shape, each estimate's part across (u1, u5,
//      a pair's midpoint; a pair's half-width stays the shape's) replaced by
//      its departure's fit; JoinSidewaysOffset: the offset added back to
//      every u, in the shape's basis (a lower-order polynomial is one with
//      its higher terms zero), so the model is an ordinary model of its
//      orders (same file, same planner) whose (u3 + u7) / 2 is the offset
//      plus the 3-7 departure, each at its own orders.
// A brush whose offset or asymmetry truly bends with d and θ keeps a higher
// order: the cross-validation then finds the lower orders worse, and the
// model is the paper's fit of the footprints as they are.

#include <array>
#include <string>
#include <utility>
#include <vector>

#include "modeling/footprint_model.h"
#include "modeling/model_selection.h"
#include "modeling/robust_fit.h"

namespace brushlab {

// How a footprint's centre across is estimated.
enum class OffsetCentre {
  // From the whole footprint: its five centre estimates, weighted by the
  // inverse of their scatter over the data, their departures fitted beside.
  kWholeFootprint,
  // (u3 + u7) / 2, the paper's centre of its width line, alone.
  kWidthLine,
};
std::string OffsetCentreToString(OffsetCentre centre);  // "whole_footprint", "width_line"
OffsetCentre StringToOffsetCentre(const std::string& text);

// The five centre estimates of a footprint: u1, u5, and the midpoints of
// the pairs 2-8, 3-7 and 4-6 (columns of u1, v1, ..., u8, v8).
constexpr int kCentreEstimates = 5;
constexpr std::array<std::pair<int, int>, kCentreEstimates> kCentreEstimateColumns = {
    {{0, 0}, {8, 8}, {2, 14}, {4, 12}, {6, 10}}};
// "u1", "u5", "2-8", "3-7", "4-6".
std::string CentreEstimateName(int estimate);

struct OffsetOrderOptions {
  // Fit the offset at its own orders (false: every coordinate at the
  // shape's orders, the paper's fit).
  bool enabled = true;
  // Where each footprint's centre c comes from.
  OffsetCentre centre = OffsetCentre::kWholeFootprint;
  // The cross-validation over the centres (its orders 0 .. the shape's)
  // leaves one footprint out at a time up to this many footprints, so that
  // no draw of folds decides the order (five folds of 150 footprints whose
  // centres are off by a few large width-line errors choose differently
  // from one draw to the next); k-fold with this many folds above, >= 2.
  int max_folds = 300;
  // Seed of the k-fold draw (above max_folds footprints).
  std::uint64_t seed = 1;
  // The loss of the offset's and the departures' fits at their orders
  // (modeling/robust_fit.h, its default scale): a width line's centre is
  // off by half of one of its vertices' error, and those errors have long
  // tails (on the benchmark's photos a p95 of 0.08 mm per footprint, the
  // largest 0.18-0.4 mm), which a quadratic loss lets pull the offset (or
  // the 3-7 departure) at the grid's edges. kNone: least squares.
  RobustLoss loss = RobustLoss::kCauchy;

  // Throws brushlab::Error naming the violated constraint.
  void Check() const;
};

struct SplitOffset {
  // The centres c, one per footprint, in every one of the 16 columns (so
  // that a model fitted to them predicts c in each; column 4 is u3's).
  FootprintData offset;
  // The footprints less their centre across: u - c, v.
  FootprintData shape;
  // Each centre estimate's departure from c (kCentreEstimateColumns'
  // order), in every column; empty for OffsetCentre::kWidthLine.
  std::vector<FootprintData> departures;
  // The estimates' weights in c (summing to 1) and their scatter, mm.
  std::array<double, kCentreEstimates> weights{};
  std::array<double, kCentreEstimates> scatter_mm{};
};

// The weight of each centre estimate in c, the inverse of its scatter
// squared, normalised to sum to 1; `scatter_mm` (may be null) gets the
// scatter. An estimate's scatter is 1.4826 MAD of its departure from the
// footprint's median estimate, less that departure's least-squares fit at
// (order_d, order_theta) (what a worn brush's asymmetry explains is not
// scatter). Equal weights where every scatter is below kMinCentreScatterMm
// (exact data).
std::array<double, kCentreEstimates> CentreWeights(const FootprintData& data, int order_d, int order_theta,
                                                   std::array<double, kCentreEstimates>* scatter_mm = nullptr);

// Below any measurement's resolution, mm: a scatter this small is exact
// data, whose estimates all agree.
constexpr double kMinCentreScatterMm = 1e-6;

// Stage 1, c estimated as `centre` says (the weights over `data` at the
// shape's orders (order_d, order_theta)). Throws brushlab::Error as
// FootprintData::Check does.
SplitOffset SplitSidewaysOffset(const FootprintData& data, OffsetCentre centre = OffsetCentre::kWidthLine,
                                int order_d = 3, int order_theta = 3);

struct OffsetOrderChoice {
  int order_d = 0;
  int order_theta = 0;
  // The loss the offset was fitted with at its own orders.
  RobustLoss loss = RobustLoss::kNone;
  // The cross-validation's curve (empty scores when it was not run).
  CrossValidationSummary cv;
  // True when the offset was fitted at its own orders.
  bool own_orders = false;
  // Where the centres came from; with kWholeFootprint, the estimates'
  // weights and each departure's orders (kCentreEstimateColumns' order).
  OffsetCentre centre = OffsetCentre::kWidthLine;
  std::array<double, kCentreEstimates> weights{};
  std::vector<std::pair<int, int>> departure_orders;

  // "sideways offset at order (1, 1) by cross-validation of the centres
  // (150 folds) (best (2, 1) 0.0401 ± 0.0030 mm), cauchy fit; centre from
  // the whole footprint (u1 0.05, u5 0.11, ...), departures at (0, 0), ..."
  // or "... at the shape's order (3, 3)".
  std::string BriefReport() const;
};

// Stage 2: the offset's orders, at most (max_order_d, max_order_theta).
// Falls back to the shape's orders when the folds cannot be made (too few
// footprints) or no lower order is feasible.
OffsetOrderChoice ChooseOffsetOrders(const FootprintData& offset, int max_order_d, int max_order_theta,
                                     const OffsetOrderOptions& options);

// Stage 4: `shape` with `offset`'s prediction added to every u. Both must
// share their variables' ranges, and offset's orders be <= shape's; throws
// brushlab::Error otherwise. The joined model keeps the shape's
// coefficient covariance (the larger basis: its standard errors do not
// understate the offset's) and takes `sigma_mm` as its residual standard
// deviation per coordinate (empty: the shape's).
FootprintModel JoinSidewaysOffset(const FootprintModel& shape, const FootprintModel& offset,
                                  const std::vector<double>& sigma_mm = {});

// Fits `offset` (SplitOffset::offset, or rows of it) at `choice`'s orders
// with options.loss.
FootprintModel FitOffset(const FootprintData& offset, const FitOptions& fit, const OffsetOrderChoice& choice,
                         const OffsetOrderOptions& options);

// Stage 4a: `shape` with each centre estimate's part across (u1, u5, a
// pair's midpoint) replaced by `departures`' prediction (kCentreEstimateColumns'
// order, each at orders <= the shape's, over the same ranges); a pair's
// half-width and every v stay the shape's. Throws brushlab::Error as
// JoinSidewaysOffset does, or for a count other than kCentreEstimates.
FootprintModel SmoothDepartures(const FootprintModel& shape, const std::vector<FootprintModel>& departures);

// Stages 2-4 on a shape already fitted to split.shape (by least squares or
// robustly): the offset's and the departures' orders chosen over the rows
// `cv_rows` of the split (every row when empty: rows the shape's robust fit
// found outliers in are best left out), each fitted over every row with
// options.loss, and joined; `choice` (may be null) says which orders.
FootprintModel JoinOffsetToShape(const SplitOffset& split, const FootprintModel& shape, const FitOptions& fit,
                                 const OffsetOrderOptions& options, const std::vector<std::size_t>& cv_rows,
                                 OffsetOrderChoice* choice);

// Stages 1-4, the shape by least squares at `fit`'s orders. `summary`
// (may be null) describes the joined model over `data`; `choice` (may be
// null) the offset's orders. With options.enabled false: FitFootprintModel.
// Throws brushlab::Error as FitFootprintModel does.
FootprintModel FitFootprintModelWithOffsetOrder(const FootprintData& data, const FitOptions& fit,
                                                const OffsetOrderOptions& options, FitSummary* summary = nullptr,
                                                OffsetOrderChoice* choice = nullptr);

// The joined model's figures over `data` (residuals per coordinate; orders,
// rank and condition from `shape_summary`).
FitSummary JoinedFitSummary(const FootprintModel& joined, const FootprintData& data, const FitSummary& shape_summary);

// Residual standard deviation per coordinate of `model` on `data`,
// sqrt(RSS / (N - P)) (NaN when N <= P).
std::vector<double> ResidualSigma(const FootprintModel& model, const FootprintData& data);

}  // namespace brushlab
