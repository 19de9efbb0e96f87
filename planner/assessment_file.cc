#include "planner/assessment_file.h"

#include <filesystem>

#include "brushlab_version.h"
#include "datasets/brushlab_file.h"
#include "datasets/error.h"
#include "datasets/file_transaction.h"
#include "datasets/h5.h"

namespace brushlab {
namespace {

std::uint64_t U(std::size_t n) { return static_cast<std::uint64_t>(n); }

// One row per region: the sheet, each character, each planned stroke.
h5::Table RegionTable(const Assessment& a) {
  std::vector<std::string> scope;
  std::vector<std::int32_t> index;
  std::vector<double> target, ink, covered, missed, outlying, coverage, outlying_fraction, iou;
  std::vector<std::vector<double>> missed_by_part(kAssessedParts), outlying_by_part(kAssessedParts);
  const auto add = [&](const std::string& s, int i, const RegionAssessment& r) {
    scope.push_back(s);
    index.push_back(i);
    target.push_back(r.metrics.target_mm2);
    ink.push_back(r.metrics.ink_mm2);
    covered.push_back(r.metrics.covered_mm2);
    missed.push_back(r.metrics.missed_mm2);
    outlying.push_back(r.metrics.outlying_mm2);
    coverage.push_back(r.metrics.coverage());
    outlying_fraction.push_back(r.metrics.outlying());
    iou.push_back(r.metrics.iou());
    for (int p = 0; p < kAssessedParts; ++p) {
      missed_by_part[p].push_back(r.missed_mm2[p]);
      outlying_by_part[p].push_back(r.outlying_mm2[p]);
    }
  };
  add("sheet", -1, a.sheet);
  for (std::size_t c = 0; c < a.characters.size(); ++c) add("character", static_cast<int>(c), a.characters[c]);
  for (std::size_t k = 0; k < a.strokes.size(); ++k) add("stroke", static_cast<int>(k), a.strokes[k]);
  h5::Table t;
  t.Add("scope", scope).Add("index", index, "1").Add("target_mm2", target, "mm^2")
      .Add("ink_mm2", ink, "mm^2").Add("covered_mm2", covered, "mm^2")
      .Add("missed_mm2", missed, "mm^2").Add("outlying_mm2", outlying, "mm^2")
      .Add("coverage", coverage, "1").Add("outlying", outlying_fraction, "1").Add("iou", iou, "1");
  for (int p = 0; p < kAssessedParts; ++p) {
    const std::string part = AssessedPartToString(static_cast<AssessedPart>(p));
    t.Add("missed_" + part + "_mm2", missed_by_part[p], "mm^2");
    t.Add("outlying_" + part + "_mm2", outlying_by_part[p], "mm^2");
  }
  return t;
}

RegionAssessment RegionRow(const h5::Table& t, std::size_t i) {
  RegionAssessment r;
  r.metrics.target_mm2 = t.Doubles("target_mm2")[i];
  r.metrics.ink_mm2 = t.Doubles("ink_mm2")[i];
  r.metrics.covered_mm2 = t.Doubles("covered_mm2")[i];
  r.metrics.missed_mm2 = t.Doubles("missed_mm2")[i];
  r.metrics.outlying_mm2 = t.Doubles("outlying_mm2")[i];
  for (int p = 0; p < kAssessedParts; ++p) {
    const std::string part = AssessedPartToString(static_cast<AssessedPart>(p));
    r.missed_mm2[p] = t.Doubles("missed_" + part + "_mm2")[i];
    r.outlying_mm2[p] = t.Doubles("outlying_" + part + "_mm2")[i];
  }
  return r;
}

}  // namespace

void WriteAssessment(const std::string& plan_path, const Assessment& a) {
  const PlanFileData plan = ReadPlanFile(plan_path);
  if (plan.plan_id != a.plan_id) {
    throw Error(plan_path + ": the assessment is of plan " + a.plan_id + ", the file holds plan " +
                plan.plan_id);
  }
  const WriteLock lock = WriteLock::Acquire(plan_path);
  RemoveStaleTemporaries(plan_path, lock);
  WriteTransaction(plan_path, lock, [&](h5::File& file) {
    if (file.Exists(kAssessmentGroup)) file.Remove(kAssessmentGroup);
    const h5::Group g = file.CreateGroup(kAssessmentGroup);
    g.SetAttribute("photo_file", a.photo_file);
    g.SetAttribute("photo_sha256", a.photo_sha256);
    g.SetAttribute("plan_id", a.plan_id);
    g.SetAttribute("created_utc", a.created_utc);
    g.SetAttribute("software_version", std::string("brushlab ") + BRUSHLAB_VERSION);
    g.SetAttribute("registration", a.registration.method);
    g.SetAttribute("registration_summary", a.registration.summary);
    g.SetAttribute("markers_found", static_cast<std::int64_t>(a.registration.markers_found));
    g.SetAttribute("markers_planned", static_cast<std::int64_t>(a.registration.markers_planned));
    g.SetAttribute("rms_px", a.registration.rms_px);
    g.SetAttribute("lens", a.registration.camera.BriefReport());
    g.SetAttribute("paper_level", a.levels.paper);
    g.SetAttribute("ink_level", a.levels.ink);
    g.SetAttribute("threshold", a.levels.threshold);
    g.SetAttribute("otsu_threshold", a.levels.otsu_threshold);
    g.SetAttribute("seconds", a.seconds);
    g.SetAttribute("cpu_seconds", a.cpu_seconds);
    g.SetAttribute("raster_min_x_mm", a.frame.min_x_mm);
    g.SetAttribute("raster_max_y_mm", a.frame.max_y_mm);
    g.SetAttribute("raster_px_per_mm", a.frame.px_per_mm);
    file.WriteTable(std::string(kAssessmentGroup) + "/regions", RegionTable(a));
    h5::Table samples;
    std::vector<std::int32_t> stroke, sample;
    std::vector<std::string> part;
    std::vector<double> ml, mr, ol, orr;
    for (const SampleAssessment& s : a.samples) {
      stroke.push_back(s.stroke);
      sample.push_back(s.sample);
      part.push_back(AssessedPartToString(s.part));
      ml.push_back(s.missed_left_mm2);
      mr.push_back(s.missed_right_mm2);
      ol.push_back(s.outlying_left_mm2);
      orr.push_back(s.outlying_right_mm2);
    }
    samples.Add("stroke", stroke, "1").Add("sample", sample, "1").Add("part", part)
        .Add("missed_left_mm2", ml, "mm^2").Add("missed_right_mm2", mr, "mm^2")
        .Add("outlying_left_mm2", ol, "mm^2").Add("outlying_right_mm2", orr, "mm^2");
    file.WriteTable(std::string(kAssessmentGroup) + "/samples", samples);
    const RasterFrame& f = a.frame;
    g.Write<std::uint8_t>("ink", {U(f.height_px), U(f.width_px)}, a.ink.pixels, "1");
    g.WriteImage("overlay", {U(f.height_px), U(f.width_px), 3}, a.OverlayRgb())
        .SetAttribute("title", "assessed: covered grey, outlying red, missed blue");
  });
}

std::optional<Assessment> ReadAssessment(const std::string& plan_path) {
  const PlanFileData plan = ReadPlanFile(plan_path);
  const h5::File file = h5::File::Open(plan_path, h5::File::Access::kReadOnly);
  if (!file.IsGroup(kAssessmentGroup)) return std::nullopt;
  const h5::Group g = file.OpenGroup(kAssessmentGroup);
  const std::string where = plan_path + ": " + kAssessmentGroup;
  Assessment a;
  a.photo_file = g.GetStringAttribute("photo_file");
  a.photo_sha256 = g.GetStringAttribute("photo_sha256");
  a.plan_id = g.GetStringAttribute("plan_id");
  a.created_utc = g.GetStringAttribute("created_utc");
  a.registration.method = g.GetStringAttribute("registration");
  a.registration.summary = g.GetStringAttribute("registration_summary");
  a.registration.markers_found = static_cast<int>(g.GetIntAttribute("markers_found"));
  a.registration.markers_planned = static_cast<int>(g.GetIntAttribute("markers_planned"));
  a.registration.rms_px = g.GetDoubleAttribute("rms_px");
  a.levels.paper = g.GetDoubleAttribute("paper_level");
  a.levels.ink = g.GetDoubleAttribute("ink_level");
  a.levels.threshold = g.GetDoubleAttribute("threshold");
  a.levels.otsu_threshold = g.GetDoubleAttribute("otsu_threshold");
  a.seconds = g.GetDoubleAttribute("seconds");
  a.cpu_seconds = g.GetDoubleAttribute("cpu_seconds");
  const h5::Dataset ink = g.OpenDataset("ink");
  const h5::Shape shape = ink.shape();
  if (shape.size() != 2) throw Error(where + "/ink: expected (H, W)");
  a.frame.min_x_mm = g.GetDoubleAttribute("raster_min_x_mm");
  a.frame.max_y_mm = g.GetDoubleAttribute("raster_max_y_mm");
  a.frame.px_per_mm = g.GetDoubleAttribute("raster_px_per_mm");
  a.frame.height_px = static_cast<int>(shape[0]);
  a.frame.width_px = static_cast<int>(shape[1]);
  a.ink.frame = a.frame;
  a.ink.pixels = ink.Read<std::uint8_t>();
  a.target = RasteriseTarget(plan.strokes, a.frame);
  const h5::Table regions = g.OpenDataset("regions").ReadTable();
  for (std::size_t i = 0; i < regions.rows(); ++i) {
    const std::string& scope = regions.Strings("scope")[i];
    if (scope == "sheet") {
      a.sheet = RegionRow(regions, i);
    } else if (scope == "character") {
      a.characters.push_back(RegionRow(regions, i));
    } else if (scope == "stroke") {
      a.strokes.push_back(RegionRow(regions, i));
    } else {
      throw Error(where + "/regions: row " + std::to_string(i) + " has scope '" + scope +
                  "' (sheet, character or stroke)");
    }
  }
  if (a.strokes.size() != plan.strokes.size()) {
    throw Error(where + "/regions: " + std::to_string(a.strokes.size()) + " strokes, the plan has " +
                std::to_string(plan.strokes.size()));
  }
  const h5::Table samples = g.OpenDataset("samples").ReadTable();
  for (std::size_t i = 0; i < samples.rows(); ++i) {
    SampleAssessment s;
    s.stroke = samples.Int32s("stroke")[i];
    s.sample = samples.Int32s("sample")[i];
    s.part = StringToAssessedPart(samples.Strings("part")[i]);
    s.missed_left_mm2 = samples.Doubles("missed_left_mm2")[i];
    s.missed_right_mm2 = samples.Doubles("missed_right_mm2")[i];
    s.outlying_left_mm2 = samples.Doubles("outlying_left_mm2")[i];
    s.outlying_right_mm2 = samples.Doubles("outlying_right_mm2")[i];
    if (s.stroke < 0 || s.stroke >= static_cast<int>(plan.strokes.size()) || s.sample < 0 ||
        s.sample >= static_cast<int>(plan.strokes[s.stroke].samples.size())) {
      throw Error(where + "/samples: row " + std::to_string(i) + " names stroke " +
                  std::to_string(s.stroke) + " sample " + std::to_string(s.sample) +
                  ", which the plan does not have");
    }
    a.samples.push_back(s);
  }
  return a;
}

}  // namespace brushlab
