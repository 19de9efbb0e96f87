#pragma once

// The state behind the review page (brushlab review): one session's
// footprints, outlines, correction log and top views, and the edits an
// operator makes. Every edit is one crash-safe commit through the correction
// log of calibration/corrections.h (the code `brushlab correct` runs), so
// the page never holds anything the file does not.
//
// Concurrency: each footprint has a revision, the number of rows the log
// holds for its stroke. An edit names the revision it was made on; one made
// on an older revision is refused with ReviewConflict and nothing is written.
// The session's write lock is held for the object's lifetime, so no other
// writer can change the file under it.
//
// Frames (DESIGN.md): vertices and outlines in the footprint frame (u, v) in
// mm; the sheet frame in mm. JSON is produced and parsed here so that the
// server (review_server.h) only routes requests.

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

  // Every footprint's summary, the sheets, the counts (JSON).
  std::string SessionJson() const;
  // One footprint with its outline, close-up geometry, model prediction and
  // correction history (JSON). Throws ReviewNotFound.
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

  const std::string& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace brushlab
