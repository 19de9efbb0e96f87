#include "planner/plan_report.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>

#include "datasets/error.h"
#include "datasets/file_transaction.h"
#include "imaging/photo_io.h"
#include "planner/assessment_file.h"

namespace brushlab {
namespace {

namespace fs = std::filesystem;

std::string Escape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '&': out += "&amp;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string Fixed(double v, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}

// A small line plot of y over x as inline SVG.
std::string Plot(const std::vector<double>& x, const std::vector<double>& y1,
                 const std::vector<double>& y2, const std::string& label1,
                 const std::string& label2) {
  const int w = 360, h = 120, pad = 28;
  if (x.size() < 2) return "";
  const double x0 = x.front(), x1 = std::max(x.back(), x0 + 1e-9);
  const auto range = [](const std::vector<double>& v) {
    double lo = *std::min_element(v.begin(), v.end()), hi = *std::max_element(v.begin(), v.end());
    if (hi - lo < 1e-9) hi = lo + 1.0;
    return std::pair<double, double>{lo, hi};
  };
  const auto [a0, a1] = range(y1);
  const auto [b0, b1] = range(y2);
  const auto line = [&](const std::vector<double>& y, double lo, double hi, const char* colour) {
    std::ostringstream out;
    out << "<polyline fill='none' stroke='" << colour << "' stroke-width='1.5' points='";
    for (std::size_t i = 0; i < x.size(); ++i) {
      out << Fixed(pad + (x[i] - x0) / (x1 - x0) * (w - 2 * pad), 1) << ","
          << Fixed(h - pad / 2 - (y[i] - lo) / (hi - lo) * (h - pad), 1) << " ";
    }
    out << "'/>";
    return out.str();
  };
  std::ostringstream svg;
  svg << "<svg width='" << w << "' height='" << h << "' style='background:#fafafa'>"
      << line(y1, a0, a1, "#c0392b") << line(y2, b0, b1, "#2c6fbb")
      << "<text x='4' y='12' font-size='10' fill='#c0392b'>" << Escape(label1) << " "
      << Fixed(a0, 2) << ".." << Fixed(a1, 2) << "</text>"
      << "<text x='200' y='12' font-size='10' fill='#2c6fbb'>" << Escape(label2) << " "
      << Fixed(b0, 2) << ".." << Fixed(b1, 2) << "</text>"
      << "<text x='" << w / 2 - 40 << "' y='" << h - 2
      << "' font-size='10'>arc length 0.." << Fixed(x1, 1) << " mm</text></svg>";
  return svg.str();
}

// The assessment from the photo of the written sheet (assessment_file.h),
// when the plan has one: figures per sheet, character and stroke, where the
// area was lost, and its overlay (written as assessed.png).
std::string AssessmentSection(const Assessment& a, const std::string& dir,
                              std::vector<std::string>* written, std::ostringstream* csv) {
  std::ostringstream html;
  html << "<h2>Assessed from the photo of the written sheet</h2><p>Photo "
       << Escape(a.photo_file) << " (sha256 " << Escape(a.photo_sha256.substr(0, 16)) << "), "
       << Escape(a.created_utc) << "; registration by " << Escape(a.registration.method) << ": "
       << Escape(a.registration.summary) << "; ink levels (paper 1 after the light): paper "
       << Fixed(a.levels.paper, 3) << ", body " << Fixed(a.levels.ink, 3) << ", threshold "
       << Fixed(a.levels.threshold, 3) << "; " << Fixed(a.seconds, 2) << " s.</p>";
  html << "<table><tr><th></th><th>coverage</th><th>outlying</th><th>IoU</th>";
  for (int p = 0; p < kAssessedParts; ++p) {
    html << "<th>missed " << AssessedPartToString(static_cast<AssessedPart>(p)) << " mm²</th>";
  }
  for (int p = 0; p < kAssessedParts - 1; ++p) {
    html << "<th>outlying " << AssessedPartToString(static_cast<AssessedPart>(p)) << " mm²</th>";
  }
  html << "</tr>";
  const auto row = [&](const std::string& name, const RegionAssessment& r) {
    html << "<tr><th>" << Escape(name) << "</th><td>" << Fixed(r.metrics.coverage(), 3) << "</td><td>"
         << Fixed(r.metrics.outlying(), 3) << "</td><td>" << Fixed(r.metrics.iou(), 3) << "</td>";
    for (int p = 0; p < kAssessedParts; ++p) html << "<td>" << Fixed(r.missed_mm2[p], 1) << "</td>";
    for (int p = 0; p < kAssessedParts - 1; ++p) html << "<td>" << Fixed(r.outlying_mm2[p], 1) << "</td>";
    html << "</tr>";
  };
  row("sheet", a.sheet);
  *csv << "assessed,photo," << a.photo_file << "," << a.sheet.metrics.coverage() << ","
       << a.sheet.metrics.outlying() << "," << a.sheet.metrics.iou() << ","
       << a.sheet.metrics.target_mm2 << "\n";
  for (std::size_t c = 0; c < a.characters.size(); ++c) row("character " + std::to_string(c + 1), a.characters[c]);
  for (std::size_t k = 0; k < a.strokes.size(); ++k) row("row " + std::to_string(k) + " of /strokes", a.strokes[k]);
  html << "</table>";
  Image8 rgb;
  rgb.width = static_cast<std::uint64_t>(a.frame.width_px);
  rgb.height = static_cast<std::uint64_t>(a.frame.height_px);
  rgb.channels = 3;
  rgb.pixels = a.OverlayRgb();
  const std::string path = (fs::path(dir) / "assessed.png").string();
  WritePhoto(rgb, path);
  written->push_back(path);
  html << "<figure style='display:inline-block'><img src='assessed.png'><figcaption>assessed from "
       << "the photo</figcaption></figure>";
  return html.str();
}

}  // namespace

std::vector<std::string> WritePlanReport(const PlanFileData& plan, const std::string& plan_path,
                                         const std::string& dir) {
  std::error_code error;
  fs::create_directories(dir, error);
  if (error) throw Error(dir + ": cannot create the report folder: " + error.message());
  std::vector<std::string> written;

  std::ostringstream html;
  html << "<!doctype html><html><head><meta charset='utf-8'><title>Plan "
       << Escape(plan.text) << "</title><style>body{font-family:sans-serif;margin:2em}"
       << "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:4px 8px;"
       << "text-align:right}img{max-width:420px;border:1px solid #ddd;margin:4px}"
       << ".key span{padding:2px 8px;margin-right:6px;color:white}</style></head><body>";
  html << "<h1>Plan of " << Escape(plan.text) << "</h1><p>" << Escape(fs::path(plan_path).filename().string())
       << ", plan " << Escape(plan.plan_id) << ", " << Escape(plan.created_utc) << ", "
       << Escape(plan.software_version) << "<br>characters: " << Escape(plan.character_source)
       << "; model " << Escape(plan.model_file) << " (" << Escape(plan.model_brush)
       << ", sha256 " << Escape(plan.model_sha256.substr(0, 16)) << "); method <b>"
       << Escape(plan.method) << "</b>; " << plan.strokes.size() << " strokes planned</p>";
  const RangeCount range = CountOutOfRange(plan.strokes);
  html << "<p>Training range of the model: pressure " << Fixed(plan.model_pressure_range_mm.min, 2)
       << ".." << Fixed(plan.model_pressure_range_mm.max, 2) << " mm, inclination "
       << Fixed(plan.model_inclination_range_deg.min, 1) << ".."
       << Fixed(plan.model_inclination_range_deg.max, 1) << " deg; range policy <b>"
       << Escape(plan.range_policy.empty() ? "not recorded" : plan.range_policy) << "</b>: <b>"
       << range.out_of_range << "</b> of " << range.samples
       << " samples outside it (their footprints are extrapolated).</p>";

  // Figures side by side: one row per method, simulated and robot.
  std::vector<std::string> methods;
  for (const std::string m : {"width", "paper", "inside"}) {
    for (const PlanFigures& f : plan.figures) {
      if (f.method == m && std::find(methods.begin(), methods.end(), m) == methods.end()) {
        methods.push_back(m);
      }
    }
  }
  html << "<h2>Figures against the target outline</h2><p>Coverage = target area inked / "
       << "target area; outlying = ink outside the target / target area; IoU = covered / "
       << "(target ∪ ink). Simulated: the model's footprints swept along the trajectory; "
       << "robot: what the virtual robot, whose true brush is not the model, wrote.</p>";
  html << "<table><tr><th>method</th><th>simulated coverage</th><th>outlying</th><th>IoU</th>"
       << "<th>robot coverage</th><th>outlying</th><th>IoU</th></tr>";
  std::ostringstream csv;
  csv << "method,kind,brush,coverage,outlying,iou,target_area_mm2\n";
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
      html << "<td>" << Fixed(it->metrics.coverage(), 3) << "</td><td>"
           << Fixed(it->metrics.outlying(), 3) << "</td><td>" << Fixed(it->metrics.iou(), 3)
           << "</td>";
      csv << m << "," << kind << "," << it->brush << "," << it->metrics.coverage() << ","
          << it->metrics.outlying() << "," << it->metrics.iou() << "," << it->metrics.target_mm2
          << "\n";
    }
    html << "</tr>";
  }
  html << "</table>";
  if (!plan.parent_plan_id.empty()) {
    html << "<p>Refinement " << plan.refinement << " of plan " << Escape(plan.parent_plan_id) << " ("
         << Escape(plan.parent_plan_file) << "): " << Escape(plan.refinement_summary) << ".</p>";
  }
  if (const std::optional<Assessment> a = ReadAssessment(plan_path)) {
    html << AssessmentSection(*a, dir, &written, &csv);
  }

  html << "<h2>Target and ink</h2><p class='key'><span style='background:#5a5a5a'>covered</span>"
       << "<span style='background:#dc2828'>outlying</span><span style='background:#3c6ee6'>"
       << "missed</span></p>";
  for (const PlanImage& image : plan.images) {
    std::string file = image.name;
    std::replace(file.begin(), file.end(), '/', '-');
    file += ".png";
    Image8 rgb;
    rgb.width = static_cast<std::uint64_t>(image.width_px);
    rgb.height = static_cast<std::uint64_t>(image.height_px);
    rgb.channels = 3;
    rgb.pixels = image.rgb;
    const std::string path = (fs::path(dir) / file).string();
    WritePhoto(rgb, path);
    written.push_back(path);
    html << "<figure style='display:inline-block'><img src='" << Escape(file) << "'><figcaption>"
         << Escape(image.name.find('/') == std::string::npos ? plan.method + "/" + image.name : image.name)
         << "</figcaption></figure>";
  }

  html << "<h2>Pressure d and inclination θ along each stroke</h2>";
  for (std::size_t k = 0; k < plan.strokes.size(); ++k) {
    const StrokeTrajectory& s = plan.strokes[k];
    std::vector<double> arc, d, t;
    for (const PlannedSample& p : s.samples) {
      arc.push_back(p.medial.arc_mm);
      d.push_back(p.pressure_mm);
      t.push_back(p.inclination_deg);
    }
    html << "<div style='display:inline-block;margin:4px'><div>character " << s.character + 1
         << ", stroke " << s.stroke + 1 << (s.part > 0 ? ", part " + std::to_string(s.part + 1) : "")
         << "</div>" << Plot(arc, d, t, "d mm", "θ deg") << "</div>";
  }
  html << "</body></html>\n";

  const auto write_text = [&](const std::string& name, const std::string& text) {
    const std::string path = (fs::path(dir) / name).string();
    WriteTextFileAtomically(path, text);
    written.push_back(path);
  };
  write_text("summary.csv", csv.str());
  write_text("index.html", html.str());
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
