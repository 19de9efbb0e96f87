#include "reports/svg_plot.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <sstream>

namespace brushlab::svg {
namespace {

std::string Attr(const std::string& name, double value, int precision = 2) {
  return " " + name + "=\"" + Number(value, precision) + "\"";
}

std::string TooltipElement(const std::string& tooltip) {
  return tooltip.empty() ? "" : "<title>" + Escape(tooltip) + "</title>";
}

// Finite values of `v`.
std::pair<double, double> FiniteRange(const std::vector<double>& v) {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  for (double x : v) {
    if (!std::isfinite(x)) continue;
    lo = std::min(lo, x);
    hi = std::max(hi, x);
  }
  if (!std::isfinite(lo)) return {0.0, 1.0};
  if (hi <= lo) return {lo - 0.5, lo + 0.5};
  return {lo, hi};
}

// Cell edges around centre values: midpoints, the ends extended by half
// the neighbouring gap.
std::vector<double> Edges(const std::vector<double>& centres) {
  std::vector<double> e(centres.size() + 1);
  if (centres.size() == 1) return {centres[0] - 0.5, centres[0] + 0.5};
  for (std::size_t i = 1; i < centres.size(); ++i) e[i] = 0.5 * (centres[i - 1] + centres[i]);
  e.front() = centres.front() - (e[1] - centres.front());
  e.back() = centres.back() + (centres.back() - e[centres.size() - 1]);
  return e;
}

}  // namespace

std::string Escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Number(double value, int precision) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.*f", precision, value);
  std::string s = buffer;
  // "-0.00" and "0.00" are the same number: one spelling.
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

std::string Exact(double value) {
  if (!std::isfinite(value)) return Number(value);
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.17g", value);
  return buffer;
}

std::string Rgb::Hex() const {
  char buffer[8];
  std::snprintf(buffer, sizeof buffer, "#%02x%02x%02x", std::clamp(r, 0, 255),
                std::clamp(g, 0, 255), std::clamp(b, 0, 255));
  return buffer;
}

Rgb Viridis(double t) {
  // matplotlib's viridis at 0, 1/8, ..., 1; linear in between.
  static constexpr std::array<std::array<int, 3>, 9> kStops = {{{68, 1, 84},
                                                                {71, 44, 122},
                                                                {59, 81, 139},
                                                                {44, 113, 142},
                                                                {33, 144, 141},
                                                                {39, 173, 129},
                                                                {92, 200, 99},
                                                                {170, 220, 50},
                                                                {253, 231, 37}}};
  if (!std::isfinite(t)) t = 0.0;
  t = std::clamp(t, 0.0, 1.0) * 8.0;
  const int i = std::min(7, static_cast<int>(t));
  const double f = t - i;
  auto mix = [&](int c) {
    return static_cast<int>(std::lround(kStops[i][c] + f * (kStops[i + 1][c] - kStops[i][c])));
  };
  return {mix(0), mix(1), mix(2)};
}

Rgb Category(int index) {
  static constexpr std::array<std::array<int, 3>, 10> kColors = {{{31, 119, 180},
                                                                 {255, 127, 14},
                                                                 {44, 160, 44},
                                                                 {214, 39, 40},
                                                                 {148, 103, 189},
                                                                 {140, 86, 75},
                                                                 {227, 119, 194},
                                                                 {127, 127, 127},
                                                                 {188, 189, 34},
                                                                 {23, 190, 207}}};
  const auto& c = kColors[static_cast<std::size_t>(((index % 10) + 10) % 10)];
  return {c[0], c[1], c[2]};
}

double Scale::operator()(double value) const {
  double a = domain_min, b = domain_max, v = value;
  if (log) {
    a = std::log10(a);
    b = std::log10(b);
    v = std::log10(v);
  }
  if (b == a) return 0.5 * (range_min + range_max);
  return range_min + (v - a) / (b - a) * (range_max - range_min);
}

std::vector<double> NiceTicks(double min, double max, int count, bool log) {
  std::vector<double> ticks;
  if (!(max > min) || count < 1) return {min};
  if (log) {
    for (int e = static_cast<int>(std::floor(std::log10(min)));
         e <= static_cast<int>(std::ceil(std::log10(max))); ++e) {
      const double t = std::pow(10.0, e);
      if (t >= min * (1 - 1e-9) && t <= max * (1 + 1e-9)) ticks.push_back(t);
    }
    if (ticks.size() < 2) {
      for (double m : {2.0, 5.0}) {
        for (int e = static_cast<int>(std::floor(std::log10(min)));
             e <= static_cast<int>(std::ceil(std::log10(max))); ++e) {
          const double t = m * std::pow(10.0, e);
          if (t >= min && t <= max) ticks.push_back(t);
        }
      }
      std::sort(ticks.begin(), ticks.end());
    }
    return ticks;
  }
  const double raw = (max - min) / count;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * magnitude;
    if (step >= raw) break;
  }
  for (double t = std::ceil(min / step - 1e-9) * step; t <= max + 1e-9 * step; t += step) {
    ticks.push_back(std::abs(t) < 1e-12 * step ? 0.0 : t);
  }
  return ticks;
}

Figure::Figure(double width, double height, const std::string& title)
    : width_(width), height_(height), title_(title) {}

void Figure::Rect(double x, double y, double w, double h, const std::string& fill,
                  const std::string& extra, const std::string& tooltip) {
  body_ += "<rect" + Attr("x", x) + Attr("y", y) + Attr("width", w) + Attr("height", h) +
           " fill=\"" + fill + "\"" + (extra.empty() ? "" : " " + extra) + ">" +
           TooltipElement(tooltip) + "</rect>\n";
}

void Figure::Line(double x1, double y1, double x2, double y2, const std::string& stroke,
                  double width, const std::string& extra) {
  body_ += "<line" + Attr("x1", x1) + Attr("y1", y1) + Attr("x2", x2) + Attr("y2", y2) +
           " stroke=\"" + stroke + "\"" + Attr("stroke-width", width, 1) +
           (extra.empty() ? "" : " " + extra) + "/>\n";
}

void Figure::Circle(double cx, double cy, double r, const std::string& fill,
                    const std::string& extra, const std::string& tooltip) {
  body_ += "<circle" + Attr("cx", cx) + Attr("cy", cy) + Attr("r", r) + " fill=\"" + fill + "\"" +
           (extra.empty() ? "" : " " + extra) + ">" + TooltipElement(tooltip) + "</circle>\n";
}

void Figure::Polyline(const std::vector<Point>& points, const std::string& stroke, double width,
                      bool closed, const std::string& extra, const std::string& fill) {
  std::string list;
  for (const Point& p : points) {
    if (!std::isfinite(p.first) || !std::isfinite(p.second)) continue;
    if (!list.empty()) list += ' ';
    list += Number(p.first) + "," + Number(p.second);
  }
  body_ += std::string(closed ? "<polygon" : "<polyline") + " points=\"" + list + "\" fill=\"" +
           fill + "\" stroke=\"" + stroke + "\"" + Attr("stroke-width", width, 1) +
           (extra.empty() ? "" : " " + extra) + "/>\n";
}

void Figure::Text(double x, double y, const std::string& text, const std::string& anchor,
                  double size, const std::string& extra) {
  body_ += "<text" + Attr("x", x) + Attr("y", y) + " text-anchor=\"" + anchor + "\"" +
           Attr("font-size", size, 1) + (extra.empty() ? "" : " " + extra) + ">" + Escape(text) +
           "</text>\n";
}

void Figure::Axes(const Scale& x, const Scale& y, const std::string& x_label,
                  const std::string& y_label, int x_ticks, int y_ticks) {
  const double left = x.range_min, right = x.range_max;
  const double bottom = y.range_min, top = y.range_max;
  Line(left, bottom, right, bottom, "#333");
  Line(left, bottom, left, top, "#333");
  auto label = [](double t) {
    const double a = std::abs(t);
    if (a == 0) return std::string("0");
    if (a >= 100 || std::abs(t - std::round(t)) < 1e-9) return Number(t, 0);
    if (a >= 1) return Number(t, 1);
    if (a >= 0.01) return Number(t, 2);
    return Number(t, 4);
  };
  for (double t : NiceTicks(std::min(x.domain_min, x.domain_max),
                            std::max(x.domain_min, x.domain_max), x_ticks, x.log)) {
    const double px = x(t);
    Line(px, bottom, px, bottom + 4, "#333");
    Text(px, bottom + 15, label(t), "middle", 10);
  }
  for (double t : NiceTicks(std::min(y.domain_min, y.domain_max),
                            std::max(y.domain_min, y.domain_max), y_ticks, y.log)) {
    const double py = y(t);
    Line(left - 4, py, left, py, "#333");
    Text(left - 6, py + 3.5, label(t), "end", 10);
  }
  Text(0.5 * (left + right), bottom + 30, x_label, "middle", 11);
  const double cy = 0.5 * (top + bottom);
  body_ += "<text x=\"12\" y=\"" + Number(cy) + "\" text-anchor=\"middle\" font-size=\"11\" "
           "transform=\"rotate(-90 12 " + Number(cy) + ")\">" + Escape(y_label) + "</text>\n";
}

void Figure::Arrow(double x1, double y1, double x2, double y2, const std::string& stroke,
                   double width, double head, const std::string& extra) {
  const double dx = x2 - x1, dy = y2 - y1, length = std::hypot(dx, dy);
  body_ += "<g" + (extra.empty() ? std::string() : " " + extra) + ">\n";
  if (!(length > head)) {
    Line(x1, y1, x2, y2, stroke, width);
  } else {
    const double ux = dx / length, uy = dy / length;
    const double bx = x2 - head * ux, by = y2 - head * uy, half = 0.45 * head;
    Line(x1, y1, bx, by, stroke, width);
    Polyline({{x2, y2}, {bx - half * uy, by + half * ux}, {bx + half * uy, by - half * ux}}, "none", 1.0,
             true, "", stroke);
  }
  body_ += "</g>\n";
}

void Figure::Image(double x, double y, double w, double h, const std::string& href,
                   const std::string& extra) {
  body_ += "<image" + Attr("x", x) + Attr("y", y) + Attr("width", w) + Attr("height", h) +
           " preserveAspectRatio=\"none\" image-rendering=\"pixelated\" href=\"" + Escape(href) +
           "\"" + (extra.empty() ? "" : " " + extra) + "/>\n";
}

void Figure::BeginLink(const std::string& href, const std::string& tooltip, const std::string& extra) {
  body_ += "<a href=\"" + Escape(href) + "\"" + (extra.empty() ? "" : " " + extra) + ">" +
           TooltipElement(tooltip) + "\n";
}

void Figure::EndLink() { body_ += "</a>\n"; }

void Figure::BeginGroup(const std::string& tooltip, const std::string& extra) {
  body_ += "<g" + (extra.empty() ? std::string() : " " + extra) + ">" + TooltipElement(tooltip) + "\n";
}

void Figure::EndGroup() { body_ += "</g>\n"; }

void Figure::ColorBar(double x, double y, double w, double h, double min, double max,
                      const std::string& label, bool saturates) {
  constexpr int kSteps = 32;
  for (int i = 0; i < kSteps; ++i) {
    const double t = (i + 0.5) / kSteps;
    Rect(x, y + h - (i + 1) * h / kSteps, w, h / kSteps + 0.3, Viridis(t).Hex());
  }
  Text(x + w + 3, y + 8, (saturates ? "≥" : "") + Number(max, 3), "start", 9,
       "class=\"colorbar-max\"");
  Text(x + w + 3, y + h, Number(min, 3), "start", 9, "class=\"colorbar-min\"");
  Text(x + w + 3, y + 0.5 * h + 3, label, "start", 9);
}

std::string Figure::ToString() const {
  std::ostringstream out;
  out << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << Number(width_, 0)
      << "\" height=\"" << Number(height_, 0) << "\" viewBox=\"0 0 " << Number(width_, 0) << " "
      << Number(height_, 0) << "\" font-family=\"sans-serif\" role=\"img\">\n"
      << "<title>" << Escape(title_) << "</title>\n"
      << body_ << "</svg>\n";
  return out.str();
}

std::string RenderHeatMap(const HeatMap& map) {
  Figure figure(map.width, map.height, map.title);
  const double left = 42, top = 22, bottom_margin = 40, bar = 64;
  const double right = map.width - bar, bottom = map.height - bottom_margin;
  figure.Text(0.5 * (left + right), 13, map.title, "middle", 11, "font-weight=\"bold\"");
  if (map.x.empty() || map.y.empty()) return figure.ToString();
  const std::vector<double> xe = Edges(map.x), ye = Edges(map.y);
  const Scale sx{xe.front(), xe.back(), left, right};
  const Scale sy{ye.front(), ye.back(), bottom, top};
  auto [lo, hi] = FiniteRange(map.values);
  if (std::isfinite(map.min)) lo = map.min;
  if (std::isfinite(map.max)) hi = map.max;
  if (!(hi > lo)) hi = lo + 1e-12;
  for (std::size_t j = 0; j < map.y.size(); ++j) {
    for (std::size_t i = 0; i < map.x.size(); ++i) {
      const double v = map.values[j * map.x.size() + i];
      const double x0 = sx(xe[i]), x1 = sx(xe[i + 1]);
      const double y0 = sy(ye[j + 1]), y1 = sy(ye[j]);
      const bool has = std::isfinite(v);
      figure.Rect(x0, y0, x1 - x0 + 0.2, y1 - y0 + 0.2,
                  has ? Viridis((v - lo) / (hi - lo)).Hex() : "#e4e4e4",
                  "class=\"cell\" data-x=\"" + Number(map.x[i], 4) + "\" data-y=\"" +
                      Number(map.y[j], 4) + "\" data-value=\"" +
                      (has ? Number(v, map.precision + 3) : std::string("nan")) + "\"",
                  map.x_label + " " + Number(map.x[i], 2) + ", " + map.y_label + " " +
                      Number(map.y[j], 2) + ": " +
                      (has ? Number(v, map.precision) + " " + map.value_label
                           : std::string("no data")));
    }
  }
  // Marching squares over the cell centres; each crossing segment drawn alone.
  for (double level : map.contours) {
    for (std::size_t j = 0; j + 1 < map.y.size(); ++j) {
      for (std::size_t i = 0; i + 1 < map.x.size(); ++i) {
        const std::size_t nx = map.x.size();
        const std::array<double, 4> v = {map.values[j * nx + i], map.values[j * nx + i + 1],
                                         map.values[(j + 1) * nx + i + 1],
                                         map.values[(j + 1) * nx + i]};
        const std::array<Point, 4> p = {Point{map.x[i], map.y[j]}, Point{map.x[i + 1], map.y[j]},
                                        Point{map.x[i + 1], map.y[j + 1]},
                                        Point{map.x[i], map.y[j + 1]}};
        if (!std::all_of(v.begin(), v.end(), [](double a) { return std::isfinite(a); })) continue;
        std::vector<Point> crossings;
        for (int e = 0; e < 4; ++e) {
          const double a = v[e], b = v[(e + 1) % 4];
          if ((a < level) == (b < level)) continue;
          const double f = (level - a) / (b - a);
          const Point& pa = p[e];
          const Point& pb = p[(e + 1) % 4];
          crossings.push_back({pa.first + f * (pb.first - pa.first),
                               pa.second + f * (pb.second - pa.second)});
        }
        for (std::size_t c = 0; c + 1 < crossings.size(); c += 2) {
          figure.Line(sx(crossings[c].first), sy(crossings[c].second),
                      sx(crossings[c + 1].first), sy(crossings[c + 1].second), "#ffffff", 1.0,
                      "class=\"contour\" data-level=\"" + Number(level, 4) + "\"");
        }
      }
    }
  }
  // Axes framed on the cells' outer edges.
  figure.Axes(sx, sy, map.x_label, map.y_label, 5, 5);
  figure.ColorBar(right + 10, top, 10, bottom - top, lo, hi, map.value_label, map.saturates);
  return figure.ToString();
}

std::string RenderLineChart(const LineChart& chart) {
  Figure figure(chart.width, chart.height, chart.title);
  const double left = 56, right = chart.width - 130, top = 26, bottom = chart.height - 42;
  figure.Text(0.5 * (left + right), 14, chart.title, "middle", 12, "font-weight=\"bold\"");
  std::vector<double> xs, ys;
  for (const Series& s : chart.series) {
    for (std::size_t k = 0; k < s.x.size(); ++k) {
      if (!std::isfinite(s.y[k]) || (chart.log_y && s.y[k] <= 0)) continue;
      xs.push_back(s.x[k]);
      const double e = k < s.error.size() && std::isfinite(s.error[k]) ? s.error[k] : 0.0;
      ys.push_back(s.y[k] + e);
      ys.push_back(chart.log_y ? std::max(s.y[k] - e, 0.5 * s.y[k]) : s.y[k] - e);
    }
  }
  if (std::isfinite(chart.reference_y)) ys.push_back(chart.reference_y);
  if (xs.empty()) {
    figure.Text(0.5 * chart.width, 0.5 * chart.height, "no data");
    return figure.ToString();
  }
  auto [x0, x1] = FiniteRange(xs);
  auto [y0, y1] = FiniteRange(ys);
  const double pad_x = 0.05 * (x1 - x0);
  Scale sx{x0 - pad_x, x1 + pad_x, left, right};
  Scale sy;
  if (chart.log_y) {
    y0 = std::max(y0, 1e-12);
    sy = {y0 / 1.3, y1 * 1.3, bottom, top, true};
  } else {
    const double pad_y = 0.08 * (y1 - y0);
    sy = {y0 - pad_y, y1 + pad_y, bottom, top};
  }
  figure.Axes(sx, sy, chart.x_label, chart.y_label);
  if (std::isfinite(chart.reference_y)) {
    figure.Line(left, sy(chart.reference_y), right, sy(chart.reference_y), "#888", 1.0,
                "stroke-dasharray=\"5 3\" class=\"reference\" data-y=\"" +
                    Number(chart.reference_y, 6) + "\"");
    figure.Text(right + 4, sy(chart.reference_y) + 3, chart.reference_label, "start", 9);
  }
  for (std::size_t si = 0; si < chart.series.size(); ++si) {
    const Series& s = chart.series[si];
    const std::string color = Category(static_cast<int>(si)).Hex();
    std::vector<Point> line;
    for (std::size_t k = 0; k < s.x.size(); ++k) {
      if (!std::isfinite(s.y[k]) || (chart.log_y && s.y[k] <= 0)) continue;
      line.push_back({sx(s.x[k]), sy(s.y[k])});
    }
    figure.Polyline(line, color, 1.5, false);
    for (std::size_t k = 0; k < s.x.size(); ++k) {
      if (!std::isfinite(s.y[k]) || (chart.log_y && s.y[k] <= 0)) continue;
      const double px = sx(s.x[k]), py = sy(s.y[k]);
      if (k < s.error.size() && std::isfinite(s.error[k]) && s.error[k] > 0) {
        const double lo = chart.log_y ? std::max(s.y[k] - s.error[k], sy.domain_min)
                                      : s.y[k] - s.error[k];
        figure.Line(px, sy(lo), px, sy(s.y[k] + s.error[k]), color, 1.0);
      }
      figure.Circle(px, py, 3.0, color,
                    "class=\"point\" data-series=\"" + Escape(s.name) + "\" data-x=\"" +
                        Number(s.x[k], 6) + "\" data-y=\"" + Number(s.y[k], 6) + "\"",
                    s.name + ", " + chart.x_label + " " + Number(s.x[k], 3) + ": " +
                        Number(s.y[k], 4));
    }
    const double ly = top + 14.0 * static_cast<double>(si);
    figure.Line(right + 10, ly, right + 26, ly, color, 2.0);
    figure.Text(right + 30, ly + 3.5, s.name, "start", 10);
  }
  for (const Point& h : chart.highlights) {
    figure.Circle(sx(h.first), sy(h.second), 7.0, "none",
                  "stroke=\"#d62728\" stroke-width=\"2\" class=\"highlight\" data-x=\"" +
                      Number(h.first, 6) + "\" data-y=\"" + Number(h.second, 6) + "\"",
                  chart.highlight_label);
  }
  if (!chart.highlights.empty()) {
    const double ly = top + 14.0 * static_cast<double>(chart.series.size()) + 6;
    figure.Circle(right + 18, ly, 6.0, "none", "stroke=\"#d62728\" stroke-width=\"2\"");
    figure.Text(right + 30, ly + 3.5, chart.highlight_label, "start", 10);
  }
  return figure.ToString();
}

std::string RenderBarChart(const BarChart& chart) {
  Figure figure(chart.width, chart.height, chart.title);
  const double left = 56, right = chart.width - 110, top = 26, bottom = chart.height - 42;
  figure.Text(0.5 * (left + right), 14, chart.title, "middle", 12, "font-weight=\"bold\"");
  double hi = 0.0;
  for (const auto& s : chart.values) {
    for (double v : s) {
      if (std::isfinite(v)) hi = std::max(hi, v);
    }
  }
  if (!(hi > 0)) hi = 1.0;
  const std::size_t nc = chart.categories.size(), ns = chart.values.size();
  if (nc == 0 || ns == 0) return figure.ToString();
  const Scale sy{0.0, 1.08 * hi, bottom, top};
  const double group = (right - left) / static_cast<double>(nc);
  const double bar = 0.8 * group / static_cast<double>(ns);
  figure.Line(left, bottom, right, bottom, "#333");
  figure.Line(left, bottom, left, top, "#333");
  for (double t : NiceTicks(0.0, 1.08 * hi, 5)) {
    if (chart.tick_precision == 0 && t != std::round(t)) continue;  // counts: whole ticks only
    figure.Line(left - 4, sy(t), left, sy(t), "#333");
    figure.Text(left - 6, sy(t) + 3.5,
                Number(t, chart.tick_precision >= 0 ? chart.tick_precision : (hi < 0.1 ? 3 : 2)), "end", 10);
  }
  const double cy = 0.5 * (top + bottom);
  for (std::size_t c = 0; c < nc; ++c) {
    const double gx = left + group * static_cast<double>(c) + 0.1 * group;
    for (std::size_t s = 0; s < ns; ++s) {
      const double v = chart.values[s][c];
      if (!std::isfinite(v)) continue;
      figure.Rect(gx + bar * static_cast<double>(s), sy(v), bar - 1, bottom - sy(v),
                  Category(static_cast<int>(s)).Hex(),
                  "class=\"bar\" data-category=\"" + Escape(chart.categories[c]) +
                      "\" data-series=\"" + Escape(chart.series_names[s]) + "\" data-value=\"" +
                      Number(v, 6) + "\"",
                  chart.categories[c] + " " + chart.series_names[s] + ": " + Number(v, 4));
    }
    figure.Text(left + group * (static_cast<double>(c) + 0.5), bottom + 15, chart.categories[c],
                "middle", 10);
  }
  for (std::size_t s = 0; s < ns; ++s) {
    const double ly = top + 14.0 * static_cast<double>(s);
    figure.Rect(right + 10, ly - 5, 12, 10, Category(static_cast<int>(s)).Hex());
    figure.Text(right + 26, ly + 3.5, chart.series_names[s], "start", 10);
  }
  figure.Text(12, cy, chart.y_label, "middle", 11,
              "transform=\"rotate(-90 12 " + Number(cy) + ")\"");
  return figure.ToString();
}

std::string RenderScatterChart(const ScatterChart& chart) {
  Figure figure(chart.width, chart.height, chart.title);
  const double left = 56, right = chart.width - 20, top = 26, bottom = chart.height - 58;
  figure.Text(0.5 * (left + right), 14, chart.title, "middle", 12, "font-weight=\"bold\"");
  std::vector<double> xs, ys;
  for (const ScatterSeries& s : chart.series) {
    for (std::size_t k = 0; k < s.x.size() && k < s.y.size(); ++k) {
      if (!std::isfinite(s.x[k]) || !std::isfinite(s.y[k])) continue;
      xs.push_back(s.x[k]);
      ys.push_back(s.y[k]);
    }
  }
  if (std::isfinite(chart.reference_radius)) {
    for (double sign : {-1.0, 1.0}) {
      xs.push_back(sign * chart.reference_radius);
      ys.push_back(sign * chart.reference_radius);
    }
  }
  if (xs.empty()) {
    figure.Text(0.5 * chart.width, 0.5 * chart.height, "no data");
    return figure.ToString();
  }
  auto [x0, x1] = FiniteRange(xs);
  auto [y0, y1] = FiniteRange(ys);
  if (chart.equal_aspect) {
    // The origin in view, and one mm (or unit) the same length both ways.
    x0 = std::min(x0, 0.0), x1 = std::max(x1, 0.0), y0 = std::min(y0, 0.0), y1 = std::max(y1, 0.0);
    const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
    const double per_px = 1.1 * std::max((x1 - x0) / (right - left), (y1 - y0) / (bottom - top));
    x0 = cx - 0.5 * per_px * (right - left), x1 = cx + 0.5 * per_px * (right - left);
    y0 = cy - 0.5 * per_px * (bottom - top), y1 = cy + 0.5 * per_px * (bottom - top);
  } else {
    const double pad_x = 0.06 * (x1 - x0), pad_y = 0.06 * (y1 - y0);
    x0 -= pad_x, x1 += pad_x, y0 -= pad_y, y1 += pad_y;
  }
  const Scale sx{x0, x1, left, right};
  const Scale sy{y0, y1, bottom, top};
  figure.Axes(sx, sy, chart.x_label, chart.y_label);
  if (x0 < 0 && x1 > 0) figure.Line(sx(0), top, sx(0), bottom, "#ccc", 1.0);
  if (y0 < 0 && y1 > 0) figure.Line(left, sy(0), right, sy(0), "#ccc", 1.0);
  if (std::isfinite(chart.reference_radius)) {
    const double rx = std::abs(sx(chart.reference_radius) - sx(0));
    const double ry = std::abs(sy(chart.reference_radius) - sy(0));
    std::vector<Point> ring;
    for (int i = 0; i <= 72; ++i) {
      const double a = 2.0 * std::numbers::pi * i / 72.0;
      ring.push_back({sx(0) + rx * std::cos(a), sy(0) + ry * std::sin(a)});
    }
    figure.Polyline(ring, "#888", 1.0, true,
                    "stroke-dasharray=\"5 3\" class=\"reference\" data-radius=\"" +
                        Number(chart.reference_radius, 6) + "\"");
  }
  double legend_x = left;
  for (std::size_t si = 0; si < chart.series.size(); ++si) {
    const ScatterSeries& s = chart.series[si];
    const std::string color = Category(static_cast<int>(si)).Hex();
    for (std::size_t k = 0; k < s.x.size() && k < s.y.size(); ++k) {
      if (!std::isfinite(s.x[k]) || !std::isfinite(s.y[k])) continue;
      const std::string tooltip = k < s.tooltips.size() ? s.tooltips[k] : "";
      const bool link = k < s.links.size() && !s.links[k].empty();
      if (link) figure.BeginLink(s.links[k]);
      figure.Circle(sx(s.x[k]), sy(s.y[k]), 3.0, color,
                    "fill-opacity=\"0.8\" class=\"point\" data-series=\"" + Escape(s.name) +
                        "\" data-x=\"" + Number(s.x[k], 6) + "\" data-y=\"" + Number(s.y[k], 6) + "\"" +
                        (k < s.ids.size() ? " data-id=\"" + Escape(s.ids[k]) + "\"" : std::string()),
                    tooltip);
      if (link) figure.EndLink();
    }
    const double ly = chart.height - 10;
    figure.Circle(legend_x + 5, ly - 3.5, 4.0, color);
    figure.Text(legend_x + 13, ly, s.name, "start", 10);
    legend_x += 24 + 6.0 * static_cast<double>(s.name.size());
  }
  if (std::isfinite(chart.reference_radius) && !chart.reference_label.empty()) {
    figure.Line(legend_x, chart.height - 13.5, legend_x + 16, chart.height - 13.5, "#888", 1.0,
                "stroke-dasharray=\"5 3\"");
    figure.Text(legend_x + 20, chart.height - 10, chart.reference_label, "start", 10);
  }
  return figure.ToString();
}

}  // namespace brushlab::svg
