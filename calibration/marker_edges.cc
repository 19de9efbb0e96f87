#include "calibration/marker_edges.h"

#include <algorithm>
#include <cmath>

#include "datasets/error.h"
#include "datasets/statistics.h"

namespace brushlab {
namespace {

// Step of the profile across an edge, px.
constexpr double kProfileStepPx = 0.25;

double Bilinear(const Image8& gray, double x, double y) {
  const int w = static_cast<int>(gray.width), h = static_cast<int>(gray.height);
  if (!(x >= 0.0 && y >= 0.0 && x <= w - 1.0 && y <= h - 1.0)) return std::nan("");
  const int x0 = std::min(w - 2, static_cast<int>(x));
  const int y0 = std::min(h - 2, static_cast<int>(y));
  const double fx = x - x0, fy = y - y0;
  const std::uint8_t* p = gray.pixels.data() + static_cast<std::size_t>(y0) * gray.width + x0;
  const double top = p[0] + fx * (p[1] - p[0]);
  const double bottom = p[gray.width] + fx * (p[gray.width + 1] - p[gray.width]);
  return top + fy * (bottom - top);
}

// A line a x + b y = c with a^2 + b^2 = 1 through the points' centroid along
// their principal direction (total least squares); points further than 4
// robust deviations dropped once.
bool FitLine(std::vector<PixelPoint> points, int min_points, std::array<double, 3>* line) {
  for (int pass = 0; pass < 2; ++pass) {
    if (static_cast<int>(points.size()) < min_points) return false;
    double mx = 0, my = 0;
    for (const PixelPoint& p : points) mx += p[0], my += p[1];
    mx /= points.size();
    my /= points.size();
    double sxx = 0, sxy = 0, syy = 0;
    for (const PixelPoint& p : points) {
      sxx += (p[0] - mx) * (p[0] - mx);
      sxy += (p[0] - mx) * (p[1] - my);
      syy += (p[1] - my) * (p[1] - my);
    }
    // The normal is the eigenvector of the smaller eigenvalue.
    const double angle = 0.5 * std::atan2(2.0 * sxy, sxx - syy);
    const double a = -std::sin(angle), b = std::cos(angle);
    *line = {a, b, a * mx + b * my};
    if (pass == 1) break;
    std::vector<double> distance;
    for (const PixelPoint& p : points) distance.push_back(std::abs(a * p[0] + b * p[1] - (*line)[2]));
    const double limit = std::max(0.05, 4.0 * 1.4826 * UpperMedian(distance));
    std::vector<PixelPoint> kept;
    for (std::size_t i = 0; i < points.size(); ++i) {
      if (distance[i] <= limit) kept.push_back(points[i]);
    }
    points = std::move(kept);
  }
  return true;
}

}  // namespace

void MarkerEdgeOptions::Check() const {
  if (!(side_fraction > 0.0 && side_fraction < 1.0)) {
    throw Error("MarkerEdgeOptions: side_fraction must be in (0, 1)");
  }
  if (points_per_side < 2) throw Error("MarkerEdgeOptions: points_per_side must be >= 2");
  if (!(profile_half_length_px >= 2.0)) {
    throw Error("MarkerEdgeOptions: profile_half_length_px must be >= 2");
  }
  if (!(min_contrast > 0.0)) throw Error("MarkerEdgeOptions: min_contrast must be > 0");
  if (!(min_side_px >= 4.0 * profile_half_length_px)) {
    throw Error("MarkerEdgeOptions: min_side_px must be >= 4 profile_half_length_px");
  }
  if (min_points_per_side < 2 || min_points_per_side > points_per_side) {
    throw Error("MarkerEdgeOptions: min_points_per_side must be in [2, points_per_side]");
  }
}

MarkerEdges FindMarkerEdges(const Image8& gray, const std::array<PixelPoint, 4>& corners,
                            const MarkerEdgeOptions& o) {
  o.Check();
  THROW_CHECK(gray.channels == 1 && gray.pixels.size() == gray.width * gray.height);
  double cx = 0, cy = 0;
  for (const PixelPoint& p : corners) cx += p[0] / 4, cy += p[1] / 4;
  const int steps = static_cast<int>(std::lround(o.profile_half_length_px / kProfileStepPx));
  const int level_steps = std::max(1, 2 * steps / 3);
  std::vector<double> profile(static_cast<std::size_t>(2 * steps + 1));
  MarkerEdges edges;
  for (int k = 0; k < 4; ++k) {
    const PixelPoint& a = corners[static_cast<std::size_t>(k)];
    const PixelPoint& b = corners[static_cast<std::size_t>((k + 1) % 4)];
    const double length = std::hypot(b[0] - a[0], b[1] - a[1]);
    if (!(length >= o.min_side_px)) continue;
    // The normal pointing out of the marker.
    double nx = -(b[1] - a[1]) / length, ny = (b[0] - a[0]) / length;
    const double mx = 0.5 * (a[0] + b[0]), my = 0.5 * (a[1] + b[1]);
    if (nx * (mx - cx) + ny * (my - cy) < 0) nx = -nx, ny = -ny;
    for (int i = 0; i < o.points_per_side; ++i) {
      const double t = 0.5 - 0.5 * o.side_fraction + o.side_fraction * (i + 0.5) / o.points_per_side;
      const double qx = a[0] + t * (b[0] - a[0]), qy = a[1] + t * (b[1] - a[1]);
      bool inside_photo = true;
      for (int s = -steps; s <= steps; ++s) {
        const double v = Bilinear(gray, qx + s * kProfileStepPx * nx, qy + s * kProfileStepPx * ny);
        inside_photo &= std::isfinite(v);
        profile[static_cast<std::size_t>(s + steps)] = v;
      }
      if (!inside_photo) continue;
      // Black inside, white outside; the crossing of their middle nearest
      // the quad's side.
      double black = 0, white = 0;
      for (int j = 0; j < level_steps; ++j) {
        black += profile[static_cast<std::size_t>(j)] / level_steps;
        white += profile[profile.size() - 1 - static_cast<std::size_t>(j)] / level_steps;
      }
      if (white - black < o.min_contrast) continue;
      const double middle = 0.5 * (black + white);
      double best = 1e9;
      for (int j = 0; j + 1 < static_cast<int>(profile.size()); ++j) {
        const double p0 = profile[static_cast<std::size_t>(j)], p1 = profile[static_cast<std::size_t>(j + 1)];
        if ((p0 - middle) * (p1 - middle) > 0 || p0 == p1) continue;
        const double s = (j - steps + (middle - p0) / (p1 - p0)) * kProfileStepPx;
        if (std::abs(s) < std::abs(best)) best = s;
      }
      if (std::abs(best) > o.profile_half_length_px) continue;
      edges.sides[static_cast<std::size_t>(k)].push_back({qx + best * nx, qy + best * ny});
    }
  }
  return edges;
}

bool CornersFromEdges(const MarkerEdges& edges, const CameraModel& lens,
                      std::array<PixelPoint, 4>* corners, const MarkerEdgeOptions& o) {
  o.Check();
  std::array<std::array<double, 3>, 4> lines{};
  for (int k = 0; k < 4; ++k) {
    std::vector<PixelPoint> points;
    for (const PixelPoint& p : edges.sides[static_cast<std::size_t>(k)]) {
      PixelPoint u = p;
      if (lens.HasDistortion() && !lens.Undistort(p[0], p[1], &u[0], &u[1])) continue;
      points.push_back(u);
    }
    if (!FitLine(points, o.min_points_per_side, &lines[static_cast<std::size_t>(k)])) return false;
  }
  std::array<PixelPoint, 4> out{};
  for (int k = 0; k < 4; ++k) {
    const auto& l1 = lines[static_cast<std::size_t>((k + 3) % 4)];
    const auto& l2 = lines[static_cast<std::size_t>(k)];
    const double det = l1[0] * l2[1] - l1[1] * l2[0];
    // Adjacent sides of a square seen in any sane photo are far from parallel.
    if (!(std::abs(det) > 0.1)) return false;
    PixelPoint p = {(l1[2] * l2[1] - l1[1] * l2[2]) / det, (l1[0] * l2[2] - l1[2] * l2[0]) / det};
    lens.Distort(p[0], p[1], &p[0], &p[1]);
    out[static_cast<std::size_t>(k)] = p;
  }
  *corners = out;
  return true;
}

}  // namespace brushlab
