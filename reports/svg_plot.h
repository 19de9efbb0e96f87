#pragma once

// A small, deterministic SVG plotting module for the reports: the same data
// give the same bytes (fixed number formatting, no clocks, no random ids), so
// that a figure can be diff-tested and a page needs no script to be read.
// Every element carries its style as presentation attributes, so a figure
// cut out of a page still renders alone. Chart elements carry a `class`
// (`cell`, `point`, `measured`, ...) and `data-*` values, so that tests and
// other tools can read the figures back.
//
// Coordinates are SVG user units (px), y down; the charts map data to them
// with a Scale.

#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace brushlab::svg {

// Text escaped for HTML/SVG content and attribute values.
std::string Escape(const std::string& text);
// Fixed-point with `precision` decimals, "-0" written as "0"; "nan"/"inf"
// spelled out (never used as coordinates).
std::string Number(double value, int precision = 2);
// All 17 significant digits (a double read back is the same double).
std::string Exact(double value);

struct Rgb {
  int r = 0;
  int g = 0;
  int b = 0;
  std::string Hex() const;  // "#rrggbb"
};
// The viridis colour map (perceptually uniform, readable in grey and by
// colour-blind readers) at t in [0, 1] (clamped).
Rgb Viridis(double t);
// A categorical colour (Tableau 10), index modulo 10.
Rgb Category(int index);

// Affine map from a data interval to a pixel interval; log10 when `log`.
struct Scale {
  double domain_min = 0.0;
  double domain_max = 1.0;
  double range_min = 0.0;
  double range_max = 1.0;
  bool log = false;

  double operator()(double value) const;
};

// About `count` round tick values covering [min, max] (1, 2, 5 × 10^k steps;
// powers of ten for a log scale).
std::vector<double> NiceTicks(double min, double max, int count, bool log = false);

using Point = std::pair<double, double>;

// One SVG figure, built element by element. Attributes passed as `extra` are
// written verbatim after the standard ones (e.g. `class="cell" data-d="3"`).
class Figure {
 public:
  // `title` becomes the figure's <title> (its accessible name).
  Figure(double width, double height, const std::string& title);

  void Rect(double x, double y, double w, double h, const std::string& fill,
            const std::string& extra = "", const std::string& tooltip = "");
  void Line(double x1, double y1, double x2, double y2, const std::string& stroke,
            double width = 1.0, const std::string& extra = "");
  void Circle(double cx, double cy, double r, const std::string& fill, const std::string& extra = "",
              const std::string& tooltip = "");
  void Polyline(const std::vector<Point>& points, const std::string& stroke, double width,
                bool closed, const std::string& extra = "", const std::string& fill = "none");
  // anchor: "start", "middle", "end".
  void Text(double x, double y, const std::string& text, const std::string& anchor = "middle",
            double size = 11.0, const std::string& extra = "");
  // An x and a y axis with ticks and labels framing the plot area
  // [x.range_min, x.range_max] × [y.range_max, y.range_min] (y down).
  void Axes(const Scale& x, const Scale& y, const std::string& x_label,
            const std::string& y_label, int x_ticks = 6, int y_ticks = 5);
  // A line from (x1, y1) to (x2, y2) ending in a filled arrowhead of
  // length `head` (a line alone when shorter than the head), as one group
  // carrying `extra`.
  void Arrow(double x1, double y1, double x2, double y2, const std::string& stroke,
             double width = 1.0, double head = 5.0, const std::string& extra = "");
  // An embedded image (a data: URI: a page needs nothing else) stretched
  // over (x, y, w, h), pixels drawn as squares.
  void Image(double x, double y, double w, double h, const std::string& href,
             const std::string& extra = "");
  // What is drawn between BeginLink and EndLink links to `href` (an anchor
  // on the page) and shows `tooltip`; links do not nest.
  void BeginLink(const std::string& href, const std::string& tooltip = "",
                 const std::string& extra = "");
  void EndLink();
  // The same without a link: a group that shows `tooltip`.
  void BeginGroup(const std::string& tooltip = "", const std::string& extra = "");
  void EndGroup();
  // A vertical colour bar for [min, max] at (x, y), size (w, h).
  // `saturates`: values above max are drawn in its colour (label "≥ max").
  void ColorBar(double x, double y, double w, double h, double min, double max,
                const std::string& label, bool saturates = false);

  double width() const { return width_; }
  double height() const { return height_; }
  std::string ToString() const;

 private:
  double width_;
  double height_;
  std::string title_;
  std::string body_;
};

// A grid of cells coloured by value (viridis), one cell per (x, y) pair of
// the given centre values: `values` row-major over y then x, NaN = no data
// (drawn light grey). Cells get class "cell" and data-x, data-y, data-value.
struct HeatMap {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::string value_label;
  std::vector<double> x;
  std::vector<double> y;
  std::vector<double> values;
  // Colour range; NaN = from the finite values.
  double min = std::numeric_limits<double>::quiet_NaN();
  double max = std::numeric_limits<double>::quiet_NaN();
  // Values above max exist and are drawn in max's colour.
  bool saturates = false;
  // Iso-lines at these values (marching squares; for fine grids).
  std::vector<double> contours;
  double width = 300.0;
  double height = 230.0;
  int precision = 3;
};
std::string RenderHeatMap(const HeatMap& map);

// Lines with markers and optional error bars; markers get class "point" and
// data-series, data-x, data-y.
struct Series {
  std::string name;
  std::vector<double> x;
  std::vector<double> y;
  // Half-length of an error bar per point; empty = none.
  std::vector<double> error;
};
struct LineChart {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<Series> series;
  bool log_y = false;
  // A dashed horizontal reference line (NaN = none) and its label.
  double reference_y = std::numeric_limits<double>::quiet_NaN();
  std::string reference_label;
  // A ring drawn around these data points (class "highlight").
  std::vector<Point> highlights;
  std::string highlight_label;
  double width = 520.0;
  double height = 300.0;
};
std::string RenderLineChart(const LineChart& chart);

// Vertical bars, one group per category, one bar per series value; bars get
// class "bar" and data-category, data-series, data-value.
struct BarChart {
  std::string title;
  std::string y_label;
  std::vector<std::string> categories;
  std::vector<std::string> series_names;
  // values[s][c]: series s, category c.
  std::vector<std::vector<double>> values;
  // Decimals of the axis labels (0: whole ticks only); -1: 3 below 0.1, else 2.
  int tick_precision = -1;
  double width = 520.0;
  double height = 260.0;
};
std::string RenderBarChart(const BarChart& chart);

// Points in a plane, one colour per series; markers get class "point" and
// data-series, data-x, data-y (and data-id where ids are given).
struct ScatterSeries {
  std::string name;
  std::vector<double> x;
  std::vector<double> y;
  // Per point, all optional (empty = none): its tooltip, an id written as
  // data-id, an anchor its marker links to.
  std::vector<std::string> tooltips;
  std::vector<std::string> ids;
  std::vector<std::string> links;
};
struct ScatterChart {
  std::string title;
  std::string x_label;
  std::string y_label;
  std::vector<ScatterSeries> series;
  // One scale for x and y (positions in one plane), the origin in view.
  bool equal_aspect = false;
  // A dashed circle of this radius around the origin (NaN = none), drawn
  // with its label (class "reference").
  double reference_radius = std::numeric_limits<double>::quiet_NaN();
  std::string reference_label;
  double width = 420.0;
  double height = 360.0;
};
std::string RenderScatterChart(const ScatterChart& chart);

}  // namespace brushlab::svg
