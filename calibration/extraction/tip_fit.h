#pragma once

// The tip located from its own pixels (internal to the calibration
// library). The sides' quadratics fitted to the traced outline are biased
// near the tip: there the blur draws both edges in (the wedge narrower than
// a few blurs), so extrapolated they meet short of the apex, or aside of it.
// Here the tip region's pixels are explained at once by the blurred wedge:
//
//   R(u, v) = B + S (G * 1_W)(u, v),  W = {l(v) < u < r(v), v > v_cut}
//
// the sides l, r quadratics in v (offset and slope fitted, curvature kept
// from the outline), the cut v_cut (a blunt end; below where the sides
// meet it has no effect), B the body's level, S the step to the
// footprint's, G the measured blur (a Gaussian per frame axis). Fitted by
// Levenberg-Marquardt with analytic derivatives on Huber-weighted
// residuals. The apex is where the sides meet, or the cut where it lies
// ahead of that.
//
// What it gives besides the apex: the apex's standard error along the
// axis from the fit's covariance (the sides' offsets and slopes free, so
// their extrapolation's uncertainty is in it; the residuals correlated
// over the blur's area), and the tip's misfit (the residuals' RMS over
// the pixels' expected spread): a tip the model does not explain (split,
// flat-backed, mottled, another ink) shows a misfit, whatever its position.

#include <string>
#include <vector>

#include "calibration/extraction/common.h"
#include "calibration/footprint_extraction.h"
#include "datasets/footprint.h"

namespace brushlab::extraction {

// A pixel of the tip's window: its centre in the footprint frame, mm, and
// its reflectance.
struct TipPixel {
  double u = 0.0;
  double v = 0.0;
  double value = 0.0;
};

struct TipFitProblem {
  std::vector<TipPixel> pixels;
  // The sides to start from: u = c0 + c1 x + c2 x^2, x = v - v0 (frame mm).
  double v0 = 0.0;
  double left[3] = {0, 0, 0};
  double right[3] = {0, 0, 0};
  // The cut to start from, frame mm (below where the sides meet: none).
  double v_cut = -1e9;
  // Gaussian blur sigma along u and v, mm.
  double blur_u_mm = 0.1;
  double blur_v_mm = 0.1;
  // The pixels' expected spread about the model (noise and the ink's
  // unevenness), reflectance.
  double noise = 0.01;
  // Pixels per independent residual (the residuals are alike over about
  // the blur's area), >= 1.
  double correlated = 1.0;
};

struct TipFit {
  bool ok = false;
  // Why not, in words, when !ok.
  std::string failure;
  // The fitted sides and cut (as in the problem).
  double v0 = 0.0;
  double left[3] = {0, 0, 0};
  double right[3] = {0, 0, 0};
  double v_cut = 0.0;
  // The apex (frame mm), whether the cut gives it (a blunt end), and its
  // standard error along v, mm.
  Point2 apex{0.0, 0.0};
  bool cut_apex = false;
  double apex_se_mm = 0.0;
  // And across (along u), mm: a tip placed aside shows here.
  double apex_u_se_mm = 0.0;
  // The levels: the body's and the step to the footprint's (negative:
  // darker).
  double body_level = 0.0;
  double step = 0.0;
  // RMS residual over the problem's noise (1: the model explains the
  // pixels as well as their noise allows).
  double misfit = 0.0;
  // The residuals' sum of squares and their variance per degree of
  // freedom, reflectance^2.
  double sse = 0.0;
  double variance = 0.0;
  int iterations = 0;
  int pixels = 0;
};

// The apex of sides and a cut: where the sides meet coming down from
// `v_top` (frame mm), or the cut where it lies ahead of that; NaN where
// neither bounds the wedge (sides apart and no cut below v_top).
Point2 TipApex(double v0, const double left[3], const double right[3], double v_cut, double v_top,
               bool* by_cut = nullptr);

TipFit FitTip(const TipFitProblem& problem, const TipFitOptions& options = {});

// The tip fits' reweighting (FitTip, FitSplitTip): the residuals' Huber
// cost at `threshold`, and their robust scale (the median absolute
// residual as a sigma, never below a floor for noiseless drawn pixels).
double TipHuberCost(const std::vector<double>& residual, double threshold);
double TipRobustScale(const std::vector<double>& residual);

}  // namespace brushlab::extraction
