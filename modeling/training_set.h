#pragma once

// The training set of a model fit, read from session files: each session's
// final footprints (/footprints/final; sources `auto` and `corrected` are
// used, `rejected` and `missing` are not) with the plan's pressure and
// inclination of each stroke (/plan/strokes). Reads no images, so that an
// archive of thousands of sessions refits quickly.

#include <functional>
#include <string>
#include <vector>

#include "datasets/model_file.h"
#include "datasets/session.h"
#include "modeling/footprint_model.h"

namespace brushlab {

// Session files named by `inputs`: a file stands for itself; a folder for
// every brushlab session file under it (recursively, by their `schema`
// attribute, in path order; model files and other files are skipped).
// Throws brushlab::Error for a name that does not exist, a folder with no
// session file, or no input at all.
std::vector<std::string> ExpandSessionPaths(const std::vector<std::string>& inputs);

struct TrainingSetOptions {
  // A session whose `brush` differs from the first session's is an error
  // (otherwise a warning).
  bool strict_brush = false;
  // A session whose grid (/plan/grid) differs from the first session's is
  // an error. Otherwise the sessions are pooled with a warning: the model is
  // a function of (d, θ), so footprints from any grid inform it, but the
  // reader should know (the fit report shows each grid).
  bool strict_grid = false;
  // Fit on a session whose data no longer match its content_sha256 (changed
  // outside brushlab) instead of refusing it; the model records it.
  bool accept_changed_content = false;
  // Fold a session's saved review edits that its journal holds but the file
  // does not yet (a review server killed or running) into the file before
  // reading it (takes the session's write lock for that); false refuses
  // such a session.
  bool fold_journals = true;

  void Check() const {}
};

struct TrainingSet {
  FootprintData data;  // session = index into sessions
  std::vector<TrainingSession> sessions;
  // The plan's grid of each session (parallel to sessions).
  std::vector<Grid> grids;
  // The brush of the first session.
  std::string brush;
  // Problems that do not stop the fit (mixed brushes, mixed grids), one
  // line each.
  std::vector<std::string> warnings;
  // One line per session read although its data did not match its
  // content_sha256 (accept_changed_content); empty when none.
  std::vector<std::string> changed_content_accepted;
  // Sessions whose journal was folded in before they were read.
  std::vector<std::string> folded_journals;
  std::int64_t rejected = 0;
  std::int64_t missing = 0;

  // True when some session's grid differs from the first session's.
  bool GridsDiffer() const;
};

// "10 inclinations 5..50 deg x 15 pressures 1..15 mm".
std::string DescribeGrid(const Grid& grid);

// Called after each session is read: (sessions done, sessions in all, path).
using TrainingProgress = std::function<void(std::size_t, std::size_t, const std::string&)>;

// Throws brushlab::Error naming the file (and HDF5 path, stroke) for: a file
// that is not a session or is of a newer schema version, a session without
// /footprints/final, a session whose footprints are all rejected or missing,
// a non-finite vertex of a used footprint or a non-finite plan value.
TrainingSet ReadTrainingSet(const std::vector<std::string>& paths,
                            const TrainingSetOptions& options = TrainingSetOptions(),
                            const TrainingProgress& progress = nullptr);

}  // namespace brushlab
