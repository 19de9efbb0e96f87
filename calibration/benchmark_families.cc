#include "calibration/benchmark_families.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "acquisition/grid_plan.h"
#include "acquisition/virtual/synthetic_ink.h"
#include "calibration/benchmark_overlay.h"
#include "calibration/extraction_benchmark.h"
#include "datasets/error.h"

namespace brushlab {
namespace {

struct Family {
  const char* name;
  const char* what;
};

constexpr Family kFamilies[] = {
    {"sharp", "Gaussian blur 0.3-0.7 px, area-sampled (ink 2x finer) or point-sampled (aliased), 12-24 MP"},
    {"soft", "Gaussian blur 1.5-3 px"},
    {"psf", "defocus disc 0.8-2.5 px, motion smear 0-1.5 px, residual Gaussian 0.3-0.6 px"},
    {"noise", "sensor noise 1-8 levels, JPEG quality 50-95"},
    {"lighting", "vignette 0-0.5, light gradient 0-0.5 in any direction"},
    {"paper", "paper level 150-245, fibre texture 0-0.1, table level 30-200, cockled 0-0.6 mm"},
    {"ink", "feathering halo 0.1-0.5 mm, mottled drying, body and dwell contrast"},
    {"brush", "blunt, split, bent tips, asymmetric sides, other sizes"},
    {"camera", "tilt 0-35 deg, any azimuth, roll +-5 deg, 12-45 MP, focal 24-50 mm"},
    {"lens", "focal 16-35 mm, radial distortion -2.5 to +1 % at the corners, tangential up to 0.1 %"},
    {"mixed", "all of the above at once"},
};

// SplitMix64: a bijection of 64-bit words with good mixing.
std::uint64_t Mix(std::uint64_t z) {
  z += 0x9E3779B97F4A7C15ULL;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// FNV-1a of the family's name.
std::uint64_t Hash(const std::string& text) {
  std::uint64_t h = 0xCBF29CE484222325ULL;
  for (unsigned char c : text) h = (h ^ c) * 0x100000001B3ULL;
  return h;
}

// The draws of one photo: its own, portable stream (no std::
// distribution, whose results are the library's choice).
class Draws {
 public:
  explicit Draws(std::uint64_t seed) : state_(seed) {}
  double Uniform(double lo, double hi) {
    state_ = Mix(state_);
    return lo + (hi - lo) * static_cast<double>(state_ >> 11) * 0x1.0p-53;
  }
  int Integer(int lo, int hi) {  // in [lo, hi]
    return std::min(hi, lo + static_cast<int>(Uniform(0.0, hi - lo + 1.0)));
  }
  bool Chance(double p) { return Uniform(0.0, 1.0) < p; }

 private:
  std::uint64_t state_;
};

// A 3:2 photo of about `megapixels`.
void SetSize(double megapixels, PhotoOptions* photo) {
  const double width = std::sqrt(megapixels * 1e6 * 1.5);
  photo->width_px = 2 * static_cast<int>(std::lround(width / 2));
  photo->height_px = 2 * static_cast<int>(std::lround(width / 3));
}

void DrawSharp(Draws& d, PhotoOptions* photo) {
  photo->blur_sigma_px = d.Uniform(0.3, 0.7);
  // Half of them area-sampled (the sensor integrates over its pixels), half
  // point-sampled: aliased, as a camera without a low-pass filter or a
  // renderer that samples at pixel centres gives them.
  photo->sensor_supersampling = d.Integer(1, 2);
  SetSize(d.Uniform(12.0, 24.0), photo);
}

void DrawSoft(Draws& d, PhotoOptions* photo) { photo->blur_sigma_px = d.Uniform(1.5, 3.0); }

void DrawPsf(Draws& d, PhotoOptions* photo) {
  photo->defocus_radius_px = d.Uniform(0.8, 2.5);
  photo->motion_length_px = d.Uniform(0.0, 1.5);
  photo->motion_deg = d.Uniform(0.0, 180.0);
  photo->blur_sigma_px = d.Uniform(0.3, 0.6);
}

void DrawNoise(Draws& d, PhotoOptions* photo) {
  photo->noise_sigma = d.Uniform(1.0, 8.0);
  photo->jpeg_quality = d.Integer(50, 95);
}

void DrawLighting(Draws& d, PhotoOptions* photo) {
  photo->vignette = d.Uniform(0.0, 0.5);
  photo->light_gradient = d.Uniform(0.0, 0.5);
  photo->light_gradient_deg = d.Uniform(0.0, 360.0);
}

void DrawPaper(Draws& d, PhotoOptions* photo) {
  photo->paper_level = d.Uniform(150.0, 245.0);
  photo->paper_texture = d.Uniform(0.0, 0.1);
  photo->table_level = d.Uniform(30.0, 200.0);
}

void DrawInk(Draws& d, BrushInk* ink) {
  ink->halo_mm = d.Uniform(0.1, 0.5);
  ink->halo_darkening = d.Uniform(0.02, 0.15);
  ink->dwell_mottle = d.Uniform(0.1, 0.4);
  ink->mottle_scale_mm = d.Uniform(0.5, 2.0);
  ink->body_transmittance = d.Uniform(0.2, 0.42);
  ink->dwell_contrast = d.Uniform(0.15, 0.5);
}

void DrawBrush(Draws& d, BrushGeometry* g) {
  g->tip_exponent = d.Uniform(0.5, 1.0);
  g->front_exponent = d.Uniform(0.35, 0.7);
  g->asymmetry = d.Uniform(-0.3, 0.3);
  g->tip_bend = d.Uniform(-0.3, 0.3);
  g->max_width_mm = d.Uniform(9.0, 15.0);
  g->max_length_mm = d.Uniform(28.0, 40.0);
  g->trail_fraction = d.Uniform(0.15, 0.4);
  const bool split = d.Chance(0.5);
  const double depth = d.Uniform(0.05, 0.25);
  const double gap = d.Uniform(0.05, 0.3);
  g->split_depth = split ? depth : 0.0;
  g->split_gap = split ? gap : 0.0;
}

void DrawCamera(Draws& d, PhotoOptions* photo) {
  photo->tilt_deg = d.Uniform(0.0, 35.0);
  photo->azimuth_deg = d.Uniform(0.0, 360.0);
  photo->roll_deg = d.Uniform(-5.0, 5.0);
  SetSize(d.Uniform(12.0, 45.0), photo);
  photo->focal_length_mm = d.Uniform(24.0, 50.0);
}

// The distortion is drawn as the fraction it moves the photo's corners by
// (what a lens datasheet quotes), so that it means the same at every focal
// length: k1 r^2 + k2 r^4 at the corner's normalised radius r, a fifth of
// it from k2.
void DrawLens(Draws& d, PhotoOptions* photo) {
  photo->focal_length_mm = d.Uniform(16.0, 35.0);
  const double corner_fraction = d.Uniform(-0.025, 0.01);
  const double sensor_height_mm = photo->sensor_width_mm * photo->height_px / photo->width_px;
  const double r2 = (photo->sensor_width_mm * photo->sensor_width_mm + sensor_height_mm * sensor_height_mm) /
                    (4.0 * photo->focal_length_mm * photo->focal_length_mm);
  photo->k1 = 0.8 * corner_fraction / r2;
  photo->k2 = 0.2 * corner_fraction / (r2 * r2);
  photo->p1 = d.Uniform(-0.001, 0.001);
  photo->p2 = d.Uniform(-0.001, 0.001);
}

void DrawCockle(Draws& d, PhotoOptions* photo) {
  photo->cockle_amplitude_mm = d.Uniform(0.0, 0.6);
  photo->cockle_wavelength_mm = d.Uniform(60.0, 150.0);
}

}  // namespace

std::string BenchmarkSplitToString(BenchmarkSplit split) {
  return split == BenchmarkSplit::kTune ? "tune" : "held-out";
}

BenchmarkSplit StringToBenchmarkSplit(const std::string& text) {
  if (text == "tune") return BenchmarkSplit::kTune;
  if (text == "held-out") return BenchmarkSplit::kHeldOut;
  throw Error("benchmark: unknown split '" + text + "' (tune or held-out)");
}

std::vector<std::string> BenchmarkFamilyNames() {
  std::vector<std::string> names;
  for (const Family& f : kFamilies) names.emplace_back(f.name);
  return names;
}

std::string BenchmarkFamilyDescription(const std::string& family) {
  std::string names;
  for (const Family& f : kFamilies) {
    if (family == f.name) return f.what;
    names += (names.empty() ? "" : ", ") + std::string(f.name);
  }
  throw Error("benchmark: no family '" + family + "' (there are " + names + ")");
}

std::uint64_t BenchmarkPhotoSeed(const std::string& family, BenchmarkSplit split, int index) {
  if (index < 0) throw Error("benchmark: a photo's index must be >= 0");
  return Mix(Hash(family) ^ (2 * static_cast<std::uint64_t>(index) + static_cast<std::uint64_t>(split)));
}

std::vector<std::string> MixedEffectNames() {
  return {"blur", "noise", "lighting", "paper", "cockle", "ink", "brush", "camera", "lens"};
}

namespace {

// The mixed photo `p` with `effect` back at the default look (the brush
// and ink of the shipped fresh profile, PhotoOptions' defaults); the
// photo's size and focal length stay as drawn (the lens's distortion is
// drawn for that focal length).
void LeaveOut(const std::string& effect, DrawnPhoto* p) {
  const PhotoOptions base;
  const BrushProfile fresh = ShippedBrushProfile("fresh");
  PhotoOptions& o = p->photo;
  if (effect == "blur") {
    o.blur_sigma_px = base.blur_sigma_px;
    o.defocus_radius_px = base.defocus_radius_px;
    o.motion_length_px = base.motion_length_px;
    o.motion_deg = base.motion_deg;
    o.sensor_supersampling = base.sensor_supersampling;
  } else if (effect == "noise") {
    o.noise_sigma = base.noise_sigma;
    o.jpeg_quality = base.jpeg_quality;
  } else if (effect == "lighting") {
    o.vignette = base.vignette;
    o.light_gradient = base.light_gradient;
    o.light_gradient_deg = base.light_gradient_deg;
  } else if (effect == "paper") {
    o.paper_level = base.paper_level;
    o.paper_texture = base.paper_texture;
    o.table_level = base.table_level;
  } else if (effect == "cockle") {
    o.cockle_amplitude_mm = base.cockle_amplitude_mm;
    o.cockle_wavelength_mm = base.cockle_wavelength_mm;
  } else if (effect == "ink") {
    p->brush.ink = fresh.ink;
  } else if (effect == "brush") {
    p->brush.geometry = fresh.geometry;
  } else if (effect == "camera") {
    o.tilt_deg = base.tilt_deg;
    o.azimuth_deg = base.azimuth_deg;
    o.roll_deg = base.roll_deg;
  } else if (effect == "lens") {
    o.k1 = base.k1;
    o.k2 = base.k2;
    o.k3 = base.k3;
    o.p1 = base.p1;
    o.p2 = base.p2;
  } else {
    std::string names;
    for (const std::string& n : MixedEffectNames()) names += (names.empty() ? "" : ", ") + n;
    throw Error("benchmark: no effect '" + effect + "' to leave out (there are " + names + ")");
  }
}

}  // namespace

DrawnPhoto DrawBenchmarkPhoto(const std::string& family, BenchmarkSplit split, int index,
                              const std::vector<std::string>& without) {
  BenchmarkFamilyDescription(family);  // throws for an unknown family
  if (!without.empty() && family != "mixed") {
    throw Error("benchmark: effects are left out of the mixed family only, not '" + family + "'");
  }
  DrawnPhoto p;
  p.family = family;
  p.split = split;
  p.index = index;
  p.seed = BenchmarkPhotoSeed(family, split, index);
  p.brush = ShippedBrushProfile("fresh");
  p.photo.seed = p.seed;
  Draws d(p.seed);
  p.sheet = d.Integer(0, 2);
  const bool all = family == "mixed";
  if (all) {
    // One of the three kinds of blur.
    const int blur = d.Integer(0, 2);
    if (blur == 0) DrawSharp(d, &p.photo);
    if (blur == 1) DrawSoft(d, &p.photo);
    if (blur == 2) DrawPsf(d, &p.photo);
  }
  if (family == "sharp") DrawSharp(d, &p.photo);
  if (family == "soft") DrawSoft(d, &p.photo);
  if (family == "psf") DrawPsf(d, &p.photo);
  if (all || family == "noise") DrawNoise(d, &p.photo);
  if (all || family == "lighting") DrawLighting(d, &p.photo);
  if (all || family == "paper") DrawPaper(d, &p.photo);
  if (all || family == "ink") DrawInk(d, &p.brush.ink);
  if (all || family == "brush") DrawBrush(d, &p.brush.geometry);
  if (family == "camera" || (all && p.photo.sensor_supersampling == 1)) {
    DrawCamera(d, &p.photo);
  } else if (all) {
    // A sharp photo keeps its size (the finer ink raster's memory); the
    // rest of the camera is drawn.
    const int width = p.photo.width_px, height = p.photo.height_px;
    DrawCamera(d, &p.photo);
    p.photo.width_px = width;
    p.photo.height_px = height;
  }
  // Drawn last, so that the other families' photos stay those they were.
  if (all || family == "lens") DrawLens(d, &p.photo);
  if (all || family == "paper") DrawCockle(d, &p.photo);
  // Drawn whole first, so that the other parameters stay those drawn.
  for (const std::string& effect : without) LeaveOut(effect, &p);
  p.brush.name = "drawn";
  p.brush.Check();
  p.photo.Check();
  return p;
}

std::string DrawnPhoto::Describe() const {
  const PhotoOptions& o = photo;
  const BrushGeometry& g = brush.geometry;
  const BrushInk& i = brush.ink;
  std::ostringstream out;
  out << std::setprecision(3) << family << "/" << BenchmarkSplitToString(split) << "/" << index
      << " seed 0x" << std::hex << seed << std::dec << ": sheet " << sheet << "; camera "
      << o.width_px << "x" << o.height_px << " focal " << o.focal_length_mm << " mm tilt "
      << o.tilt_deg << " az " << o.azimuth_deg << " roll " << o.roll_deg << "; blur "
      << o.blur_sigma_px << " px";
  if (o.sensor_supersampling > 1) out << " area-sampled x" << o.sensor_supersampling;
  out << " disc " << o.defocus_radius_px << " motion " << o.motion_length_px << " px @ "
      << o.motion_deg << " deg; noise " << o.noise_sigma << " jpeg " << o.jpeg_quality
      << "; light vignette " << o.vignette << " gradient " << o.light_gradient << " @ "
      << o.light_gradient_deg << " deg; paper " << o.paper_level << " texture " << o.paper_texture
      << " table " << o.table_level << " cockle " << o.cockle_amplitude_mm << " mm @ "
      << o.cockle_wavelength_mm << " mm; lens k1 " << o.k1 << " k2 " << o.k2 << " p1 " << o.p1
      << " p2 " << o.p2 << "; ink body " << i.body_transmittance << " dwell "
      << i.dwell_contrast << " halo " << i.halo_mm << " mm x " << i.halo_darkening << " mottle "
      << i.dwell_mottle << " @ " << i.mottle_scale_mm << " mm; brush tip " << g.tip_exponent
      << " front " << g.front_exponent << " asym " << g.asymmetry << " bend " << g.tip_bend
      << " split " << g.split_depth << " x " << g.split_gap << " max " << g.max_length_mm << " x "
      << g.max_width_mm << " mm trail " << g.trail_fraction;
  return out.str();
}

void FamilyRunOptions::Check() const {
  if (photos < 1) throw Error("benchmark: photos must be >= 1");
  if (index < -1) throw Error("benchmark: index must be >= 0 (or -1 for all)");
  if (splits.empty()) throw Error("benchmark: no split to run");
  if (!(bad_mm > 0.0)) throw Error("benchmark: bad_mm must be > 0");
  for (const std::string& effect : without) {
    const std::vector<std::string> names = MixedEffectNames();
    if (std::find(names.begin(), names.end(), effect) == names.end()) {
      throw Error("benchmark: no effect '" + effect + "' to leave out of the mixed family");
    }
  }
  extraction.Check();
}

std::string FamilySummary::BriefReport() const {
  return family + " " + BenchmarkSplitToString(split) + ": " + std::to_string(photos) + " photos, " +
         figures.BriefReport();
}

std::vector<FamilySummary> RunBenchmarkFamily(const std::string& family,
                                              const FamilyRunOptions& options) {
  options.Check();
  BenchmarkFamilyDescription(family);
  const auto say = [&](const std::string& line) {
    if (options.progress) options.progress(line);
  };
  const Plan plan = MakeGridPlan(GridOptions(), LayoutOptions());
  std::vector<FamilySummary> summaries;
  for (BenchmarkSplit split : options.splits) {
    FamilySummary summary;
    summary.family = family;
    if (family == "mixed") {
      for (const std::string& effect : options.without) summary.family += " -" + effect;
    }
    summary.split = split;
    TruthComparison comparison(options.bad_mm);
    const int first = options.index >= 0 ? options.index : 0;
    const int last = options.index >= 0 ? options.index : options.photos - 1;
    for (int index = first; index <= last; ++index) {
      const DrawnPhoto p = DrawBenchmarkPhoto(family, split, index, family == "mixed" ? options.without : std::vector<std::string>());
      if (options.verbose) say("  " + p.Describe());
      TruthComparison photo(options.bad_mm);
      try {
        const SheetMeasurement m = MeasureSheetPhoto(plan, p.sheet, SynthesizePlanInk(plan, p.sheet),
                                                     p.brush, p.photo, options.extraction);
        for (std::size_t i = 0; i < m.errors.size(); ++i) {
          comparison.Add(m.errors[i]);
          photo.Add(m.errors[i]);
          if (options.per_stroke) say(BenchmarkStrokeLine(m.strokes[i], m.extracted[i], m.errors[i], p.brush, 0.0));
          if (!options.dump_dir.empty()) {
            WriteBenchmarkOverlay(m.gray, m.homography, m.strokes[i], 0.0, p.brush, m.extracted[i],
                                  options.dump_dir + "/" + family + "-" + BenchmarkSplitToString(split) +
                                      "-" + std::to_string(index) + "-stroke-" +
                                      std::to_string(m.strokes[i].stroke) + ".png");
          }
        }
        if (options.verbose) say("    " + m.BriefReport());
      } catch (const Error& e) {
        // The markers were not found: every footprint of the sheet missing.
        FootprintVertices none;
        none.fill({std::nan(""), std::nan("")});
        for (const PlannedStroke& s : plan.strokes) {
          if (s.sheet != p.sheet || s.role != StrokeRole::kGrid) continue;
          comparison.Add(s.stroke, none, kFlagMissing, none);
          photo.Add(s.stroke, none, kFlagMissing, none);
        }
        say("    " + family + "/" + BenchmarkSplitToString(split) + "/" + std::to_string(index) +
            ": " + e.what());
      }
      ++summary.photos;
      if (options.verbose) {
        const TruthComparisonSummary figures = photo.Summary();
        say("    " + figures.BriefReport());
        say("    " + figures.BiasReport());
      }
    }
    summary.figures = comparison.Summary();
    say(summary.BriefReport());
    summaries.push_back(std::move(summary));
  }
  return summaries;
}

std::string FormatFamilyTable(const std::vector<FamilySummary>& summaries) {
  std::ostringstream out;
  out << std::left << std::setw(10) << "family" << std::setw(10) << "split" << std::right
      << std::setw(7) << "photos" << std::setw(11) << "median mm" << std::setw(8) << "p95 mm"
      << std::setw(8) << "max mm" << std::setw(9) << "found %" << std::setw(13) << "unflagged %"
      << std::setw(8) << "silent" << "\n";
  for (const FamilySummary& s : summaries) {
    const TruthComparisonSummary& f = s.figures;
    // A family with effects left out ("mixed -brush -lens") keeps a space
    // before its split.
    out << std::left << std::setw(10) << s.family << (s.family.size() >= 10 ? " " : "") << std::setw(10)
        << BenchmarkSplitToString(s.split)
        << std::right << std::setw(7) << s.photos << std::fixed << std::setprecision(3)
        << std::setw(11) << f.median_mm << std::setw(8) << f.p95_mm << std::setw(8) << f.max_mm
        << std::setprecision(1) << std::setw(9) << f.FoundPercent() << std::setw(13)
        << f.UnflaggedPercent() << std::setw(8) << f.silent_bad << "\n";
  }
  return out.str();
}

}  // namespace brushlab
