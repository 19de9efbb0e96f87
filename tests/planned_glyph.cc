#include "tests/planned_glyph.h"

#include "acquisition/grid_plan.h"
#include "planner/evaluation.h"
#include "planner/glyph_image.h"
#include "tests/synthetic_brush.h"

namespace brushlab::test {

PlanFileData PlanGlyphFile(const std::string& path, const std::string& glyph_text) {
  const GlyphImageOptions glyph;
  const LayoutOptions layout;
  CharacterPlacement placement;
  placement.x_mm = layout.sheet_width_mm / 2.0;
  placement.y_mm = layout.sheet_height_mm / 2.0;
  placement.size_mm = 100.0 / GlyphEmFraction(glyph);
  const PassagePlan plan = PlanPassage(GlyphCharacters(glyph_text, glyph), {placement},
                                       FreshBrushModel(), PlannerOptions(), layout);
  PlanFileData file;
  file.text = glyph_text;
  file.character_source = "test glyph";
  file.placements = plan.placements;
  file.method = "inside";
  file.strokes = plan.strokes;
  for (const StrokeTrajectory& s : plan.strokes) {
    std::vector<std::array<double, 5>> poses;
    for (const PlannedSample& p : s.samples) {
      const Pose5 pose = SamplePose(p, layout);
      poses.push_back({pose.x_mm, pose.y_mm, pose.z_mm, pose.a_deg, pose.b_deg});
    }
    file.poses.push_back(std::move(poses));
  }
  for (const ProgramLine& line : ToProgramLines(plan.program)) {
    file.program.push_back({line.text, line.stroke, line.ends_stroke});
  }
  file.has_sheet = true;
  file.sheet_origin_x_mm = layout.sheet_origin_x_mm;
  file.sheet_origin_y_mm = layout.sheet_origin_y_mm;
  file.sheet_width_mm = layout.sheet_width_mm;
  file.sheet_height_mm = layout.sheet_height_mm;
  WritePlanFile(path, file, true);
  return ReadPlanFile(path);
}

std::vector<PhotoCondition> SmallPhotoConditions() {
  std::vector<PhotoCondition> out;
  for (PhotoCondition c : AssessmentPhotoConditions()) {
    if (c.name != "all three" && c.name.find("lens") == std::string::npos) continue;
    c.photo.width_px = 3000;
    c.photo.height_px = 2000;
    out.push_back(c);
  }
  return out;
}

}  // namespace brushlab::test
