#pragma once

// Zhang-Suen thinning (T. Y. Zhang, C. Y. Suen, "A fast parallel algorithm
// for thinning digital patterns", CACM 27(3), 1984): the medial skeleton of
// a binary image, one pixel wide, 8-connected. The same two sub-iterations
// and conditions as OpenCV contrib's cv::ximgproc::thinning
// (THINNING_ZHANGSUEN), whose result its test compares with pixel for pixel;
// written here because linking ximgproc brings OpenCV's imgcodecs and with
// it ~140 shared libraries (GDAL, Poppler...) loaded at every start of the
// program (0.2 s of CPU, 40 MB), for this one function.

#include <opencv2/core.hpp>

namespace brushlab {

// `binary` CV_8UC1, ink >= 128 (as OpenCV's division by 255 rounds);
// returns the skeleton as 0/255, CV_8UC1, the same size. Ink on the
// image's outermost rows and columns is kept as it is (as OpenCV keeps it).
cv::Mat ThinZhangSuen(const cv::Mat& binary);

}  // namespace brushlab
