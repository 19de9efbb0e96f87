#include "planner/plan_file.h"

#include <array>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "brushlab_version.h"
#include "datasets/brushlab_file.h"
#include "datasets/error.h"
#include "datasets/file_transaction.h"
#include "datasets/file_kind.h"
#include "datasets/h5.h"
#include "datasets/plan_records.h"
#include "datasets/provenance.h"

namespace brushlab {
namespace {

std::vector<double> Flatten(const Polyline2& points) {
  std::vector<double> out;
  out.reserve(points.size() * 2);
  for (const Vec2& p : points) {
    out.push_back(p.x());
    out.push_back(p.y());
  }
  return out;
}

Polyline2 Unflatten(const std::vector<double>& values) {
  Polyline2 out;
  for (std::size_t i = 0; i + 1 < values.size(); i += 2) out.emplace_back(values[i], values[i + 1]);
  return out;
}

std::uint64_t U(std::size_t n) { return static_cast<std::uint64_t>(n); }

}  // namespace

void WritePlanFile(const std::string& path, const PlanFileData& input, bool replace) {
  PlanFileData plan = input;
  if (plan.plan_id.empty()) plan.plan_id = NewUuid();
  if (plan.created_utc.empty()) plan.created_utc = UtcNowIso8601();
  if (plan.software_version.empty()) plan.software_version = std::string("brushlab ") + BRUSHLAB_VERSION;
  THROW_CHECK(plan.poses.empty() || plan.poses.size() == plan.strokes.size());
  if (!replace && std::filesystem::exists(path)) {
    throw Error(path + ": exists; choose another name or pass --force to replace it");
  }
  if (replace && std::filesystem::exists(path)) RefuseToReplaceOtherKind(path, "brushlab.plan");
  const WriteLock lock = WriteLock::Acquire(path);
  TransactionOptions options;
  options.create = !(replace && std::filesystem::exists(path));
  WriteTransaction(
      path, lock,
      [&](h5::File& file) {
        for (const auto& child : file.Children()) file.Remove(child);
        for (const auto& name : file.AttributeNames()) file.DeleteAttribute(name);
        file.SetAttribute("schema", "brushlab.plan");
        file.SetAttribute("schema_version", kPlanSchemaVersion);
        file.SetAttribute("plan_id", plan.plan_id);
        file.SetAttribute("created_utc", plan.created_utc);
        file.SetAttribute("software_version", plan.software_version);
        file.SetAttribute("text", plan.text);
        file.SetAttribute("character_source", plan.character_source);
        file.SetAttribute("model_file", plan.model_file);
        file.SetAttribute("model_id", plan.model_id);
        file.SetAttribute("model_sha256", plan.model_sha256);
        file.SetAttribute("model_brush", plan.model_brush);
        file.SetAttribute("method", plan.method);
        file.SetAttribute("range_policy", plan.range_policy);
        file.SetAttribute("model_pressure_range_mm",
                          std::vector<double>{plan.model_pressure_range_mm.min,
                                              plan.model_pressure_range_mm.max});
        file.SetAttribute("model_inclination_range_deg",
                          std::vector<double>{plan.model_inclination_range_deg.min,
                                              plan.model_inclination_range_deg.max});
        file.SetAttribute("samples_out_of_range", CountOutOfRange(plan.strokes).out_of_range);
        if (!plan.parent_plan_id.empty()) {
          file.SetAttribute("parent_plan_id", plan.parent_plan_id);
          file.SetAttribute("parent_plan_file", plan.parent_plan_file);
          file.SetAttribute("refinement", static_cast<std::int64_t>(plan.refinement));
          file.SetAttribute("refinement_summary", plan.refinement_summary);
        }
        file.SetAttribute("frame", "sheet frame: mm, x right, y away from the operator, origin "
                                   "at the sheet's lower-left corner; poses in the machine "
                                   "frame of acquisition/kinematics.h");

        const h5::Group options_group = file.CreateGroup("/options");
        for (const auto& [name, value] : plan.options) options_group.SetAttribute(name, value);

        if (!plan.placements.empty()) {
          std::vector<PlanCharacterRecord> characters;
          for (const CharacterPlacement& p : plan.placements) {
            characters.push_back({p.x_mm, p.y_mm, p.size_mm});
          }
          PlanCharacterTable().Write(file, "characters", characters);
        }

        const h5::Group strokes = file.CreateGroup("/strokes");
        strokes.SetAttribute("count", static_cast<std::int64_t>(plan.strokes.size()));
        for (std::size_t k = 0; k < plan.strokes.size(); ++k) {
          const StrokeTrajectory& s = plan.strokes[k];
          const h5::Group g = strokes.CreateGroup(std::to_string(k));
          g.SetAttribute("character", static_cast<std::int64_t>(s.character));
          g.SetAttribute("stroke", static_cast<std::int64_t>(s.stroke));
          g.SetAttribute("part", static_cast<std::int64_t>(s.part));
          g.Write<double>("outline", {U(s.outline.size()), 2}, Flatten(s.outline), "mm");
          g.Write<double>("median", {U(s.median.size()), 2}, Flatten(s.median), "mm");
          if (!s.holes.empty()) {
            const h5::Group holes = g.CreateGroup("holes");
            for (std::size_t h = 0; h < s.holes.size(); ++h) {
              holes.Write<double>(std::to_string(h), {U(s.holes[h].size()), 2}, Flatten(s.holes[h]),
                                  "mm");
            }
          }
          const std::size_t n = s.samples.size();
          std::vector<double> medial, centre, sw, d, t, md, mt, heading, arc, outside, dwell, fp;
          std::vector<std::uint8_t> out_of_range;
          for (const PlannedSample& p : s.samples) {
            medial.insert(medial.end(), {p.medial.point.x(), p.medial.point.y()});
            centre.insert(centre.end(), {p.centre.x(), p.centre.y()});
            sw.push_back(p.medial.width_mm());
            d.push_back(p.pressure_mm);
            t.push_back(p.inclination_deg);
            md.push_back(p.matched_pressure_mm);
            mt.push_back(p.matched_inclination_deg);
            heading.push_back(p.heading_deg);
            arc.push_back(p.medial.arc_mm);
            outside.push_back(p.outside_mm);
            dwell.push_back(p.dwell_s);
            out_of_range.push_back(p.out_of_range ? 1 : 0);
            for (const Vec2& v : p.footprint) fp.insert(fp.end(), {v.x(), v.y()});
          }
          g.Write<double>("samples", {U(n), 2}, medial, "mm");
          g.Write<double>("arc_mm", {U(n)}, arc, "mm");
          g.Write<double>("centres", {U(n), 2}, centre, "mm");
          g.Write<double>("stroke_width_mm", {U(n)}, sw, "mm");
          g.Write<double>("pressure_mm", {U(n)}, d, "mm");
          g.Write<double>("inclination_deg", {U(n)}, t, "deg");
          g.Write<double>("matched_pressure_mm", {U(n)}, md, "mm");
          g.Write<double>("matched_inclination_deg", {U(n)}, mt, "deg");
          g.Write<double>("heading_deg", {U(n)}, heading, "deg");
          g.Write<double>("outside_mm", {U(n)}, outside, "mm");
          g.Write<std::uint8_t>("out_of_range", {U(n)}, out_of_range, "1");
          g.Write<double>("dwell_s", {U(n)}, dwell, "s");
          g.Write<double>("footprints", {U(n), 8, 2}, fp, "mm");
          if (!plan.poses.empty()) {
            std::vector<double> poses;
            for (const auto& pose : plan.poses[k]) poses.insert(poses.end(), pose.begin(), pose.end());
            g.Write<double>("poses", {U(plan.poses[k].size()), 5}, poses, "mm, mm, mm, deg, deg")
                .SetAttribute("columns", std::vector<std::string>{"x_mm", "y_mm", "z_mm", "roll_deg",
                                                                  "pitch_deg"});
          }
        }
        if (!plan.figures.empty()) {
          std::vector<PlanFiguresRecord> figures;
          for (const PlanFigures& f : plan.figures) {
            figures.push_back({f.kind, f.brush, f.method, f.metrics.coverage(),
                               f.metrics.outlying(), f.metrics.iou(), f.metrics.target_mm2});
          }
          PlanFiguresTable().Write(file, "figures", figures);
        }
        if (!plan.gcode.empty()) file.WriteStrings("gcode", {plan.gcode});
        if (plan.has_sheet) {
          const h5::Group sheet = file.CreateGroup("/sheet");
          sheet.SetAttribute("origin_x_mm", plan.sheet_origin_x_mm);
          sheet.SetAttribute("origin_y_mm", plan.sheet_origin_y_mm);
          sheet.SetAttribute("width_mm", plan.sheet_width_mm);
          sheet.SetAttribute("height_mm", plan.sheet_height_mm);
          sheet.SetAttribute("frame", "the sheet's lower-left corner in the machine frame, mm");
        }
        if (!plan.program.empty()) ProgramLineTable().Write(file, "program", plan.program);
        if (plan.writing) WriteAcquisition(file, *plan.writing, kPlanWritingGroup);
        for (const PlanImage& image : plan.images) {
          const h5::Group images = file.OpenOrCreateGroup("/images");
          std::string name = image.name;
          for (char& c : name) if (c == '/') c = '_';
          images.WriteImage(name, {U(image.height_px), U(image.width_px), 3}, image.rgb)
              .SetAttribute("title", image.name);
        }
      },
      options);
}

PlanFileData ReadPlanFile(const std::string& path) {
  if (!std::filesystem::is_regular_file(path)) throw Error(path + ": no such file");
  if (!h5::File::IsHdf5(path)) throw Error(path + ": not an HDF5 file");
  const h5::File file = h5::File::Open(path, h5::File::Access::kReadOnly);
  if (!file.HasAttribute("schema") || file.GetStringAttribute("schema") != "brushlab.plan") {
    throw Error(path + ": not a brushlab plan file (root attribute schema is not brushlab.plan)");
  }
  if (file.GetIntAttribute("schema_version") > kPlanSchemaVersion) {
    throw Error(path + ": written by a newer brushlab: schema_version " +
                std::to_string(file.GetIntAttribute("schema_version")) + " > " +
                std::to_string(kPlanSchemaVersion));
  }
  PlanFileData plan;
  plan.plan_id = file.GetStringAttribute("plan_id");
  plan.created_utc = file.GetStringAttribute("created_utc");
  plan.software_version = file.GetStringAttribute("software_version");
  plan.text = file.GetStringAttribute("text");
  plan.character_source = file.GetStringAttribute("character_source");
  plan.model_file = file.GetStringAttribute("model_file");
  plan.model_id = file.GetStringAttribute("model_id");
  plan.model_sha256 = file.GetStringAttribute("model_sha256");
  plan.model_brush = file.GetStringAttribute("model_brush");
  plan.method = file.GetStringAttribute("method");
  if (file.HasAttribute("parent_plan_id")) {
    plan.parent_plan_id = file.GetStringAttribute("parent_plan_id");
    plan.parent_plan_file = file.GetStringAttribute("parent_plan_file");
    plan.refinement = static_cast<int>(file.GetIntAttribute("refinement"));
    plan.refinement_summary = file.GetStringAttribute("refinement_summary");
  }
  if (file.HasAttribute("range_policy")) {
    plan.range_policy = file.GetStringAttribute("range_policy");
    const std::vector<double> d = file.GetDoublesAttribute("model_pressure_range_mm");
    const std::vector<double> t = file.GetDoublesAttribute("model_inclination_range_deg");
    if (d.size() != 2 || t.size() != 2) {
      throw Error(path + ": / @model_pressure_range_mm and @model_inclination_range_deg must "
                  "hold 2 values (min, max)");
    }
    plan.model_pressure_range_mm = {d[0], d[1]};
    plan.model_inclination_range_deg = {t[0], t[1]};
  }
  if (file.Exists("characters")) {
    for (const PlanCharacterRecord& c : PlanCharacterTable().Read(file.OpenDataset("characters"))) {
      plan.placements.push_back({c.x_mm, c.y_mm, c.size_mm});
    }
  }
  const h5::Group strokes = file.OpenGroup("/strokes");
  const std::int64_t count = strokes.GetIntAttribute("count");
  for (std::int64_t k = 0; k < count; ++k) {
    const h5::Group g = strokes.OpenGroup(std::to_string(k));
    StrokeTrajectory s;
    s.character = static_cast<int>(g.GetIntAttribute("character"));
    s.stroke = static_cast<int>(g.GetIntAttribute("stroke"));
    s.part = static_cast<int>(g.GetIntAttribute("part"));
    s.outline = Unflatten(g.OpenDataset("outline").Read<double>());
    s.median = Unflatten(g.OpenDataset("median").Read<double>());
    if (g.Exists("holes")) {
      const h5::Group holes = g.OpenGroup("holes");
      for (std::size_t h = 0; holes.Exists(std::to_string(h)); ++h) {
        s.holes.push_back(Unflatten(holes.OpenDataset(std::to_string(h)).Read<double>()));
      }
    }
    const Polyline2 medial = Unflatten(g.OpenDataset("samples").Read<double>());
    const Polyline2 centres = Unflatten(g.OpenDataset("centres").Read<double>());
    const auto arc = g.OpenDataset("arc_mm").Read<double>();
    const auto sw = g.OpenDataset("stroke_width_mm").Read<double>();
    const auto d = g.OpenDataset("pressure_mm").Read<double>();
    const auto t = g.OpenDataset("inclination_deg").Read<double>();
    const auto heading = g.OpenDataset("heading_deg").Read<double>();
    const auto fp = g.OpenDataset("footprints").Read<double>();
    const std::vector<std::uint8_t> out_of_range =
        g.Exists("out_of_range") ? g.OpenDataset("out_of_range").Read<std::uint8_t>()
                                 : std::vector<std::uint8_t>(medial.size(), 0);
    // Files written before the corner pause have no dwell: none.
    const std::vector<double> dwell = g.Exists("dwell_s") ? g.OpenDataset("dwell_s").Read<double>()
                                                          : std::vector<double>(medial.size(), 0.0);
    const std::size_t n = medial.size();
    if (centres.size() != n || sw.size() != n || d.size() != n || t.size() != n ||
        heading.size() != n || arc.size() != n || fp.size() != 16 * n ||
        out_of_range.size() != n || dwell.size() != n) {
      throw Error(path + ": /strokes/" + std::to_string(k) + ": datasets of different lengths");
    }
    std::vector<double> poses;
    if (g.Exists("poses")) poses = g.OpenDataset("poses").Read<double>();
    if (!poses.empty() && poses.size() != 5 * n) {
      throw Error(path + ": /strokes/" + std::to_string(k) + "/poses: " +
                  std::to_string(poses.size() / 5) + " poses for " + std::to_string(n) + " samples");
    }
    std::vector<std::array<double, 5>> stroke_poses;
    for (std::size_t i = 0; i < n; ++i) {
      PlannedSample p;
      if (!poses.empty()) {
        stroke_poses.push_back({poses[5 * i], poses[5 * i + 1], poses[5 * i + 2],
                                poses[5 * i + 3], poses[5 * i + 4]});
      }
      p.medial.point = medial[i];
      p.medial.arc_mm = arc[i];
      p.medial.left_mm = p.medial.right_mm = 0.5 * sw[i];
      const double a = heading[i] * std::numbers::pi / 180.0;
      p.medial.tangent = Vec2(std::cos(a), std::sin(a));
      p.centre = centres[i];
      p.pressure_mm = d[i];
      p.inclination_deg = t[i];
      p.heading_deg = heading[i];
      p.out_of_range = out_of_range[i] != 0;
      if (!std::isfinite(dwell[i]) || dwell[i] < 0.0) {
        throw Error(path + ": /strokes/" + std::to_string(k) + "/dwell_s: sample " +
                    std::to_string(i) + " has a negative or non-finite dwell");
      }
      p.dwell_s = dwell[i];
      s.out_of_range += p.out_of_range;
      for (int v = 0; v < 8; ++v) p.footprint[v] = Vec2(fp[16 * i + 2 * v], fp[16 * i + 2 * v + 1]);
      s.samples.push_back(p);
    }
    if (!stroke_poses.empty()) plan.poses.push_back(std::move(stroke_poses));
    plan.strokes.push_back(std::move(s));
  }
  if (file.Exists("figures")) {
    for (const PlanFiguresRecord& r : PlanFiguresTable().Read(file.OpenDataset("figures"))) {
      PlanFigures f;
      f.kind = r.kind;
      f.brush = r.brush;
      f.method = r.method;
      // Only the ratios are stored; areas are relative to the target.
      f.metrics.target_mm2 = r.target_area_mm2;
      f.metrics.covered_mm2 = r.coverage * r.target_area_mm2;
      f.metrics.outlying_mm2 = r.outlying * r.target_area_mm2;
      plan.figures.push_back(f);
    }
  }
  if (file.IsGroup("/options")) {
    const h5::Group options = file.OpenGroup("/options");
    for (const std::string& name : options.AttributeNames()) {
      plan.options.emplace_back(name, options.GetDoubleAttribute(name));
    }
  }
  if (file.IsGroup("/sheet")) {
    const h5::Group sheet = file.OpenGroup("/sheet");
    plan.has_sheet = true;
    plan.sheet_origin_x_mm = sheet.GetDoubleAttribute("origin_x_mm");
    plan.sheet_origin_y_mm = sheet.GetDoubleAttribute("origin_y_mm");
    plan.sheet_width_mm = sheet.GetDoubleAttribute("width_mm");
    plan.sheet_height_mm = sheet.GetDoubleAttribute("height_mm");
  }
  if (file.Exists("program")) {
    plan.program = ProgramLineTable().Read(file.OpenDataset("program"));
    for (std::size_t i = 0; i < plan.program.size(); ++i) {
      if (plan.program[i].stroke >= static_cast<std::int32_t>(plan.strokes.size())) {
        throw Error(path + ": /program: line " + std::to_string(i + 1) + " names stroke " +
                    std::to_string(plan.program[i].stroke) + " but the plan has " +
                    std::to_string(plan.strokes.size()));
      }
    }
  }
  plan.writing = ReadAcquisition(file, kPlanWritingGroup);
  // The tool points, sheet frame: the poses less the sheet's origin.
  if (plan.has_sheet && plan.poses.size() == plan.strokes.size()) {
    for (std::size_t k = 0; k < plan.strokes.size(); ++k) {
      for (std::size_t i = 0; i < plan.strokes[k].samples.size(); ++i) {
        plan.strokes[k].samples[i].tool = Vec2(plan.poses[k][i][0] - plan.sheet_origin_x_mm,
                                               plan.poses[k][i][1] - plan.sheet_origin_y_mm);
      }
    }
  }
  if (file.Exists("images")) {
    const h5::Group images = file.OpenGroup("/images");
    for (const std::string& name : images.Children()) {
      const h5::Dataset d = images.OpenDataset(name);
      const h5::Shape shape = d.shape();
      if (shape.size() != 3 || shape[2] != 3) continue;
      PlanImage image;
      image.name = d.HasAttribute("title") ? d.GetStringAttribute("title") : name;
      image.height_px = static_cast<int>(shape[0]);
      image.width_px = static_cast<int>(shape[1]);
      image.rgb = d.Read<std::uint8_t>();
      plan.images.push_back(std::move(image));
    }
  }
  return plan;
}

}  // namespace brushlab
