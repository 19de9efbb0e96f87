#include "reports/svg_plot.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <array>
#include <regex>

namespace brushlab::svg {
namespace {

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

TEST(SvgPlot, NumbersAndTextAreWrittenOneWay) {
  EXPECT_EQ(Number(-0.0001, 2), "0.00");
  EXPECT_EQ(Number(1.005, 1), "1.0");
  EXPECT_EQ(Number(-2.5, 1), "-2.5");
  EXPECT_EQ(Number(std::nan(""), 2), "nan");
  EXPECT_EQ(Exact(0.1), "0.10000000000000001");
  EXPECT_EQ(std::stod(Exact(1.0 / 3.0)), 1.0 / 3.0);
  EXPECT_EQ(Escape("a<b & \"c\"'"), "a&lt;b &amp; &quot;c&quot;&#39;");
}

TEST(SvgPlot, ViridisEndsAndScales) {
  EXPECT_EQ(Viridis(0.0).Hex(), "#440154");
  EXPECT_EQ(Viridis(1.0).Hex(), "#fde725");
  EXPECT_EQ(Viridis(7.0).Hex(), "#fde725");  // clamped
  EXPECT_EQ(Viridis(0.5).Hex(), "#21908d");
  const Scale linear{0.0, 10.0, 100.0, 200.0};
  EXPECT_DOUBLE_EQ(linear(5.0), 150.0);
  const Scale log{1.0, 100.0, 0.0, 2.0, true};
  EXPECT_DOUBLE_EQ(log(10.0), 1.0);
  EXPECT_THAT(NiceTicks(0.0, 1.0, 5), ::testing::ElementsAre(0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0));
  EXPECT_THAT(NiceTicks(0.003, 2.0, 4, true), ::testing::ElementsAre(0.01, 0.1, 1.0));
}

TEST(SvgPlot, HeatMapHasOneCellPerValueAndIsDeterministic) {
  HeatMap map;
  map.title = "f <x, y>";
  map.x = {1, 2, 3, 4};
  map.y = {10, 20, 30};
  for (double y : map.y) {
    for (double x : map.x) map.values.push_back(x + y / 10.0);
  }
  map.values[11] = std::nan("");
  map.contours = {3.5};
  const std::string a = RenderHeatMap(map);
  EXPECT_EQ(a, RenderHeatMap(map));
  EXPECT_EQ(Count(a, "class=\"cell\""), 12);
  EXPECT_EQ(Count(a, "data-value=\"nan\""), 1);
  EXPECT_THAT(a, ::testing::HasSubstr("<title>f &lt;x, y&gt;</title>"));
  // f = x + y/10 = 3.5 crosses the cell squares away from the missing value.
  EXPECT_GT(Count(a, "class=\"contour\""), 0);
  // Every contour endpoint lies on the level line, mapped back from pixels.
  const std::regex line("<line x1=\"([-0-9.]+)\" y1=\"([-0-9.]+)\" x2=\"([-0-9.]+)\" y2=\"([-0-9.]+)\"[^>]*class=\"contour\"");
  // The plot area: left 42, right width - 64, top 22, bottom height - 40,
  // framed on the outer cell edges 0.5..4.5 and 5..35.
  const Scale sx{0.5, 4.5, 42.0, map.width - 64.0};
  const Scale sy{5.0, 35.0, map.height - 40.0, 22.0};
  int checked = 0;
  for (auto it = std::sregex_iterator(a.begin(), a.end(), line); it != std::sregex_iterator(); ++it) {
    for (int e = 0; e < 2; ++e) {
      const double px = std::stod((*it)[1 + 2 * e]), py = std::stod((*it)[2 + 2 * e]);
      const double x = sx.domain_min + (px - sx.range_min) / (sx.range_max - sx.range_min) * 4.0;
      const double y = sy.domain_min + (py - sy.range_min) / (sy.range_max - sy.range_min) * 30.0;
      EXPECT_NEAR(x + y / 10.0, 3.5, 0.02);
      ++checked;
    }
  }
  EXPECT_GT(checked, 0);
}

TEST(SvgPlot, LineChartMarksEveryFinitePoint) {
  LineChart chart;
  chart.series = {{"a", {1, 2, 3}, {0.1, 0.05, std::nan("")}, {0.01, 0.01, 0.01}},
                  {"b", {1, 2, 3}, {0.2, 0.1, 0.07}, {}}};
  chart.log_y = true;
  chart.reference_y = 0.06;
  chart.highlights = {{2, 0.05}};
  const std::string svg = RenderLineChart(chart);
  EXPECT_EQ(Count(svg, "class=\"point\""), 5);
  EXPECT_EQ(Count(svg, "class=\"highlight\""), 1);
  EXPECT_EQ(Count(svg, "class=\"reference\""), 1);
  EXPECT_THAT(svg, ::testing::Not(::testing::HasSubstr("nan\"")));
}

TEST(SvgPlot, ArrowsImagesAndLinks) {
  Figure figure(100, 80, "f");
  figure.Arrow(10, 10, 40, 50, "#123456", 1.5, 5.0, "class=\"residual\"");
  figure.Arrow(10, 10, 12, 11, "#123456", 1.5, 5.0, "class=\"residual\"");  // shorter than its head
  figure.BeginLink("#stroke-3", "stroke <3>");
  figure.Image(0, 0, 20, 10, "data:image/png;base64,AAAA");
  figure.EndLink();
  figure.BeginGroup("a group");
  figure.Circle(1, 1, 1, "#000");
  figure.EndGroup();
  const std::string svg = figure.ToString();
  // Every arrow is one group carrying its class, a head only where it fits.
  EXPECT_EQ(Count(svg, "<g class=\"residual\">"), 2);
  EXPECT_EQ(Count(svg, "<polygon"), 1);
  // The head's tip is the arrow's end.
  EXPECT_THAT(svg, ::testing::HasSubstr("<polygon points=\"40.00,50.00 "));
  EXPECT_THAT(svg, ::testing::HasSubstr("<a href=\"#stroke-3\"><title>stroke &lt;3&gt;</title>"));
  EXPECT_THAT(svg, ::testing::HasSubstr("href=\"data:image/png;base64,AAAA\""));
  EXPECT_EQ(Count(svg, "<a "), Count(svg, "</a>"));
  EXPECT_EQ(Count(svg, "<g"), Count(svg, "</g>"));
}

TEST(SvgPlot, ScatterChartMarksEveryFinitePointOnOneScale) {
  ScatterChart chart;
  chart.series = {{"a", {0.1, -0.3, std::nan("")}, {0.2, 0.1, 1.0}, {"one", "two", "three"}, {"1", "2", "3"}, {"#s1", "", ""}},
                  {"b", {1.0}, {-2.0}, {}, {}, {}}};
  chart.equal_aspect = true;
  const std::string svg = RenderScatterChart(chart);
  EXPECT_EQ(Count(svg, "class=\"point\""), 3);
  EXPECT_EQ(Count(svg, "data-id=\""), 2);
  EXPECT_EQ(Count(svg, "<a href=\"#s1\">"), 1);
  EXPECT_THAT(svg, ::testing::HasSubstr("<title>two</title>"));
  // One unit is as long across as up: the points' pixel offsets from the
  // origin keep the data's ratio.
  const std::regex point("<circle cx=\"([-0-9.]+)\" cy=\"([-0-9.]+)\"[^>]*data-x=\"([-0-9.]+)\" data-y=\"([-0-9.]+)\"");
  std::vector<std::array<double, 4>> p;
  for (auto it = std::sregex_iterator(svg.begin(), svg.end(), point); it != std::sregex_iterator(); ++it) {
    p.push_back({std::stod((*it)[1]), std::stod((*it)[2]), std::stod((*it)[3]), std::stod((*it)[4])});
  }
  ASSERT_EQ(p.size(), 3u);
  const double kx = (p[2][0] - p[0][0]) / (p[2][2] - p[0][2]);
  const double ky = (p[2][1] - p[0][1]) / (p[2][3] - p[0][3]);
  EXPECT_NEAR(kx, -ky, 0.02 * std::abs(kx));  // y up on the page is y down in SVG
}

}  // namespace
}  // namespace brushlab::svg
