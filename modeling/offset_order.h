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
//   1. SplitSidewaysOffset: each footprint's centre c = (u3 + u7) / 2, and
//      its shape: every u less c, the v as they are;
//   2. ChooseOffsetOrders: the offset's orders (m', n') <= the shape's by
//      leave-one-out cross-validation over the centres, the fewest terms
//      within one standard error of the best (modeling/model_selection.h's
//      rule);
//   3. the shape fitted at the shape's orders, the offset at (m', n')
//      (with a robust loss: the centres' errors have long tails);
//   4. JoinSidewaysOffset: the offset added back to every u, in the shape's
//      basis (a lower-order polynomial is one with its higher terms zero),
//      so the model is an ordinary model of its orders (same file, same
//      planner) whose (u3 + u7) / 2 is the offset fitted at (m', n').
// A brush whose offset truly bends with d and θ keeps a higher order: the
// cross-validation then finds the lower orders worse.

#include <string>

#include "modeling/footprint_model.h"
#include "modeling/model_selection.h"
#include "modeling/robust_fit.h"

namespace brushlab {

struct OffsetOrderOptions {
  // Fit the offset at its own orders (false: every coordinate at the
  // shape's orders, the paper's fit).
  bool enabled = true;
  // The cross-validation over the centres (its orders 0 .. the shape's)
  // leaves one footprint out at a time up to this many footprints, so that
  // no draw of folds decides the order (five folds of 150 footprints whose
  // centres are off by a few large width-line errors choose differently
  // from one draw to the next); k-fold with this many folds above, >= 2.
  int max_folds = 300;
  // Seed of the k-fold draw (above max_folds footprints).
  std::uint64_t seed = 1;
  // The loss of the offset's fit at its orders (modeling/robust_fit.h, its
  // default scale): a footprint's centre is off by half of one width-line
  // vertex's error, and those errors have long tails (on the benchmark's
  // photos a p95 of 0.08 mm per footprint, the largest 0.18-0.4 mm), which
  // a quadratic loss lets pull the offset at the grid's edges. kNone:
  // least squares.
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
};

// Stage 1. Throws brushlab::Error as FootprintData::Check does.
SplitOffset SplitSidewaysOffset(const FootprintData& data);

struct OffsetOrderChoice {
  int order_d = 0;
  int order_theta = 0;
  // The loss the offset was fitted with at its own orders.
  RobustLoss loss = RobustLoss::kNone;
  // The cross-validation's curve (empty scores when it was not run).
  CrossValidationSummary cv;
  // True when the offset was fitted at its own orders.
  bool own_orders = false;

  // "sideways offset at order (1, 1) by cross-validation of the centres
  // (150 folds) (best (2, 1) 0.0401 ± 0.0030 mm), cauchy fit" or "... at
  // the shape's order (3, 3)".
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
