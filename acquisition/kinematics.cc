#include "acquisition/kinematics.h"

#include <cmath>
#include <numbers>

namespace brushlab {
namespace {
constexpr double kRad = std::numbers::pi / 180.0;
}  // namespace

RollPitch RollPitchFor(double inclination_deg, double direction_deg) {
  const double t = inclination_deg * kRad, p = direction_deg * kRad;
  return {-std::asin(std::sin(t) * std::sin(p)) / kRad,
          std::atan2(std::sin(t) * std::cos(p), std::cos(t)) / kRad};
}

Axis3 BrushAxis(const RollPitch& angles) {
  const double a = angles.roll_deg * kRad, b = angles.pitch_deg * kRad;
  return {std::cos(a) * std::sin(b), -std::sin(a), std::cos(a) * std::cos(b)};
}

double InclinationDeg(const Axis3& axis) {
  const double norm = std::sqrt(axis.x * axis.x + axis.y * axis.y + axis.z * axis.z);
  return std::acos(std::fmin(1.0, std::fmax(-1.0, axis.z / norm))) / kRad;
}

double LeanAzimuthDeg(const Axis3& axis) {
  if (std::hypot(axis.x, axis.y) < 1e-12) return 0.0;
  return std::atan2(axis.y, axis.x) / kRad;
}

double ToolPointZ(double pressure_mm, double inclination_deg, double brush_length_mm) {
  return brush_length_mm * std::cos(inclination_deg * kRad) - pressure_mm;
}

}  // namespace brushlab
