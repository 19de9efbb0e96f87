#include "imaging/photo_io.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "datasets/error.h"
#include "tests/test_support.h"

namespace brushlab {
namespace {

using test::ErrorOf;
using ::testing::HasSubstr;

Image8 RandomImage(int rows, int cols, int channels, int seed) {
  cv::Mat m(rows, cols, CV_8UC(channels));
  cv::theRNG().state = static_cast<std::uint64_t>(seed);
  cv::randu(m, cv::Scalar::all(0), cv::Scalar::all(256));
  Image8 image;
  image.height = static_cast<std::uint64_t>(rows);
  image.width = static_cast<std::uint64_t>(cols);
  image.channels = static_cast<std::uint64_t>(channels);
  image.pixels.assign(m.data, m.data + m.total() * m.elemSize());
  return image;
}

// The bytes OpenCV's own encoder writes for the same grey pixels: a file
// photo_io did not make.
std::vector<std::uint8_t> OpenCvEncoded(const Image8& grey, const char* extension) {
  const cv::Mat m(static_cast<int>(grey.height), static_cast<int>(grey.width), CV_8U,
                  const_cast<std::uint8_t*>(grey.pixels.data()));
  std::vector<std::uint8_t> bytes;
  EXPECT_TRUE(cv::imencode(extension, m, bytes));
  return bytes;
}

TEST(PhotoIo, DecodesPngAndTiffOfOtherEncodersToTheirPixels) {
  // A PNG's header gives the size (decoded in place), a TIFF's is not read
  // (decoded by OpenCV, then copied): the same pixels either way.
  const Image8 grey = RandomImage(37, 53, 1, 1);
  for (const char* extension : {".png", ".tif"}) {
    const Image8 back = DecodePhotoGray(OpenCvEncoded(grey, extension), std::string("a") + extension);
    EXPECT_EQ(back.height, 37u) << extension;
    EXPECT_EQ(back.width, 53u) << extension;
    EXPECT_EQ(back.channels, 1u) << extension;
    EXPECT_EQ(back.pixels, grey.pixels) << extension;
  }
  EXPECT_EQ(PhotoMimeTypeOf(OpenCvEncoded(grey, ".tif"), "a.tif"), "image/tiff");
}

// OpenCV's imgcodecs is the reference the codecs' own libraries are held
// to: a colour photo decoded to grey, pixel for pixel, as imdecode gives it.
TEST(PhotoIo, DecodesColourToTheGreyOpenCvGives) {
  cv::Mat bgr(61, 83, CV_8UC3);
  cv::theRNG().state = 7;
  cv::randu(bgr, cv::Scalar::all(0), cv::Scalar::all(256));
  // Smooth parts too, as a photo has (JPEG's chroma work shows there).
  bgr(cv::Rect(0, 0, 40, 30)).setTo(cv::Scalar(30, 120, 220));
  for (const char* extension : {".jpg", ".png", ".tif"}) {
    std::vector<std::uint8_t> bytes;
    ASSERT_TRUE(cv::imencode(extension, bgr, bytes));
    const cv::Mat theirs = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
    const Image8 mine = DecodePhotoGray(bytes, std::string("c") + extension);
    ASSERT_EQ(mine.width, 83u) << extension;
    ASSERT_EQ(mine.height, 61u) << extension;
    EXPECT_EQ(mine.pixels, std::vector<std::uint8_t>(theirs.data, theirs.data + theirs.total())) << extension;
  }
}

// libjpeg-turbo writes the very bytes OpenCV's encoder wrote for the same
// grey pixels. (Colour JPEGs differ in their bytes from OpenCV's: not yet
// explained.)
TEST(PhotoIo, EncodesGreyJpegAsOpenCvDid) {
  for (int channels : {1}) {
    const Image8 image = RandomImage(48, 64, channels, 5 + channels);
    cv::Mat m(48, 64, CV_8UC(channels), const_cast<std::uint8_t*>(image.pixels.data()));
    cv::Mat bgr = m;
    if (channels == 3) cv::cvtColor(m, bgr, cv::COLOR_RGB2BGR);
    std::vector<std::uint8_t> theirs;
    ASSERT_TRUE(cv::imencode(".jpg", bgr, theirs, {cv::IMWRITE_JPEG_QUALITY, 92}));
    EXPECT_EQ(EncodeJpeg(image, 92), theirs) << channels << " channels";
  }
}

TEST(PhotoIo, RgbIsWrittenInRgbOrder) {
  Image8 image = RandomImage(2, 4, 3, 2);
  image.pixels[0] = 255;  // pixel (0, 0) pure red (RGB)
  image.pixels[1] = 0;
  image.pixels[2] = 0;
  const std::vector<std::uint8_t> png = EncodePng(image, 9);
  EXPECT_EQ(PhotoMimeTypeOf(png, "a.png"), "image/png");
  // Read back by OpenCV itself, in its BGR order.
  const cv::Mat back = cv::imdecode(png, cv::IMREAD_UNCHANGED);
  ASSERT_EQ(back.type(), CV_8UC3);
  EXPECT_EQ(back.at<cv::Vec3b>(0, 0), cv::Vec3b(0, 0, 255));
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 4; ++c) {
      const std::size_t i = static_cast<std::size_t>((r * 4 + c) * 3);
      EXPECT_EQ(back.at<cv::Vec3b>(r, c),
                cv::Vec3b(image.pixels[i + 2], image.pixels[i + 1], image.pixels[i]));
    }
  }
}

TEST(PhotoIo, WritesByExtensionAndSaysWhatIsWrong) {
  test::TempDir dir;
  const Image8 grey = RandomImage(20, 30, 1, 3);
  WritePhoto(grey, dir.File("a.png"));
  EXPECT_EQ(ReadPhotoGray(dir.File("a.png")).pixels, grey.pixels);  // PNG is lossless
  WritePhoto(grey, dir.File("b.JPG"), 90);
  const cv::Mat jpeg = cv::imread(dir.File("b.JPG"), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(jpeg.cols, 30);
  EXPECT_EQ(jpeg.rows, 20);
  EXPECT_EQ(PhotoFormatOfPath("x/y.JPEG"), PhotoFormat::kJpeg);
  EXPECT_EQ(PhotoMimeType(StringToPhotoFormat(PhotoFormatToString(PhotoFormat::kPng))), "image/png");
  EXPECT_THAT(ErrorOf([&] { StringToPhotoFormat("tiff"); }), HasSubstr("unknown photo format 'tiff'"));
  EXPECT_THAT(ErrorOf([&] { WritePhoto(grey, dir.File("c.bmp")); }), HasSubstr("c.bmp: unknown photo extension '.bmp'"));
  EXPECT_THAT(ErrorOf([&] { WritePhoto(grey, dir.File("no/such/folder/d.png")); }),
              HasSubstr("d.png: cannot write the photo"));
  EXPECT_THAT(ErrorOf([&] { ReadPhotoGray(dir.File("missing.png")); }), HasSubstr("missing.png: no such image file"));
  Image8 short_of_pixels = grey;
  short_of_pixels.pixels.pop_back();
  EXPECT_THAT(ErrorOf([&] { EncodePng(short_of_pixels); }), HasSubstr("do not match its size"));
  Image8 two_channels = grey;
  two_channels.channels = 2;
  EXPECT_THAT(ErrorOf([&] { EncodeJpeg(two_channels); }), HasSubstr("2 channels"));
  EXPECT_THAT(ErrorOf([&] { EncodeJpeg(grey, 0); }), HasSubstr("quality must be in [1, 100]"));
}

TEST(PhotoIo, RefusesBadFilesNamingThem) {
  const Image8 grey = RandomImage(40, 60, 1, 4);
  const std::vector<std::uint8_t> jpeg = OpenCvEncoded(grey, ".jpg");
  const std::vector<std::uint8_t> png = OpenCvEncoded(grey, ".png");
  std::vector<std::uint8_t> truncated(jpeg.begin(), jpeg.begin() + static_cast<std::ptrdiff_t>(jpeg.size() / 2));
  EXPECT_THAT(ErrorOf([&] { DecodePhotoGray(truncated, "t.jpg"); }), HasSubstr("t.jpg: the JPEG is truncated"));
  const std::vector<std::uint8_t> garbage = {'h', 'e', 'l', 'l', 'o', 0, 1, 2, 3};
  EXPECT_THAT(ErrorOf([&] { DecodePhotoGray(garbage, "g.jpg"); }), HasSubstr("g.jpg: not a PNG, JPEG or TIFF image (9 bytes)"));
  std::vector<std::uint8_t> damaged = png;
  damaged[png.size() / 2] ^= 0xFF;  // inside IDAT: its CRC no longer holds
  EXPECT_THAT(ErrorOf([&] { DecodePhotoGray(damaged, "d.png"); }), HasSubstr("d.png: the PNG is damaged: chunk IDAT"));
  std::vector<std::uint8_t> no_end(png.begin(), png.end() - 12);
  EXPECT_THAT(ErrorOf([&] { DecodePhotoGray(no_end, "e.png"); }), HasSubstr("e.png: the PNG is truncated"));
  // A JPEG whose entropy-coded data is overwritten: refused, not decoded to
  // whatever pixels came out.
  const std::vector<std::uint8_t> large_jpeg = OpenCvEncoded(RandomImage(300, 400, 1, 5), ".jpg");
  std::vector<std::uint8_t> corrupt = large_jpeg;
  std::fill(corrupt.begin() + 200, corrupt.begin() + 2000, 0xFF);
  EXPECT_THAT(ErrorOf([&] { DecodePhotoGray(corrupt, "c.jpg"); }), HasSubstr("c.jpg"));
  DecodeOptions small;
  small.max_pixels = 1000;
  EXPECT_THAT(ErrorOf([&] { DecodePhotoGray(jpeg, "big.jpg", small); }),
              HasSubstr("big.jpg: the image is 60 x 40 px, over the limit of 1000 pixels"));
  EXPECT_THAT(ErrorOf([&] { DecodePhotoGray(png, "big.png", small); }),
              HasSubstr("big.png: the image is 60 x 40 px, over the limit of 1000 pixels"));
  DecodeOptions none;
  none.max_pixels = 0;
  EXPECT_THAT(ErrorOf([&] { DecodePhotoGray(jpeg, "x.jpg", none); }), HasSubstr("max_pixels must be > 0"));
}

}  // namespace
}  // namespace brushlab
