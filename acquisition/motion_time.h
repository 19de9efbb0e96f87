#pragma once

// How long a GRBL-like machine takes to run each line of a program, for the
// sender's progress and time-left figures (acquisition_run.h). A small
// interpreter of the G-code the robot programs use (G0 G1 G4 G20 G21 G90 G91
// G93 G94, M0 M1 M2 M30, F, axes X Y Z A B C) feeds a look-ahead planner
// over the whole program, the best a controller's planner can do:
// trapezoidal speed profiles at the programmed feed and one acceleration,
// corner speeds by GRBL's junction-deviation rule, a full stop at every
// dwell, pause, homing and program end.
//
// A move that only turns the brush (no X Y Z travel) is timed in degrees: F
// in deg/min and the acceleration in deg/s², as the virtual controller and
// LinuxCNC read it.

#include <cstddef>
#include <string>
#include <vector>

namespace brushlab {

struct MotionTimeOptions {
  // Acceleration along the path, mm/s² (GRBL $120-$122, one value for
  // every axis); deg/s² for a move that only turns.
  double acceleration_mm_per_s2 = 500.0;
  // Rapid (G0) rate, mm/min (GRBL $110-$112).
  double rapid_mm_per_min = 3000.0;
  // Junction deviation, mm (GRBL $11): how fast a corner may be taken.
  double junction_deviation_mm = 0.01;

  void Check() const;
};

// The machine time each line adds, s, in program order: a move's time
// with its share of acceleration and deceleration, a dwell's P. Comments,
// modal codes, pauses (the operator's time is not the machine's), $
// commands and lines the interpreter cannot read take 0. Axes whose
// position is not yet known (before the first move that names them) add no
// travel.
std::vector<double> EstimateLineSeconds(const std::vector<std::string>& lines,
                                        const MotionTimeOptions& options = {});

// The time of one straight move of `length` (mm or deg) that enters at
// `entry_speed`, leaves at `exit_speed` and runs at most at
// `nominal_speed` (all per second), with `acceleration`: a trapezoid, or a
// triangle when the move is too short to reach the nominal speed.
double TrapezoidSeconds(double length, double entry_speed, double exit_speed, double nominal_speed,
                        double acceleration);

// GRBL's junction speed (per second) between two straight moves along unit
// directions `from` and `to`: sqrt(a δ sin(θ/2) / (1 - sin(θ/2))), θ the
// angle between the reversed incoming and the outgoing direction; 0 for a
// reversal, unbounded (a large number) for a straight continuation.
double JunctionSpeed(const double from[3], const double to[3], double acceleration,
                     double junction_deviation);

// A G-code number as GRBL reads one at `text[at]`: an optional sign,
// digits, at most one decimal point; no exponent, no hexadecimal (strtod
// would take "0X1" as hex). Returns the characters used, 0 if none.
std::size_t ReadGcodeNumber(const std::string& text, std::size_t at, double* value);

}  // namespace brushlab
