#include "planner/assessment_file.h"

#include <filesystem>

#include "brushlab_version.h"
#include "datasets/brushlab_file.h"
#include "datasets/error.h"
#include "datasets/file_transaction.h"
#include "datasets/h5.h"
#include "datasets/plan_records.h"

namespace brushlab {
namespace {

std::uint64_t U(std::size_t n) { return static_cast<std::uint64_t>(n); }

static_assert(kAssessedParts == static_cast<int>(kAssessedPartNames.size()),
              "the assessment's tables name every part");

AssessmentRegionRecord RegionRecord(const std::string& scope, int index, const RegionAssessment& r) {
  AssessmentRegionRecord row;
  row.scope = scope;
  row.index = index;
  row.target_mm2 = r.metrics.target_mm2;
  row.ink_mm2 = r.metrics.ink_mm2;
  row.covered_mm2 = r.metrics.covered_mm2;
  row.missed_mm2 = r.metrics.missed_mm2;
  row.outlying_mm2 = r.metrics.outlying_mm2;
  row.coverage = r.metrics.coverage();
  row.outlying = r.metrics.outlying();
  row.iou = r.metrics.iou();
  for (int p = 0; p < kAssessedParts; ++p) {
    row.missed_by_part_mm2[p] = r.missed_mm2[p];
    row.outlying_by_part_mm2[p] = r.outlying_mm2[p];
  }
  return row;
}

// One row per region: the sheet, each character, each planned stroke.
std::vector<AssessmentRegionRecord> RegionRecords(const Assessment& a) {
  std::vector<AssessmentRegionRecord> rows = {RegionRecord("sheet", -1, a.sheet)};
  for (std::size_t c = 0; c < a.characters.size(); ++c) {
    rows.push_back(RegionRecord("character", static_cast<int>(c), a.characters[c]));
  }
  for (std::size_t k = 0; k < a.strokes.size(); ++k) {
    rows.push_back(RegionRecord("stroke", static_cast<int>(k), a.strokes[k]));
  }
  return rows;
}

RegionAssessment RegionFromRecord(const AssessmentRegionRecord& row) {
  RegionAssessment r;
  r.metrics.target_mm2 = row.target_mm2;
  r.metrics.ink_mm2 = row.ink_mm2;
  r.metrics.covered_mm2 = row.covered_mm2;
  r.metrics.missed_mm2 = row.missed_mm2;
  r.metrics.outlying_mm2 = row.outlying_mm2;
  for (int p = 0; p < kAssessedParts; ++p) {
    r.missed_mm2[p] = row.missed_by_part_mm2[p];
    r.outlying_mm2[p] = row.outlying_by_part_mm2[p];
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
    AssessmentRegionTable().Write(g, "regions", RegionRecords(a));
    std::vector<AssessmentSampleRecord> samples;
    for (const SampleAssessment& s : a.samples) {
      samples.push_back({s.stroke, s.sample, AssessedPartToString(s.part), s.missed_left_mm2,
                         s.missed_right_mm2, s.outlying_left_mm2, s.outlying_right_mm2,
                         s.missed_beyond_mm2, s.outlying_beyond_mm2});
    }
    AssessmentSampleTable().Write(g, "samples", samples);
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
  const std::vector<AssessmentRegionRecord> regions = AssessmentRegionTable().Read(g.OpenDataset("regions"));
  for (std::size_t i = 0; i < regions.size(); ++i) {
    const std::string& scope = regions[i].scope;
    if (scope == "sheet") {
      a.sheet = RegionFromRecord(regions[i]);
    } else if (scope == "character") {
      a.characters.push_back(RegionFromRecord(regions[i]));
    } else if (scope == "stroke") {
      a.strokes.push_back(RegionFromRecord(regions[i]));
    } else {
      throw Error(where + "/regions: row " + std::to_string(i) + " has scope '" + scope +
                  "' (sheet, character or stroke)");
    }
  }
  if (a.strokes.size() != plan.strokes.size()) {
    throw Error(where + "/regions: " + std::to_string(a.strokes.size()) + " strokes, the plan has " +
                std::to_string(plan.strokes.size()));
  }
  const std::vector<AssessmentSampleRecord> samples = AssessmentSampleTable().Read(g.OpenDataset("samples"));
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const AssessmentSampleRecord& row = samples[i];
    SampleAssessment s;
    s.stroke = row.stroke;
    s.sample = row.sample;
    s.part = StringToAssessedPart(row.part);
    s.missed_left_mm2 = row.missed_left_mm2;
    s.missed_right_mm2 = row.missed_right_mm2;
    s.outlying_left_mm2 = row.outlying_left_mm2;
    s.outlying_right_mm2 = row.outlying_right_mm2;
    s.missed_beyond_mm2 = row.missed_beyond_mm2;
    s.outlying_beyond_mm2 = row.outlying_beyond_mm2;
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
