// model predict's points file and its CSV output: columns found by name,
// every bad line named, and the written table read back field by field.

#include "modeling/prediction_io.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "datasets/error.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

void Write(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

TEST(PredictionIo, ReadsTheNamedColumnsInAnyOrder) {
  const test::TempDir dir;
  Write(dir.File("in.csv"), "note, inclination_deg ,pressure_mm\r\nx,20,5\r\n\r\ny, 30.5 ,8\n");
  const PredictionPoints p = ReadPredictionPointsCsv(dir.File("in.csv"));
  EXPECT_EQ(p.pressure_mm, (std::vector<double>{5, 8}));
  EXPECT_EQ(p.inclination_deg, (std::vector<double>{20, 30.5}));
}

TEST(PredictionIo, NamesTheFileAndLineOfBadInput) {
  const test::TempDir dir;
  const auto refused = [&](const std::string& text, const std::string& message) {
    Write(dir.File("bad.csv"), text);
    try {
      ReadPredictionPointsCsv(dir.File("bad.csv"));
      ADD_FAILURE() << "accepted " << text;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(message), std::string::npos) << e.what();
    }
  };
  refused("", "bad.csv: empty");
  refused("pressure_mm,theta\n5,20\n", "bad.csv: line 1: needs columns pressure_mm and inclination_deg");
  refused("pressure_mm,inclination_deg\n5,20\n7\n", "bad.csv: line 3: too few columns");
  refused("pressure_mm,inclination_deg\n5,2O\n", "bad.csv: line 2: '2O' is not a finite number");
  refused("pressure_mm,inclination_deg\nnan,20\n", "line 2: 'nan' is not a finite number");
  EXPECT_THROW(ReadPredictionPointsCsv(dir.File("missing.csv")), Error);
}

TEST(PredictionIo, WritesOneRowPerPointWithTheFileCoordinateNames) {
  const test::TempDir dir;
  PredictionPoints points;
  points.pressure_mm = {5, 8};
  points.inclination_deg = {20, 30};
  ModelPrediction p;
  p.coordinates_mm = CoordinateMatrix(2, 16);
  for (int c = 0; c < 16; ++c) {
    p.coordinates_mm(0, c) = c + 0.125;
    p.coordinates_mm(1, c) = -c / 3.0;
  }
  WritePredictionsCsv(dir.File("out.csv"), points, p);
  std::ifstream in(dir.File("out.csv"));
  std::string header, row0, row1, extra;
  std::getline(in, header);
  std::getline(in, row0);
  std::getline(in, row1);
  EXPECT_FALSE(std::getline(in, extra));
  EXPECT_EQ(header.rfind("pressure_mm,inclination_deg,u1_mm,v1_mm,u2_mm,", 0), 0u) << header;
  EXPECT_EQ(header.substr(header.size() - 12), ",u8_mm,v8_mm") << header;
  std::vector<double> values;
  std::stringstream fields(row1);
  for (std::string f; std::getline(fields, f, ',');) values.push_back(std::stod(f));
  ASSERT_EQ(values.size(), 18u);
  EXPECT_EQ(values[0], 8);
  EXPECT_EQ(values[1], 30);
  for (int c = 0; c < 16; ++c) EXPECT_NEAR(values[2 + c], -c / 3.0, 1e-9) << "column " << c;
  EXPECT_EQ(row0.substr(0, 10), "5,20,0.125");
}

}  // namespace
}  // namespace brushlab
