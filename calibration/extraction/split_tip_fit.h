#pragma once

// A split tip located from its own pixels (internal to the calibration
// library). Where a brush's hairs part, the footprint's back ends in two
// prongs with a notch between them facing the tip. A notch only a few
// blurs deep leaves neither prong a wedge of its own: the blur carries
// each prong's ink across the notch, and the rear prong's wedge alone
// (tip_fit.h) does not explain its pixels. Here the whole split tip is
// explained at once, as the union of two blurred wedges, each cut off
// where it ends blunt:
//
//   R(u, v) = B + S (G * 1_W)(u, v),  W = W_left u W_right,
//   W_p = {a_p(v) < u < b_p(v), v > c_p}
//
// each prong's sides u(v) (its outer side and its side of the notch, the
// outer one's curvature given), so each ends in its apex where they meet,
// or its cut where it ends blunt ahead of that; the notch's sides
// meet at the notch's top, above which the union is one region between
// the outer sides. B the body's level, S the step to the footprint's (and
// its change along v: a tip's ink fades), G the measured blur (a Gaussian
// per frame axis). Fitted by Levenberg-Marquardt with analytic
// derivatives on Huber-weighted residuals, as FitTip is.
//
// What it gives: both apices and the notch's top; the rear prong's apex's
// standard error from the fit's covariance (the residuals correlated over
// the blur's area), and the misfit (the residuals' RMS over the pixels'
// expected spread): a tip the two wedges do not explain shows it.

#include <string>
#include <vector>

#include "calibration/extraction/common.h"
#include "calibration/extraction/extraction_options.h"
#include "calibration/extraction/tip_fit.h"

namespace brushlab::extraction {

// A side u = c[0] + c[1] x + c[2] x^2, x = v - v0, frame mm: its offset
// and slope fitted, its curvature kept as given (from the traced outline,
// as FitTip keeps it; the notch's sides are lines).
struct SplitTipLine {
  double c[3] = {0, 0, 0};
};

// The sides, left to right across: the left prong's outer side and its
// side of the notch, the right prong's side of the notch and its outer
// side.
enum SplitTipSide { kLeftOuter = 0, kLeftNotch, kRightNotch, kRightOuter };

struct SplitTipFitProblem {
  std::vector<TipPixel> pixels;
  double v0 = 0.0;
  // The sides to start from (SplitTipSide's order).
  SplitTipLine sides[4];
  // Each prong's cut to start from (left, right), frame mm: a blunt end,
  // as FitTip's; below where its sides meet it has no effect.
  double cut[2] = {-1e9, -1e9};
  // Which prong's apex is asked for (vertex 1): the left's or the right's.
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
  double v0 = 0.0;
  SplitTipLine sides[4];
  // The prongs' apices and the notch's top (frame mm).
  Point2 rear_apex{kNaN, kNaN};
  Point2 other_apex{kNaN, kNaN};
  Point2 notch_top{kNaN, kNaN};
  // The prongs' cuts (left, right), and whether the rear's gives its end
  // (a blunt prong).
  double cut[2] = {kNaN, kNaN};
  bool rear_cut = false;
  // The rear apex's standard error along v and across (u), mm.
  double apex_se_mm = kNaN;
  double apex_u_se_mm = kNaN;
  // The levels: the body's, and the step to the footprint's (negative:
  // darker) at the window's middle.
  double body_level = 0.0;
  double step = 0.0;
  // RMS residual over the problem's noise.
  double misfit = kNaN;
  double sse = 0.0;
  double variance = 0.0;
  int iterations = 0;
  int pixels = 0;
};

// Where two lines meet (frame mm, the curvatures ignored); NaN where they
// are parallel.
Point2 SplitTipLinesMeet(double v0, const SplitTipLine& a, const SplitTipLine& b);
// A prong's end, its sides `left` and `right` across: where they meet
// coming down from `v_top` (the notch's top), or its cut where it lies
// ahead of that (midway between the sides); NaN where neither (TipApex).
Point2 ProngEnd(double v0, const SplitTipLine& left, const SplitTipLine& right, double cut, double v_top);

SplitTipFit FitSplitTip(const SplitTipFitProblem& problem, const TipFitOptions& options = {});

}  // namespace brushlab::extraction
