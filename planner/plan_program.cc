#include "planner/plan_program.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "acquisition/kinematics.h"
#include "acquisition/virtual/sheet_renderer.h"
#include "acquisition/virtual/virtual_controller.h"
#include "acquisition/virtual/virtual_robot.h"
#include "datasets/error.h"

namespace brushlab {
namespace {

std::string Mm(double v) {
  std::ostringstream out;
  out.setf(std::ios::fixed);
  out.precision(2);
  out << v << " mm";
  return out.str();
}

void CheckWorkspace(const Waypoint& w, const LayoutOptions& l, const std::string& where) {
  const Pose5& p = w.pose;
  std::string problem;
  const auto range = [&](double v, double lo, double hi, const char* axis) {
    if (!problem.empty()) return;
    if (v < lo - 1e-9 || v > hi + 1e-9) {
      problem = std::string(axis) + " " + Mm(v) + " outside [" + Mm(lo) + ", " + Mm(hi) + "]";
    }
  };
  range(p.x_mm, l.workspace_min_x_mm, l.workspace_max_x_mm, "x");
  range(p.y_mm, l.workspace_min_y_mm, l.workspace_max_y_mm, "y");
  range(p.z_mm, l.workspace_min_z_mm, l.workspace_max_z_mm, "z");
  if (problem.empty() && std::max(std::abs(p.a_deg), std::abs(p.b_deg)) >
                             l.workspace_max_tilt_deg + 1e-9) {
    problem = "tilt beyond workspace_max_tilt_deg";
  }
  if (!problem.empty()) {
    throw Error(where + ": waypoint '" + w.comment + "' is outside the robot's workspace: " +
                problem + " (place the text with --at, or make it smaller with --size-mm)");
  }
}

std::string StrokeWhere(const StrokeTrajectory& s) {
  return "character " + std::to_string(s.character + 1) + " stroke " + std::to_string(s.stroke + 1) +
         (s.part > 0 ? " part " + std::to_string(s.part + 1) : "");
}

}  // namespace

Pose5 SamplePose(const PlannedSample& s, const LayoutOptions& layout) {
  const RollPitch ab = RollPitchFor(s.inclination_deg, s.heading_deg);
  Pose5 p;
  p.x_mm = s.tool.x() + layout.sheet_origin_x_mm;
  p.y_mm = s.tool.y() + layout.sheet_origin_y_mm;
  p.z_mm = ToolPointZ(s.pressure_mm, s.inclination_deg, layout.brush_length_mm);
  p.a_deg = ab.roll_deg;
  p.b_deg = ab.pitch_deg;
  return p;
}

RobotProgram MakePlanProgram(const std::vector<StrokeTrajectory>& strokes,
                             const LayoutOptions& layout, const std::string& description) {
  layout.Check();
  if (strokes.empty()) throw Error("nothing to write: no strokes were planned");
  RobotProgram program;
  program.travel_z_mm = TravelZ(layout);
  program.brush_length_mm = layout.brush_length_mm;
  program.sheet_origin_x_mm = layout.sheet_origin_x_mm;
  program.sheet_origin_y_mm = layout.sheet_origin_y_mm;
  program.num_strokes = static_cast<int>(strokes.size());
  program.num_sheets = 1;
  program.description = description;

  const auto add_block = [&](ProgramBlock block, std::vector<Waypoint> waypoints) {
    block.first_waypoint = static_cast<int>(program.waypoints.size());
    for (Waypoint& w : waypoints) program.waypoints.push_back(std::move(w));
    block.end_waypoint = static_cast<int>(program.waypoints.size());
    program.blocks.push_back(std::move(block));
  };
  const std::vector<Waypoint> inking = InkingWaypoints(layout);
  const double length = layout.brush_length_mm;
  for (std::size_t n = 0; n < strokes.size(); ++n) {
    const StrokeTrajectory& s = strokes[n];
    const std::string where = StrokeWhere(s);
    if (s.samples.empty()) throw Error(where + ": no samples planned");
    for (const PlannedSample& sample : s.samples) {
      for (const Vec2& v : sample.footprint) {
        const double off = std::max({-v.x(), v.x() - layout.sheet_width_mm, -v.y(),
                                     v.y() - layout.sheet_height_mm});
        if (off > 1e-9) {
          throw Error(where + ": a footprint reaches " + Mm(off) +
                      " off the sheet (place the text with --at, or make it smaller with "
                      "--size-mm)");
        }
      }
    }
    if (n == 0 || strokes[n - 1].character != s.character) {
      ProgramBlock ink;
      ink.kind = ProgramBlock::Kind::kInking;
      ink.stroke = static_cast<int>(n);
      ink.sheet = 0;
      ink.title = "inking before character " + std::to_string(s.character + 1) +
                  ": ink well, blotting pad, straighten the hairs";
      add_block(ink, inking);
    }
    std::vector<Waypoint> w;
    const auto add = [&](Waypoint::Kind kind, const Pose5& pose, double feed, double dwell,
                         std::string comment) {
      Waypoint p;
      p.kind = kind;
      p.pose = pose;
      p.feed_mm_per_min = feed;
      p.dwell_s = dwell;
      p.stroke = static_cast<int>(n);
      p.comment = std::move(comment);
      CheckWorkspace(p, layout, where);
      w.push_back(std::move(p));
    };
    const PlannedSample& first = s.samples.front();
    const Pose5 first_pose = SamplePose(first, layout);
    Pose5 above = first_pose;
    above.z_mm = program.travel_z_mm;
    Pose5 touch = first_pose;
    touch.z_mm = ToolPointZ(0.0, first.inclination_deg, length);
    Pose5 clear = touch;
    clear.z_mm += layout.safe_height_mm;
    add(Waypoint::Kind::kTravel, above, 0, 0, "above the start, brush inclined");
    add(Waypoint::Kind::kTravel, clear, 0, 0, "tip at safe height");
    add(Waypoint::Kind::kFeed, touch, layout.plunge_feed_mm_per_min, 0, "touch: insertion 0");
    for (std::size_t i = 0; i < s.samples.size(); ++i) {
      const Pose5 pose = SamplePose(s.samples[i], layout);
      const bool same_xy = std::hypot(pose.x_mm - w.back().pose.x_mm, pose.y_mm - w.back().pose.y_mm) < 1e-9;
      std::ostringstream comment;
      comment.setf(std::ios::fixed);
      comment.precision(3);
      comment << "sample " << i << ": d " << s.samples[i].pressure_mm << " theta "
              << s.samples[i].inclination_deg;
      add(Waypoint::Kind::kFeed, pose,
          same_xy ? layout.plunge_feed_mm_per_min : layout.draw_feed_mm_per_min, 0, comment.str());
      if (s.samples[i].dwell_s > 0.0) {
        add(Waypoint::Kind::kDwell, pose, 0, s.samples[i].dwell_s,
            "pause at sample " + std::to_string(i));
      }
    }
    const Pose5 last = w.back().pose;
    Pose5 lift = last;
    const PlannedSample& end = s.samples.back();
    lift.z_mm = ToolPointZ(0.0, end.inclination_deg, length) + layout.safe_height_mm;
    add(Waypoint::Kind::kFeed, lift, layout.plunge_feed_mm_per_min, 0, "lift off");
    Pose5 up = lift;
    up.z_mm = program.travel_z_mm;
    add(Waypoint::Kind::kTravel, up, 0, 0, "up to travel height");
    add(Waypoint::Kind::kDwell, up, 0, kStrokeEndDwellS, "stroke " + std::to_string(n) + " done");

    ProgramBlock block;
    block.kind = ProgramBlock::Kind::kStroke;
    block.stroke = static_cast<int>(n);
    block.sheet = 0;
    block.title = "stroke " + std::to_string(n) + ": " + where + ", " +
                  std::to_string(s.samples.size()) + " samples, sheet 0";
    add_block(block, std::move(w));
  }
  ProgramBlock end;
  end.kind = ProgramBlock::Kind::kEnd;
  end.title = "end: park, program end";
  Waypoint park;
  park.kind = Waypoint::Kind::kTravel;
  park.pose = Pose5{layout.park_x_mm, layout.park_y_mm, program.travel_z_mm, 0, 0, 0};
  park.comment = "park at the end";
  CheckWorkspace(park, layout, "parking");
  add_block(end, {park});
  return program;
}

BrushProfile WritingBrush(const VirtualWritingOptions& options) {
  return options.profile ? *options.profile : LoadBrushProfile(options.brush);
}

VirtualInk RunOnVirtualRobot(const std::vector<std::string>& lines, const LayoutOptions& layout,
                             const VirtualWritingOptions& options) {
  const BrushProfile profile = WritingBrush(options);
  VirtualControllerOptions c = ControllerOptionsFor(layout, profile);
  if (!options.placement_error) c.placement_sigma_along_mm = c.placement_sigma_across_mm = 0.0;
  c.seed = options.seed;
  c.follow_lean = options.follow_lean;
  VirtualController controller(c);

  VirtualInk out;
  for (std::size_t n = 0; n < lines.size(); ++n) {
    const std::vector<std::string> replies = controller.ExecuteLine(lines[n]);
    const std::string reply = replies.empty() ? "" : replies.back();
    if (reply != "ok") {
      throw Error("the virtual robot answered '" + reply + "' to line " + std::to_string(n + 1) +
                  ": " + lines[n]);
    }
  }
  out.lines = static_cast<int>(lines.size());
  const auto it = controller.ink().find(0);
  if (it != controller.ink().end()) out.traces = it->second;
  for (const auto& [stroke, drawn] : controller.strokes()) out.touchdowns += drawn.touchdowns;
  return out;
}

VirtualWriting WriteWithVirtualRobot(const RobotProgram& program, const LayoutOptions& layout,
                                     const RasterFrame& frame,
                                     const VirtualWritingOptions& options) {
  std::vector<std::string> lines;
  for (const ProgramLine& line : ToProgramLines(program)) lines.push_back(line.text);
  return InkOnRaster(RunOnVirtualRobot(lines, layout, options), frame, options);
}

VirtualWriting InkOnRaster(VirtualInk ink, const RasterFrame& frame,
                           const VirtualWritingOptions& options) {
  const BrushProfile profile = WritingBrush(options);
  VirtualWriting out;
  out.lines = ink.lines;
  out.touchdowns = ink.touchdowns;

  // Render only the frame's part of the sheet: the traces moved so that
  // the frame's lower-left corner is a small sheet's origin.
  const double min_y_mm = frame.max_y_mm - frame.height_px / frame.px_per_mm;
  std::vector<InkTrace> traces = std::move(ink.traces);
  for (InkTrace& t : traces) {
    for (ContactSample& s : t.samples) {
      s.x_mm -= frame.min_x_mm;
      s.y_mm -= min_y_mm;
    }
  }
  SheetPlan sheet;
  sheet.width_mm = frame.width_px / frame.px_per_mm;
  sheet.height_mm = frame.height_px / frame.px_per_mm;
  if (options.photo) {
    const RenderedPhoto photo = RenderSheetPhoto(sheet, traces, profile, options.photo_options);
    const int type = photo.image.channels == 3 ? CV_8UC3 : CV_8UC1;
    const cv::Mat image(static_cast<int>(photo.image.height), static_cast<int>(photo.image.width),
                        type, const_cast<std::uint8_t*>(photo.image.pixels.data()));
    cv::Mat grey;
    if (photo.image.channels == 3) {
      cv::cvtColor(image, grey, cv::COLOR_RGB2GRAY);
    } else {
      grey = image;
    }
    // Raster pixel -> sheet mm -> photo pixel.
    const double s = frame.px_per_mm;
    const cv::Matx33d sheet_from_raster(1.0 / s, 0.0, 0.5 / s, 0.0, -1.0 / s,
                                        sheet.height_mm - 0.5 / s, 0.0, 0.0, 1.0);
    const cv::Matx33d photo_from_sheet(photo.photo_from_sheet.data());
    const cv::Matx33d photo_from_raster = photo_from_sheet * sheet_from_raster;
    cv::Mat rectified;
    cv::warpPerspective(grey, rectified, cv::Mat(photo_from_raster),
                        cv::Size(frame.width_px, frame.height_px),
                        cv::INTER_LINEAR | cv::WARP_INVERSE_MAP, cv::BORDER_REPLICATE);
    // The frame is the photographed sheet: its outermost pixels mix in the
    // table around it. The target lies margin_mm inside, so they hold no ink.
    const int band = 3;
    cv::rectangle(rectified, cv::Rect(0, 0, frame.width_px, frame.height_px), cv::Scalar(255), 2 * band);
    out.grey.assign(rectified.datastart, rectified.dataend);
    out.ink = MaskFromGrey(frame, out.grey, -1.0);
    return out;
  }
  TopViewOptions top;
  top.px_per_mm = frame.px_per_mm;
  const RenderedPhoto view = RenderTopView(sheet, traces, profile, top);
  THROW_CHECK(view.image.channels == 1);
  out.grey.assign(static_cast<std::size_t>(frame.width_px) * frame.height_px, 255);
  const int rows = std::min<int>(frame.height_px, static_cast<int>(view.image.height));
  const int cols = std::min<int>(frame.width_px, static_cast<int>(view.image.width));
  for (int r = 0; r < rows; ++r) {
    for (int col = 0; col < cols; ++col) {
      out.grey[static_cast<std::size_t>(r) * frame.width_px + col] =
          view.image.pixels[static_cast<std::size_t>(r) * view.image.width + col];
    }
  }
  // Half way between paper (255) and the body's level.
  const double threshold = 255.0 * (1.0 + profile.ink.body_transmittance) / 2.0;
  out.ink = MaskFromGrey(frame, out.grey, threshold);
  return out;
}

}  // namespace brushlab
