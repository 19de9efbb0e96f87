#include "planner/trajectory.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>

#include "datasets/error.h"
#include "planner/footprint_curve.h"

namespace brushlab {
namespace {

// CornerGesture::kTurn: the first move after the corner advances at least
// this much in the new direction, mm.
constexpr double kCornerMinMoveMm = 0.5;

// Distance from p to segment ab and the closest point.
double SegmentDistance(const Vec2& p, const Vec2& a, const Vec2& b, Vec2* closest) {
  const Vec2 e = b - a;
  const double length2 = e.squaredNorm();
  const double t = length2 > 0.0 ? std::clamp((p - a).dot(e) / length2, 0.0, 1.0) : 0.0;
  *closest = a + t * e;
  return (p - *closest).norm();
}

// Signed distance and its gradient (unit vector pointing away from the
// polygon, i.e. the direction in which the signed distance grows).
double SignedDistanceWithGradient(const Vec2& p, const Polyline2& polygon, Vec2* gradient) {
  double best = std::numeric_limits<double>::infinity();
  Vec2 nearest = p;
  bool inside = false;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2& a = polygon[j];
    const Vec2& b = polygon[i];
    if ((b.y() > p.y()) != (a.y() > p.y()) &&
        p.x() < (a.x() - b.x()) * (p.y() - b.y()) / (a.y() - b.y()) + b.x()) {
      inside = !inside;
    }
    Vec2 c;
    const double d = SegmentDistance(p, a, b, &c);
    if (d < best) {
      best = d;
      nearest = c;
    }
  }
  if (gradient != nullptr) {
    const Vec2 away = p - nearest;
    *gradient = away.norm() > 1e-12 ? Vec2((inside ? -1.0 : 1.0) * away.normalized()) : Vec2::Zero();
  }
  return inside ? -best : best;
}

bool InsidePolygonFast(const Vec2& p, const Polyline2& polygon) {
  bool inside = false;
  const std::size_t n = polygon.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vec2& a = polygon[j];
    const Vec2& b = polygon[i];
    if ((b.y() > p.y()) != (a.y() > p.y()) &&
        p.x() < (a.x() - b.x()) * (p.y() - b.y()) / (a.y() - b.y()) + b.x()) {
      inside = !inside;
    }
  }
  return inside;
}

Vec2 Right(const Vec2& forward) { return Vec2(forward.y(), -forward.x()); }

// The edges of a region's rings bucketed into horizontal slabs: the
// even-odd test over every ring (inside the outline and in no hole) looks
// at the edges of one slab only, a few instead of the hundreds of an
// image's blob.
class RegionIndex {
 public:
  RegionIndex(const Polyline2& outline, const std::vector<Polyline2>& holes) {
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Vec2& p : outline) {
      lo = std::min(lo, p.y());
      hi = std::max(hi, p.y());
    }
    y0_ = lo;
    const int count = std::clamp(static_cast<int>(outline.size()) / 4, 1, kMaxSlabs);
    slab_ = std::max((hi - lo) / count, 1e-9);
    slabs_.resize(static_cast<std::size_t>(count));
    near_.resize(static_cast<std::size_t>(count));
    const auto add_ring = [&](const Polyline2& ring) {
      for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
        const Vec2& a = ring[j];
        const Vec2& b = ring[i];
        const int first = Slab(std::min(a.y(), b.y()));
        const int last = Slab(std::max(a.y(), b.y()));
        for (int k = first; k <= last; ++k) near_[static_cast<std::size_t>(k)].push_back({a, b});
        if (a.y() == b.y()) continue;  // never crossed by the half-open test
        for (int k = first; k <= last; ++k) slabs_[static_cast<std::size_t>(k)].push_back({a, b});
      }
    };
    add_ring(outline);
    for (const Polyline2& hole : holes) add_ring(hole);
  }

  bool Inside(const Vec2& p) const {
    if (p.y() < y0_ || p.y() > y0_ + slab_ * static_cast<double>(slabs_.size())) return false;
    bool inside = false;
    for (const auto& [a, b] : slabs_[static_cast<std::size_t>(Slab(p.y()))]) {
      if ((b.y() > p.y()) != (a.y() > p.y()) &&
          p.x() < (a.x() - b.x()) * (p.y() - b.y()) / (a.y() - b.y()) + b.x()) {
        inside = !inside;
      }
    }
    return inside;
  }

  // Whether some edge of the region's rings lies within `tolerance` of p:
  // only the slabs the band [y - tolerance, y + tolerance] meets can hold
  // one (every edge, horizontal ones too, is in each slab its y-range meets).
  bool NearBoundary(const Vec2& p, double tolerance) const {
    const double top = y0_ + slab_ * static_cast<double>(near_.size());
    if (p.y() + tolerance < y0_ || p.y() - tolerance > top) return false;
    const int first = Slab(p.y() - tolerance);
    const int last = Slab(p.y() + tolerance);
    for (int k = first; k <= last; ++k) {
      for (const auto& [a, b] : near_[static_cast<std::size_t>(k)]) {
        Vec2 c;
        if (SegmentDistance(p, a, b, &c) <= tolerance) return true;
      }
    }
    return false;
  }

 private:
  static constexpr int kMaxSlabs = 512;
  int Slab(double y) const {
    return std::clamp(static_cast<int>((y - y0_) / slab_), 0, static_cast<int>(slabs_.size()) - 1);
  }
  double y0_ = 0.0;
  double slab_ = 1.0;
  std::vector<std::vector<std::pair<Vec2, Vec2>>> slabs_;
  // Every edge by slab, for the distance (NearBoundary).
  std::vector<std::vector<std::pair<Vec2, Vec2>>> near_;
};

// A target region: an outline less its holes, and optionally its index.
struct Region {
  const Polyline2& outline;
  const std::vector<Polyline2>& holes;
  const RegionIndex* index = nullptr;
};

bool InsideRegionFast(const Vec2& p, const Region& region) {
  if (region.index != nullptr) return region.index->Inside(p);
  if (!InsidePolygonFast(p, region.outline)) return false;
  for (const Polyline2& hole : region.holes) {
    if (InsidePolygonFast(p, hole)) return false;
  }
  return true;
}

// Signed distance from the region's boundary (every ring), > 0 outside, and
// its gradient as for one polygon.
double RegionDistanceWithGradient(const Vec2& p, const Region& region, Vec2* gradient) {
  Vec2 g_best = Vec2::Zero();
  double best = std::abs(SignedDistanceWithGradient(p, region.outline, &g_best));
  bool inside = InsidePolygonFast(p, region.outline);
  Vec2 nearest_away = g_best;
  const bool in_outline = inside;
  for (const Polyline2& hole : region.holes) {
    Vec2 g;
    const double d = SignedDistanceWithGradient(p, hole, &g);
    if (d < 0.0) inside = false;
    if (std::abs(d) < best) {
      best = std::abs(d);
      // g points away from the hole, i.e. into the region.
      nearest_away = -g;
      g_best = Vec2::Zero();
    }
  }
  if (gradient != nullptr) {
    if (g_best != Vec2::Zero()) {
      // The outline is nearest: its gradient was signed by the outline alone.
      *gradient = in_outline == inside ? g_best : Vec2(-g_best);
    } else {
      *gradient = nearest_away;
    }
  }
  return inside ? -best : best;
}

// The footprint at the evaluator's current (d, θ), its centre at `centre`,
// turned to `forward`.
struct Placed {
  std::array<Vec2, 8> vertices;
  Vec2 tool = Vec2::Zero();
};

Placed Place(const FootprintEvaluator& e, const Vec2& centre, const Vec2& forward) {
  Placed out;
  out.tool = centre - SheetFromFootprint(Vec2::Zero(), forward, e.centre());
  for (int k = 0; k < 8; ++k) out.vertices[k] = SheetFromFootprint(out.tool, forward, e.vertex(k));
  return out;
}

Placed PlaceAtTool(const FootprintEvaluator& e, const Vec2& tool, const Vec2& forward) {
  Placed out;
  out.tool = tool;
  for (int k = 0; k < 8; ++k) out.vertices[k] = SheetFromFootprint(tool, forward, e.vertex(k));
  return out;
}

// The path the footprint centres should follow, with arc lengths; beyond
// its end it goes on straight along its last direction.
class CentrePath {
 public:
  explicit CentrePath(Polyline2 points) : points_(std::move(points)), arc_(points_.size(), 0.0) {
    for (std::size_t i = 1; i < points_.size(); ++i) {
      arc_[i] = arc_[i - 1] + (points_[i] - points_[i - 1]).norm();
    }
  }
  double length() const { return arc_.back(); }
  Vec2 At(double s) const {
    if (points_.size() < 2) return points_.front();
    if (s <= 0.0) return points_.front() + s * Direction(1);
    if (s >= arc_.back()) return points_.back() + (s - arc_.back()) * Direction(points_.size() - 1);
    std::size_t i = static_cast<std::size_t>(
        std::upper_bound(arc_.begin(), arc_.end(), s) - arc_.begin());
    i = std::clamp<std::size_t>(i, 1, points_.size() - 1);
    const double t = (s - arc_[i - 1]) / std::max(arc_[i] - arc_[i - 1], 1e-12);
    return points_[i - 1] + t * (points_[i] - points_[i - 1]);
  }

 private:
  // Unit direction of segment i-1 -> i, or of the nearest longer one.
  Vec2 Direction(std::size_t i) const {
    const Vec2 d = points_[i] - points_[i - 1];
    if (d.norm() > 1e-9) return d.normalized();
    const Vec2 all = points_.back() - points_.front();
    return all.norm() > 1e-9 ? Vec2(all.normalized()) : Vec2::UnitX();
  }
  Polyline2 points_;
  std::vector<double> arc_;
};

// Where the tool point was at the previous sample and where it headed.
struct Trail {
  bool started = false;
  double arc_mm = 0.0;
  Vec2 point = Vec2::Zero();
  Vec2 tool = Vec2::Zero();
  Vec2 heading = Vec2::UnitX();
};

// The brush trails the tool point: the program leans the brush (A/B) along
// the direction the tool point moves in, the footprint turns with the lean
// (the virtual robot's follow_lean), and the footprint
// centre c (footprint frame, c_v < 0: behind the tool point) follows it like
// a trailer. The tool point therefore runs ahead on the centre path, at arc
// length s - c_v for a sample at s (pure pursuit), never backwards, and the
// footprint is turned to the direction of its last move; on curves the
// centre cuts inside the path by about c_v^2 / (2 R). The first sample heads
// along the medial tangent.
Trail PursuitPlacement(const FootprintEvaluator& e, const Trail& previous, const CentrePath& path,
                       double arc_mm, const Vec2& tangent) {
  const Vec2 c = e.centre();
  Trail out;
  out.started = true;
  out.arc_mm = arc_mm - c.y();
  if (previous.started) out.arc_mm = std::max(out.arc_mm, previous.arc_mm + 1e-3);
  out.point = path.At(out.arc_mm);
  if (previous.started) {
    const Vec2 move = out.point - previous.point;
    out.heading = move.norm() > 1e-9 ? Vec2(move.normalized()) : previous.heading;
  } else {
    out.heading = tangent;
  }
  out.tool = out.point - c.x() * Right(out.heading);
  return out;
}

// D of eq. (5): the worst vertex's distance outside the outline (0 if all
// are inside), its index and the distance field's gradient there.
double OutsideDistance(const Placed& placed, const Region& region, int* worst,
                       Vec2* gradient) {
  double d_max = 0.0;
  *worst = -1;
  for (int k = 0; k < 8; ++k) {
    // The parity test alone settles a vertex inside; only those outside need
    // the distance.
    if (InsideRegionFast(placed.vertices[k], region)) continue;
    Vec2 g;
    const double d = RegionDistanceWithGradient(placed.vertices[k], region, &g);
    if (d > d_max) {
      d_max = d;
      *worst = k;
      *gradient = g;
    }
  }
  return d_max;
}

// Whether some vertex lies more than `tolerance` outside the region: the
// question the bisection asks, answered without the worst distance (a
// vertex is settled by the first boundary edge within the tolerance).
// With `curve_points` > 1 the points of the curve through the vertices
// (footprint_curve.h) between them are asked too: the outline the brush
// paints.
bool OutsideBeyond(const Placed& placed, const Region& region, double tolerance,
                   int curve_points) {
  const auto near_ring = [&](const Vec2& p, const Polyline2& ring) {
    for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
      Vec2 c;
      if (SegmentDistance(p, ring[j], ring[i], &c) <= tolerance) return true;
    }
    return false;
  };
  const auto beyond = [&](const Vec2& v) {
    if (InsideRegionFast(v, region)) return false;
    if (region.index != nullptr) return !region.index->NearBoundary(v, tolerance);
    bool near = near_ring(v, region.outline);
    for (std::size_t h = 0; !near && h < region.holes.size(); ++h) near = near_ring(v, region.holes[h]);
    return !near;
  };
  for (const Vec2& v : placed.vertices) {
    if (beyond(v)) return true;
  }
  if (curve_points <= 1) return false;
  const std::vector<CurveWeights>& weights = FootprintCurveWeights(curve_points);
  for (std::size_t k = 0; k < weights.size(); ++k) {
    if (k % static_cast<std::size_t>(curve_points) == 0) continue;  // a vertex
    Vec2 p = Vec2::Zero();
    for (int j = 0; j < 8; ++j) p += weights[k].weight[j] * placed.vertices[j];
    if (beyond(p)) return true;
  }
  return false;
}

struct Bounds {
  double d_min, d_max, t_min, t_max;
};

Bounds ToBounds(const SearchBounds& b) {
  return {b.min_pressure_mm, b.max_pressure_mm, b.min_inclination_deg, b.max_inclination_deg};
}

// Paper eq. (4): projected Gauss-Newton on r = u7 - u3 - SW.
int MatchWidth(FootprintEvaluator& e, double target, const Bounds& b, bool fix_theta,
               const PlannerOptions& o, double* d, double* t) {
  int iterations = 0;
  *d = std::clamp(*d, b.d_min, b.d_max);
  *t = std::clamp(*t, b.t_min, b.t_max);
  e.Evaluate(*d, *t);
  double r = e.width_mm() - target;
  for (; iterations < o.max_width_iterations && std::abs(r) > o.width_tolerance_mm; ++iterations) {
    const double gd = e.by_pressure(6).x() - e.by_pressure(2).x();
    const double gt = fix_theta ? 0.0 : (e.by_inclination(6).x() - e.by_inclination(2).x());
    // Minimum-norm step in scaled variables; a variable at the bound it
    // would cross is held.
    bool hold_d = false, hold_t = fix_theta;
    double step_d = 0.0, step_t = 0.0;
    for (int pass = 0; pass < 2; ++pass) {
      const double a = hold_d ? 0.0 : gd;
      const double c = hold_t ? 0.0 : gt * o.inclination_scale_deg;
      const double n2 = a * a + c * c;
      if (n2 < 1e-18) break;
      step_d = -r * a / n2;
      step_t = -r * c / n2 * o.inclination_scale_deg;
      const bool d_blocked = !hold_d && ((*d <= b.d_min && step_d < 0) || (*d >= b.d_max && step_d > 0));
      const bool t_blocked = !hold_t && ((*t <= b.t_min && step_t < 0) || (*t >= b.t_max && step_t > 0));
      if (!d_blocked && !t_blocked) break;
      hold_d = hold_d || d_blocked;
      hold_t = hold_t || t_blocked;
      step_d = step_t = 0.0;
    }
    if (step_d == 0.0 && step_t == 0.0) break;
    bool improved = false;
    for (int halving = 0; halving < 12; ++halving) {
      const double nd = std::clamp(*d + step_d, b.d_min, b.d_max);
      const double nt = std::clamp(*t + step_t, b.t_min, b.t_max);
      e.Evaluate(nd, nt);
      const double nr = e.width_mm() - target;
      if (std::abs(nr) < std::abs(r)) {
        *d = nd;
        *t = nt;
        r = nr;
        improved = true;
        break;
      }
      step_d *= 0.5;
      step_t *= 0.5;
    }
    if (!improved) break;
  }
  e.Evaluate(*d, *t);
  return iterations;
}

// Paper eq. (6) by steepest descent: λ1 D + λ2 |θ - θ0| + λ3 |d - d0|.
void PaperShrink(FootprintEvaluator& e, const Region& outline, const Vec2& centre,
                 const Vec2& forward, const Bounds& b, const PlannerOptions& o, double* d,
                 double* t) {
  const double d0 = *d, t0 = *t;
  const auto cost = [&](double dd, double tt, double distance) {
    return o.lambda_distance * distance + o.lambda_inclination * std::abs(tt - t0) +
           o.lambda_pressure * std::abs(dd - d0);
  };
  // The subgradient component that descends fastest for a penalty |x - x0|.
  const auto component = [](double slope, double weight, double x, double x0) {
    if (x != x0) return slope + weight * (x > x0 ? 1.0 : -1.0);
    if (std::abs(slope) <= weight) return 0.0;
    return slope > 0 ? slope - weight : slope + weight;
  };
  for (int it = 0; it < o.max_shrink_iterations; ++it) {
    e.Evaluate(*d, *t);
    Placed placed = Place(e, centre, forward);
    int worst = -1;
    Vec2 g;
    const double distance = OutsideDistance(placed, outline, &worst, &g);
    if (worst < 0) return;
    // The vertex moves with (d, θ) relative to the centre, which stays put.
    const Vec2 c_d = 0.5 * (e.by_pressure(2) + e.by_pressure(6));
    const Vec2 c_t = 0.5 * (e.by_inclination(2) + e.by_inclination(6));
    const Vec2 p_d = SheetFromFootprint(Vec2::Zero(), forward, e.by_pressure(worst) - c_d);
    const Vec2 p_t = SheetFromFootprint(Vec2::Zero(), forward, e.by_inclination(worst) - c_t);
    const double gd = component(o.lambda_distance * g.dot(p_d), o.lambda_pressure, *d, d0);
    const double gt = component(o.lambda_distance * g.dot(p_t), o.lambda_inclination, *t, t0);
    if (gd == 0.0 && gt == 0.0) return;
    const double current = cost(*d, *t, distance);
    bool improved = false;
    for (double alpha = 2.0; alpha > 1e-4; alpha *= 0.5) {
      const double nd = std::clamp(*d - alpha * gd, b.d_min, b.d_max);
      const double nt = std::clamp(*t - alpha * gt, b.t_min, b.t_max);
      e.Evaluate(nd, nt);
      int w2 = -1;
      Vec2 g2;
      const double nd_out = OutsideDistance(Place(e, centre, forward), outline, &w2, &g2);
      if (cost(nd, nt, nd_out) < current - 1e-9) {
        *d = nd;
        *t = nt;
        improved = true;
        break;
      }
    }
    if (!improved) return;
  }
}

// The largest d in [0, d] whose footprint is inside (bisection; D grows with d).
void ShrinkInside(FootprintEvaluator& e, const Region& outline, const Trail& trail,
                  const CentrePath& path, double arc_mm, const Vec2& tangent, double tolerance_mm,
                  int curve_points, double min_d, double* d, double t) {
  const auto outside = [&](double dd) {
    e.Evaluate(dd, t);
    const Trail here = PursuitPlacement(e, trail, path, arc_mm, tangent);
    return OutsideBeyond(PlaceAtTool(e, here.tool, here.heading), outline, tolerance_mm,
                         curve_points);
  };
  if (!outside(*d)) return;
  double lo = min_d, hi = *d;
  if (outside(lo)) {
    *d = lo;
    return;
  }
  for (int it = 0; it < 10; ++it) {
    const double mid = 0.5 * (lo + hi);
    (outside(mid) ? hi : lo) = mid;
  }
  *d = lo;
}

// The area of the footprint at the evaluator's (d, θ), mm^2 (shoelace).
double FootprintArea(const FootprintEvaluator& e) {
  double twice = 0.0;
  for (int k = 0, j = 7; k < 8; j = k++) {
    twice += e.vertex(j).x() * e.vertex(k).y() - e.vertex(k).x() * e.vertex(j).y();
  }
  return 0.5 * std::abs(twice);
}

// PlannerOptions::vary_inclination: among the candidate inclinations, each
// pressed as hard as width matching asks and then shrunk inside, the pair
// whose footprint is largest and inside; (d, θ) is left as it is when no
// candidate fits better.
void ChooseInclination(FootprintEvaluator& e, const Region& region, const Trail& trail,
                       const CentrePath& path, const MedialSample& medial, double target_mm,
                       const Bounds& b, double previous_deg, double max_step_deg,
                       const PlannerOptions& o, double* d, double* t) {
  const auto fits = [&](double dd, double tt) {
    e.Evaluate(dd, tt);
    const Trail here = PursuitPlacement(e, trail, path, medial.arc_mm, medial.tangent);
    return !OutsideBeyond(PlaceAtTool(e, here.tool, here.heading), region, o.inside_tolerance_mm,
                          o.inside_curve_points);
  };
  if (!fits(*d, *t)) return;
  e.Evaluate(*d, *t);
  double best_area = FootprintArea(e);
  double best_d = *d, best_t = *t;
  // The candidates lie within the rate limit of the previous sample's θ, so
  // that the limit does not move θ afterwards (and the footprint out of the
  // outline): θ climbs or falls gradually along the stroke.
  const int n = o.inclination_candidates;
  for (int j = 0; j < n; ++j) {
    double tt = std::clamp(previous_deg + max_step_deg * (2.0 * j / (n - 1) - 1.0), b.t_min, b.t_max);
    if (std::abs(tt - *t) < 1e-9) continue;
    double dd = *d;
    MatchWidth(e, target_mm, b, /*fix_theta=*/true, o, &dd, &tt);
    ShrinkInside(e, region, trail, path, medial.arc_mm, medial.tangent, o.inside_tolerance_mm,
                 o.inside_curve_points, b.d_min, &dd, tt);
    if (!fits(dd, tt)) continue;
    const double area = FootprintArea(e);
    if (area > best_area + 1e-6) {
      best_area = area;
      best_d = dd;
      best_t = tt;
    }
  }
  *d = best_d;
  *t = best_t;
  e.Evaluate(*d, *t);
}

double PolylineLength(const Polyline2& line) {
  double length = 0.0;
  for (std::size_t i = 1; i < line.size(); ++i) length += (line[i] - line[i - 1]).norm();
  return length;
}

}  // namespace

std::string CornerGestureToString(CornerGesture gesture) {
  switch (gesture) {
    case CornerGesture::kLift: return "lift";
    case CornerGesture::kTurn: return "turn";
  }
  THROW_CHECK_MSG(false, "unknown corner gesture");
}

CornerGesture StringToCornerGesture(const std::string& text) {
  if (text == "lift") return CornerGesture::kLift;
  if (text == "turn") return CornerGesture::kTurn;
  throw Error("unknown corner gesture '" + text + "' (lift or turn)");
}

std::string PlannerMethodToString(PlannerMethod method) {
  switch (method) {
    case PlannerMethod::kWidth: return "width";
    case PlannerMethod::kPaper: return "paper";
    case PlannerMethod::kInside: return "inside";
  }
  THROW_CHECK_MSG(false, "unknown planner method");
}

PlannerMethod StringToPlannerMethod(const std::string& text) {
  if (text == "width") return PlannerMethod::kWidth;
  if (text == "paper") return PlannerMethod::kPaper;
  if (text == "inside") return PlannerMethod::kInside;
  throw Error("unknown planner method '" + text + "' (width, paper or inside)");
}

std::string RangePolicyToString(RangePolicy policy) {
  switch (policy) {
    case RangePolicy::kBound: return "bound";
    case RangePolicy::kReport: return "report";
  }
  THROW_CHECK_MSG(false, "unknown range policy");
}

RangePolicy StringToRangePolicy(const std::string& text) {
  if (text == "bound") return RangePolicy::kBound;
  if (text == "report") return RangePolicy::kReport;
  throw Error("unknown training-range policy '" + text + "' (bound or report)");
}

RangeCount CountOutOfRange(const std::vector<StrokeTrajectory>& strokes) {
  RangeCount count;
  for (const StrokeTrajectory& s : strokes) {
    count.samples += static_cast<std::int64_t>(s.samples.size());
    for (const PlannedSample& p : s.samples) count.out_of_range += p.out_of_range;
  }
  return count;
}

SearchBounds PlannerSearchBounds(const FootprintModel& model, const PlannerOptions& options) {
  const VariableRange& pressure = model.pressure_range_mm();
  const VariableRange& inclination = model.inclination_range_deg();
  SearchBounds b;
  b.min_pressure_mm = 0.0;
  b.max_pressure_mm = options.max_pressure_mm > 0.0 ? options.max_pressure_mm : pressure.max;
  b.min_inclination_deg = options.min_inclination_deg;
  b.max_inclination_deg = options.max_inclination_deg;
  if (options.range_policy == RangePolicy::kBound) {
    b.min_pressure_mm = std::max(b.min_pressure_mm, pressure.min);
    b.max_pressure_mm = std::min(b.max_pressure_mm, pressure.max);
    b.min_inclination_deg = std::max(b.min_inclination_deg, inclination.min);
    b.max_inclination_deg = std::min(b.max_inclination_deg, inclination.max);
    const auto text = [](double lo, double hi) {
      std::ostringstream out;
      out << "[" << lo << ", " << hi << "]";
      return out.str();
    };
    if (b.min_pressure_mm > b.max_pressure_mm) {
      throw Error("the largest pressure allowed (" + std::to_string(options.max_pressure_mm) +
                  " mm) is below the model's training range " + text(pressure.min, pressure.max) +
                  " mm; raise it or plan with --range-policy report");
    }
    if (b.min_inclination_deg > b.max_inclination_deg) {
      throw Error("the planner's inclination range " +
                  text(options.min_inclination_deg, options.max_inclination_deg) +
                  " deg does not meet the model's training range " +
                  text(inclination.min, inclination.max) +
                  " deg; change it or plan with --range-policy report");
    }
  }
  return b;
}

void PlannerOptions::Check() const {
  medial.Check();
  const auto require = [](bool ok, const std::string& what) {
    if (!ok) throw Error("planner options: " + what);
  };
  require(min_inclination_deg >= 0.0 && min_inclination_deg <= max_inclination_deg &&
              max_inclination_deg < 90.0,
          "need 0 <= min_inclination_deg <= max_inclination_deg < 90");
  require(std::isfinite(max_pressure_mm), "max_pressure_mm must be finite");
  require(start_pressure_mm >= 0.0, "start_pressure_mm must be >= 0");
  require(inclination_scale_deg > 0.0, "inclination_scale_deg must be > 0");
  require(max_width_iterations >= 1 && max_shrink_iterations >= 0, "iteration limits must be >= 1");
  require(width_tolerance_mm > 0.0, "width_tolerance_mm must be > 0");
  require(lambda_distance > 0.0 && lambda_inclination >= 0.0 && lambda_pressure >= 0.0,
          "need lambda_distance > 0 and lambda_inclination, lambda_pressure >= 0");
  require(inside_tolerance_mm >= 0.0, "inside_tolerance_mm must be >= 0");
  require(inside_curve_points >= 1 && inside_curve_points <= 64,
          "inside_curve_points must be in [1, 64]");
  require(end_tolerance_length_mm >= 0.0, "end_tolerance_length_mm must be >= 0");
  require(extend_ends_mm >= 0.0 && extend_clearance_mm >= 0.0,
          "extend_ends_mm and extend_clearance_mm must be >= 0");
  require(width_margin_mm >= 0.0 && width_margin_mm < 5.0, "width_margin_mm must be in [0, 5)");
  require(split_turn_deg >= 0.0 && split_turn_deg < 180.0 && split_window_mm > 0.0,
          "need 0 <= split_turn_deg < 180 and split_window_mm > 0");
  require(max_pressure_rate >= 0.0 && max_inclination_rate_deg_per_mm >= 0.0,
          "rate limits must be >= 0 (0 = unlimited)");
  require(hook_flick_mm >= 0.0, "hook_flick_mm must be >= 0");
  require(std::isfinite(corner_pause_s) && corner_pause_s >= 0.0,
          "corner_pause_s must be a finite number >= 0");
  require(inclination_candidates >= 2, "inclination_candidates must be >= 2");
  require(!vary_inclination || max_inclination_rate_deg_per_mm > 0.0,
          "vary_inclination needs max_inclination_rate_deg_per_mm > 0 (a jump of θ moves the "
          "footprint far along the stroke: its centre lies behind the tool point by c_v, "
          "which grows with θ)");
}

FootprintEvaluator::FootprintEvaluator(const FootprintModel& model)
    : model_(model), d_(1, 0.0), t_(1, 0.0) {}

void FootprintEvaluator::Evaluate(double pressure_mm, double inclination_deg) {
  d_[0] = pressure_mm;
  t_[0] = inclination_deg;
  EvaluateOptions options;
  options.derivatives = true;
  model_.EvaluateInto(d_, t_, options, &prediction_);
}

Vec2 FootprintEvaluator::vertex(int k) const {
  return Vec2(prediction_.coordinates_mm(0, 2 * k), prediction_.coordinates_mm(0, 2 * k + 1));
}
Vec2 FootprintEvaluator::by_pressure(int k) const {
  return Vec2(prediction_.d_by_pressure(0, 2 * k), prediction_.d_by_pressure(0, 2 * k + 1));
}
Vec2 FootprintEvaluator::by_inclination(int k) const {
  return Vec2(prediction_.d_by_inclination(0, 2 * k),
              prediction_.d_by_inclination(0, 2 * k + 1));
}

double SignedDistanceToPolygon(const Vec2& p, const Polyline2& polygon) {
  return SignedDistanceWithGradient(p, polygon, nullptr);
}

bool InsidePolygon(const Vec2& p, const Polyline2& polygon) {
  return SignedDistanceWithGradient(p, polygon, nullptr) < 0.0;
}

double SignedDistanceToRegion(const Vec2& p, const Polyline2& outline,
                              const std::vector<Polyline2>& holes) {
  return RegionDistanceWithGradient(p, Region{outline, holes}, nullptr);
}

bool InsideRegion(const Vec2& p, const Polyline2& outline, const std::vector<Polyline2>& holes) {
  return SignedDistanceToRegion(p, outline, holes) < 0.0;
}

Vec2 SheetFromFootprint(const Vec2& origin, const Vec2& forward, const Vec2& p_in_footprint) {
  return origin + p_in_footprint.x() * Right(forward) + p_in_footprint.y() * forward;
}

StrokeTrajectory PlanStroke(const CharacterStroke& stroke, const FootprintModel& model,
                            const PlannerOptions& options) {
  options.Check();
  if (model.order_d() < 1) {
    throw Error("the model has order 0 in pressure: its width does not depend on d, so no "
                "width can be matched");
  }
  const bool inside = options.method == PlannerMethod::kInside;
  const Bounds bounds = ToBounds(PlannerSearchBounds(model, options));

  StrokeTrajectory out;
  out.outline = stroke.outline;
  out.holes = stroke.holes;
  const RegionIndex index(stroke.outline, stroke.holes);
  const Region region{stroke.outline, stroke.holes, &index};
  out.median = stroke.median;
  Polyline2 median = stroke.median;
  std::vector<double> widths = stroke.median_width;
  if (inside && options.extend_ends_mm > 0.0 && median.size() >= 2) {
    const auto extend = [&](const Vec2& end, const Vec2& towards) {
      const Vec2 d = end - towards;
      if (d.norm() < 1e-9) return end;
      const Vec2 u = d.normalized();
      const double room =
          RayToRegion(end, u, stroke.outline, stroke.holes) - options.extend_clearance_mm;
      if (!std::isfinite(room) || room <= 0.0 || !InsideRegion(end, stroke.outline, stroke.holes)) {
        return end;
      }
      return Vec2(end + std::min(room, options.extend_ends_mm) * u);
    };
    const Vec2 first = extend(median.front(), median[1]);
    const Vec2 last = extend(median.back(), median[median.size() - 2]);
    if ((first - median.front()).norm() > 1e-9) {
      median.insert(median.begin(), first);
      if (!widths.empty()) widths.insert(widths.begin(), widths.front());
    }
    if ((last - median.back()).norm() > 1e-9) {
      median.push_back(last);
      if (!widths.empty()) widths.push_back(widths.back());
    }
  }
  const std::vector<MedialSample> medial =
      SampleMedialAxis(median, stroke.outline, options.medial, widths, stroke.holes);
  FootprintEvaluator e(model);
  const std::size_t n = medial.size();
  out.samples.resize(n);

  // 1. Width matching, warm-started along the stroke.
  double d = options.start_pressure_mm;
  double t = inside ? bounds.t_min
                    : std::clamp(options.start_inclination_deg, bounds.t_min, bounds.t_max);
  for (std::size_t i = 0; i < n; ++i) {
    PlannedSample& s = out.samples[i];
    s.medial = medial[i];
    s.centre = inside && options.centre_on_chord ? medial[i].chord_midpoint() : medial[i].point;
    const double target = medial[i].width_mm() + (inside && medial[i].width_mm() > 0.0 ? options.width_margin_mm : 0.0);
    out.width_iterations += MatchWidth(e, target, bounds, inside, options, &d, &t);
    s.matched_pressure_mm = d;
    s.matched_inclination_deg = t;
    s.pressure_mm = d;
    s.inclination_deg = t;
  }
  // 2. The rate limits, forward (growth) and backward (drops): they only
  // lower d and pull θ toward its neighbour's value.
  const auto limit_rates = [&] {
    if (options.max_pressure_rate > 0.0) {
      for (std::size_t i = 1; i < n; ++i) {
        const double ds = out.samples[i].medial.arc_mm - out.samples[i - 1].medial.arc_mm;
        out.samples[i].pressure_mm = std::min(out.samples[i].pressure_mm,
                                              out.samples[i - 1].pressure_mm + options.max_pressure_rate * ds);
      }
      for (std::size_t i = n; i-- > 1;) {
        const double ds = out.samples[i].medial.arc_mm - out.samples[i - 1].medial.arc_mm;
        out.samples[i - 1].pressure_mm = std::min(out.samples[i - 1].pressure_mm,
                                                  out.samples[i].pressure_mm + options.max_pressure_rate * ds);
      }
    }
    if (options.max_inclination_rate_deg_per_mm > 0.0) {
      for (std::size_t i = 1; i < n; ++i) {
        const double ds = out.samples[i].medial.arc_mm - out.samples[i - 1].medial.arc_mm;
        const double limit = options.max_inclination_rate_deg_per_mm * ds;
        const double prev = out.samples[i - 1].inclination_deg;
        out.samples[i].inclination_deg = std::clamp(out.samples[i].inclination_deg, prev - limit, prev + limit);
      }
    }
  };
  limit_rates();

  // 3. Placement along the stroke with the brush trailing the tool point
  // (see PursuitPlacement), and the improvement at the heading the robot
  // will really have.
  Polyline2 targets;
  for (const PlannedSample& s : out.samples) targets.push_back(s.centre);
  if (inside && options.centre_on_chord) {
    // Chord midpoints jitter where the outline is ragged: a moving average over about 1 mm.
    const int half = std::max(1, static_cast<int>(std::lround(1.0 / options.medial.step_mm)));
    Polyline2 smooth(targets.size());
    for (std::size_t i = 0; i < targets.size(); ++i) {
      Vec2 sum = Vec2::Zero();
      int count = 0;
      for (int k = -half; k <= half; ++k) {
        const long j = static_cast<long>(i) + k;
        if (j < 0 || j >= static_cast<long>(targets.size())) continue;
        sum += targets[static_cast<std::size_t>(j)];
        ++count;
      }
      smooth[i] = sum / count;
    }
    targets = smooth;
  }
  const CentrePath path(targets);
  // The tolerance at a sample: larger within end_tolerance_length_mm of the
  // part's ends (its tips and the sides of a sharp turn) when asked.
  const double length_mm = n > 0 ? medial.back().arc_mm : 0.0;
  const auto tolerance_at = [&](double arc_mm) {
    const bool at_end = options.end_inside_tolerance_mm >= 0.0 &&
                        (arc_mm < options.end_tolerance_length_mm ||
                         arc_mm > length_mm - options.end_tolerance_length_mm);
    return at_end ? options.end_inside_tolerance_mm : options.inside_tolerance_mm;
  };
  // `choose`: vary the inclination where a footprint is shrunk (the first
  // pass only; the later pass only lowers d at the inclination chosen).
  const auto place_all = [&](bool improve, bool choose) {
    Trail trail;
    for (std::size_t i = 0; i < n; ++i) {
      PlannedSample& s = out.samples[i];
      double fd = s.pressure_mm, ft = s.inclination_deg;
      e.Evaluate(fd, ft);
      const Trail here = PursuitPlacement(e, trail, path, s.medial.arc_mm, s.medial.tangent);
      if (improve && options.method == PlannerMethod::kPaper) {
        PaperShrink(e, region, SheetFromFootprint(here.tool, here.heading, e.centre()),
                    here.heading, bounds, options, &fd, &ft);
      } else if (improve && inside) {
        const double matched = fd;
        ShrinkInside(e, region, trail, path, s.medial.arc_mm, s.medial.tangent,
                     tolerance_at(s.medial.arc_mm), options.inside_curve_points, bounds.d_min,
                     &fd, ft);
        if (choose && options.vary_inclination && fd < matched) {
          const double target = s.medial.width_mm() + options.width_margin_mm;
          const bool first = i == 0;
          const double previous = first ? ft : out.samples[i - 1].inclination_deg;
          const double step = first ? 0.0
                                    : options.max_inclination_rate_deg_per_mm *
                                          (s.medial.arc_mm - out.samples[i - 1].medial.arc_mm);
          ChooseInclination(e, region, trail, path, s.medial, target, bounds, previous, step,
                            options, &fd, &ft);
        }
      }
      if (improve && (fd != s.pressure_mm || ft != s.inclination_deg)) ++out.shrunk;
      s.pressure_mm = fd;
      s.inclination_deg = ft;
      e.Evaluate(fd, ft);
      trail = PursuitPlacement(e, trail, path, s.medial.arc_mm, s.medial.tangent);
    }
  };
  place_all(true, true);
  limit_rates();
  // A drop spread backwards moves the tool points before it; check those
  // footprints again (shrinking only lowers d, so this settles).
  if (inside) {
    place_all(true, false);
    limit_rates();
  }

  // 4. The final placement and figures.
  const auto finalise = [&] {
    out.outside = out.out_of_range = 0;
    Trail trail;
    for (PlannedSample& s : out.samples) {
      e.Evaluate(s.pressure_mm, s.inclination_deg);
      trail = PursuitPlacement(e, trail, path, s.medial.arc_mm, s.medial.tangent);
      const Placed placed = PlaceAtTool(e, trail.tool, trail.heading);
      s.tool = placed.tool;
      s.footprint = placed.vertices;
      s.centre = 0.5 * (placed.vertices[2] + placed.vertices[6]);
      s.heading_deg = std::atan2(trail.heading.y(), trail.heading.x()) * 180.0 / std::numbers::pi;
      s.width_mm = e.width_mm();
      int worst = -1;
      Vec2 g;
      s.outside_mm = OutsideDistance(placed, region, &worst, &g);
      if (s.outside_mm > tolerance_at(s.medial.arc_mm)) ++out.outside;
      s.out_of_range = e.out_of_range();
      out.out_of_range += s.out_of_range;
    }
  };
  finalise();
  // 5. Lift off (and touch down) where the footprint fits: the end samples
  // that stick out although at the smallest pressure allowed are dropped.
  if (inside && options.trim_ends && out.samples.size() > 2) {
    const auto sticks_out = [&](const PlannedSample& s) {
      return s.outside_mm > tolerance_at(s.medial.arc_mm) && s.pressure_mm <= bounds.d_min + 1e-9;
    };
    std::size_t first = 0, last = out.samples.size();
    while (last - first > 2 && sticks_out(out.samples[first])) ++first;
    while (last - first > 2 && sticks_out(out.samples[last - 1])) --last;
    if (first > 0 || last < out.samples.size()) {
      out.samples.erase(out.samples.begin() + static_cast<long>(last), out.samples.end());
      out.samples.erase(out.samples.begin(), out.samples.begin() + static_cast<long>(first));
      finalise();
    }
  }
  return out;
}

std::vector<Polyline2> SplitAtSharpTurns(const Polyline2& median, double turn_deg,
                                         double window_mm) {
  if (median.empty()) return {median};
  const std::vector<std::size_t> cuts = SharpTurnCuts(median, turn_deg, window_mm);
  std::vector<Polyline2> parts;
  for (std::size_t p = 0; p + 1 < cuts.size(); ++p) {
    parts.emplace_back(median.begin() + static_cast<long>(cuts[p]),
                       median.begin() + static_cast<long>(cuts[p + 1]) + 1);
  }
  return parts;
}

std::vector<std::size_t> SharpTurnCuts(const Polyline2& median, double turn_deg,
                                       double window_mm) {
  if (median.empty()) return {0, 0};
  if (turn_deg <= 0.0 || median.size() < 3) return {0, median.size() - 1};
  std::vector<double> arc(median.size(), 0.0);
  for (std::size_t i = 1; i < median.size(); ++i) arc[i] = arc[i - 1] + (median[i] - median[i - 1]).norm();
  const auto at = [&](double s) {
    s = std::clamp(s, 0.0, arc.back());
    std::size_t i = 1;
    while (i + 1 < arc.size() && arc[i] < s) ++i;
    const double t = (s - arc[i - 1]) / std::max(arc[i] - arc[i - 1], 1e-12);
    return Vec2(median[i - 1] + t * (median[i] - median[i - 1]));
  };
  std::vector<std::size_t> cuts{0};
  double last_cut = 0.0;
  for (std::size_t i = 1; i + 1 < median.size(); ++i) {
    const Vec2 before = median[i] - at(arc[i] - window_mm);
    const Vec2 after = at(arc[i] + window_mm) - median[i];
    if (before.norm() < 1e-9 || after.norm() < 1e-9) continue;
    const double turn = std::acos(std::clamp(before.normalized().dot(after.normalized()), -1.0, 1.0)) *
                        180.0 / std::numbers::pi;
    // A part shorter than the window is no part: keep it with its neighbour.
    if (turn > turn_deg && arc[i] - last_cut >= window_mm && arc.back() - arc[i] >= 0.5 * window_mm) {
      cuts.push_back(i);
      last_cut = arc[i];
    }
  }
  cuts.push_back(median.size() - 1);
  return cuts;
}

namespace {

// PlannerOptions::corner_pause_s on the samples that part `part` of
// `num_parts` wrote into `run` (from sample `written_from` on): the last
// one when another part follows (the brush turns or lifts there), and the
// one nearest `hook_turn` (the turn a flicked hook runs through) in the
// last part.
void MarkCornerPauses(std::size_t num_parts, std::size_t part,
                      const std::optional<Vec2>& hook_turn, double pause_s,
                      std::size_t written_from, StrokeTrajectory* run) {
  std::vector<PlannedSample>& samples = run->samples;
  if (pause_s <= 0.0 || written_from >= samples.size()) return;
  if (part + 1 < num_parts) samples.back().dwell_s = pause_s;
  if (part + 1 == num_parts && hook_turn) {
    std::size_t nearest = written_from;
    for (std::size_t i = written_from; i < samples.size(); ++i) {
      if ((samples[i].medial.point - *hook_turn).squaredNorm() <
          (samples[nearest].medial.point - *hook_turn).squaredNorm()) {
        nearest = i;
      }
    }
    samples[nearest].dwell_s = pause_s;
  }
}

}  // namespace

std::vector<StrokeTrajectory> PlanCharacters(const std::vector<Character>& characters,
                                             const FootprintModel& model,
                                             const PlannerOptions& options) {
  std::vector<StrokeTrajectory> out;
  const bool split = options.method == PlannerMethod::kInside && options.split_turn_deg > 0.0;
  for (std::size_t c = 0; c < characters.size(); ++c) {
    for (std::size_t k = 0; k < characters[c].strokes.size(); ++k) {
      const CharacterStroke& stroke = characters[c].strokes[k];
      // The parts between sharp turns, as index ranges of the medial axis:
      // a stroke from an image has a width at each medial point, cut with it.
      if (!stroke.median_width.empty() && stroke.median_width.size() != stroke.median.size()) {
        throw Error("stroke " + std::to_string(k) + " of character " + std::to_string(c) + " has " +
                    std::to_string(stroke.median_width.size()) + " widths for " +
                    std::to_string(stroke.median.size()) + " medial points");
      }
      std::vector<std::size_t> cuts =
          split && (stroke.median_width.empty() || options.split_image_strokes)
              ? SharpTurnCuts(stroke.median, options.split_turn_deg, options.split_window_mm)
              : std::vector<std::size_t>{0, stroke.median.empty() ? 0 : stroke.median.size() - 1};
      const auto part_length = [&](std::size_t p) {
        return PolylineLength(Polyline2(stroke.median.begin() + static_cast<long>(cuts[p]),
                                        stroke.median.begin() + static_cast<long>(cuts[p + 1]) + 1));
      };
      // The flick of a hook: no lift before a short last part.
      std::optional<Vec2> hook_turn;
      if (cuts.size() > 2 && options.hook_flick_mm > 0.0 &&
          part_length(cuts.size() - 2) < options.hook_flick_mm) {
        hook_turn = stroke.median[cuts[cuts.size() - 2]];
        cuts.erase(cuts.end() - 2);
      }
      std::vector<Polyline2> parts;
      std::vector<std::vector<double>> part_widths;
      if (stroke.median.empty()) {
        parts.emplace_back();
        part_widths.emplace_back();
        cuts.clear();
      }
      for (std::size_t p = 0; p + 1 < cuts.size(); ++p) {
        const long from = static_cast<long>(cuts[p]), to = static_cast<long>(cuts[p + 1]) + 1;
        parts.emplace_back(stroke.median.begin() + from, stroke.median.begin() + to);
        part_widths.push_back(stroke.median_width.empty()
                                  ? std::vector<double>{}
                                  : std::vector<double>(stroke.median_width.begin() + from,
                                                        stroke.median_width.begin() + to));
      }
      const bool turn = options.corner_gesture == CornerGesture::kTurn && parts.size() > 1;
      double offset_mm = 0.0;
      for (std::size_t p = 0; p < parts.size(); ++p) {
        CharacterStroke piece{stroke.outline, stroke.holes, parts[p], part_widths[p]};
        StrokeTrajectory s = PlanStroke(piece, model, options);
        std::size_t written_from = 0;
        s.character = static_cast<int>(c);
        s.stroke = static_cast<int>(k);
        s.part = turn ? 0 : static_cast<int>(p);
        if (turn && p > 0) {
          // The brush stays down: this part's samples continue the previous
          // part's run, their arc lengths along the whole medial axis.
          StrokeTrajectory& run = out.back();
          // The move from the corner goes the new way: samples whose tool
          // point lies behind the last one (the new part's extension back
          // into the corner) would turn the brush backwards.
          std::size_t first = 0;
          if (!run.samples.empty()) {
            const Vec2 from = run.samples.back().tool;
            while (first + 1 < s.samples.size()) {
              const double h = s.samples[first].heading_deg * std::numbers::pi / 180.0;
              if ((s.samples[first].tool - from).dot(Vec2(std::cos(h), std::sin(h))) >
                  kCornerMinMoveMm) {
                break;
              }
              ++first;
            }
          }
          written_from = run.samples.size();
          for (std::size_t j = first; j < s.samples.size(); ++j) {
            PlannedSample sample = s.samples[j];
            sample.medial.arc_mm += offset_mm;
            run.samples.push_back(sample);
          }
          run.width_iterations += s.width_iterations;
          run.shrunk += s.shrunk;
          run.outside += s.outside;
          run.out_of_range += s.out_of_range;
          run.median = stroke.median;
        } else {
          out.push_back(std::move(s));
        }
        MarkCornerPauses(parts.size(), p, hook_turn, options.corner_pause_s, written_from,
                         &out.back());
        offset_mm += PolylineLength(parts[p]);
      }
    }
  }
  return out;
}

}  // namespace brushlab
