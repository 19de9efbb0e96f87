#pragma once

// What the ink does in the paper after the brush left it, applied to the
// sheet's ink raster (sheet_renderer.cc: 8-bit brightness, paper 255) before
// the markers are printed on it (BrushInk, brush_profile.h):
//  - feathering: ink wicks into the fibres around every mark; the paper next
//    to it darkens by about halo_darkening and clears over halo_mm, as the
//    mark's mask diffuses (a Gaussian of halo_mm / 2: 5 % left at halo_mm).
//    Only paper pixels change, so the mark keeps its own edge;
//  - mottled drying: where the dwell darkened the body (pixels darker than
//    the body level), the darkening varies by dwell_mottle (relative
//    standard deviation) in patches of about mottle_scale_mm.

#include <cstdint>

#include <opencv2/core.hpp>

#include "acquisition/virtual/brush_profile.h"

namespace brushlab {

// `raster`: CV_8UC1, `px_per_mm` of the sheet per pixel; `body_level` the
// stroke body's brightness in it. Deterministic for a given seed; nothing
// changes when halo_mm, halo_darkening and dwell_mottle are 0.
void ApplyInkEffects(const BrushInk& ink, double px_per_mm, std::uint8_t body_level,
                     std::uint64_t seed, cv::Mat* raster);

}  // namespace brushlab
