#include "planner/image_input.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <fstream>
#include <functional>

#include "datasets/error.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using ::testing::HasSubstr;

// White paper, black strokes of a known width: the skeleton paths and their
// widths against the drawing.
class ImageInput : public ::testing::Test {
 protected:
  std::string Draw(const std::string& name, const std::function<void(cv::Mat&)>& draw) {
    cv::Mat image(400, 400, CV_8U, cv::Scalar(235));
    draw(image);
    const std::string path = dir_.File(name);
    cv::imwrite(path, image);
    return path;
  }
  test::TempDir dir_;
};

TEST_F(ImageInput, AnLIsOneStrokeWithItsWidth) {
  // 30 px wide: em scale 1024 / 400 = 2.56 units a pixel.
  const std::string path = Draw("l.png", [](cv::Mat& m) {
    cv::rectangle(m, cv::Point(100, 60), cv::Point(129, 300), cv::Scalar(20), cv::FILLED);
    cv::rectangle(m, cv::Point(100, 271), cv::Point(320, 300), cv::Scalar(20), cv::FILLED);
  });
  const Character c = LoadCharacterImage(path);
  ASSERT_EQ(c.strokes.size(), 1u);
  const CharacterStroke& s = c.strokes[0];
  ASSERT_EQ(s.median.size(), s.median_width.size());
  // Down first (more vertical than horizontal), from the top (larger em y).
  EXPECT_GT(s.median.front().y(), s.median.back().y());
  // Away from the ends and the corner the width is the bar's.
  const std::size_t mid = s.median.size() / 4;
  EXPECT_NEAR(s.median_width[mid], 30 * 1024.0 / 400, 2 * 2.56 + 1e-9);
  EXPECT_GT(s.outline.size(), 4u);
}

TEST_F(ImageInput, HorizontalStrokesRunLeftToRightTopFirst) {
  const std::string path = Draw("two.png", [](cv::Mat& m) {
    cv::rectangle(m, cv::Point(60, 250), cv::Point(340, 275), cv::Scalar(10), cv::FILLED);
    cv::rectangle(m, cv::Point(80, 100), cv::Point(320, 125), cv::Scalar(10), cv::FILLED);
  });
  const Character c = LoadCharacterImage(path);
  ASSERT_EQ(c.strokes.size(), 2u);
  for (const CharacterStroke& s : c.strokes) EXPECT_LT(s.median.front().x(), s.median.back().x());
  // The upper bar (image rows 100..125) first.
  EXPECT_GT(c.strokes[0].median.front().y(), c.strokes[1].median.front().y());
}

// A square ring (口 without its strokes' ends): every stroke's region is
// the ring, its counter a hole of the drawn size (em scale 2.56 units a px).
TEST_F(ImageInput, AClosedCounterIsAHole) {
  const std::string path = Draw("ring.png", [](cv::Mat& m) {
    cv::rectangle(m, cv::Point(100, 100), cv::Point(299, 299), cv::Scalar(20), cv::FILLED);
    cv::rectangle(m, cv::Point(130, 130), cv::Point(269, 269), cv::Scalar(235), cv::FILLED);
  });
  const Character c = LoadCharacterImage(path);
  ASSERT_GE(c.strokes.size(), 1u);
  const auto area = [](const Polyline2& ring) {
    double a = 0;
    for (std::size_t i = 0; i < ring.size(); ++i) {
      const Vec2& p = ring[i];
      const Vec2& q = ring[(i + 1) % ring.size()];
      a += p.x() * q.y() - q.x() * p.y();
    }
    return std::abs(a) / 2;
  };
  const double unit = 1024.0 / 400;
  for (const CharacterStroke& s : c.strokes) {
    ASSERT_EQ(s.holes.size(), 1u);
    // The ink's edges, not the boundary pixels' centres: 200 px and 140 px squares.
    EXPECT_NEAR(area(s.outline), 200 * 200 * unit * unit, 0.01 * 200 * 200 * unit * unit);
    EXPECT_NEAR(area(s.holes[0]), 140 * 140 * unit * unit, 0.01 * 140 * 140 * unit * unit);
  }
}

TEST_F(ImageInput, BadImagesNameTheProblem) {
  const auto message = [](const std::string& path) {
    try {
      LoadCharacterImage(path);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(message(Draw("blank.png", [](cv::Mat&) {})), HasSubstr("no ink found"));
  EXPECT_THAT(message(Draw("cut.png", [](cv::Mat& m) {
                cv::rectangle(m, cv::Point(0, 100), cv::Point(200, 130), cv::Scalar(0), cv::FILLED);
              })),
              HasSubstr("the ink touches the image border at pixel (0, 100)"));
  EXPECT_THAT(message(dir_.File("missing.png")), HasSubstr("missing.png: no such image file"));
  {
    std::ofstream bad(dir_.File("bad.png"));
    bad << "not an image";
  }
  EXPECT_THAT(message(dir_.File("bad.png")), HasSubstr("bad.png: not a PNG, JPEG or TIFF image"));
}

}  // namespace
}  // namespace brushlab
