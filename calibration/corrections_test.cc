// Manual corrections on footprints whose construction is computed by hand: a
// hexagonal outline (tip (0, -6), bottom (0, 6), sides at u = -2 and 2
// between v = -3 and 3), so that every recomputed vertex has a known value.

#include "calibration/corrections.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "datasets/error.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using test::ErrorOf;
using ::testing::HasSubstr;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const std::vector<Point2> kHexagon = {{0, -6}, {-2, -3}, {-2, 3}, {0, 6}, {2, 3}, {2, -3}};
// Its vertices: cross lines at v = -3, 0, 3.
const FootprintVertices kHexagonVertices = {
    Point2{0, -6}, Point2{-2, -3}, Point2{-2, 0}, Point2{-2, 3},
    Point2{0, 6},  Point2{2, 3},   Point2{2, 0},  Point2{2, -3}};

// Three strokes: 0 and 1 the hexagon, 2 missing (no footprint, no outline).
struct Fixture {
  AutoFootprints automatic;
  std::vector<std::vector<Point2>> outlines{kHexagon, kHexagon, {}};
  Fixture() {
    for (int s = 0; s < 3; ++s) {
      for (const Point2& p : kHexagonVertices) {
        automatic.vertices_mm.push_back(s == 2 ? kNaN : p.u);
        automatic.vertices_mm.push_back(s == 2 ? kNaN : p.v);
      }
      automatic.quality.push_back(s == 2 ? kNaN : 1.0);
      automatic.flags.push_back(s == 2 ? 1u : 0u);
    }
  }
};

Point2 VertexOf(const FinalFootprints& f, int stroke, int vertex) {
  const std::size_t i = static_cast<std::size_t>((stroke * 8 + vertex - 1) * 2);
  return {f.vertices_mm[i], f.vertices_mm[i + 1]};
}

CorrectionRecord Entry(int stroke, int vertex, double u = kNaN, double v = kNaN) {
  CorrectionRecord r;
  r.stroke = stroke;
  r.vertex = vertex;
  r.new_u_mm = u;
  r.new_v_mm = v;
  return r;
}

#define EXPECT_POINT(p, eu, ev)        \
  do {                                 \
    EXPECT_NEAR((p).u, (eu), 1e-12);   \
    EXPECT_NEAR((p).v, (ev), 1e-12);   \
  } while (0)

TEST(BuildFinalFootprints, WithoutCorrectionsTheyAreTheAutomaticOnes) {
  const Fixture x;
  const FinalFootprints f = BuildFinalFootprints(x.automatic, x.outlines, {});
  ASSERT_EQ(f.size(), 3u);
  EXPECT_EQ(f.source[0], FootprintSource::kAuto);
  EXPECT_EQ(f.source[1], FootprintSource::kAuto);
  EXPECT_EQ(f.source[2], FootprintSource::kMissing);
  for (int k = 1; k <= 8; ++k) EXPECT_POINT(VertexOf(f, 1, k), kHexagonVertices[k - 1].u, kHexagonVertices[k - 1].v);
}

TEST(BuildFinalFootprints, AMovedTipRecomputesTheSidesFromTheOutline) {
  const Fixture x;
  const FinalFootprints f = BuildFinalFootprints(x.automatic, x.outlines, {Entry(0, 1, 0.0, -4.0)});
  EXPECT_EQ(f.source[0], FootprintSource::kCorrected);
  // Centre line (0, -4)..(0, 6): cross lines at v = -1.5, 1, 3.5; the last
  // meets the edges (-2, 3)-(0, 6) and (2, 3)-(0, 6) at u = -/+ 5/3.
  EXPECT_POINT(VertexOf(f, 0, 1), 0, -4);
  EXPECT_POINT(VertexOf(f, 0, 2), -2, -1.5);
  EXPECT_POINT(VertexOf(f, 0, 3), -2, 1);
  EXPECT_POINT(VertexOf(f, 0, 4), -5.0 / 3.0, 3.5);
  EXPECT_POINT(VertexOf(f, 0, 5), 0, 6);
  EXPECT_POINT(VertexOf(f, 0, 6), 5.0 / 3.0, 3.5);
  EXPECT_POINT(VertexOf(f, 0, 7), 2, 1);
  EXPECT_POINT(VertexOf(f, 0, 8), 2, -1.5);
  // The other strokes are untouched.
  EXPECT_EQ(f.source[1], FootprintSource::kAuto);
  EXPECT_POINT(VertexOf(f, 1, 1), 0, -6);
}

TEST(BuildFinalFootprints, AnotherVertexMovesAloneAndAnUndoRestoresIt) {
  const Fixture x;
  std::vector<CorrectionRecord> log = {Entry(1, 3, -2.5, 0.5)};
  FinalFootprints f = BuildFinalFootprints(x.automatic, x.outlines, log);
  EXPECT_EQ(f.source[1], FootprintSource::kCorrected);
  EXPECT_POINT(VertexOf(f, 1, 3), -2.5, 0.5);
  for (int k : {1, 2, 4, 5, 6, 7, 8}) {
    EXPECT_POINT(VertexOf(f, 1, k), kHexagonVertices[k - 1].u, kHexagonVertices[k - 1].v);
  }
  // A tip moved after it keeps the moved vertex 3 (the latest of each wins).
  log.push_back(Entry(1, 1, 0.0, -4.0));
  f = BuildFinalFootprints(x.automatic, x.outlines, log);
  EXPECT_POINT(VertexOf(f, 1, 3), -2.5, 0.5);
  EXPECT_POINT(VertexOf(f, 1, 2), -2, -1.5);
  // Undoing both: the automatic footprint again.
  log.push_back(Entry(1, 3));
  log.push_back(Entry(1, 1));
  f = BuildFinalFootprints(x.automatic, x.outlines, log);
  for (int k = 1; k <= 8; ++k) {
    EXPECT_POINT(VertexOf(f, 1, k), kHexagonVertices[k - 1].u, kHexagonVertices[k - 1].v);
  }
}

TEST(BuildFinalFootprints, VerdictsRejectAndClear) {
  const Fixture x;
  std::vector<CorrectionRecord> log = {Entry(0, kCodeReject)};
  FinalFootprints f = BuildFinalFootprints(x.automatic, x.outlines, log);
  EXPECT_EQ(f.source[0], FootprintSource::kRejected);
  EXPECT_TRUE(std::isnan(VertexOf(f, 0, 1).u));
  EXPECT_TRUE(std::isnan(VertexOf(f, 0, 8).v));
  // Accepting or flagging it withdraws the rejection, as a clear does.
  for (int code : {kCodeAccept, kCodeFlag, kCodeClearVerdict}) {
    std::vector<CorrectionRecord> then = log;
    then.push_back(Entry(0, code));
    f = BuildFinalFootprints(x.automatic, x.outlines, then);
    EXPECT_EQ(f.source[0], FootprintSource::kAuto) << code;
    EXPECT_POINT(VertexOf(f, 0, 5), 0, 6);
  }
  // A stroke the footprints do not have is skipped.
  f = BuildFinalFootprints(x.automatic, x.outlines, {Entry(7, kCodeReject), Entry(-1, 1, 0, 0)});
  EXPECT_EQ(f.source[0], FootprintSource::kAuto);
}

TEST(BuildFinalFootprints, AMissingFootprintIsCorrectedOnlyWhenComplete) {
  const Fixture x;
  std::vector<CorrectionRecord> log;
  for (int k = 1; k <= 7; ++k) log.push_back(Entry(2, k, kHexagonVertices[k - 1].u, kHexagonVertices[k - 1].v));
  EXPECT_EQ(BuildFinalFootprints(x.automatic, x.outlines, log).source[2], FootprintSource::kMissing);
  log.push_back(Entry(2, 8, 2, -3));
  const FinalFootprints f = BuildFinalFootprints(x.automatic, x.outlines, log);
  EXPECT_EQ(f.source[2], FootprintSource::kCorrected);
  EXPECT_POINT(VertexOf(f, 2, 8), 2, -3);
}

std::vector<CorrectionRecord> Resolve(const Fixture& x, const std::vector<Correction>& corrections) {
  return ResolveCorrections(x.automatic, x.outlines, {}, corrections, "ann", 10.0, "2026-01-01T00:00:00Z");
}

Correction Move(int stroke, int vertex, double u, double v) {
  Correction c;
  c.stroke = stroke;
  c.vertex = vertex;
  c.u_mm = u;
  c.v_mm = v;
  c.origin = "fix.csv line 2";
  return c;
}

TEST(ResolveCorrections, RecordsTheOldVertexWhoAndWhen) {
  const Fixture x;
  Correction tip = Move(0, 1, 0.5, -5.5);
  tip.note = "tip moved";
  const auto records = Resolve(x, {tip, Move(0, 3, -2.2, 0.1)});
  ASSERT_EQ(records.size(), 2u);
  EXPECT_EQ(records[0].old_u_mm, 0);
  EXPECT_EQ(records[0].old_v_mm, -6);
  EXPECT_EQ(records[0].new_v_mm, -5.5);
  EXPECT_EQ(records[0].operator_name, "ann");
  EXPECT_EQ(records[0].time_utc, "2026-01-01T00:00:00Z");
  EXPECT_EQ(records[0].note, "tip moved");
  // Vertex 3 as the moved tip left it: centre line (0.5, -5.5)..(0, 6), half
  // way at v = 0.25 on the left side u = -2.
  EXPECT_NEAR(records[1].old_u_mm, -2, 1e-12);
  EXPECT_NEAR(records[1].old_v_mm, 0.25, 1e-12);
}

TEST(ResolveCorrections, BadCorrectionsAreRefusedNamingTheirOrigin) {
  const Fixture x;
  EXPECT_THAT(ErrorOf([&] { Resolve(x, {Move(3, 1, 0, 0)}); }),
              HasSubstr("fix.csv line 2: unknown stroke 3 (the session has 3 strokes, 0..2)"));
  EXPECT_THAT(ErrorOf([&] { Resolve(x, {Move(0, -4, 0, 0)}); }),
              HasSubstr("fix.csv line 2: vertex -4 is neither 1..8 nor a verdict code"));
  // 10 mm from the nearest outline point (2, 3) and vertex is the limit.
  EXPECT_NO_THROW(Resolve(x, {Move(0, 7, 12, 3)}));
  EXPECT_THAT(ErrorOf([&] { Resolve(x, {Move(0, 7, 12.01, 3)}); }), HasSubstr("outside the stroke"));
  EXPECT_THAT(ErrorOf([&] { Resolve(x, {Move(0, 1, 0, 6.5)}); }),
              HasSubstr("stroke 0: the tip (vertex 1) must have a smaller v than the bottom (vertex 5)"));
  EXPECT_THAT(ErrorOf([&] { Resolve(x, {Move(2, 3, -2, 0)}); }),
              HasSubstr("stroke 2 has no automatic footprint or outline; give all 8 vertices"));
  std::vector<Correction> all_eight;
  for (int k = 1; k <= 8; ++k) all_eight.push_back(Move(2, k, kHexagonVertices[k - 1].u, kHexagonVertices[k - 1].v));
  EXPECT_EQ(Resolve(x, all_eight).size(), 8u);
}

TEST(ReadCorrectionsCsv, ReadsWhatSpreadsheetsWrite) {
  test::TempDir dir;
  const std::string path = dir.File("fix.csv");
  std::ofstream(path) << "\xEF\xBB\xBFnote,stroke,vertex,u_mm,v_mm\r\n"
                      << "# a comment\n"
                      << "\n"
                      << "\"tip, moved \"\"by hand\"\"\",4,1, 0.25 ,-3.5\r\n"
                      << "bad photo,7,0,,\n";
  const std::vector<Correction> c = ReadCorrectionsCsv(path);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0].stroke, 4);
  EXPECT_EQ(c[0].vertex, 1);
  EXPECT_EQ(c[0].u_mm, 0.25);
  EXPECT_EQ(c[0].v_mm, -3.5);
  EXPECT_EQ(c[0].note, "tip, moved \"by hand\"");
  EXPECT_EQ(c[0].origin, path + " line 4");
  EXPECT_EQ(c[1].vertex, 0);
  EXPECT_TRUE(std::isnan(c[1].u_mm));
  EXPECT_EQ(c[1].note, "bad photo");
}

TEST(ReadCorrectionsCsv, BadLinesAreNamedByLine) {
  test::TempDir dir;
  const std::string path = dir.File("fix.csv");
  const auto error = [&](const std::string& text) {
    std::ofstream(path) << text;
    return ErrorOf([&] { ReadCorrectionsCsv(path); });
  };
  EXPECT_THAT(error("stroke,vertex,u_mm\n"), HasSubstr("fix.csv line 1: the header lacks column 'v_mm'"));
  EXPECT_THAT(error(""), HasSubstr("fix.csv: empty corrections file"));
  EXPECT_THAT(error("stroke,vertex,u_mm,v_mm\n1,1,0,0\n1.5,1,0,0\n"),
              HasSubstr("fix.csv line 3: stroke '1.5' is not a stroke number"));
  EXPECT_THAT(error("stroke,vertex,u_mm,v_mm\n1e10,1,0,0\n"), HasSubstr("stroke '1e10' is not a stroke number"));
  EXPECT_THAT(error("stroke,vertex,u_mm,v_mm\n1,9,0,0\n"), HasSubstr("line 2: vertex must be 1..8"));
  EXPECT_THAT(error("stroke,vertex,u_mm,v_mm\n1,2,nan,0\n"), HasSubstr("line 2: u_mm 'nan' is not a finite number"));
  EXPECT_THAT(error("stroke,vertex,u_mm,v_mm\n1,2,0\n"), HasSubstr("line 2: no value for column 'v_mm'"));
  EXPECT_THAT(ErrorOf([&] { ReadCorrectionsCsv(dir.File("none.csv")); }),
              HasSubstr("none.csv: cannot open the corrections file"));
}

TEST(CorrectionRecords, RoundTripThroughTheJournalsPayload) {
  CorrectionRecord r = Entry(5, 3, 1.25, -0.5);
  r.old_u_mm = -2;
  r.old_v_mm = 0;
  r.operator_name = "ann";
  r.time_utc = "2026-01-01T00:00:00Z";
  r.note = "ünïcode, \"quoted\"";
  const CorrectionRecord verdict = Entry(6, kCodeReject);
  const auto back = DecodeCorrectionRecords(EncodeCorrectionRecords({r, verdict}));
  ASSERT_EQ(back.size(), 2u);
  EXPECT_EQ(back[0].stroke, 5);
  EXPECT_EQ(back[0].vertex, 3);
  EXPECT_EQ(back[0].old_u_mm, -2);
  EXPECT_EQ(back[0].new_u_mm, 1.25);
  EXPECT_EQ(back[0].new_v_mm, -0.5);
  EXPECT_EQ(back[0].note, r.note);
  EXPECT_EQ(back[1].vertex, kCodeReject);
  EXPECT_TRUE(std::isnan(back[1].new_u_mm));
  EXPECT_THAT(ErrorOf([] { DecodeCorrectionRecords("[{\"stroke\": 1}]"); }),
              HasSubstr("malformed correction records"));
  EXPECT_THAT(ErrorOf([] { DecodeCorrectionRecords("not json"); }), HasSubstr("malformed correction records"));
}

}  // namespace
}  // namespace brushlab
