#pragma once

// Randomised photo families for the extraction benchmark: photos whose look
// is drawn from wide ranges, so that the extraction is measured on more than
// one renderer's look (issue: thresholds tuned against one look).
//
// A photo is named by (family, split, index) and its parameters are a pure
// function of that name: the seed is SplitMix64 of the family's hash XOR
// (2 index + split), so the two splits never share a photo, and a photo can
// be drawn again alone (`--family ink --split held-out --index 3`). Per
// photo the brush, the ink, the paper and the camera are drawn once, as one
// session's sheet would be; the sheet itself (of the default grid's three)
// is drawn too. Tune on `tune`; report `held-out`, never tuned on.
//
// Families (each varies its own effect over the default look; `mixed`
// draws all at once):
//   sharp     Gaussian blur 0.3-0.7 px, the sensor integrating over its
//             pixels (ink rendered 2x finer and area-averaged), 12-24 MP
//   soft      Gaussian blur 1.5-3 px
//   psf       defocus disc 0.8-2.5 px, motion smear 0-1.5 px any way, a
//             residual Gaussian 0.3-0.6 px
//   noise     sensor noise 1-8 levels, JPEG quality 50-95
//   lighting  vignette 0-0.5, light gradient 0-0.5 in any direction
//   paper     paper level 150-245, fibre texture 0-0.1, table level 30-200,
//             cockled paper (height waves 0-0.6 mm, 60-150 mm long)
//   ink       feathering halo 0.1-0.5 mm (2-15 % darker), mottled drying
//             10-40 % at 0.5-2 mm, body 20-42 % transmittance, dwell
//             contrast 0.15-0.5
//   brush     blunt tips (tip exponent 0.5-1), split tips (half the
//             brushes), bent tips, asymmetric sides, other sizes
//   camera    tilt 0-35 deg, any azimuth, roll +-5 deg, 12-45 MP, focal
//             length 24-50 mm
//   lens      focal length 16-35 mm, radial distortion moving the corners
//             by -2.5 % (barrel) to +1 % (pincushion), tangential terms
//             up to 0.001
//   mixed     all of the above

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/virtual/sheet_renderer.h"
#include "calibration/footprint_extraction.h"
#include "calibration/truth_comparison.h"

namespace brushlab {

enum class BenchmarkSplit { kTune = 0, kHeldOut = 1 };
std::string BenchmarkSplitToString(BenchmarkSplit split);  // "tune", "held-out"
// Throws brushlab::Error for another name.
BenchmarkSplit StringToBenchmarkSplit(const std::string& text);

// sharp, soft, psf, noise, lighting, paper, ink, brush, camera, lens, mixed.
std::vector<std::string> BenchmarkFamilyNames();
// One line for --help; throws brushlab::Error naming the families for an
// unknown one.
std::string BenchmarkFamilyDescription(const std::string& family);

// The seed of photo (family, split, index); index >= 0.
std::uint64_t BenchmarkPhotoSeed(const std::string& family, BenchmarkSplit split, int index);

// One photo's drawn parameters.
struct DrawnPhoto {
  std::string family;
  BenchmarkSplit split = BenchmarkSplit::kTune;
  int index = 0;
  std::uint64_t seed = 0;
  // The default grid's sheet photographed.
  int sheet = 0;
  // The true brush (geometry and ink).
  BrushProfile brush;
  // The camera, light and paper; its seed is the photo's.
  PhotoOptions photo;

  // "ink/held-out/3 seed 0x...: sheet 1; camera 6000x4000 ..., brush ..."
  // with every drawn parameter.
  std::string Describe() const;
};

// The effects the mixed family draws at once, each of which can be left
// out: blur, noise, lighting, paper (its levels and texture), cockle, ink,
// brush, camera (tilt, azimuth, roll), lens (distortion).
std::vector<std::string> MixedEffectNames();

// Pure: the same arguments give the same parameters. `without`: effects of
// the mixed family left at the default look (MixedEffectNames), every other
// parameter drawn as without it, so that the same photos measure what each
// effect costs. Throws brushlab::Error for an unknown family, a negative
// index, an unknown effect, or effects left out of another family.
DrawnPhoto DrawBenchmarkPhoto(const std::string& family, BenchmarkSplit split, int index,
                              const std::vector<std::string>& without = {});

struct FamilyRunOptions {
  // Photos per family and split (indices 0..photos-1).
  int photos = 3;
  // Only this index (-1 = all of 0..photos-1).
  int index = -1;
  std::vector<BenchmarkSplit> splits = {BenchmarkSplit::kTune, BenchmarkSplit::kHeldOut};
  // The mixed family's effects left out (DrawBenchmarkPhoto); other
  // families take none.
  std::vector<std::string> without;
  // A footprint with a vertex further off than this must be flagged, mm.
  double bad_mm = 0.5;
  ExtractionOptions extraction;
  // Report each photo's drawn parameters and figures through `progress`.
  bool verbose = false;
  // Report every stroke's errors and the extraction's reasons
  // (BenchmarkStrokeLine).
  bool per_stroke = false;
  // Folder for a close-up per footprint, found or missing (BenchmarkOverlay),
  // named <family>-<split>-<index>-stroke-<n>.png; "" = none.
  std::string dump_dir;
  std::function<void(const std::string&)> progress;

  void Check() const;
};

struct FamilySummary {
  std::string family;
  BenchmarkSplit split = BenchmarkSplit::kTune;
  int photos = 0;
  TruthComparisonSummary figures;

  // "ink held-out: 3 photos, 150/150 found, ..."
  std::string BriefReport() const;
};

// Measures the family's photos, one summary per split (in options' order).
std::vector<FamilySummary> RunBenchmarkFamily(const std::string& family,
                                              const FamilyRunOptions& options);

// The figures as a table, one row per family and split: vertex error
// median, p95, max (mm), found %, unflagged %, silent (unflagged footprints
// over bad_mm).
std::string FormatFamilyTable(const std::vector<FamilySummary>& summaries);

}  // namespace brushlab
