// The dictionaries a plan may name against OpenCV's aruco module itself: the
// id is OpenCV's enum value and the size the number of markers OpenCV holds.

#include "datasets/marker_dictionary.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/aruco.hpp>

#include "datasets/error.h"

namespace brushlab {
namespace {

TEST(MarkerDictionary, AgreesWithOpenCv) {
  const struct {
    const char* name;
    int opencv_id;
    int markers;
  } expected[] = {
      {"DICT_4X4_50", cv::aruco::DICT_4X4_50, 50},
      {"DICT_4X4_1000", cv::aruco::DICT_4X4_1000, 1000},
      {"DICT_5X5_100", cv::aruco::DICT_5X5_100, 100},
      {"DICT_6X6_250", cv::aruco::DICT_6X6_250, 250},
      {"DICT_7X7_1000", cv::aruco::DICT_7X7_1000, 1000},
      {"DICT_ARUCO_ORIGINAL", cv::aruco::DICT_ARUCO_ORIGINAL, 1024},
  };
  for (const auto& e : expected) {
    const MarkerDictionary& d = FindMarkerDictionary(e.name);
    EXPECT_STREQ(d.name, e.name);
    EXPECT_EQ(d.opencv_id, e.opencv_id) << e.name;
    EXPECT_EQ(d.size, e.markers) << e.name;
    const cv::Ptr<cv::aruco::Dictionary> opencv =
        cv::aruco::getPredefinedDictionary(static_cast<cv::aruco::PREDEFINED_DICTIONARY_NAME>(d.opencv_id));
    EXPECT_EQ(opencv->bytesList.rows, d.size) << e.name;
  }
  // Every one of OpenCV's predefined dictionaries up to the original aruco
  // one is in the table under OpenCV's name, with OpenCV's size.
  const char* sides[] = {"4X4", "5X5", "6X6", "7X7"};
  const int sizes[] = {50, 100, 250, 1000};
  for (int side = 0; side < 4; ++side) {
    for (int s = 0; s < 4; ++s) {
      const std::string name = std::string("DICT_") + sides[side] + "_" + std::to_string(sizes[s]);
      const MarkerDictionary& d = FindMarkerDictionary(name);
      EXPECT_EQ(d.opencv_id, side * 4 + s) << name;
      const auto opencv =
          cv::aruco::getPredefinedDictionary(static_cast<cv::aruco::PREDEFINED_DICTIONARY_NAME>(d.opencv_id));
      EXPECT_EQ(opencv->bytesList.rows, sizes[s]) << name;
      EXPECT_EQ(opencv->markerSize, side + 4) << name;
    }
  }
}

TEST(MarkerDictionary, AnUnknownNameIsRefusedWithExamples) {
  try {
    FindMarkerDictionary("DICT_4X4_51");
    ADD_FAILURE() << "accepted";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("unknown marker dictionary 'DICT_4X4_51' (e.g. DICT_4X4_50"));
  }
  EXPECT_THROW(FindMarkerDictionary("dict_4x4_50"), Error);
}

}  // namespace
}  // namespace brushlab
