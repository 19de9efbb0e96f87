#pragma once

// The robot's pose convention: how the 5-DOF platform's axes place the brush.
//
// Machine frame: x, y, z in mm, axes parallel to the sheet frame's, with the
// paper surface at z = 0; the sheet's lower-left corner lies at
// (sheet_origin_x_mm, sheet_origin_y_mm). The machine's X Y Z are the
// position of the **tool point**: the centre of the roll/pitch head, on the
// brush axis, `brush_length_mm` above the tip of the undeformed brush.
//
// A (roll) turns about the machine's +x axis, B (pitch) about +y, both
// right-handed, in degrees; C is the axial servo turning the brush about its
// own axis. With A = B = 0 the brush hangs vertically. The unit vector from
// the tip to the tool point (the brush axis, "up" along the handle) is
//
//   h = Ry(B) * Rx(A) * (0, 0, 1) = (cos A sin B, -sin A, cos A cos B).
//
// For a stroke with inclination θ from the vertical and direction of travel
// φ (sheet frame, 0 = +x, counter-clockwise), the handle leans forward, in
// the direction of travel, so that the hairs (and the tip, vertex 1) trail:
//
//   h = (sin θ cos φ, sin θ sin φ, cos θ),
//   A = -asin(sin θ sin φ),   B = atan2(sin θ cos φ, cos θ).
//
// Pressure d is how far the tool point is lowered below the height at which
// the tip just touches the paper at that inclination: z = L cos θ - d, with
// L = brush_length_mm. The tip of the undeformed brush is then d below the
// paper, and L sin θ behind the tool point's vertical projection.

namespace brushlab {

// The brush axis, tip to tool point, as a unit vector in the machine frame.
struct Axis3 {
  double x = 0.0;
  double y = 0.0;
  double z = 1.0;
};

struct RollPitch {
  double roll_deg = 0.0;   // A
  double pitch_deg = 0.0;  // B
};

// A, B for inclination θ and direction of travel φ (degrees).
RollPitch RollPitchFor(double inclination_deg, double direction_deg);

// The brush axis that A, B produce.
Axis3 BrushAxis(const RollPitch& angles);

// Inclination from the vertical and the azimuth of the lean (the direction
// the handle leans to, 0 = +x, counter-clockwise) of an axis, degrees. The
// azimuth is 0 for a vertical brush.
double InclinationDeg(const Axis3& axis);
double LeanAzimuthDeg(const Axis3& axis);

// Height of the tool point for pressure d at inclination θ.
double ToolPointZ(double pressure_mm, double inclination_deg, double brush_length_mm);

}  // namespace brushlab
