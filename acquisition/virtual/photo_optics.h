#pragma once

// The camera's optics beyond a Gaussian blur, for the sheet renderer
// (sheet_renderer.h PhotoOptions):
//  - PsfKernel: a defocus disc and a straight motion smear convolved with a
//    Gaussian, integrated over each photo pixel, for a photo sampled at its
//    pixel centres;
//  - AverageOverPhotoPixels: for a sharp photo, what the sensor does to the
//    light before sampling (the Gaussian and each pixel's square area),
//    applied to an ink raster finer than the photo, so that sampling the
//    raster at the photo's pixel centres gives the photo's pixels.

#include <array>

#include <opencv2/core.hpp>

namespace brushlab {

// Normalised CV_32F kernel, odd size, centred. motion_deg: image x to the
// right, y up. All lengths in photo px, >= 0.
cv::Mat PsfKernel(double sigma_px, double defocus_radius_px, double motion_length_px,
                  double motion_deg);

// `photo_from_raster`: the Jacobian (row-major 2x2, photo px per raster px)
// where the kernel is built (the sheet's centre). Convolves the CV_8UC1
// raster with |det J| (box * G_sigma)(J q): a photo pixel's square and the
// Gaussian (photo px) seen on the raster.
void AverageOverPhotoPixels(const std::array<double, 4>& photo_from_raster, double sigma_px,
                            cv::Mat* raster);

}  // namespace brushlab
