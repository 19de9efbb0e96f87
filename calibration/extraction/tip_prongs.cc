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
  out.rear_index = rear;
  for (const int way : {1, -1}) {
    double climbed = v_rear;
    std::size_t climbed_index = rear;
    for (std::size_t k = 1; k < m; ++k) {
      const std::size_t j = (way > 0 ? rear + k : rear + m - k) % m;
      const Point2& q = outline[j];
      if (q.v > v_limit) break;
      if (q.v > climbed) {
        climbed = q.v;
        climbed_index = j;
      }
      const double notch = climbed - q.v;
      if (notch >= min_notch_mm && (!out.split || q.v < out.other.v)) {
        out.split = true;
        out.other = q;
        out.notch_mm = notch;
        out.other_index = j;
        out.notch_index = climbed_index;
        out.way = way;
      }
    }
  }
  if (out.split) {
    out.lead_mm = out.other.v - out.rear.v;
    out.apart_mm = std::hypot(out.other.u - out.rear.u, out.other.v - out.rear.v);
  }
  return out;
}

ProngCut CutOffOtherProng(const std::vector<Point2>& outline, const TipProngs& prongs) {
  ProngCut cut;
  const std::size_t m = outline.size();
  if (!prongs.split || m < 3 || prongs.notch_index >= m || prongs.other_index >= m) return cut;
  const auto step = [&](std::size_t i, int way) { return way > 0 ? (i + 1) % m : (i + m - 1) % m; };
  const double v_top = outline[prongs.notch_index].v;
  // From the other prong's end on, the way the walk went, to where its
  // outer side comes back up to the notch's top.
  std::size_t back_up = prongs.other_index;
  std::size_t walked = 0;
  while (outline[back_up].v < v_top) {
    back_up = step(back_up, prongs.way);
    if (++walked >= m || back_up == prongs.rear_index) return cut;
  }
  // In the outline's own order: `rear` runs from one end of the chord to
  // the other, `other` between them.
  const std::size_t first = prongs.way > 0 ? back_up : prongs.notch_index;
  const std::size_t last = prongs.way > 0 ? prongs.notch_index : back_up;
  for (std::size_t i = first;; i = (i + 1) % m) {
    cut.rear.push_back(outline[i]);
    if (i == last) break;
  }
  for (std::size_t i = (last + 1) % m; i != first; i = (i + 1) % m) cut.other.push_back(outline[i]);
  cut.notch_top_v = v_top;
  cut.ok = cut.rear.size() >= 3 && !cut.other.empty();
  return cut;
}

std::vector<Point2> RejoinOtherProng(const std::vector<Point2>& rear, const ProngCut& cut) {
  if (!cut.ok) return {};
  const Point2& end = cut.rear.back();
  const auto at = std::find_if(rear.begin(), rear.end(), [&](const Point2& q) { return q.u == end.u && q.v == end.v; });
  if (at == rear.end()) return {};
  std::vector<Point2> out(rear.begin(), at + 1);
  out.insert(out.end(), cut.other.begin(), cut.other.end());
  out.insert(out.end(), at + 1, rear.end());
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
