#pragma once

// The planned strokes as a robot program: 5-DOF poses of the tool point
// (kinematics and roll/pitch convention of acquisition/kinematics.h) per
// sample, linearly interpolated by the controller, with lift moves between
// strokes and re-inking before every character; G-code by the acquisition
// program writer (acquisition/motion.h ToGcode), and the check by writing
// it with the virtual robot (acquisition/virtual/virtual_controller.h).
//
// Per stroke: travel lifted to above the first sample's tool point with
// A/B of its (θ, heading) already set; down to the tip at safe height;
// plunge until the tip just touches (insertion 0); then one G1 per sample
// to (tool point, z = ToolPointZ(d, θ, L), A, B of (θ, heading)), and after
// a sample with a dwell (the corner pause) G4 P<dwell_s> there; straight
// up to safe height, up to travel height; G4 P0.01 as the stroke's
// completion marker. The block's title "stroke N: character C stroke K,
// sheet S" names the stroke for the controller (and the virtual robot).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/grid_plan.h"
#include "acquisition/motion.h"
#include "acquisition/virtual/sheet_renderer.h"
#include "planner/simulation.h"
#include "planner/trajectory.h"

namespace brushlab {

// The robot pose of one planned sample (machine frame: sheet + origin).
Pose5 SamplePose(const PlannedSample& sample, const LayoutOptions& layout);

// The program for the strokes (in order; a new character re-inks). Throws
// brushlab::Error naming the character, the stroke and the waypoint when a
// pose leaves the robot's workspace or a footprint leaves the sheet.
RobotProgram MakePlanProgram(const std::vector<StrokeTrajectory>& strokes,
                             const LayoutOptions& layout, const std::string& description = "");

struct VirtualWritingOptions {
  // The virtual robot's true brush: a shipped profile name or a profile file.
  std::string brush = "fresh";
  // The brush itself, when given (it wins over `brush`): one made for an
  // evaluation, e.g. a shipped brush given a sideways offset.
  std::optional<BrushProfile> profile;
  // Apply the profile's placement error per stroke.
  bool placement_error = true;
  // The footprint of the moving brush lies along its lean, else along each
  // move (VirtualControllerOptions::follow_lean).
  bool follow_lean = true;
  std::uint64_t seed = 1;
  // Compare a photo instead of the clean top view: the sheet photographed
  // from the side (sheet_renderer.h: perspective, blur, uneven light, paper
  // texture, noise, JPEG-free), rectified back onto the raster with the
  // camera's homography, ink by Otsu's threshold.
  bool photo = false;
  PhotoOptions photo_options = [] {
    PhotoOptions o;
    o.width_px = 2400;
    o.height_px = 1600;
    return o;
  }();
};

// The brush options.profile gives, else LoadBrushProfile(options.brush).
BrushProfile WritingBrush(const VirtualWritingOptions& options);

// What the virtual robot drew on the plan's sheet (sheet frame, mm).
struct VirtualInk {
  std::vector<InkTrace> traces;
  int lines = 0;
  int touchdowns = 0;
};

// Streams G-code lines (a plan's /program, as `brushlab write` does) to a
// virtual controller (the GRBL line protocol in process, as `robot sim`
// serves it) holding options.brush. Throws brushlab::Error naming the line
// the controller refused.
VirtualInk RunOnVirtualRobot(const std::vector<std::string>& lines, const LayoutOptions& layout,
                             const VirtualWritingOptions& options = {});

struct VirtualWriting {
  // The written ink on `frame`, and the clean top view it came from (grey).
  Mask ink;
  std::vector<std::uint8_t> grey;
  int lines = 0;
  int touchdowns = 0;
};

// Streams the program's G-code lines to a virtual controller (the GRBL
// line protocol in process, as `robot sim` serves it), renders the sheet it
// drew as a top view at frame.px_per_mm and takes the ink darker than half
// way between paper and the brush's body (or, with options.photo, takes
// its photo and rectifies it). Throws brushlab::Error naming the line the
// controller refused.
VirtualWriting WriteWithVirtualRobot(const RobotProgram& program, const LayoutOptions& layout,
                                     const RasterFrame& frame,
                                     const VirtualWritingOptions& options = {});

// The second half of WriteWithVirtualRobot: what the robot drew, on the raster.
VirtualWriting InkOnRaster(VirtualInk ink, const RasterFrame& frame,
                           const VirtualWritingOptions& options = {});

}  // namespace brushlab
