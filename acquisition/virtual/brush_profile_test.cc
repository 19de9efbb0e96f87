#include "acquisition/virtual/brush_profile.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <string>

#include "datasets/error.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;

std::string SourceDir() {
  const char* dir = std::getenv("BRUSHLAB_SOURCE_DIR");
  return dir ? dir : ".";
}

std::string ErrorOf(const std::string& json, const std::string& source = "brush.json") {
  try {
    ParseBrushProfile(json, source);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(BrushProfileTest, ShippedFilesAreTheCompiledInProfiles) {
  for (const std::string& name : ShippedBrushProfileNames()) {
    const std::string path = SourceDir() + "/acquisition/virtual/brushes/" + name + ".json";
    const BrushProfile from_file = ReadBrushProfile(path);
    const BrushProfile shipped = ShippedBrushProfile(name);
    EXPECT_EQ(from_file.name, name);
    EXPECT_EQ(BrushProfileToJson(from_file), BrushProfileToJson(shipped)) << path;
    EXPECT_FALSE(shipped.description.empty());
  }
}

TEST(BrushProfileTest, FreshIsTheDefaultAndWornDiffers) {
  const BrushProfile fresh = ShippedBrushProfile("fresh");
  EXPECT_EQ(BrushProfileToJson(fresh).substr(BrushProfileToJson(fresh).find("\"geometry\"")),
            BrushProfileToJson(BrushProfile()).substr(
                BrushProfileToJson(BrushProfile()).find("\"geometry\"")));
  const BrushProfile worn = ShippedBrushProfile("worn");
  EXPECT_EQ(fresh.geometry.asymmetry, 0.0);
  EXPECT_NE(worn.geometry.asymmetry, 0.0);
  EXPECT_NE(worn.geometry.tip_bend, 0.0);
  EXPECT_GT(worn.geometry.max_width_mm, fresh.geometry.max_width_mm);  // splayed
  EXPECT_LT(worn.ink.dwell_contrast, fresh.ink.dwell_contrast);
}

TEST(BrushProfileTest, RoundTripsThroughJson) {
  BrushProfile profile = ShippedBrushProfile("worn");
  profile.geometry.brush_length_mm = 37.25;
  profile.placement.sigma_across_mm = 0.5;
  const BrushProfile back = ParseBrushProfile(BrushProfileToJson(profile), "round trip");
  EXPECT_EQ(BrushProfileToJson(back), BrushProfileToJson(profile));
  EXPECT_EQ(back.geometry.brush_length_mm, 37.25);
}

TEST(BrushProfileTest, MissingKeysKeepTheDefaults) {
  const BrushProfile profile =
      ParseBrushProfile(R"({"name": "mine", "ink": {"dwell_contrast": 0.05}})", "mine.json");
  EXPECT_EQ(profile.name, "mine");
  EXPECT_EQ(profile.ink.dwell_contrast, 0.05);
  EXPECT_EQ(profile.geometry.max_width_mm, BrushGeometry().max_width_mm);
}

TEST(BrushProfileTest, UnknownKeysNameTheFileAndKey) {
  EXPECT_EQ(ErrorOf(R"({"name": "x", "colour": 1})"),
            "brush.json: unknown key 'colour' (expected name, description, geometry, ink, "
            "placement)");
  EXPECT_EQ(ErrorOf(R"({"geometry": {"max_widht_mm": 3}})"),
            "brush.json: unknown key 'geometry.max_widht_mm'");
  // A key of another section.
  EXPECT_EQ(ErrorOf(R"({"ink": {"brush_length_mm": 3}})"),
            "brush.json: unknown key 'ink.brush_length_mm'");
}

TEST(BrushProfileTest, OutOfRangeValuesNameTheFileAndKey) {
  EXPECT_EQ(ErrorOf(R"({"geometry": {"max_width_mm": -1}})", "b.json"),
            "b.json: key geometry.max_width_mm must be in (0, 100] (got -1)");
  EXPECT_EQ(ErrorOf(R"({"ink": {"dwell_contrast": 1.0}})", "b.json"),
            "b.json: key ink.dwell_contrast must be in [0, 1) (got 1)");
  EXPECT_EQ(ErrorOf(R"({"placement": {"sigma_along_mm": -0.1}})", "b.json"),
            "b.json: key placement.sigma_along_mm must be in [0, 10] (got -0.1)");
  EXPECT_EQ(ErrorOf(R"({"geometry": {"length_depth_scale_mm": 0}})", "b.json"),
            "b.json: key geometry.length_depth_scale_mm must be > 0 (got 0)");
  EXPECT_THAT(ErrorOf(R"({"geometry": {"asymmetry": 0.5}})"), HasSubstr("geometry.asymmetry"));
  EXPECT_EQ(ErrorOf(R"({"geometry": {"offset_u_per_inclination": 0.5}})", "b.json"),
            "b.json: key geometry.offset_u_per_inclination must be in [-0.1, 0.1] (got 0.5)");
}

// A brush printing beside its axis, read from its file; the shipped ones are
// centred.
TEST(BrushProfileTest, SidewaysOffsetIsReadAndOffByDefault) {
  const BrushProfile profile = ParseBrushProfile(
      R"({"name": "bent", "geometry": {"offset_u_mm": 0.12, "offset_u_per_pressure": 0.01,
          "offset_u_per_inclination": -0.002}})",
      "bent.json");
  EXPECT_EQ(profile.geometry.offset_u_mm, 0.12);
  EXPECT_EQ(profile.geometry.offset_u_per_pressure, 0.01);
  EXPECT_EQ(profile.geometry.offset_u_per_inclination, -0.002);
  for (const std::string& name : ShippedBrushProfileNames()) {
    const BrushGeometry& g = ShippedBrushProfile(name).geometry;
    EXPECT_EQ(g.offset_u_mm, 0.0) << name;
    EXPECT_EQ(g.offset_u_per_pressure, 0.0) << name;
    EXPECT_EQ(g.offset_u_per_inclination, 0.0) << name;
  }
}

TEST(BrushProfileTest, BadTypesAndBadJson) {
  EXPECT_EQ(ErrorOf(R"({"geometry": {"max_width_mm": "wide"}})"),
            "brush.json: key 'geometry.max_width_mm' must be a number");
  EXPECT_EQ(ErrorOf(R"({"geometry": 3})"), "brush.json: key 'geometry' must be an object");
  EXPECT_EQ(ErrorOf(R"({"name": 3})"), "brush.json: key 'name' must be a string");
  EXPECT_EQ(ErrorOf(R"([1, 2])"), "brush.json: a brush profile must be a JSON object");
  EXPECT_THAT(ErrorOf(R"({"name": "x",)"), HasSubstr("brush.json: not valid JSON"));
}

TEST(BrushProfileTest, FileErrorsNameTheFile) {
  test::TempDir dir;
  const std::string path = dir.File("broken.json");
  std::ofstream(path) << R"({"placement": {"sigma_across_mm": 99}})";
  try {
    ReadBrushProfile(path);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_THAT(e.what(), HasSubstr(path + ": key placement.sigma_across_mm"));
  }
  EXPECT_THROW(ReadBrushProfile(dir.File("missing.json")), Error);
  EXPECT_THAT(
      [&] {
        try {
          LoadBrushProfile(dir.File("missing.json"));
        } catch (const Error& e) {
          return std::string(e.what());
        }
        return std::string();
      }(),
      HasSubstr("missing.json: cannot open"));
  EXPECT_EQ(LoadBrushProfile("worn").name, "worn");
  EXPECT_THROW(ShippedBrushProfile("golden"), Error);
}

}  // namespace
}  // namespace brushlab
