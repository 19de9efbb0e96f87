#include "calibration/extraction/extraction_options.h"

#include "datasets/error.h"

namespace brushlab {
namespace {

// Throws naming the option and the constraint it violates.
void Require(bool ok, const std::string& option, const std::string& constraint) {
  if (!ok) throw Error("ExtractionOptions: " + option + " must be " + constraint);
}

}  // namespace

void PatchOptions::Check() const {
  Require(reference_margin_mm >= 0, "patch.reference_margin_mm", ">= 0");
  Require(start_margin_mm >= 0, "patch.start_margin_mm", ">= 0");
  Require(lighting_start_percent >= 0 && lighting_start_percent < 100, "patch.lighting_start_percent",
          "in [0, 100)");
  Require(lighting_inlier_band > 0 && lighting_inlier_band < 1, "patch.lighting_inlier_band", "in (0, 1)");
  Require(lighting_passes >= 1, "patch.lighting_passes", ">= 1");
}

}  // namespace brushlab
