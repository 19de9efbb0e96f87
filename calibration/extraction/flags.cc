#include "calibration/extraction/flags.h"

#include <iomanip>
#include <limits>
#include <sstream>

namespace brushlab::extraction {

std::string Figure(double x) {
  std::ostringstream out;
  out << std::setprecision(3) << x;
  return out.str();
}

void FlagCollector::Raise(std::uint32_t bit, const std::string& why) {
  bits_ |= bit;
  if (!why_.empty()) why_ += "; ";
  why_ += why;
}

void FlagCollector::Missing(std::uint32_t more, const std::string& why) { Raise(kFlagMissing | more, why); }

FootprintExtraction FlagCollector::Close(FootprintExtraction e) const {
  e.flags = bits_;
  e.why = why_;
  if (missing()) {
    constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    e.found = false;
    e.outline.clear();
    for (Point2& p : e.vertices) p = {kNaN, kNaN};
    e.quality = kNaN;
  }
  return e;
}

}  // namespace brushlab::extraction
