#include "calibration/extraction/tip_prongs.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace brushlab::extraction {

TipProngs FindTipProngs(const std::vector<Point2>& outline, double min_notch_mm, double back_fraction) {
  TipProngs out;
  const std::size_t m = outline.size();
  if (m < 3 || !(min_notch_mm > 0)) return out;
  const std::size_t rear = static_cast<std::size_t>(Rearmost(outline) - outline.begin());
  const double v_rear = outline[rear].v;
  const double v_limit = v_rear + back_fraction * (Foremost(outline)->v - v_rear);
  out.rear = outline[rear];
  // Each way round from the rearmost point, while in the back: the
  // highest point climbed so far, and the lowest point after a climb
  // deeper than the notch's tolerance (the other prong's end).
  for (const int way : {1, -1}) {
    double climbed = v_rear;
    for (std::size_t k = 1; k < m; ++k) {
      const std::size_t j = (rear + m + static_cast<std::size_t>(way) * k) % m;
      const Point2& q = outline[j];
      if (q.v > v_limit) break;
      climbed = std::max(climbed, q.v);
      const double notch = climbed - q.v;
      if (notch >= min_notch_mm && (!out.split || q.v < out.other.v)) {
        out.split = true;
        out.other = q;
        out.notch_mm = notch;
      }
    }
  }
  if (out.split) {
    out.lead_mm = out.other.v - out.rear.v;
    out.apart_mm = std::hypot(out.other.u - out.rear.u, out.other.v - out.rear.v);
  }
  return out;
}

double ProngNotchTolerance(double edge_se_mm, double blur_sigma_mm, const TipProngOptions& o) {
  return o.notch_sigmas * edge_se_mm + o.notch_blurs * blur_sigma_mm;
}

double ProngLeadTolerance(double edge_se_mm, double blur_sigma_mm, const TipProngOptions& o) {
  return o.lead_sigmas * std::numbers::sqrt2 * edge_se_mm + o.lead_blurs * blur_sigma_mm;
}

bool ProngsAmbiguous(const TipProngs& prongs, double lead_tolerance_mm, const TipProngOptions& o) {
  return prongs.split && prongs.lead_mm < lead_tolerance_mm && prongs.apart_mm > o.ambiguous_apart_mm;
}

void FlagAmbiguousProngs(bool ambiguous, const TipProngs& prongs, double lead_tolerance_mm, FlagCollector* flags) {
  if (!ambiguous) return;
  flags->Raise(kFlagIrregularOutline, "a split tip whose prongs end " + Figure(prongs.lead_mm) +
                                          " mm apart along the axis (told apart beyond " +
                                          Figure(lead_tolerance_mm) + " mm), " + Figure(prongs.apart_mm) +
                                          " mm apart: vertex 1 may be either");
}

}  // namespace brushlab::extraction
