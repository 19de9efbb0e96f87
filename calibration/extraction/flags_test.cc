#include "calibration/extraction/flags.h"

#include <cmath>

#include <gtest/gtest.h>


namespace brushlab::extraction {
namespace {

TEST(FlagCollector, RaisesBitsAndJoinsTheirReasons) {
  FlagCollector flags;
  flags.Raise(kFlagLowContrast, "edge standard error " + Figure(0.04567) + " mm");
  flags.Raise(kFlagTouchesOtherInk, "ink runs on");
  EXPECT_FALSE(flags.missing());
  EXPECT_EQ(flags.bits(), kFlagLowContrast | kFlagTouchesOtherInk);
  EXPECT_EQ(flags.why(), "edge standard error 0.0457 mm; ink runs on");
  FootprintExtraction e;
  e.found = true;
  e.quality = 0.9;
  e.outline = {{0, 0}, {1, 0}, {0, 1}};
  const FootprintExtraction closed = flags.Close(e);
  EXPECT_TRUE(closed.found);
  EXPECT_EQ(closed.flags, flags.bits());
  EXPECT_EQ(closed.why, flags.why());
  EXPECT_EQ(closed.outline.size(), 3u);
}

TEST(FlagCollector, MissingClearsTheFootprintButKeepsTheFigures) {
  FlagCollector flags;
  flags.Raise(kFlagReferenceNotFound, "no reference line");
  flags.Missing(kFlagIrregularOutline, "edges found at too few outline points");
  EXPECT_TRUE(flags.missing());
  EXPECT_EQ(flags.bits(), kFlagReferenceNotFound | kFlagIrregularOutline | kFlagMissing);
  FootprintExtraction e;
  e.found = true;
  e.quality = 0.9;
  e.contrast_snr = 12.0;
  e.outline = {{0, 0}, {1, 0}, {0, 1}};
  for (Point2& q : e.vertices) q = {1, 2};
  const FootprintExtraction closed = flags.Close(e);
  EXPECT_FALSE(closed.found);
  EXPECT_TRUE(closed.outline.empty());
  EXPECT_TRUE(std::isnan(closed.quality));
  for (const Point2& q : closed.vertices) EXPECT_TRUE(std::isnan(q.u) && std::isnan(q.v));
  EXPECT_EQ(closed.contrast_snr, 12.0);
  EXPECT_EQ(closed.why, "no reference line; edges found at too few outline points");
  EXPECT_EQ(FootprintFlagsToString(closed.flags), "missing|reference_not_found|irregular_outline");
}

TEST(FlagCollector, DoubtStaysOnceRaised) {
  FlagCollector flags;
  flags.Doubt(false);
  EXPECT_FALSE(flags.doubtful());
  flags.Doubt(true);
  flags.Doubt(false);
  EXPECT_TRUE(flags.doubtful());
  EXPECT_FALSE(flags.missing());
}

}  // namespace
}  // namespace brushlab::extraction
