#pragma once

// The levels (internal to the calibration library): along the stroke body's
// centre line, the body's level behind the footprint's tip and the darker
// footprint's from the tip to the front, split at the tip (a step along the
// stroke, whatever the footprint's share of it: Otsu over the whole stroke
// fails when the footprint is small); the pixel noise and the contrast.

#include <vector>

#include <opencv2/core.hpp>

#include "calibration/extraction/common.h"
#include "calibration/extraction/flags.h"
#include "calibration/extraction/patch.h"
#include "calibration/extraction/stroke_body.h"
#include "calibration/footprint_extraction.h"

namespace brushlab::extraction {

// The body's run along its centre line (patch rows and columns).
struct CentreRun {
  int cu = 0;         // the centre line's column
  int band = 0;       // half-width of the band read about it, px
  int r_back = 0;     // the run's first and last body rows on the centre line
  int r_front = 0;
  int edge_rows = 0;  // rows left out at the run's ends and either side of the tip (the edges' blur)
  cv::Mat interior;   // CV_8U, the body eroded: pixels clear of its edges
  std::vector<double> along;    // band mean per row kept, from the back
  std::vector<int> along_rows;  // their rows
};

struct Levels {
  CentreRun run;
  int r_tip = 0;           // the row where the footprint begins on the centre line
  double body = kNaN;      // the body's reflectance behind the tip (median)
  double dwell = kNaN;     // the footprint's ahead of it
  double noise = kNaN;     // the body's spread about its level (robust sigma), with the ink's unevenness
  double pixel_noise = kNaN;  // the pixels' own noise (less their smoothed values)
  double contrast_snr = 0.0;  // (body - dwell) / pixel_noise
  double edge_se_mm = kNaN;   // standard error of one edge point on the footprint/body step
  double Step() const { return body - dwell; }
};

// The run, the tip and the levels. The tip: walking back from the front,
// the first peak of the darkening gradient along v at least half as strong
// as the strongest, which must stand out of the gradient's noise (a blurred
// step, sharp unlike the ink's slow unevenness); where none does, the
// run's best two-level breakpoint, darker ahead. Flags low_contrast when
// an edge point's standard error exceeds options.max_edge_se_mm. Missing
// without a run or a darker footprint.
Levels MeasureLevels(const Patch& patch, const StrokeBody& body, const BodySides& sides, const Blur& blur,
                     const ExtractionOptions& options, FlagCollector* flags);

}  // namespace brushlab::extraction
