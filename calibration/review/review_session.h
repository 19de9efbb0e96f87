#pragma once

// The state behind the review page (brushlab review): one session's
// footprints, outlines, correction log and top views, and the edits an
// operator makes. Every edit goes to the correction log of
// calibration/corrections.h (the code `brushlab correct` runs): it is saved
// at once as one record of the session's write-ahead journal (durable when
// Edit returns, a few ms), and a committer thread folds the journal into the
// session file by crash-safe commits when edits pause (fold_idle_s, at the
// latest fold_max_delay_s) and on destruction. A journal left by a killed
// server is folded in by the next SessionWriter (any brushlab command that
// writes the session, or the next review), so the page never holds anything
// the file and its journal do not. Readers that only read the file (dataset
// info, h5py) see an edit once it is folded in.
//
// Concurrency: each footprint has a revision, the number of rows the log
// holds for its stroke, journaled rows included. An edit names the revision it was made on; one made
// on an older revision is refused with ReviewConflict and nothing is written.
// The session's write lock is held for the object's lifetime, so no other
// writer can change the file under it.
//
// Frames (docs/design.md): vertices and outlines in the footprint frame (u, v) in
// mm; the sheet frame in mm. JSON is produced and parsed here so that the
// server (review_server.h) only routes requests.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "datasets/error.h"

namespace brushlab {

// An edit made on a footprint revision that is no longer the latest.
class ReviewConflict : public Error {
 public:
  using Error::Error;
};

// A stroke or sheet that the session does not have.
class ReviewNotFound : public Error {
 public:
  using Error::Error;
};

struct ReviewSessionOptions {
  // Model file whose prediction at each stroke's (d, theta) is shown; empty
  // for none.
  std::string model_path;
  // Recorded as the operator of every correction.
  std::string operator_name = "operator";
  // Largest side of the downscaled sheet preview, px.
  int preview_max_px = 1600;
  // Resolution of a footprint's close-up crop, px/mm.
  double crop_px_per_mm = 40.0;
  // Margin of the close-up around the footprint, mm.
  double crop_margin_mm = 4.0;
  // Largest distance of a moved vertex from the footprint, mm (as
  // ApplyCorrections).
  double max_distance_mm = 10.0;
  // Open a session whose data no longer match its content hash (changed
  // outside brushlab) as it is, instead of refusing it (SessionWriterOptions).
  bool accept_changed_content = false;
  // The journal is folded into the file once no edit came for this long, s.
  double fold_idle_s = 0.5;
  // ... or at the latest this long after the first edit not yet folded, s.
  double fold_max_delay_s = 5.0;

  void Check() const;
};

class ReviewSession {
 public:
  // Opens the session and takes its write lock; throws brushlab::Error if
  // the file is not a session, another process writes it, or the model file
  // cannot be read. A session without automatic footprints opens (the page
  // says what to run first).
  ReviewSession(const std::string& session_path, const ReviewSessionOptions& options = {});
  ~ReviewSession();
  ReviewSession(const ReviewSession&) = delete;
  ReviewSession& operator=(const ReviewSession&) = delete;

  // Every footprint's summary, the sheets, the counts (JSON). The
  // footprints and counts are the grid's: registration marks (rows of
  // /plan/strokes with role `registration`) are counted apart
  // ("registration_marks"), neither listed nor editable.
  std::string SessionJson() const;
  // One footprint with its outline, close-up geometry, model prediction and
  // correction history (JSON). Throws ReviewNotFound, also for a mark.
  std::string FootprintJson(int stroke) const;

  // Applies an edit given as JSON and returns FootprintJson of the stroke.
  //   {"revision": R, "action": "move", "vertex": 1..8, "u_mm": U, "v_mm": V}
  //   {"revision": R, "action": "accept" | "reject" | "clear"}
  //   {"revision": R, "action": "flag", "note": "..."}
  //   {"revision": R, "action": "restore", "state": STATE}  (undo, redo)
  // STATE is a footprint's "state" member as FootprintJson gives it: the
  // vertices moved by hand and the verdict. "note" is optional everywhere.
  // Throws ReviewConflict for a stale revision, ReviewNotFound for an
  // unknown stroke, brushlab::Error for a malformed or refused edit (nothing
  // is written then).
  std::string Edit(int stroke, const std::string& request_json);

  // The sheet's rectified top view, downscaled (JPEG). Throws ReviewNotFound.
  std::vector<std::uint8_t> SheetPreviewJpeg(int sheet) const;
  // The close-up of a stroke in its footprint frame (PNG); its geometry is
  // FootprintJson's "crop". Throws ReviewNotFound.
  std::vector<std::uint8_t> CropPng(int stroke) const;

  // Folds the journaled edits into the session file now (the committer
  // does it on its own); throws brushlab::Error if the commit fails (the
  // edits stay saved in the journal).
  void FoldJournal();
  // Edits saved in the journal and not yet folded into the file.
  std::size_t UnfoldedEdits() const;

  const std::string& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace brushlab
