#pragma once

// Manual corrections of automatic footprints, and the final footprints.
//
// An operator moves a vertex (u, v in the footprint frame, mm). Moving the
// tip (1) or the bottom (5) recomputes vertices 2-4 and 6-8 from the stored
// outline by the construction of datasets/footprint.h; moving another vertex
// moves that vertex alone. Vertex 0 rejects the stroke's footprint (it is
// not fitted). Every correction is appended to /footprints/corrections
// (never rewritten); /footprints/final is rebuilt from /footprints/auto, the
// outlines and the whole log, in log order, so that it can always be
// remade from what is stored.
//
// The review tool (brushlab review) writes the same log, with verdicts as
// vertex codes below 1 (see CorrectionCode) and a non-finite new (u, v) for
// a vertex that goes back to its automatic value (an undo).

#include <cstdint>
#include <string>
#include <vector>

#include "datasets/correction_log.h"
#include "datasets/footprint.h"
#include "datasets/h5.h"
#include "datasets/session.h"

namespace brushlab {

// Values of Correction::vertex other than the vertices 1..8. Every entry but
// a kCodeReject clears a rejection; the verdicts leave the vertices as they
// are.
enum CorrectionCode : int {
  kCodeReject = 0,        // no usable footprint
  kCodeAccept = -1,       // checked, good as it is
  kCodeFlag = -2,         // needs a second look (the note says why)
  kCodeClearVerdict = -3  // withdraws an accept, flag or rejection
};

struct Correction {
  int stroke = 0;
  // 1..8 (a non-finite u_mm or v_mm puts the vertex back to its automatic
  // value), or a CorrectionCode.
  int vertex = 0;
  double u_mm = 0.0;
  double v_mm = 0.0;
  std::string note;
  // Where it came from, for messages ("fix.csv line 3").
  std::string origin;
};

// Reads a corrections file: a header `stroke,vertex,u_mm,v_mm,note` (note
// optional), one correction per line. Throws brushlab::Error naming the file
// and line for a missing column, a bad number, a vertex outside 0..8.
std::vector<Correction> ReadCorrectionsCsv(const std::string& path);

// The outline of each stroke (empty where none), from /footprints/auto/outlines.
std::vector<std::vector<Point2>> ReadOutlines(const h5::Group& root, std::size_t num_strokes);
void WriteOutlines(const h5::Group& root, const std::vector<std::vector<Point2>>& outlines);

std::vector<CorrectionRecord> ReadCorrectionLog(const h5::Group& root);

// The final footprints from the automatic ones, the outlines and the log.
FinalFootprints BuildFinalFootprints(const AutoFootprints& automatic,
                                     const std::vector<std::vector<Point2>>& outlines,
                                     const std::vector<CorrectionRecord>& log);

struct CorrectionSummary {
  int applied = 0;
  int rejected_strokes = 0;
  int corrected_strokes = 0;
  std::string BriefReport() const;
};

// Checks every correction (known stroke, a vertex 1..8 or CorrectionCode, a
// footprint or outline to correct,
// the new vertex within `max_distance_mm` of the stroke's footprint, tip
// before bottom), then appends them to the log with `operator_name` and the
// current time and rebuilds /footprints/final. Throws brushlab::Error naming
// the correction's origin before anything is written.
CorrectionSummary ApplyCorrections(const h5::Group& root, const std::vector<Correction>& corrections,
                                   const std::string& operator_name, double max_distance_mm = 10.0);

// The log entries that `corrections` add to `log`, checked as
// ApplyCorrections checks them (same errors), stamped with `operator_name`
// and `time_utc`. Writes nothing.
std::vector<CorrectionRecord> ResolveCorrections(const AutoFootprints& automatic,
                                                 const std::vector<std::vector<Point2>>& outlines,
                                                 const std::vector<CorrectionRecord>& log,
                                                 const std::vector<Correction>& corrections,
                                                 const std::string& operator_name,
                                                 double max_distance_mm, const std::string& time_utc);

// Appends resolved entries to the log and rebuilds /footprints/final.
void AppendCorrectionRecords(const h5::Group& root, const std::vector<CorrectionRecord>& records);

// The review saves its edits through the session's journal (see
// SessionWriter::Journal): one record of this kind per edit, holding the
// resolved log entries; folding it in is AppendCorrectionRecords. Any
// program linking this module can fold such records in.
inline constexpr char kCorrectionJournalKind[] = "corrections";
std::string EncodeCorrectionRecords(const std::vector<CorrectionRecord>& records);
// Throws brushlab::Error for a payload that is not EncodeCorrectionRecords'.
std::vector<CorrectionRecord> DecodeCorrectionRecords(const std::string& payload);
// Journals `records` (durable on return); returns the record's sequence.
std::int64_t JournalCorrectionRecords(SessionWriter& writer, const std::vector<CorrectionRecord>& records);

// Rebuilds /footprints/final from what the file holds.
void RebuildFinalFootprints(const h5::Group& root);

}  // namespace brushlab
