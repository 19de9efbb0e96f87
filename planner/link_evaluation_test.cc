#include "planner/link_evaluation.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "datasets/error.h"
#include "tests/planned_glyph.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;

const StarvationRow& RowOf(const std::vector<StarvationRow>& rows, StreamingProtocol protocol) {
  for (const StarvationRow& r : rows) {
    if (r.protocol == protocol) return r;
  }
  throw Error("no row for " + StreamingProtocolToString(protocol));
}

// Behind a link without latency or baud limit, character counting keeps
// GRBL's planner as full as a filled planner: the brush's time on the paper
// is the filled run's (the same virtual machine's clock), never starved.
TEST(Starvation, AnIdealLinkCostsNothing) {
  test::TempDir dir;
  const PlanFileData plan = test::PlanGlyphFile(dir.File("plan.h5"));
  StarvationOptions options;
  options.feeds_mm_per_s = {60.0};
  options.latency_s = 0.0;
  options.baud = 0;
  options.protocols = {StreamingProtocol::kCharacterCounting};
  const std::vector<StarvationRow> rows = EvaluateStarvation(plan, options);
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].outcome, "completed");
  EXPECT_EQ(rows[0].stats.starved_moments, 0);
  EXPECT_GT(rows[0].PaperS(), 0.0);
  EXPECT_NEAR(rows[0].SlowedS(), 0.0, 1e-6 * rows[0].PaperS());
}

// GRBL's own account of its protocols: waiting for each `ok` leaves one
// line in flight, so at a link's latency the planner runs short and the
// brush slows or stands on the paper; character counting keeps the
// receive buffer full and costs less.
TEST(Starvation, WaitingForEachOkCostsMoreThanCharacterCounting) {
  test::TempDir dir;
  const PlanFileData plan = test::PlanGlyphFile(dir.File("plan.h5"));
  StarvationOptions options;
  options.feeds_mm_per_s = {60.0};
  options.latency_s = 0.02;
  const std::vector<StarvationRow> rows = EvaluateStarvation(plan, options);
  ASSERT_EQ(rows.size(), 2u);
  const StarvationRow& counting = RowOf(rows, StreamingProtocol::kCharacterCounting);
  const StarvationRow& waiting = RowOf(rows, StreamingProtocol::kSendResponse);
  EXPECT_EQ(counting.outcome, "completed");
  EXPECT_EQ(waiting.outcome, "completed");
  EXPECT_GT(waiting.SlowedS(), 0.0);
  EXPECT_GT(waiting.SlowedS(), counting.SlowedS());
  EXPECT_GE(waiting.stats.starved_moments, counting.stats.starved_moments);
  // Both wrote the same program: the same filled-planner reference.
  EXPECT_EQ(waiting.filled_paper_s, counting.filled_paper_s);

  const std::string table = FormatStarvationTable("plan.h5", plan, options);
  EXPECT_THAT(table, HasSubstr("20.00 ms latency each way"));
  EXPECT_EQ(std::count(table.begin(), table.end(), '\n'), 3 + 2) << table;
}

TEST(Starvation, BadOptionsAndOldPlansAreErrors) {
  StarvationOptions options;
  options.feeds_mm_per_s = {};
  EXPECT_EQ(test::ErrorOf([&] { options.Check(); }), "name at least one feed");
  options.feeds_mm_per_s = {0.0};
  EXPECT_EQ(test::ErrorOf([&] { options.Check(); }), "feeds must be > 0 mm/s");
  PlanFileData without_sheet;
  EXPECT_THAT(test::ErrorOf([&] { EvaluateStarvation(without_sheet, StarvationOptions()); }),
              HasSubstr("does not say where its sheet lies"));
}

// The sender's estimate at half-way against the virtual machine's own
// clock for the rest of a small grid's session: within a few per cent (the
// model predicts the machine's motion; the commits are what it cannot
// know).
TEST(TimeLeft, TheEstimateAtHalfWayMatchesTheVirtualClock) {
  test::TempDir dir;
  TimeLeftOptions options;
  options.grid.inclinations_deg = {10, 30};
  options.grid.pressures_mm = {2, 6, 10};
  options.work_dir = dir.File("work");
  const TimeLeftFigure figure = EvaluateTimeLeft(options);
  EXPECT_EQ(figure.strokes, MakeGridPlan(options.grid, LayoutOptions()).strokes.size());
  EXPECT_GT(figure.actual_s, 0.0);
  EXPECT_LT(figure.actual_s, figure.total_s + figure.all_commits_s);
  EXPECT_LT(std::abs(figure.Error()), 0.05) << figure.BriefReport();
}

// A kill -9 and a link drop of `brushlab acquire run` on a small grid,
// against the virtual robot's own count of what it drew: nothing completed
// is lost, nothing drawn twice, the file valid after each.
TEST(Interruptions, NeitherAKillNorADropLosesOrRedrawsAStroke) {
  test::TempDir dir;
  InterruptionOptions options;
  options.interruptions = 2;
  options.drop_fraction = 0.5;
  options.budget_min = 3.0;
  options.last_run_min = 3.0;
  options.grid.inclinations_deg = {10, 20, 30, 40};
  options.grid.pressures_mm = {2, 4, 6, 8, 10};
  options.brushlab_exe = BRUSHLAB_EXE;
  options.work_dir = dir.File("work");
  const InterruptionFigures figures = EvaluateInterruptions("", options);
  EXPECT_EQ(figures.job, "acquisition");
  EXPECT_FALSE(figures.budget_spent);
  EXPECT_EQ(figures.kills + figures.drops, 2) << figures.BriefReport();
  EXPECT_GE(figures.jobs, 1) << figures.BriefReport();
  EXPECT_EQ(figures.completed_lost, 0) << figures.BriefReport();
  EXPECT_EQ(figures.drawn_twice, 0) << figures.BriefReport();
  EXPECT_EQ(figures.unrecorded, 0) << figures.BriefReport();
  EXPECT_EQ(figures.invalid_files, 0) << figures.BriefReport();
  EXPECT_GT(figures.strokes_completed, 0) << figures.BriefReport();
}

TEST(Interruptions, BadOptionsAreErrors) {
  InterruptionOptions options;
  options.work_dir = "somewhere";
  EXPECT_EQ(test::ErrorOf([&] { options.Check(); }), "brushlab_exe is not set");
  options.brushlab_exe = "brushlab";
  options.drop_fraction = 1.5;
  EXPECT_EQ(test::ErrorOf([&] { options.Check(); }), "drop_fraction must be in [0, 1]");
}

}  // namespace
}  // namespace brushlab
