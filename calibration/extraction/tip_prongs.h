#pragma once

// A split tip's two prongs (internal to the calibration library). A brush
// whose hairs part leaves a footprint with a notch facing the tip between
// two prongs; vertex 1 is the rearmost prong's end. The wedge model of the
// tip (tip.h) does not hold there: the region between the outline's two
// sides is no wedge, and its cut lands in the notch. So the prongs are
// found on the traced outline: from its rearmost point the outline is
// walked both ways through the footprint's back; a prong is a point the
// walk comes back down to after climbing, past a notch deeper than the
// outline's noise resolves. Where the two prongs end closer along the axis
// than their noise tells apart, vertex 1 may be either: the footprint is
// flagged, whichever the outline's rearmost point is.

#include <cstddef>
#include <string>
#include <vector>

#include "calibration/extraction/common.h"
#include "calibration/extraction/extraction_options.h"
#include "calibration/extraction/flags.h"

namespace brushlab::extraction {

struct TipProngs {
  // Two prongs parted by a notch facing the tip.
  bool split = false;
  // Their ends (frame mm): the rearmost point of the outline, and the
  // other prong's rearmost point.
  Point2 rear{};
  Point2 other{};
  // The notch's depth, mm, seen from the other prong's end (how far the
  // outline climbs between the two ends beyond the other's).
  double notch_mm = 0.0;
  // How far the rear prong's end leads the other's along the axis, mm, and
  // how far apart the two ends lie.
  double lead_mm = kNaN;
  double apart_mm = kNaN;
  // Where they lie on the outline: the rear prong's end, the other's, and
  // the notch's top between them (the highest point the walk climbed to),
  // and the way round (+1 or -1 in index) from the rear end to the other.
  std::size_t rear_index = 0;
  std::size_t other_index = 0;
  std::size_t notch_index = 0;
  int way = 0;
};

// A split outline cut in two at the notch's top (TipProngs::notch_index):
// `rear` is the outline without the other prong (the run from the notch's
// top round the rear prong and the front to the other prong's outer side
// where it comes back up to the notch's top, closed by the chord across),
// in the outline's own order, ending at one end of the chord; `other` the
// other prong's points the chord cuts off, in the same order (they follow
// `rear`'s last point). The rear prong is then the tip of `rear`, its own
// two sides meeting at its end; `notch_top_v` is where its inner side ends.
struct ProngCut {
  bool ok = false;
  std::vector<Point2> rear;
  std::vector<Point2> other;
  double notch_top_v = kNaN;
};
ProngCut CutOffOtherProng(const std::vector<Point2>& outline, const TipProngs& prongs);

// `rear` as the tip model left it (its points ahead of the tip kept as
// they were) with the other prong's points put back after the chord's end
// (ProngCut::rear's last point); empty where that point is no longer in it.
std::vector<Point2> RejoinOtherProng(const std::vector<Point2>& rear, const ProngCut& cut);

// The prongs of a closed outline (frame mm, tip at the smallest v): a
// notch counts where it is deeper than `min_notch_mm`; the walk ends
// `back_fraction` of the way from the rearmost point to the foremost.
TipProngs FindTipProngs(const std::vector<Point2>& outline, double min_notch_mm, double back_fraction);

// The tolerances from the outline's noise (one edge point's standard
// error, mm) and the blur (sigma, mm): the least notch that parts two
// prongs, and the least lead that tells their ends apart.
double ProngNotchTolerance(double edge_se_mm, double blur_sigma_mm, const TipProngOptions& options);
double ProngLeadTolerance(double edge_se_mm, double blur_sigma_mm, const TipProngOptions& options);

// Two prongs whose ends are not told apart (lead under
// `lead_tolerance_mm`) and lie further apart than
// TipProngOptions::ambiguous_apart_mm: vertex 1 may be either.
bool ProngsAmbiguous(const TipProngs& prongs, double lead_tolerance_mm, const TipProngOptions& options);

// The check: flags irregular_outline, saying why, where `ambiguous`.
void FlagAmbiguousProngs(bool ambiguous, const TipProngs& prongs, double lead_tolerance_mm, FlagCollector* flags);

}  // namespace brushlab::extraction
