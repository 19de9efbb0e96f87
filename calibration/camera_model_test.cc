// The lens model against OpenCV's own projection (cv::projectPoints), and
// camera files as another OpenCV program writes and reads them.

#include "calibration/camera_model.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>

#include "datasets/error.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using test::ErrorOf;
using ::testing::HasSubstr;

CameraModel Lens() {
  CameraModel m = NominalCameraModel(6000, 4000);
  m.source = CameraModelSource::kSelf;
  m.fx_px = 3700;
  m.fy_px = 3650;
  m.cx_px = 3010;
  m.cy_px = 1985;
  m.distortion = {-0.08, 0.02, 0.001, -0.0005, -0.003};
  return m;
}

TEST(CameraModel, DistortsAsOpenCvProjects) {
  const CameraModel m = Lens();
  const cv::Matx33d k(m.fx_px, 0, m.cx_px, 0, m.fy_px, m.cy_px, 0, 0, 1);
  const std::vector<double> d(m.distortion.begin(), m.distortion.end());
  for (double col : {0.0, 1000.0, 3010.0, 5999.0}) {
    for (double row : {0.0, 2000.0, 3999.0}) {
      // The point the pinhole sees at (col, row), at depth 1.
      const std::vector<cv::Point3d> ray = {{(col - m.cx_px) / m.fx_px, (row - m.cy_px) / m.fy_px, 1.0}};
      std::vector<cv::Point2d> projected;
      cv::projectPoints(ray, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, d, projected);
      double dc = 0, dr = 0;
      m.Distort(col, row, &dc, &dr);
      EXPECT_NEAR(dc, projected[0].x, 1e-6) << col << ", " << row;
      EXPECT_NEAR(dr, projected[0].y, 1e-6) << col << ", " << row;
      double uc = 0, ur = 0;
      ASSERT_TRUE(m.Undistort(dc, dr, &uc, &ur)) << col << ", " << row;
      EXPECT_NEAR(uc, col, 1e-3);
      EXPECT_NEAR(ur, row, 1e-3);
    }
  }
}

TEST(CameraModel, WithoutDistortionPixelsStayAndFarOutsideTheInversionFails) {
  CameraModel none = NominalCameraModel(400, 300);
  EXPECT_FALSE(none.HasDistortion());
  EXPECT_DOUBLE_EQ(none.fx_px, 250.0);  // half the diagonal
  EXPECT_DOUBLE_EQ(none.cx_px, 199.5);
  EXPECT_DOUBLE_EQ(none.cy_px, 149.5);
  double c = 0, r = 0;
  none.Distort(12.5, -3.0, &c, &r);
  EXPECT_EQ(c, 12.5);
  EXPECT_EQ(r, -3.0);
  // A strong barrel lens folds back beyond r^2 = 1 / (3 |k1|): points far
  // outside the photo have no undistorted pixel.
  CameraModel barrel = none;
  barrel.distortion[0] = -0.5;
  EXPECT_TRUE(barrel.Undistort(200, 150, &c, &r));
  EXPECT_FALSE(barrel.Undistort(200 + 20 * 250, 150, &c, &r));
}

TEST(CameraModel, ChecksNameTheViolatedConstraint) {
  EXPECT_NO_THROW(Lens().Check("cam.yaml"));
  CameraModel m = Lens();
  m.width_px = 0;
  EXPECT_THAT(ErrorOf([&] { m.Check("cam.yaml"); }), HasSubstr("cam.yaml: the image size must be positive"));
  m = Lens();
  m.fy_px = -1;
  EXPECT_THAT(ErrorOf([&] { m.Check("c"); }), HasSubstr("the focal lengths must be positive and finite"));
  m = Lens();
  m.cx_px = std::nan("");
  EXPECT_THAT(ErrorOf([&] { m.Check("c"); }), HasSubstr("the principal point must be finite"));
  m = Lens();
  m.distortion[4] = INFINITY;
  EXPECT_THAT(ErrorOf([&] { m.Check("c"); }), HasSubstr("the distortion coefficients must be finite"));
  m = Lens();
  m.rms_px = -0.1;
  EXPECT_THAT(ErrorOf([&] { m.Check("c"); }), HasSubstr("the RMS must be >= 0"));
  m = Lens();
  m.file_name = "cam.yaml";
  EXPECT_NO_THROW(CheckCameraFitsPhoto(m, 6000, 4000, "p.jpg"));
  EXPECT_THAT(ErrorOf([&] { CheckCameraFitsPhoto(m, 4000, 6000, "p.jpg"); }),
              HasSubstr("p.jpg: the camera model of cam.yaml is for 6000 x 4000 px photos, this photo is 4000 x 6000 px"));
  EXPECT_EQ(StringToCameraModelSource(CameraModelSourceToString(CameraModelSource::kFile)), CameraModelSource::kFile);
  EXPECT_THAT(ErrorOf([] { StringToCameraModelSource("auto"); }), HasSubstr("unknown camera model source 'auto'"));
}

TEST(CameraFile, ReadsWhatOpenCvWritesAndWritesWhatOpenCvReads) {
  test::TempDir dir;
  // As another OpenCV program writes a calibration: four coefficients, no
  // brushlab entries but the sizes.
  {
    cv::FileStorage fs(dir.File("other.yaml"), cv::FileStorage::WRITE);
    fs << "image_width" << 1920 << "image_height" << 1080;
    fs << "camera_matrix" << cv::Mat(cv::Matx33d(1500, 0, 961, 0, 1490, 539, 0, 0, 1));
    fs << "distortion_coefficients" << cv::Mat(cv::Matx14d(-0.1, 0.05, 0.001, 0.002));
  }
  const CameraModel read = ReadCameraFile(dir.File("other.yaml"));
  EXPECT_EQ(read.source, CameraModelSource::kFile);
  EXPECT_EQ(read.file_name, "other.yaml");
  EXPECT_EQ(read.width_px, 1920);
  EXPECT_EQ(read.height_px, 1080);
  EXPECT_EQ(read.fx_px, 1500);
  EXPECT_EQ(read.fy_px, 1490);
  EXPECT_EQ(read.cx_px, 961);
  EXPECT_EQ(read.cy_px, 539);
  EXPECT_EQ(read.distortion[3], 0.002);
  EXPECT_EQ(read.distortion[4], 0.0);

  CameraModel lens = Lens();
  lens.rms_px = 0.25;
  lens.views = 12;
  lens.corners = 960;
  WriteCameraFile(lens, dir.File("mine.yaml"));
  cv::FileStorage fs(dir.File("mine.yaml"), cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  EXPECT_EQ(static_cast<int>(fs["image_width"]), 6000);
  cv::Mat k, d;
  fs["camera_matrix"] >> k;
  fs["distortion_coefficients"] >> d;
  EXPECT_EQ(k.at<double>(0, 0), 3700);
  EXPECT_EQ(k.at<double>(1, 2), 1985);
  ASSERT_EQ(d.total(), 5u);
  EXPECT_EQ(d.at<double>(4), -0.003);
  EXPECT_EQ(static_cast<double>(fs["rms_px"]), 0.25);
  EXPECT_EQ(static_cast<int>(fs["views"]), 12);
}

TEST(CameraFile, BadFilesAreNamedWithWhatIsWrong) {
  test::TempDir dir;
  EXPECT_THAT(ErrorOf([&] { ReadCameraFile(dir.File("none.yaml")); }), HasSubstr("none.yaml: no such camera file"));
  {
    cv::FileStorage fs(dir.File("no_k.yaml"), cv::FileStorage::WRITE);
    fs << "image_width" << 10 << "image_height" << 10;
  }
  EXPECT_THAT(ErrorOf([&] { ReadCameraFile(dir.File("no_k.yaml")); }),
              HasSubstr("no_k.yaml: no 'camera_matrix' in the camera file"));
  {
    cv::FileStorage fs(dir.File("three.yaml"), cv::FileStorage::WRITE);
    fs << "image_width" << 10 << "image_height" << 10;
    fs << "camera_matrix" << cv::Mat(cv::Matx33d(5, 0, 5, 0, 5, 5, 0, 0, 1));
    fs << "distortion_coefficients" << cv::Mat(cv::Matx13d(0.1, 0, 0));
  }
  EXPECT_THAT(ErrorOf([&] { ReadCameraFile(dir.File("three.yaml")); }),
              HasSubstr("distortion_coefficients must hold 4 or 5 values (k1 k2 p1 p2 [k3]), has 3"));
  {
    cv::FileStorage fs(dir.File("flat.yaml"), cv::FileStorage::WRITE);
    fs << "image_width" << 10 << "image_height" << 10;
    fs << "camera_matrix" << cv::Mat(cv::Matx33d(0, 0, 5, 0, 5, 5, 0, 0, 1));
    fs << "distortion_coefficients" << cv::Mat(cv::Matx14d(0, 0, 0, 0));
  }
  EXPECT_THAT(ErrorOf([&] { ReadCameraFile(dir.File("flat.yaml")); }),
              HasSubstr("flat.yaml: the focal lengths must be positive"));
  std::ofstream(dir.File("junk.yaml")) << "%YAML:1.0\n: : [\n";
  EXPECT_THAT(ErrorOf([&] { ReadCameraFile(dir.File("junk.yaml")); }), HasSubstr("junk.yaml: "));
  CameraModel bad = Lens();
  bad.fx_px = 0;
  EXPECT_THAT(ErrorOf([&] { WriteCameraFile(bad, dir.File("bad.yaml")); }), HasSubstr("bad.yaml: the focal lengths"));
}

}  // namespace
}  // namespace brushlab
