#pragma once

// The fiducial-marker dictionaries a plan may name (OpenCV aruco's
// predefined ones), in one table for the planner of sheets, the renderer that
// prints them and the calibration that detects them. OpenCV's own headers
// stay out of here: `opencv_id` is the value of cv::aruco's
// PREDEFINED_DICTIONARY_NAME, checked against OpenCV where it is used.

#include <string>

namespace brushlab {

struct MarkerDictionary {
  const char* name;  // "DICT_4X4_50"
  int opencv_id;     // cv::aruco::DICT_4X4_50
  int size;          // markers in the dictionary
};

// Throws brushlab::Error for a name not in the table, with examples.
const MarkerDictionary& FindMarkerDictionary(const std::string& name);

}  // namespace brushlab
