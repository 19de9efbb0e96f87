#include "reports/plan_report.h"

#include <algorithm>
#include <filesystem>
#include <optional>
#include <sstream>

#include "datasets/error.h"
#include "datasets/file_transaction.h"
#include "datasets/summary.h"
#include "imaging/photo_io.h"
#include "planner/assessment_file.h"
#include "reports/html_page.h"
#include "reports/svg_plot.h"

namespace brushlab {
namespace {

namespace fs = std::filesystem;
using svg::Escape;
using svg::Number;

constexpr char kPressureColour[] = "#c0392b";
constexpr char kInclinationColour[] = "#2c6fbb";

// The page's own style beside the reports' shared one: the images at a
// readable size and the colour key of the overlays.
constexpr char kPlanCss[] =
    "img{max-width:420px;border:1px solid #ddd;margin:4px}"
    ".key span{padding:2px 8px;margin-right:6px;color:white}\n";

// A small plot of d and θ over the arc length of one stroke, each scaled to
// its own range (written in the labels), as inline SVG; empty for fewer than
// two samples.
std::string StrokePlot(const std::vector<double>& arc_mm, const std::vector<double>& pressure_mm,
                       const std::vector<double>& inclination_deg, const std::string& title) {
  constexpr double kWidth = 360, kHeight = 120, kPad = 28;
  if (arc_mm.size() < 2) return "";
  const double x0 = arc_mm.front(), x1 = std::max(arc_mm.back(), x0 + 1e-9);
  const auto range = [](const std::vector<double>& v) {
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    return std::pair<double, double>{*lo, *hi - *lo < 1e-9 ? *lo + 1.0 : *hi};
  };
  const svg::Scale x{x0, x1, kPad, kWidth - kPad};
  svg::Figure figure(kWidth, kHeight, title);
  figure.Rect(0, 0, kWidth, kHeight, "#fafafa");
  const auto series = [&](const std::vector<double>& y, const char* colour) {
    const auto [lo, hi] = range(y);
    const svg::Scale to_px{lo, hi, kHeight - kPad / 2, kPad / 2};
    std::vector<svg::Point> points;
    for (std::size_t i = 0; i < arc_mm.size(); ++i) points.push_back({x(arc_mm[i]), to_px(y[i])});
    figure.Polyline(points, colour, 1.5, false);
    return std::pair<double, double>{lo, hi};
  };
  const auto [d0, d1] = series(pressure_mm, kPressureColour);
  const auto [t0, t1] = series(inclination_deg, kInclinationColour);
  const std::string fill = "fill=\"";
  figure.Text(4, 12, "d mm " + Number(d0) + ".." + Number(d1), "start", 10,
              fill + kPressureColour + "\"");
  figure.Text(200, 12, "θ deg " + Number(t0) + ".." + Number(t1), "start", 10,
              fill + kInclinationColour + "\"");
  figure.Text(kWidth / 2, kHeight - 2, "arc length 0.." + Number(x1, 1) + " mm", "middle", 10);
  return figure.ToString();
}

// Writes `rgb` (width × height × 3) as DIR/file and adds it to `written`.
void WriteImage(const std::vector<std::uint8_t>& rgb, int width_px, int height_px,
                const std::string& dir, const std::string& file, std::vector<std::string>* written) {
  Image8 image;
  image.width = static_cast<std::uint64_t>(width_px);
  image.height = static_cast<std::uint64_t>(height_px);
  image.channels = 3;
  image.pixels = rgb;
  const std::string path = (fs::path(dir) / file).string();
  WritePhoto(image, path);
  written->push_back(path);
}

std::string ImageFigure(const std::string& file, const std::string& caption) {
  return "<figure style=\"display:inline-block\"><img src=\"" + Escape(file) + "\" alt=\"" +
         Escape(caption) + "\"><figcaption>" + Escape(caption) + "</figcaption></figure>\n";
}

// The coverage, outlying and IoU cells of `m`.
std::string MetricCells(const CoverageMetrics& m) {
  return html::NumberCell(m.coverage(), 3) + html::NumberCell(m.outlying(), 3) +
         html::NumberCell(m.iou(), 3);
}

std::string Heading(const PlanFileData& plan, const std::string& plan_path) {
  std::ostringstream html;
  html << "<h1>Plan of " << Escape(plan.text) << "</h1>\n<p>"
       << Escape(fs::path(plan_path).filename().string()) << ", plan " << Escape(plan.plan_id)
       << ", " << Escape(plan.created_utc) << ", " << Escape(plan.software_version)
       << "<br>characters: " << Escape(plan.character_source) << "; model "
       << Escape(plan.model_file) << " (" << Escape(plan.model_brush) << ", sha256 "
       << Escape(plan.model_sha256.substr(0, 16)) << "); method <b>" << Escape(plan.method)
       << "</b>; " << plan.strokes.size() << " strokes planned</p>\n";
  const RangeCount range = CountOutOfRange(plan.strokes);
  html << "<p>Training range of the model: pressure " << Number(plan.model_pressure_range_mm.min)
       << ".." << Number(plan.model_pressure_range_mm.max) << " mm, inclination "
       << Number(plan.model_inclination_range_deg.min, 1) << ".."
       << Number(plan.model_inclination_range_deg.max, 1) << " deg; range policy <b>"
       << Escape(plan.range_policy.empty() ? "not recorded" : plan.range_policy) << "</b>: <b>"
       << range.out_of_range << "</b> of " << range.samples
       << " samples outside it (their footprints are extrapolated).</p>\n";
  return html.str();
}

// The figures of each method planned, simulated and on the robot (the
// paper's Fig. 10), as a table and as rows of summary.csv.
std::string MethodSection(const PlanFileData& plan, std::ostringstream* csv) {
  std::vector<std::string> methods;
  for (const std::string m : {"width", "paper", "inside"}) {
    const bool planned = std::any_of(plan.figures.begin(), plan.figures.end(),
                                     [&](const PlanFigures& f) { return f.method == m; });
    if (planned) methods.push_back(m);
  }
  std::ostringstream html;
  html << "<h2>Figures against the target outline</h2>\n<p>Coverage = target area inked / "
       << "target area; outlying = ink outside the target / target area; IoU = covered / "
       << "(target ∪ ink). Simulated: the model's footprints swept along the trajectory; "
       << "robot: what the virtual robot, whose true brush is not the model, wrote.</p>\n";
  html << "<table><tr><th>method</th><th>simulated coverage</th><th>outlying</th><th>IoU</th>"
       << "<th>robot coverage</th><th>outlying</th><th>IoU</th></tr>\n";
  for (const std::string& m : methods) {
    html << "<tr><th>" << Escape(m) << (m == plan.method ? " (this plan)" : "") << "</th>";
    for (const std::string kind : {"simulated", "robot"}) {
      const auto it = std::find_if(plan.figures.begin(), plan.figures.end(), [&](const PlanFigures& f) {
        return f.method == m && f.kind == kind;
      });
      if (it == plan.figures.end()) {
        html << "<td>–</td><td>–</td><td>–</td>";
        continue;
      }
      html << MetricCells(it->metrics);
      *csv << m << "," << kind << "," << it->brush << "," << it->metrics.coverage() << ","
           << it->metrics.outlying() << "," << it->metrics.iou() << "," << it->metrics.target_mm2
           << "\n";
    }
    html << "</tr>\n";
  }
  html << "</table>\n";
  std::size_t pauses = 0;
  double pause_s = 0.0;
  for (const StrokeTrajectory& s : plan.strokes) {
    for (const PlannedSample& p : s.samples) {
      pauses += p.dwell_s > 0.0;
      pause_s += std::max(0.0, p.dwell_s);
    }
  }
  html << "<p>Gestures: " << Escape(FormatPlanGestures(plan.options, pauses, pause_s)) << ".</p>\n";
  if (!plan.parent_plan_id.empty()) {
    html << "<p>Refinement " << plan.refinement << " of plan " << Escape(plan.parent_plan_id)
         << " (" << Escape(plan.parent_plan_file) << "): " << Escape(plan.refinement_summary)
         << ".</p>\n";
  }
  return html.str();
}

// The assessment from the photo of the written sheet (assessment_file.h),
// when the plan has one: figures per sheet, character and stroke, where the
// area was lost, and its overlay (written as assessed.png).
std::string AssessmentSection(const Assessment& a, const std::string& dir,
                              std::vector<std::string>* written, std::ostringstream* csv) {
  std::ostringstream html;
  html << "<h2>Assessed from the photo of the written sheet</h2>\n<p>Photo "
       << Escape(a.photo_file) << " (sha256 " << Escape(a.photo_sha256.substr(0, 16)) << "), "
       << Escape(a.created_utc) << "; registration by " << Escape(a.registration.method) << ": "
       << Escape(a.registration.summary) << "; ink levels (paper 1 after the light): paper "
       << Number(a.levels.paper, 3) << ", body " << Number(a.levels.ink, 3) << ", threshold "
       << Number(a.levels.threshold, 3) << "; " << Number(a.seconds) << " s.</p>\n";
  html << "<table><tr><th></th><th>coverage</th><th>outlying</th><th>IoU</th>";
  for (int p = 0; p < kAssessedParts; ++p) {
    html << "<th>missed " << AssessedPartToString(static_cast<AssessedPart>(p)) << " mm²</th>";
  }
  for (int p = 0; p < kAssessedParts - 1; ++p) {
    html << "<th>outlying " << AssessedPartToString(static_cast<AssessedPart>(p)) << " mm²</th>";
  }
  html << "</tr>\n";
  const auto row = [&](const std::string& name, const RegionAssessment& r) {
    html << "<tr><th>" << Escape(name) << "</th>" << MetricCells(r.metrics);
    for (int p = 0; p < kAssessedParts; ++p) html << html::NumberCell(r.missed_mm2[p], 1);
    for (int p = 0; p < kAssessedParts - 1; ++p) html << html::NumberCell(r.outlying_mm2[p], 1);
    html << "</tr>\n";
  };
  row("sheet", a.sheet);
  *csv << "assessed,photo," << a.photo_file << "," << a.sheet.metrics.coverage() << ","
       << a.sheet.metrics.outlying() << "," << a.sheet.metrics.iou() << ","
       << a.sheet.metrics.target_mm2 << "\n";
  for (std::size_t c = 0; c < a.characters.size(); ++c) {
    row("character " + std::to_string(c + 1), a.characters[c]);
  }
  for (std::size_t k = 0; k < a.strokes.size(); ++k) {
    row("row " + std::to_string(k) + " of /strokes", a.strokes[k]);
  }
  html << "</table>\n";
  WriteImage(a.OverlayRgb(), a.frame.width_px, a.frame.height_px, dir, "assessed.png", written);
  html << ImageFigure("assessed.png", "assessed from the photo");
  return html.str();
}

// The target-and-ink images the plan file holds, each written as a PNG.
std::string ImageSection(const PlanFileData& plan, const std::string& dir,
                         std::vector<std::string>* written) {
  std::ostringstream html;
  html << "<h2>Target and ink</h2>\n<p class=\"key\"><span style=\"background:#5a5a5a\">covered"
       << "</span><span style=\"background:#dc2828\">outlying</span><span style=\"background:"
       << "#3c6ee6\">missed</span></p>\n";
  for (const PlanImage& image : plan.images) {
    std::string file = image.name;
    std::replace(file.begin(), file.end(), '/', '-');
    file += ".png";
    WriteImage(image.rgb, image.width_px, image.height_px, dir, file, written);
    html << ImageFigure(file, image.name.find('/') == std::string::npos
                                  ? plan.method + "/" + image.name
                                  : image.name);
  }
  return html.str();
}

// Per stroke, its pressure and inclination along the arc length.
std::string StrokeSection(const PlanFileData& plan) {
  std::ostringstream html;
  html << "<h2>Pressure d and inclination θ along each stroke</h2>\n";
  for (const StrokeTrajectory& s : plan.strokes) {
    std::vector<double> arc, d, t;
    for (const PlannedSample& p : s.samples) {
      arc.push_back(p.medial.arc_mm);
      d.push_back(p.pressure_mm);
      t.push_back(p.inclination_deg);
    }
    const std::string name = "character " + std::to_string(s.character + 1) + ", stroke " +
                             std::to_string(s.stroke + 1) +
                             (s.part > 0 ? ", part " + std::to_string(s.part + 1) : "");
    html << "<div style=\"display:inline-block;margin:4px\"><div>" << Escape(name) << "</div>"
         << StrokePlot(arc, d, t, name + ": d and θ along the stroke") << "</div>\n";
  }
  return html.str();
}

}  // namespace

std::vector<std::string> WritePlanReport(const PlanFileData& plan, const std::string& plan_path,
                                         const std::string& dir) {
  std::error_code error;
  fs::create_directories(dir, error);
  if (error) throw Error(dir + ": cannot create the report folder: " + error.message());
  std::vector<std::string> written;
  std::ostringstream csv;
  csv << "method,kind,brush,coverage,outlying,iou,target_area_mm2\n";
  std::string html = html::PageStart("Plan " + plan.text, kPlanCss);
  html += Heading(plan, plan_path);
  html += MethodSection(plan, &csv);
  if (const std::optional<Assessment> a = ReadAssessment(plan_path)) {
    html += AssessmentSection(*a, dir, &written, &csv);
  }
  html += ImageSection(plan, dir, &written);
  html += StrokeSection(plan);
  html += html::PageEnd();

  const auto write_text = [&](const std::string& name, const std::string& text) {
    const std::string path = (fs::path(dir) / name).string();
    WriteTextFileAtomically(path, text);
    written.push_back(path);
  };
  write_text("summary.csv", csv.str());
  write_text("index.html", html);
  return written;
}

std::string FormatPlanFigures(const PlanFileData& plan) {
  std::ostringstream out;
  for (const PlanFigures& f : plan.figures) {
    out << f.method << " " << f.kind << (f.brush.empty() ? "" : " (" + f.brush + ")") << ": "
        << f.metrics.BriefReport() << "\n";
  }
  const RangeCount range = CountOutOfRange(plan.strokes);
  out << range.out_of_range << " of " << range.samples
      << " samples outside the model's training range (range policy "
      << (plan.range_policy.empty() ? "not recorded" : plan.range_policy) << ")\n";
  return out.str();
}

}  // namespace brushlab
