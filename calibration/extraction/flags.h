#pragma once

// The one place the extraction's stages raise flags and say why, and the
// "missing" exit (internal to the calibration library).

#include <cstdint>
#include <string>

#include "calibration/footprint_extraction.h"

namespace brushlab::extraction {

// A figure as the operator reads it in `why`: 3 significant digits.
std::string Figure(double x);

class FlagCollector {
 public:
  // Raises `bit` (FootprintFlag) and appends `why`, in words and figures.
  void Raise(std::uint32_t bit, const std::string& why);
  // The footprint cannot be found: kFlagMissing with `more` and the reason.
  // The stage that calls it returns; ExtractOne stops at missing().
  void Missing(std::uint32_t more, const std::string& why);
  // A check failed so far beyond what a measurement survives (the outline
  // mostly a guess): the footprint is then given as missing, with the
  // reasons, not as vertices a model would be fitted to.
  void Doubt(bool far_beyond) { doubtful_ |= far_beyond; }

  bool missing() const { return (bits_ & kFlagMissing) != 0; }
  bool doubtful() const { return doubtful_; }
  std::uint32_t bits() const { return bits_; }
  const std::string& why() const { return why_; }

  // `e` with the flags and their reasons; a missing footprint has NaN
  // vertices and quality, no outline and found = false.
  FootprintExtraction Close(FootprintExtraction e) const;

 private:
  std::uint32_t bits_ = 0;
  std::string why_;
  bool doubtful_ = false;
};

}  // namespace brushlab::extraction
