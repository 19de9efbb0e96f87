#include "datasets/marker_dictionary.h"

#include <iterator>

#include "datasets/error.h"

namespace brushlab {
namespace {

// In the order (and with the values) of cv::aruco::PREDEFINED_DICTIONARY_NAME.
constexpr MarkerDictionary kDictionaries[] = {
    {"DICT_4X4_50", 0, 50},     {"DICT_4X4_100", 1, 100},   {"DICT_4X4_250", 2, 250},
    {"DICT_4X4_1000", 3, 1000}, {"DICT_5X5_50", 4, 50},     {"DICT_5X5_100", 5, 100},
    {"DICT_5X5_250", 6, 250},   {"DICT_5X5_1000", 7, 1000}, {"DICT_6X6_50", 8, 50},
    {"DICT_6X6_100", 9, 100},   {"DICT_6X6_250", 10, 250},  {"DICT_6X6_1000", 11, 1000},
    {"DICT_7X7_50", 12, 50},    {"DICT_7X7_100", 13, 100},  {"DICT_7X7_250", 14, 250},
    {"DICT_7X7_1000", 15, 1000}, {"DICT_ARUCO_ORIGINAL", 16, 1024},
};

}  // namespace

const MarkerDictionary& FindMarkerDictionary(const std::string& name) {
  for (const MarkerDictionary& d : kDictionaries) {
    if (name == d.name) return d;
  }
  throw Error("unknown marker dictionary '" + name + "' (e.g. DICT_4X4_50, DICT_5X5_100)");
}

}  // namespace brushlab
