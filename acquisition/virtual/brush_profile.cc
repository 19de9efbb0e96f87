#include "acquisition/virtual/brush_profile.h"

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "datasets/error.h"

namespace brushlab {

// The compiled-in texts of acquisition/virtual/brushes/*.json (shipped_brushes.cc.in).
namespace internal {
extern const char* const kShippedFreshBrushJson;
extern const char* const kShippedWornBrushJson;
}  // namespace internal

namespace {

// One numeric key of a profile: where it lives and the range it must be in.
struct Field {
  const char* section;
  const char* key;
  std::function<double&(BrushProfile&)> get;
  double min;
  double max;
  bool min_inclusive;
  bool max_inclusive;
};

const std::vector<Field>& Fields() {
  constexpr double kInf = std::numeric_limits<double>::infinity();
#define BRUSHLAB_FIELD(section, key, lo, hi, lo_in, hi_in) \
  Field{#section, #key, [](BrushProfile& p) -> double& { return p.section.key; }, lo, hi, lo_in, hi_in}
  static const std::vector<Field> kFields = {
      BRUSHLAB_FIELD(geometry, brush_length_mm, 0.0, 1000.0, false, true),
      BRUSHLAB_FIELD(geometry, touch_length_mm, 0.0, 10.0, false, true),
      BRUSHLAB_FIELD(geometry, touch_width_mm, 0.0, 10.0, false, true),
      BRUSHLAB_FIELD(geometry, max_length_mm, 0.0, 200.0, false, true),
      BRUSHLAB_FIELD(geometry, max_width_mm, 0.0, 100.0, false, true),
      BRUSHLAB_FIELD(geometry, length_depth_scale_mm, 0.0, kInf, false, false),
      BRUSHLAB_FIELD(geometry, width_depth_scale_mm, 0.0, kInf, false, false),
      BRUSHLAB_FIELD(geometry, length_inclination_gain, 0.0, 10.0, true, true),
      BRUSHLAB_FIELD(geometry, width_inclination_gain, 0.0, 10.0, true, true),
      BRUSHLAB_FIELD(geometry, depth_exponent, 0.3, 1.0, true, true),
      BRUSHLAB_FIELD(geometry, trail_fraction, 0.0, 1.0, true, false),
      BRUSHLAB_FIELD(geometry, tip_exponent, 0.5, 2.0, true, true),
      BRUSHLAB_FIELD(geometry, front_exponent, 0.2, 1.0, true, true),
      BRUSHLAB_FIELD(geometry, asymmetry, -0.5, 0.5, false, false),
      BRUSHLAB_FIELD(geometry, tip_bend, -0.5, 0.5, true, true),
      BRUSHLAB_FIELD(geometry, split_depth, 0.0, 0.4, true, true),
      BRUSHLAB_FIELD(geometry, split_gap, 0.0, 0.5, true, true),
      BRUSHLAB_FIELD(geometry, offset_u_mm, -5.0, 5.0, true, true),
      BRUSHLAB_FIELD(geometry, offset_u_per_pressure, -1.0, 1.0, true, true),
      BRUSHLAB_FIELD(geometry, offset_u_per_inclination, -0.1, 0.1, true, true),
      BRUSHLAB_FIELD(ink, body_transmittance, 0.0, 1.0, false, true),
      BRUSHLAB_FIELD(ink, dwell_contrast, 0.0, 1.0, true, false),
      BRUSHLAB_FIELD(ink, dwell_time_constant_s, 0.0, kInf, false, false),
      BRUSHLAB_FIELD(ink, body_variation, 0.0, 0.5, true, true),
      BRUSHLAB_FIELD(ink, bleed_mm, 0.0, 2.0, true, true),
      BRUSHLAB_FIELD(ink, halo_mm, 0.0, 2.0, true, true),
      BRUSHLAB_FIELD(ink, halo_darkening, 0.0, 0.5, true, true),
      BRUSHLAB_FIELD(ink, dwell_mottle, 0.0, 1.0, true, true),
      BRUSHLAB_FIELD(ink, mottle_scale_mm, 0.1, 20.0, true, true),
      BRUSHLAB_FIELD(placement, sigma_along_mm, 0.0, 10.0, true, true),
      BRUSHLAB_FIELD(placement, sigma_across_mm, 0.0, 10.0, true, true),
  };
#undef BRUSHLAB_FIELD
  return kFields;
}

std::string FormatRange(const Field& f) {
  std::ostringstream out;
  const bool has_max = std::isfinite(f.max);
  if (has_max) {
    out << "in " << (f.min_inclusive ? "[" : "(") << f.min << ", " << f.max
        << (f.max_inclusive ? "]" : ")");
  } else {
    out << (f.min_inclusive ? ">= " : "> ") << f.min;
  }
  return out.str();
}

bool InRange(const Field& f, double value) {
  if (!std::isfinite(value)) return false;
  if (f.min_inclusive ? value < f.min : value <= f.min) return false;
  if (std::isfinite(f.max) && (f.max_inclusive ? value > f.max : value >= f.max)) return false;
  return true;
}

}  // namespace

void BrushProfile::Check() const {
  BrushProfile copy = *this;
  for (const Field& f : Fields()) {
    const double value = f.get(copy);
    if (!InRange(f, value)) {
      std::ostringstream out;
      out << f.section << "." << f.key << " must be " << FormatRange(f) << " (got " << value
          << ")";
      throw Error(out.str());
    }
  }
  if (geometry.touch_length_mm < geometry.touch_width_mm) {
    throw Error("geometry.touch_length_mm must be >= geometry.touch_width_mm (a droplet is "
                "longer than wide)");
  }
}

BrushProfile ParseBrushProfile(const std::string& json_text, const std::string& source) {
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::parse_error& e) {
    throw Error(source + ": not valid JSON (" + e.what() + ")");
  }
  if (!root.is_object()) throw Error(source + ": a brush profile must be a JSON object");

  BrushProfile profile;
  for (const auto& [key, value] : root.items()) {
    if (key == "name" || key == "description") {
      if (!value.is_string()) throw Error(source + ": key '" + key + "' must be a string");
      (key == "name" ? profile.name : profile.description) = value.get<std::string>();
      continue;
    }
    if (key != "geometry" && key != "ink" && key != "placement") {
      throw Error(source + ": unknown key '" + key +
                  "' (expected name, description, geometry, ink, placement)");
    }
    if (!value.is_object()) throw Error(source + ": key '" + key + "' must be an object");
    for (const auto& [sub_key, sub_value] : value.items()) {
      const Field* field = nullptr;
      for (const Field& f : Fields()) {
        if (key == f.section && sub_key == f.key) field = &f;
      }
      if (field == nullptr) {
        throw Error(source + ": unknown key '" + key + "." + sub_key + "'");
      }
      if (!sub_value.is_number()) {
        throw Error(source + ": key '" + key + "." + sub_key + "' must be a number");
      }
      field->get(profile) = sub_value.get<double>();
    }
  }
  if (profile.name.empty()) throw Error(source + ": key 'name' must not be empty");
  try {
    profile.Check();
  } catch (const Error& e) {
    throw Error(source + ": key " + e.what());
  }
  return profile;
}

BrushProfile ReadBrushProfile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open the brush profile");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw Error(path + ": cannot read the brush profile");
  return ParseBrushProfile(text.str(), path);
}

std::string BrushProfileToJson(const BrushProfile& profile) {
  nlohmann::ordered_json root;
  root["name"] = profile.name;
  root["description"] = profile.description;
  BrushProfile copy = profile;
  for (const Field& f : Fields()) root[f.section][f.key] = f.get(copy);
  return root.dump(2) + "\n";
}

std::vector<std::string> ShippedBrushProfileNames() { return {"fresh", "worn"}; }

BrushProfile ShippedBrushProfile(const std::string& name) {
  if (name == "fresh") {
    return ParseBrushProfile(internal::kShippedFreshBrushJson, "acquisition/virtual/brushes/fresh.json");
  }
  if (name == "worn") {
    return ParseBrushProfile(internal::kShippedWornBrushJson, "acquisition/virtual/brushes/worn.json");
  }
  throw Error("unknown brush profile '" + name + "' (shipped: fresh, worn; or a .json file)");
}

BrushProfile LoadBrushProfile(const std::string& name_or_path) {
  for (const std::string& name : ShippedBrushProfileNames()) {
    if (name_or_path == name) return ShippedBrushProfile(name);
  }
  return ReadBrushProfile(name_or_path);
}

}  // namespace brushlab
