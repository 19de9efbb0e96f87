#include "imaging/photo_io.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "datasets/error.h"
#include "datasets/provenance.h"

namespace brushlab {
namespace {
// Width and height from a PNG or JPEG header, {0, 0} when not found.
std::pair<std::uint64_t, std::uint64_t> HeaderSize(const std::vector<std::uint8_t>& b) {
  if (b.size() >= 24 && b[0] == 0x89 && b[1] == 'P') {
    auto be32 = [&](std::size_t i) {
      return (std::uint64_t{b[i]} << 24) | (std::uint64_t{b[i + 1]} << 16) |
             (std::uint64_t{b[i + 2]} << 8) | b[i + 3];
    };
    return {be32(16), be32(20)};
  }
  if (b.size() >= 4 && b[0] == 0xFF && b[1] == 0xD8) {
    std::size_t i = 2;
    while (i + 9 < b.size()) {
      if (b[i] != 0xFF) return {0, 0};
      const std::uint8_t marker = b[i + 1];
      const std::size_t length = (std::size_t{b[i + 2]} << 8) | b[i + 3];
      const bool sof = marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 &&
                       marker != 0xCC;
      if (sof) {
        return {(std::uint64_t{b[i + 7]} << 8) | b[i + 8], (std::uint64_t{b[i + 5]} << 8) | b[i + 6]};
      }
      i += 2 + length;
    }
  }
  return {0, 0};
}

bool EndsWithJpegEoi(const std::vector<std::uint8_t>& b) {
  std::size_t n = b.size();
  while (n > 0 && b[n - 1] == 0) --n;  // some writers pad
  return n >= 2 && b[n - 2] == 0xFF && b[n - 1] == 0xD9;
}

bool HasPngEnd(const std::vector<std::uint8_t>& b) {
  static const std::uint8_t kIend[] = {'I', 'E', 'N', 'D'};
  return b.size() >= 12 &&
         std::search(b.end() - std::min<std::size_t>(b.size(), 64), b.end(), std::begin(kIend),
                     std::end(kIend)) != b.end();
}

// "" when every chunk of the PNG up to IEND holds the data its CRC was
// computed over, else which chunk does not: libpng would print its own
// line on stderr for such a file before OpenCV gives up.
std::string DamagedPngChunk(const std::vector<std::uint8_t>& b) {
  std::size_t at = 8;
  while (at + 12 <= b.size()) {
    const std::uint32_t length = (std::uint32_t{b[at]} << 24) | (std::uint32_t{b[at + 1]} << 16) |
                                 (std::uint32_t{b[at + 2]} << 8) | std::uint32_t{b[at + 3]};
    const std::string type(b.begin() + static_cast<std::ptrdiff_t>(at + 4), b.begin() + static_cast<std::ptrdiff_t>(at + 8));
    if (length > b.size() - at - 12) return "chunk " + type + " at byte " + std::to_string(at) + " runs past the end";
    const std::size_t crc_at = at + 8 + length;
    const std::uint32_t stored = (std::uint32_t{b[crc_at]} << 24) | (std::uint32_t{b[crc_at + 1]} << 16) |
                                 (std::uint32_t{b[crc_at + 2]} << 8) | std::uint32_t{b[crc_at + 3]};
    if (Crc32(b.data() + at + 4, length + 4) != stored) {
      return "chunk " + type + " at byte " + std::to_string(at) + " fails its CRC";
    }
    if (type == "IEND") return "";
    at = crc_at + 4;
  }
  return "no IEND chunk";
}
// The image as OpenCV's BGR (or grey) Mat for imencode; `what` names it in
// the errors.
cv::Mat ForEncoding(const Image8& image, const std::string& what) {
  if (image.channels != 1 && image.channels != 3) {
    throw Error(what + ": cannot encode an image with " + std::to_string(image.channels) + " channels");
  }
  if (image.width == 0 || image.height == 0 || image.pixels.size() != image.width * image.height * image.channels) {
    throw Error(what + ": the image's pixels do not match its size (" + std::to_string(image.width) + " x " +
                std::to_string(image.height) + " x " + std::to_string(image.channels) + ", " +
                std::to_string(image.pixels.size()) + " bytes)");
  }
  const cv::Mat view(static_cast<int>(image.height), static_cast<int>(image.width),
                     image.channels == 3 ? CV_8UC3 : CV_8UC1, const_cast<std::uint8_t*>(image.pixels.data()));
  if (image.channels == 1) return view;
  cv::Mat bgr;
  cv::cvtColor(view, bgr, cv::COLOR_RGB2BGR);
  return bgr;
}

std::vector<std::uint8_t> Encode(const Image8& image, const char* extension, const std::vector<int>& params,
                                 const std::string& format) {
  const cv::Mat mat = ForEncoding(image, "photo");
  std::vector<std::uint8_t> bytes;
  bool ok = false;
  try {
    ok = cv::imencode(extension, mat, bytes, params);
  } catch (const cv::Exception& e) {
    throw Error("photo: encoding a " + std::to_string(image.width) + " x " + std::to_string(image.height) +
                " image as " + format + " failed: " + e.what());
  }
  if (!ok) {
    throw Error("photo: encoding a " + std::to_string(image.width) + " x " + std::to_string(image.height) +
                " image as " + format + " failed");
  }
  return bytes;
}

}  // namespace

std::string PhotoFormatToString(PhotoFormat format) {
  return format == PhotoFormat::kPng ? "png" : "jpeg";
}

PhotoFormat StringToPhotoFormat(const std::string& text) {
  if (text == "jpeg" || text == "jpg") return PhotoFormat::kJpeg;
  if (text == "png") return PhotoFormat::kPng;
  throw Error("unknown photo format '" + text + "' (jpeg or png)");
}

std::string PhotoMimeType(PhotoFormat format) {
  return format == PhotoFormat::kPng ? "image/png" : "image/jpeg";
}

PhotoFormat PhotoFormatOfPath(const std::string& path) {
  std::string extension = std::filesystem::path(path).extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
  if (extension == ".png") return PhotoFormat::kPng;
  if (extension == ".jpg" || extension == ".jpeg") return PhotoFormat::kJpeg;
  throw Error(path + ": unknown photo extension '" + extension + "' (.jpg, .jpeg or .png)");
}

void DecodeOptions::Check() const {
  if (max_pixels == 0) throw Error("DecodeOptions: max_pixels must be > 0");
}

std::string PhotoMimeTypeOf(const std::vector<std::uint8_t>& b, const std::string& what) {
  if (b.size() >= 8 && b[0] == 0x89 && b[1] == 'P' && b[2] == 'N' && b[3] == 'G') return "image/png";
  if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return "image/jpeg";
  if (b.size() >= 4 && ((b[0] == 'I' && b[1] == 'I' && b[2] == 42 && b[3] == 0) ||
                        (b[0] == 'M' && b[1] == 'M' && b[2] == 0 && b[3] == 42))) {
    return "image/tiff";
  }
  throw Error(what + ": not a PNG, JPEG or TIFF image (" + std::to_string(b.size()) + " bytes)");
}

// Lends OpenCV the pixels of an image as the memory of the first Mat it
// allocates with this allocator when that Mat has exactly their size, so
// that a photo is decoded straight into them: no second 24 MB buffer (new
// memory, dear to touch), no copy. Any other Mat gets memory of its own.
class LendingAllocator : public cv::MatAllocator {
 public:
  explicit LendingAllocator(std::vector<std::uint8_t>& pixels) : pixels_(pixels) {}

  cv::UMatData* allocate(int dims, const int* sizes, int type, void* data, size_t* step,
                         cv::AccessFlag /*flags*/, cv::UMatUsageFlags /*usage*/) const override {
    // Continuous, as cv::Mat::create asks for.
    std::size_t total = CV_ELEM_SIZE(type);
    for (int i = dims - 1; i >= 0; --i) {
      if (step != nullptr) step[i] = total;
      total *= static_cast<std::size_t>(sizes[i]);
    }
    auto* u = new cv::UMatData(this);
    if (data == nullptr && !lent_ && total == pixels_.size()) {
      data = pixels_.data();
      lent_ = true;
    }
    if (data != nullptr) {
      u->flags |= cv::UMatData::USER_ALLOCATED;
    } else {
      data = cv::fastMalloc(total);
    }
    u->data = u->origdata = static_cast<uchar*>(data);
    u->size = total;
    return u;
  }

  bool allocate(cv::UMatData* u, cv::AccessFlag /*flags*/,
                cv::UMatUsageFlags /*usage*/) const override {
    return u != nullptr;
  }

  void deallocate(cv::UMatData* u) const override {
    if (u == nullptr) return;
    if (!(u->flags & cv::UMatData::USER_ALLOCATED)) cv::fastFree(u->origdata);
    delete u;
  }

 private:
  std::vector<std::uint8_t>& pixels_;
  mutable bool lent_ = false;
};

Image8 DecodePhotoGray(const std::vector<std::uint8_t>& bytes, const std::string& what,
                       const DecodeOptions& options) {
  options.Check();
  const std::string mime = PhotoMimeTypeOf(bytes, what);
  if (mime == "image/jpeg" && !EndsWithJpegEoi(bytes)) {
    throw Error(what + ": the JPEG is truncated (no end-of-image marker)");
  }
  if (mime == "image/png" && !HasPngEnd(bytes)) {
    throw Error(what + ": the PNG is truncated (no IEND chunk)");
  }
  if (mime == "image/png") {
    if (const std::string damaged = DamagedPngChunk(bytes); !damaged.empty()) {
      throw Error(what + ": the PNG is damaged: " + damaged);
    }
  }
  const auto [w, h] = HeaderSize(bytes);
  if (w * h > options.max_pixels) {
    throw Error(what + ": the image is " + std::to_string(w) + " x " + std::to_string(h) +
                " px, over the limit of " + std::to_string(options.max_pixels) + " pixels");
  }
  // Decoded into the result's pixels where the header tells the size;
  // copied into them where it does not, or where OpenCV turns the photo
  // (EXIF orientation).
  Image8 out = AllocateImage(h, w, 1);
  LendingAllocator lend(out.pixels);
  cv::Mat image;
  image.allocator = &lend;
  try {
    cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8U,
                         const_cast<std::uint8_t*>(bytes.data())),
                 cv::IMREAD_GRAYSCALE, &image);
  } catch (const cv::Exception& e) {
    throw Error(what + ": cannot decode the image: " + e.what());
  }
  if (image.empty()) throw Error(what + ": cannot decode the image (corrupt " + mime + ")");
  if (static_cast<std::uint64_t>(image.total()) > options.max_pixels) {
    throw Error(what + ": the image has " + std::to_string(image.total()) +
                " pixels, over the limit of " + std::to_string(options.max_pixels));
  }
  if (image.data == out.pixels.data() && image.isContinuous() &&
      static_cast<std::uint64_t>(image.rows) == h && static_cast<std::uint64_t>(image.cols) == w) {
    return out;
  }
  Image8 copy = AllocateImage(static_cast<std::uint64_t>(image.rows),
                              static_cast<std::uint64_t>(image.cols), 1);
  for (int r = 0; r < image.rows; ++r) {
    std::copy(image.ptr(r), image.ptr(r) + image.cols, copy.pixels.begin() + r * image.cols);
  }
  image.release();
  return copy;
}

Image8 ReadPhotoGray(const std::string& path, const DecodeOptions& options) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    throw Error(path + (std::filesystem::exists(path, error) ? ": not a regular file" : ": no such image file"));
  }
  return DecodePhotoGray(ReadFileBytes(path), path, options);
}

std::vector<std::uint8_t> EncodePng(const Image8& image, int compression) {
  return Encode(image, ".png", {cv::IMWRITE_PNG_COMPRESSION, std::clamp(compression, 0, 9)}, "PNG");
}

std::vector<std::uint8_t> EncodeJpeg(const Image8& image, int quality) {
  if (quality < 1 || quality > 100) throw Error("photo: jpeg quality must be in [1, 100]");
  return Encode(image, ".jpg", {cv::IMWRITE_JPEG_QUALITY, quality}, "JPEG");
}

std::vector<std::uint8_t> EncodePhoto(const Image8& image, PhotoFormat format, int jpeg_quality) {
  return format == PhotoFormat::kJpeg ? EncodeJpeg(image, jpeg_quality) : EncodePng(image, 3);
}

void WritePhoto(const Image8& image, const std::string& path, int jpeg_quality) {
  const std::vector<std::uint8_t> bytes = EncodePhoto(image, PhotoFormatOfPath(path), jpeg_quality);
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) throw Error(path + ": cannot write the photo");
}

}  // namespace brushlab
