#pragma once

// The virtual robot's ground-truth brush: its geometry (how the footprint
// grows with insertion and inclination, virtual_brush.h), its ink (how dark
// the body and the dwell footprint are) and the robot's placement error, read
// from a JSON brush profile. Two are shipped, `acquisition/virtual/brushes/fresh.json`
// and `acquisition/virtual/brushes/worn.json`, and compiled in (ShippedBrushProfile).
//
// A profile file is one JSON object; every key is optional (a missing key
// keeps the default below, which is the fresh brush), an unknown key or a
// value out of range is a brushlab::Error naming the file and the key:
//
//   {"name": "fresh", "description": "...",
//    "geometry": {"brush_length_mm": 40, ...},
//    "ink": {"dwell_contrast": 0.35, ...},
//    "placement": {"sigma_along_mm": 0.15, ...}}

#include <string>
#include <vector>

namespace brushlab {

// The footprint model of virtual_brush.cc (see FootprintOutline there). With
// x_L = (d (1 + length_inclination_gain sin θ) / length_depth_scale_mm)^γ,
// γ = depth_exponent, and x_W likewise, the contact is
//   length = touch_length_mm + max_length_mm (1 - exp(-x_L)),
//   width  = touch_width_mm  + max_width_mm  (1 - exp(-x_W)),
// a droplet from the tip (trailing) to the round front.
struct BrushGeometry {
  // Tool point to the tip of the undeformed brush, along its axis, mm: the
  // true L of kinematics.h. The undeformed tip lies L sin θ behind the tool
  // point's vertical projection.
  double brush_length_mm = 40.0;
  // Contact length and width when the tip just touches (d = 0), mm.
  double touch_length_mm = 0.4;
  double touch_width_mm = 0.25;
  // What length and width approach under deep insertion, mm (the hairs
  // that can lie on the paper, the flattened belly).
  double max_length_mm = 36.0;
  double max_width_mm = 12.5;
  // Insertion over which length and width approach their maximum, mm.
  double length_depth_scale_mm = 22.0;
  double width_depth_scale_mm = 11.0;
  // How much inclination adds to the effect of insertion (x sin θ), >= 0.
  double length_inclination_gain = 0.8;
  double width_inclination_gain = 0.5;
  // Below 1, the contact grows fastest right after touching, as a round tip
  // pressed into the paper does (a paraboloid's contact grows as sqrt(d)),
  // in [0.3, 1].
  double depth_exponent = 0.8;
  // Part of the contact length that lies behind the undeformed tip's
  // position (the hairs drag back), in [0, 1).
  double trail_fraction = 0.3;
  // Shape of the half-width along the centre line, s in [0, 1] from tip to
  // front: s^tip_exponent (1 - s)^front_exponent. tip_exponent 1 is a sharp
  // wedge, below 1 a blunter (splayed) tip; front_exponent 0.5 a round front.
  double tip_exponent = 1.0;
  double front_exponent = 0.5;
  // Worn brushes: (right - left) / (right + left) of the half-widths, in
  // (-0.5, 0.5); and the sideways bend of the tip as a part of the width
  // (+ = to the right of travel), in [-0.5, 0.5].
  double asymmetry = 0.0;
  double tip_bend = 0.0;
  // A split tip: the hairs part into two prongs with a V-shaped notch
  // between them, split_depth of the contact length deep (in [0, 0.4]), the
  // prongs' tips split_gap of the width apart (in [0, 0.5]); the right prong
  // is the shorter by a tenth of the notch, so the tip (vertex 1) is the left
  // prong's. 0 = no split.
  double split_depth = 0.0;
  double split_gap = 0.0;
  // A brush that prints beside its axis (bent in its holder, worn to one
  // side): the whole contact stands offset_u = offset_u_mm +
  // offset_u_per_pressure d + offset_u_per_inclination θ (θ in deg) to the
  // right of travel (+u) of the tool point's projection, a smooth function
  // of pressure and inclination (virtual_brush.h SidewaysOffsetMm). It
  // applies to every contact, the reference line's included. mm in
  // [-5, 5]; mm per mm of insertion in [-1, 1]; mm per degree in [-0.1,
  // 0.1]. 0 = a brush centred on its axis.
  double offset_u_mm = 0.0;
  double offset_u_per_pressure = 0.0;
  double offset_u_per_inclination = 0.0;
};

struct BrushInk {
  // Fraction of the paper's brightness left under the stroke body, (0, 1].
  double body_transmittance = 0.30;
  // How much darker the dwell footprint gets than the body once the ink has
  // condensed: its brightness is (1 - dwell_contrast) of the body's, in
  // [0, 1). 0.05 is barely darker.
  double dwell_contrast = 0.35;
  // Time constant of that condensation, s: after a dwell t the footprint is
  // darkened by dwell_contrast (1 - exp(-t / dwell_time_constant_s)).
  double dwell_time_constant_s = 1.5;
  // Relative standard deviation of the ink density over a stroke body
  // (uneven loading; photos only), in [0, 0.5].
  double body_variation = 0.04;
  // Ink spreading into the paper at the edges, mm (a blur; photos only).
  double bleed_mm = 0.04;
  // Feathering: ink wicks into the paper fibres beyond every mark, a faint
  // halo that darkens the paper next to the mark by about halo_darkening (a
  // part of its brightness) and fades out over halo_mm; the mark keeps its
  // own edge. halo_mm in [0, 2] (0 = none), halo_darkening in [0, 0.5].
  double halo_mm = 0.0;
  double halo_darkening = 0.0;
  // Mottled drying: the dwell footprint's darkening over the body varies by
  // this relative standard deviation, in [0, 1] (0 = even), over patches of
  // about mottle_scale_mm, in [0.1, 20].
  double dwell_mottle = 0.0;
  double mottle_scale_mm = 1.0;
};

// The robot's placement error, applied by the virtual controller per stroke.
struct PlacementError {
  // Standard deviations along and across the direction of travel, mm.
  double sigma_along_mm = 0.15;
  double sigma_across_mm = 0.08;
};

struct BrushProfile {
  std::string name = "fresh";
  std::string description;
  BrushGeometry geometry;
  BrushInk ink;
  PlacementError placement;

  // Throws brushlab::Error naming the key ("geometry.max_width_mm") and the
  // constraint it violates.
  void Check() const;
};

// Reads and checks a profile file. Throws brushlab::Error naming the file and
// the key (unknown key, not a number, out of range) or the JSON error.
BrushProfile ReadBrushProfile(const std::string& path);
// The same from text; `source` names it in errors.
BrushProfile ParseBrushProfile(const std::string& json_text, const std::string& source);
// The profile as JSON (every key), e.g. to keep it with the ground truth.
std::string BrushProfileToJson(const BrushProfile& profile);

// The shipped profiles by name ("fresh", "worn"), compiled in from
// acquisition/virtual/brushes/*.json.
std::vector<std::string> ShippedBrushProfileNames();
BrushProfile ShippedBrushProfile(const std::string& name);
// A shipped profile's name or a file's path.
BrushProfile LoadBrushProfile(const std::string& name_or_path);

}  // namespace brushlab
