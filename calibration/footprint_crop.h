#pragma once

// A close-up of one footprint cut from its sheet's rectified top view, in
// the footprint frame (docs/design.md): +v (the direction of travel) up, +u to
// the right, so that every footprint shows the same way round. The review
// tool's close-ups and the calibration report's thumbnails are both made
// here.

#include <cstdint>
#include <vector>

#include "datasets/footprint.h"
#include "datasets/session.h"

namespace brushlab {

// The footprint-frame rectangle a crop shows and its pixels: crop pixel
// (c, r) is centred at (u, v) = (u_min + c / px_per_mm, v_max - r /
// px_per_mm).
struct FootprintCropBox {
  double u_min = 0.0;
  double v_max = 0.0;
  double px_per_mm = 1.0;
  int width = 0;
  int height = 0;
};

struct FootprintCropOptions {
  // Paper shown beyond the footprint on every side, mm.
  double margin_mm = 4.0;
  // Resolution of the crop, px/mm (lowered to keep within max_pixels).
  double px_per_mm = 40.0;
  // Largest crop, pixels.
  double max_pixels = 1.5e6;

  void Check() const;
};

// The box around the finite points of `points` (an outline, vertices) plus
// the margin; without any, u -6..6 mm, v -10..4 mm (a mid-grid footprint's
// size around the dwell position).
FootprintCropBox FootprintCropBoxAround(const std::vector<Point2>& points,
                                        const FootprintCropOptions& options = {});

// The crop of `view` (sheet `sheet_height_mm` high) for the footprint whose
// frame has its origin at (origin_x_mm, origin_y_mm) on the sheet and +v
// along direction_deg: bilinear, grey 128 outside the view; as many
// channels as the view.
Image8 CropTopView(const TopView& view, double sheet_height_mm, double origin_x_mm,
                   double origin_y_mm, double direction_deg, const FootprintCropBox& box);

}  // namespace brushlab
