#pragma once

// Photo encoding and decoding, in one place: PNG, JPEG and TIFF bytes and
// files to and from Image8 (8-bit, grey or RGB), by libjpeg-turbo, libpng
// and libtiff themselves. Not OpenCV's imgcodecs: it brings GDAL, Poppler
// and ~140 more shared libraries, whose loading took 0.2 s of CPU and
// 40 MB of memory at every start of the program, more than decoding a
// 24 MP photo. Every error is a brushlab::Error naming the file (or what the
// caller calls the bytes) and what is wrong with it.
//
// Decoding is to grey: the ink is black and the markers black and white, so
// colour carries nothing the measurements use, and a grey JPEG decode skips
// the chroma work. A truncated file, a file that is not an image, or an
// image larger than `max_pixels` is refused before any pixel is decoded.
//
// Image8 pixels are row-major, channels interleaved, RGB order for three
// channels. A JPEG is turned upright by its EXIF orientation, as OpenCV's
// imdecode turns it.

#include <cstdint>
#include <string>
#include <vector>

#include "datasets/session.h"

namespace brushlab {

// How a photo is stored.
enum class PhotoFormat { kJpeg, kPng };
std::string PhotoFormatToString(PhotoFormat format);  // "jpeg", "png"
// "jpeg" (or "jpg"), "png"; throws brushlab::Error for anything else.
PhotoFormat StringToPhotoFormat(const std::string& text);
std::string PhotoMimeType(PhotoFormat format);  // "image/jpeg", "image/png"
// From a path's extension, .jpg, .jpeg or .png in any case; throws
// brushlab::Error naming the path for any other.
PhotoFormat PhotoFormatOfPath(const std::string& path);

struct DecodeOptions {
  // Refuse images with more pixels than this (a huge image would exhaust
  // memory), px.
  std::uint64_t max_pixels = 100'000'000;

  void Check() const;
};

// "image/png", "image/jpeg", "image/tiff" from the bytes' signature; throws
// brushlab::Error naming `what` for anything else.
std::string PhotoMimeTypeOf(const std::vector<std::uint8_t>& bytes, const std::string& what);

// Decodes a PNG, JPEG or TIFF to grey, straight into the result's pixels
// (no second full-size buffer; a JPEG turned by its EXIF orientation is
// the exception). Throws
// brushlab::Error naming `what` (the file name) for an unknown format, a
// truncated or corrupt file, or an image over options.max_pixels.
Image8 DecodePhotoGray(const std::vector<std::uint8_t>& bytes, const std::string& what,
                       const DecodeOptions& options = {});

// The file at `path`, read and decoded to grey; errors name the path (no
// such file, unreadable, and DecodePhotoGray's).
Image8 ReadPhotoGray(const std::string& path, const DecodeOptions& options = {});

// `image` (1 or 3 channels) as a PNG file's bytes, zlib level `compression`
// (0..9, clamped).
std::vector<std::uint8_t> EncodePng(const Image8& image, int compression = 6);
// `image` (1 or 3 channels) as a JPEG file's bytes, quality 1..100.
std::vector<std::uint8_t> EncodeJpeg(const Image8& image, int quality = 92);
// EncodeJpeg at `jpeg_quality`, or EncodePng at level 3 (fast, and a photo's
// noise compresses little more at higher levels).
std::vector<std::uint8_t> EncodePhoto(const Image8& image, PhotoFormat format, int jpeg_quality = 92);

// Writes `image` to `path`, in the format of its extension (.jpg, .jpeg,
// .png). Throws brushlab::Error naming the path for another extension, an
// image that cannot be encoded, or a file that cannot be written.
void WritePhoto(const Image8& image, const std::string& path, int jpeg_quality = 92);

}  // namespace brushlab
