#pragma once

// A character from an image of calligraphy (a scan or a photo taken from
// above): binarised (Otsu's threshold unless given), its skeleton
// (Zhang-Suen, planner/thinning.h), the skeleton split into paths
// between end points and junctions, each path a stroke whose widths come
// from the distance transform of the ink.
//
// Order and orientation (the rule of thumb of stroke order): a path runs
// from its left end to its right end when it is more horizontal than
// vertical (|Δx| > |Δy| between its ends), otherwise from its upper end to
// its lower end; paths are written by their start, top to bottom, and
// left to right among starts within 5 % of the image's height. Skeleton
// spurs (free-ended paths shorter than `min_path_px` or than 1.2 times the
// ink's width where they leave the skeleton) are dropped, and two paths
// that then meet alone are joined. A stroke's region is the ink blob it
// lies in: its outer contour with the contours of the holes inside it (the
// counters of 口, 日, 国; OpenCV's two-level contour hierarchy), each put
// half a pixel out onto the ink's edge.
//
// Coordinates: the image is scaled so that its longer side spans the em
// box (1024 units, character.h) and centred in it, y flipped to point up.

#include <string>

#include "datasets/session.h"
#include "planner/character.h"

namespace brushlab {

struct ImageInputOptions {
  // Ink is darker than this grey level (0..255); < 0 = Otsu's threshold.
  double threshold = -1.0;
  // Skeleton paths shorter than this that end freely are spurs, px.
  double min_path_px = 12.0;
  // Ink blobs smaller than this are specks and ignored, px^2.
  double min_blob_px2 = 30.0;
  // The contours are simplified (Douglas-Peucker) to within this much of the
  // pixel staircase: fewer vertices make the planner's inside tests cheaper,
  // px, >= 0 (0 = keep every corner of the staircase).
  double outline_tolerance_px = 0.5;

  void Check() const;
};

// Throws brushlab::Error naming the file: it cannot be read, it has no
// ink, or the ink touches the image's border (the character may be cut).
Character LoadCharacterImage(const std::string& path, const ImageInputOptions& options = {});

// The same from an 8-bit grey image in memory (one channel); `source` names
// it in errors and in the character, `name` is the character's name.
Character CharacterFromGrey(const Image8& grey, const std::string& name, const std::string& source,
                            const ImageInputOptions& options = {});

}  // namespace brushlab
