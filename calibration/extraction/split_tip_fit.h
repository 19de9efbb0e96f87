#pragma once

// A split tip located from its own pixels (internal to the calibration
// library). Where a brush's hairs part, the footprint's back ends in two
// prongs with a notch between them facing the tip. A notch only a few
// blurs deep leaves neither prong a wedge of its own: the blur carries
// each prong's ink across the notch, and the rear prong's wedge alone
// (tip_fit.h) does not explain its pixels. Here the whole split tip is
// explained at once, as the union of two blurred prongs:
//
//   R(u, v) = B + S (G * 1_W)(u, v),  W = W_left u W_right,
//   W_p = {v > v_p, u between n_p(v) and n_p(v) -+ a_p (v - v_p)^k_p}
//
// each prong ending at (u_p, v_p), its side of the notch a line n_p
// through its end, its width from that side outwards a power of the
// distance from its end, the exponent k_p fitted: 1 is a sharp wedge, 1/2
// a rounded end, smaller a blunter, flatter one, so that blunt and sharp
// prongs are explained alike and the end is where the prong's ink ends,
// not where two extrapolated sides meet. The notch's sides meet at the
// notch's top, above which the union is one region between the outer
// sides. B the body's level, S the step to the footprint's (and its change
// along v: a tip's ink fades), G the measured blur (a Gaussian per frame
// axis). Fitted by Levenberg-Marquardt with analytic derivatives on
// Huber-weighted residuals, as FitTip is.
//
// What it gives: both prongs' ends and the notch's top; the rear prong's
// end's standard error from the fit's covariance (the residuals correlated
// over the blur's area), and the misfit: the residuals' RMS at the prongs'
// edges over their spread where the model is flat (uneven ink and paper
// leave residuals everywhere, which no model of uniform ink explains; a
// shape the prongs do not describe leaves them at its edges): a tip the two
// prongs do not explain shows it.

#include <string>
#include <vector>

#include "calibration/extraction/common.h"
#include "calibration/extraction/extraction_options.h"
#include "calibration/extraction/tip_fit.h"

namespace brushlab::extraction {

// One prong, frame mm: its end, its side of the notch u = end.u + slope x,
// x = v - end.v >= 0, and its outer side `width` x^exponent further out
// (to the left, -u, on the left prong; to the right on the right one).
struct SplitTipProng {
  Point2 end{0.0, 0.0};
  double slope = 0.0;
  double width = 0.0;
  double exponent = 1.0;

  double NotchAt(double v) const { return end.u + slope * (v - end.v); }
  // `outward`: -1 on the left prong, +1 on the right.
  double OuterAt(double v, double outward) const;
};

// The prongs, left to right across.
enum SplitTipSide { kLeftProng = 0, kRightProng = 1 };

struct SplitTipFitProblem {
  std::vector<TipPixel> pixels;
  // Where the step's change along v is taken from, frame mm.
  double v0 = 0.0;
  // The prongs to start from (SplitTipSide's order).
  SplitTipProng prongs[2];
  // Which prong's end is asked for (vertex 1): the left's or the right's.
  bool rear_is_left = true;
  // Gaussian blur sigma along u and v, mm.
  double blur_u_mm = 0.1;
  double blur_v_mm = 0.1;
  // The pixels' expected spread about the model, reflectance.
  double noise = 0.01;
  // Pixels per independent residual, >= 1.
  double correlated = 1.0;
};

struct SplitTipFit {
  bool ok = false;
  // Why not, in words, when !ok.
  std::string failure;
  // The fitted prongs (SplitTipSide's order).
  SplitTipProng prongs[2];
  // The prongs' ends and the notch's top (frame mm).
  Point2 rear_apex{kNaN, kNaN};
  Point2 other_apex{kNaN, kNaN};
  Point2 notch_top{kNaN, kNaN};
  // The rear end's standard error along v and across (u), mm.
  double apex_se_mm = kNaN;
  double apex_u_se_mm = kNaN;
  // The levels: the body's, and the step to the footprint's (negative:
  // darker) at the window's middle.
  double body_level = 0.0;
  double step = 0.0;
  // The spread of the pixels where the model is flat (over 2 blurs from
  // the prongs' edges, inside or out: the noise and the ink's and paper's
  // unevenness), at least the problem's noise, reflectance; and the
  // misfit, the RMS residual within about a blur of the prongs' edges (where
  // their shape shows) over that spread: 1 where the prongs explain their
  // edges as well as the pixels explain themselves (NaN: too few pixels
  // there).
  double spread = kNaN;
  double misfit = kNaN;
  double sse = 0.0;
  double variance = 0.0;
  int iterations = 0;
  int pixels = 0;
};

// Where the prongs' sides of the notch meet (frame mm); NaN where they are
// parallel.
Point2 SplitTipNotchTop(const SplitTipProng& left, const SplitTipProng& right);

SplitTipFit FitSplitTip(const SplitTipFitProblem& problem, const TipFitOptions& options = {});

}  // namespace brushlab::extraction
