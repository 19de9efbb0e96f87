#pragma once

// What a person wants to see first about a file (`brushlab dataset info`):
// for a session its grid, sheets, which stages are done and the counts; for a
// model its orders, training set and fit figures; for a plan its text,
// model, strokes and check figures.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "datasets/model_file.h"
#include "datasets/plan_records.h"
#include "datasets/schema.h"
#include "datasets/session.h"

namespace brushlab {

struct SessionSummary {
  std::string file;
  std::int64_t schema_version = 0;
  std::string content_sha256;
  std::string modified_utc;
  SessionMetadata metadata;
  Grid grid;
  // Rows of /plan/strokes, and of them the registration marks (role
  // `registration`): the rest are the grid's footprints.
  std::size_t strokes = 0;
  std::size_t registration_marks = 0;
  std::vector<SheetPlan> sheets;  // without markers' detail needed
  // Acquisition runs: strokes completed and interrupted, runs, last outcome.
  bool acquired = false;
  std::size_t strokes_completed = 0;
  std::size_t strokes_interrupted = 0;
  std::size_t runs = 0;
  std::string last_run_outcome;
  std::size_t photos = 0;
  // Sheets with at least one photo / with a top view.
  std::size_t sheets_photographed = 0;
  std::size_t sheets_rectified = 0;
  // Automatic footprints: whether extracted, found (finite), flagged; the
  // grid's only (this and the final footprints' counts).
  bool auto_extracted = false;
  std::size_t auto_found = 0;
  std::size_t auto_flagged = 0;
  // Final footprints by source.
  bool final_built = false;
  std::size_t final_auto = 0;
  std::size_t final_corrected = 0;
  std::size_t final_rejected = 0;
  std::size_t final_missing = 0;
  // Saved review edits in the session's journal not folded into the file.
  std::size_t journal_unfolded = 0;
};

SessionSummary SummarizeSession(const std::string& path);
std::string FormatSessionSummary(const SessionSummary& summary);

std::string FormatModelSummary(const std::string& path, const ModelFileData& model);

// A plan file (brushlab.plan), read as the schema has it (the planner's own
// reader is planner/plan_file.h).
struct PlanSummary {
  std::string file;
  std::int64_t schema_version = 0;
  std::string plan_id;
  std::string created_utc;
  std::string text;
  std::string character_source;
  std::string method;
  std::string model_file;
  std::string model_id;
  std::size_t characters = 0;
  std::size_t strokes = 0;
  std::size_t samples = 0;
  std::int64_t samples_out_of_range = 0;
  // The planner's options as /options holds them (name = value), and the
  // corner pauses: samples with /strokes/<k>/dwell_s > 0 and their seconds.
  std::vector<std::pair<std::string, double>> options;
  std::size_t pauses = 0;
  double pause_s = 0.0;
  std::vector<PlanFiguresRecord> figures;
  std::size_t program_lines = 0;
  bool has_sheet = false;
  double sheet_width_mm = 0.0;
  double sheet_height_mm = 0.0;
  // The record of writing it on a robot, if any.
  std::optional<AcquisitionRecord> writing;
};

PlanSummary SummarizePlan(const std::string& path);

// The gestures a plan was made with, from its options (corner_turn,
// hook_flick_mm, corner_pause_s, vary_inclination, max_inclination_deg) and
// its pauses: "corner lift, no hook flick, corner pause 0.5 s at 12 samples
// (6.0 s), no inclination gesture"; "not recorded" for a plan
// without these options.
std::string FormatPlanGestures(const std::vector<std::pair<std::string, double>>& options,
                               std::size_t pauses, double pause_s);
std::string FormatPlanSummary(const PlanSummary& summary);

// Summarises any brushlab file, whatever its kind.
std::string DescribeFile(const std::string& path);

}  // namespace brushlab
