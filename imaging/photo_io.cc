#include "imaging/photo_io.h"

#include <algorithm>
#include <cctype>
#include <csetjmp>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>

// jpeglib.h needs FILE and size_t declared before it.
#include <jpeglib.h>
#include <png.h>
#include <tiffio.h>

#include <opencv2/core.hpp>

#include "datasets/error.h"
#include "datasets/provenance.h"

namespace brushlab {
namespace {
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
// line on stderr for such a file before it gives up.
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
// Where an image's size is checked and its pixels allocated, between the
// codec's header and its pixels.
using Allocate = std::function<std::uint8_t*(std::uint64_t width, std::uint64_t height)>;

void CheckEncodable(const Image8& image) {
  if (image.channels != 1 && image.channels != 3) {
    throw Error("photo: cannot encode an image with " + std::to_string(image.channels) + " channels");
  }
  if (image.width == 0 || image.height == 0 || image.pixels.size() != image.width * image.height * image.channels) {
    throw Error("photo: the image's pixels do not match its size (" + std::to_string(image.width) + " x " +
                std::to_string(image.height) + " x " + std::to_string(image.channels) + ", " +
                std::to_string(image.pixels.size()) + " bytes)");
  }
}

// libjpeg's errors end its call by longjmp to the caller's setjmp (the only
// way out of its error_exit); the frames between hold no C++ objects with
// destructors. Its warnings (corrupt data it decodes anyway) are not
// printed: library code never prints.
struct JpegError {
  jpeg_error_mgr manager;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void JpegErrorExit(j_common_ptr codec) {
  auto* error = reinterpret_cast<JpegError*>(codec->err);
  (*codec->err->format_message)(codec, error->message);
  std::longjmp(error->jump, 1);
}

void JpegSilent(j_common_ptr /*codec*/) {}

// The EXIF orientation (1..8) of a JPEG's APP1 segment, 1 when it has none.
int ExifOrientation(const jpeg_saved_marker_ptr markers) {
  for (jpeg_saved_marker_ptr m = markers; m != nullptr; m = m->next) {
    const std::uint8_t* d = m->data;
    const std::size_t n = m->data_length;
    if (m->marker != JPEG_APP0 + 1 || n < 14 || std::memcmp(d, "Exif\0\0", 6) != 0) continue;
    const std::uint8_t* tiff = d + 6;
    const std::size_t size = n - 6;
    const bool little = tiff[0] == 'I';
    const auto u16 = [&](std::size_t at) -> std::uint32_t {
      return little ? tiff[at] | (tiff[at + 1] << 8) : (tiff[at] << 8) | tiff[at + 1];
    };
    const auto u32 = [&](std::size_t at) -> std::uint32_t { return little ? u16(at) | (u16(at + 2) << 16) : (u16(at) << 16) | u16(at + 2); };
    const std::size_t ifd = u32(4);
    if (ifd + 2 > size) return 1;
    const std::uint32_t entries = u16(ifd);
    for (std::uint32_t k = 0; k < entries && ifd + 2 + 12 * (k + 1) <= size; ++k) {
      const std::size_t e = ifd + 2 + 12 * k;
      if (u16(e) == 0x0112) {
        const std::uint32_t value = u16(e + 8);
        return value >= 1 && value <= 8 ? static_cast<int>(value) : 1;
      }
    }
    return 1;
  }
  return 1;
}

// Decodes a JPEG to grey: libjpeg's own luma (a colour JPEG's Y channel; a
// CMYK one through its inks). "" or what went wrong; *orientation from its
// EXIF.
std::string DecodeJpegGray(const std::vector<std::uint8_t>& bytes, const Allocate& allocate, int* orientation) {
  jpeg_decompress_struct codec{};
  JpegError error{};
  codec.err = jpeg_std_error(&error.manager);
  error.manager.error_exit = JpegErrorExit;
  error.manager.output_message = JpegSilent;
  // Set after setjmp and read after its longjmp: volatile, so the value is
  // the one last stored, not a register's copy from before.
  std::uint8_t* volatile cmyk_row = nullptr;
  if (setjmp(error.jump) != 0) {
    std::free(cmyk_row);
    jpeg_destroy_decompress(&codec);
    return error.message;
  }
  jpeg_create_decompress(&codec);
  jpeg_mem_src(&codec, bytes.data(), static_cast<unsigned long>(bytes.size()));
  jpeg_save_markers(&codec, JPEG_APP0 + 1, 0xFFFF);
  jpeg_read_header(&codec, TRUE);
  *orientation = ExifOrientation(codec.marker_list);
  const bool cmyk = codec.num_components == 4;
  codec.out_color_space = cmyk ? JCS_CMYK : JCS_GRAYSCALE;
  jpeg_start_decompress(&codec);
  std::uint8_t* pixels = nullptr;
  try {
    pixels = allocate(codec.output_width, codec.output_height);
  } catch (...) {  // refused (empty, over the limit): the codec's memory is freed
    jpeg_destroy_decompress(&codec);
    throw;
  }
  if (cmyk) cmyk_row = static_cast<std::uint8_t*>(std::malloc(4 * std::size_t{codec.output_width}));
  while (codec.output_scanline < codec.output_height) {
    std::uint8_t* row = pixels + std::size_t{codec.output_scanline} * codec.output_width;
    JSAMPROW target = cmyk ? cmyk_row : row;
    jpeg_read_scanlines(&codec, &target, 1);
    if (!cmyk) continue;
    // Adobe's inverted CMYK to RGB, then the luma weights (0.299, 0.587,
    // 0.114 in 14-bit fixed point).
    for (std::size_t c = 0; c < codec.output_width; ++c) {
      const int k = cmyk_row[4 * c + 3];
      const int r = k - ((255 - cmyk_row[4 * c]) * k >> 8);
      const int g = k - ((255 - cmyk_row[4 * c + 1]) * k >> 8);
      const int b = k - ((255 - cmyk_row[4 * c + 2]) * k >> 8);
      row[c] = static_cast<std::uint8_t>((r * 4899 + g * 9617 + b * 1868 + (1 << 13)) >> 14);
    }
  }
  jpeg_finish_decompress(&codec);
  std::free(cmyk_row);
  jpeg_destroy_decompress(&codec);
  return "";
}

// libpng's errors, as libjpeg's: longjmp out, the message kept, warnings
// dropped.
struct PngReader {
  const std::vector<std::uint8_t>* bytes = nullptr;
  std::size_t at = 0;
  char message[256] = "";
};

void PngErrorExit(png_structp png, png_const_charp message) {
  auto* reader = static_cast<PngReader*>(png_get_error_ptr(png));
  std::snprintf(reader->message, sizeof reader->message, "%s", message);
  png_longjmp(png, 1);
}

void PngSilent(png_structp /*png*/, png_const_charp /*message*/) {}

void PngRead(png_structp png, png_bytep out, png_size_t n) {
  auto* reader = static_cast<PngReader*>(png_get_io_ptr(png));
  if (n > reader->bytes->size() - reader->at) png_error(png, "the PNG ends early");
  std::memcpy(out, reader->bytes->data() + reader->at, n);
  reader->at += n;
}

// Decodes a PNG to 8-bit grey: 16 bits stripped, alpha dropped, a palette
// expanded, colour by libpng's weighted sum (0.299 red, 0.587 green).
std::string DecodePngGray(const std::vector<std::uint8_t>& bytes, const Allocate& allocate) {
  PngReader reader;
  reader.bytes = &bytes;
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &reader, PngErrorExit, PngSilent);
  if (png == nullptr) return "out of memory";
  png_infop info = png_create_info_struct(png);
  png_bytep* volatile rows = nullptr;  // set after setjmp: see DecodeJpegGray
  if (info == nullptr || setjmp(png_jmpbuf(png)) != 0) {
    std::free(rows);
    png_destroy_read_struct(&png, &info, nullptr);
    return reader.message[0] != 0 ? reader.message : "out of memory";
  }
  png_set_read_fn(png, &reader, PngRead);
  png_read_info(png, info);
  const png_uint_32 width = png_get_image_width(png, info), height = png_get_image_height(png, info);
  const int depth = png_get_bit_depth(png, info), type = png_get_color_type(png, info);
  if (depth > 8) png_set_strip_16(png);
  png_set_strip_alpha(png);
  if (type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
  if ((type & PNG_COLOR_MASK_COLOR) == 0 && depth < 8) png_set_expand_gray_1_2_4_to_8(png);
  if (type & PNG_COLOR_MASK_COLOR) png_set_rgb_to_gray(png, 1, 0.299, 0.587);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  std::uint8_t* pixels = nullptr;
  try {
    pixels = allocate(width, height);
  } catch (...) {  // refused (empty, over the limit): libpng's memory is freed
    png_destroy_read_struct(&png, &info, nullptr);
    throw;
  }
  rows = static_cast<png_bytep*>(std::malloc(sizeof(png_bytep) * height));
  if (rows == nullptr) png_error(png, "out of memory");
  for (png_uint_32 r = 0; r < height; ++r) rows[r] = pixels + std::size_t{r} * width;
  png_read_image(png, rows);
  png_read_end(png, nullptr);
  std::free(rows);
  png_destroy_read_struct(&png, &info, nullptr);
  return "";
}

// libtiff reads from memory through these; its messages are kept, per
// thread, for the error.
struct TiffReader {
  const std::vector<std::uint8_t>* bytes = nullptr;
  toff_t at = 0;
};
thread_local std::string tiff_message;

void TiffMessage(const char* module, const char* format, va_list args) {
  char text[512];
  std::vsnprintf(text, sizeof text, format, args);
  tiff_message = std::string(module != nullptr ? module : "tiff") + ": " + text;
}

void TiffIgnore(const char* /*module*/, const char* /*format*/, va_list /*args*/) {}

tsize_t TiffRead(thandle_t handle, tdata_t out, tsize_t n) {
  auto* reader = static_cast<TiffReader*>(handle);
  const toff_t size = reader->bytes->size();
  const toff_t take = reader->at >= size ? 0 : std::min<toff_t>(static_cast<toff_t>(n), size - reader->at);
  std::memcpy(out, reader->bytes->data() + reader->at, take);
  reader->at += take;
  return static_cast<tsize_t>(take);
}

tsize_t TiffWrite(thandle_t /*handle*/, tdata_t /*data*/, tsize_t /*n*/) { return 0; }

toff_t TiffSeek(thandle_t handle, toff_t offset, int whence) {
  auto* reader = static_cast<TiffReader*>(handle);
  const toff_t base = whence == SEEK_SET ? 0 : whence == SEEK_CUR ? reader->at : reader->bytes->size();
  reader->at = base + offset;
  return reader->at;
}

int TiffClose(thandle_t /*handle*/) { return 0; }

toff_t TiffSize(thandle_t handle) { return static_cast<TiffReader*>(handle)->bytes->size(); }

// Decodes a TIFF's first image to grey: libtiff's RGBA reading (any layout,
// tiles or strips, turned upright) in bands of rows, then the luma weights
// (0.299, 0.587, 0.114 in 14-bit fixed point).
std::string DecodeTiffGray(const std::vector<std::uint8_t>& bytes, const std::string& what,
                           const Allocate& allocate) {
  TIFFSetErrorHandler(TiffMessage);
  TIFFSetWarningHandler(TiffIgnore);
  tiff_message = "not a readable TIFF";
  TiffReader reader;
  reader.bytes = &bytes;
  TIFF* tiff = TIFFClientOpen(what.c_str(), "rm", &reader, TiffRead, TiffWrite, TiffSeek, TiffClose, TiffSize,
                              nullptr, nullptr);
  if (tiff == nullptr) return tiff_message;
  std::string result;
  char message[1024] = "";
  TIFFRGBAImage image{};
  if (!TIFFRGBAImageOK(tiff, message) || !TIFFRGBAImageBegin(&image, tiff, 0, message)) {
    TIFFClose(tiff);
    return message[0] != 0 ? message : tiff_message;
  }
  image.req_orientation = ORIENTATION_TOPLEFT;
  const std::uint32_t width = image.width, height = image.height;
  std::uint8_t* pixels = nullptr;
  try {
    pixels = allocate(width, height);
  } catch (...) {
    TIFFRGBAImageEnd(&image);
    TIFFClose(tiff);
    throw;
  }
  constexpr std::uint32_t kBandRows = 64;
  std::vector<std::uint32_t> band(std::size_t{width} * kBandRows);
  for (std::uint32_t r0 = 0; r0 < height && result.empty(); r0 += kBandRows) {
    const std::uint32_t rows = std::min(kBandRows, height - r0);
    image.row_offset = static_cast<int>(r0);
    image.col_offset = 0;
    if (!TIFFRGBAImageGet(&image, band.data(), width, rows)) {
      result = tiff_message;
      break;
    }
    for (std::size_t k = 0; k < std::size_t{width} * rows; ++k) {
      const std::uint32_t p = band[k];
      pixels[std::size_t{r0} * width + k] = static_cast<std::uint8_t>(
          (TIFFGetR(p) * 4899 + TIFFGetG(p) * 9617 + TIFFGetB(p) * 1868 + (1 << 13)) >> 14);
    }
  }
  TIFFRGBAImageEnd(&image);
  TIFFClose(tiff);
  return result;
}

// Writes a JPEG to memory; "" or what went wrong.
std::string EncodeJpegBytes(const Image8& image, int quality, std::vector<std::uint8_t>* bytes) {
  jpeg_compress_struct codec{};
  JpegError error{};
  codec.err = jpeg_std_error(&error.manager);
  error.manager.error_exit = JpegErrorExit;
  error.manager.output_message = JpegSilent;
  unsigned char* buffer = nullptr;
  unsigned long size = 0;
  if (setjmp(error.jump) != 0) {
    jpeg_destroy_compress(&codec);
    std::free(buffer);
    return error.message;
  }
  jpeg_create_compress(&codec);
  jpeg_mem_dest(&codec, &buffer, &size);
  codec.image_width = static_cast<JDIMENSION>(image.width);
  codec.image_height = static_cast<JDIMENSION>(image.height);
  codec.input_components = static_cast<int>(image.channels);
  codec.in_color_space = image.channels == 3 ? JCS_RGB : JCS_GRAYSCALE;
  jpeg_set_defaults(&codec);
  jpeg_set_quality(&codec, quality, TRUE);
  jpeg_start_compress(&codec, TRUE);
  const std::size_t stride = image.width * image.channels;
  while (codec.next_scanline < codec.image_height) {
    JSAMPROW row = const_cast<std::uint8_t*>(image.pixels.data()) + codec.next_scanline * stride;
    jpeg_write_scanlines(&codec, &row, 1);
  }
  jpeg_finish_compress(&codec);
  jpeg_destroy_compress(&codec);
  bytes->assign(buffer, buffer + size);
  std::free(buffer);
  return "";
}

struct PngWriter {
  std::vector<std::uint8_t>* bytes = nullptr;
  char message[256] = "";
};

void PngWriteError(png_structp png, png_const_charp message) {
  auto* writer = static_cast<PngWriter*>(png_get_error_ptr(png));
  std::snprintf(writer->message, sizeof writer->message, "%s", message);
  png_longjmp(png, 1);
}

void PngWrite(png_structp png, png_bytep data, png_size_t n) {
  auto* writer = static_cast<PngWriter*>(png_get_io_ptr(png));
  writer->bytes->insert(writer->bytes->end(), data, data + n);
}

void PngFlush(png_structp /*png*/) {}

// Writes a PNG to memory at zlib level `compression` (the run-length
// strategy: a photo's rows repeat little, and it is fast); "" or what went
// wrong.
std::string EncodePngBytes(const Image8& image, int compression, std::vector<std::uint8_t>* bytes) {
  PngWriter writer;
  writer.bytes = bytes;
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &writer, PngWriteError, PngSilent);
  if (png == nullptr) return "out of memory";
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png)) != 0) {
    png_destroy_write_struct(&png, &info);
    return writer.message[0] != 0 ? writer.message : "out of memory";
  }
  png_set_write_fn(png, &writer, PngWrite, PngFlush);
  png_set_compression_mem_level(png, 9);
  png_set_compression_level(png, compression);
  png_set_compression_strategy(png, 3);  // Z_RLE
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width), static_cast<png_uint_32>(image.height), 8,
               image.channels == 3 ? PNG_COLOR_TYPE_RGB : PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  const std::size_t stride = image.width * image.channels;
  for (std::size_t r = 0; r < image.height; ++r) {
    png_write_row(png, const_cast<std::uint8_t*>(image.pixels.data()) + r * stride);
  }
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return "";
}

// `image` turned upright by its EXIF orientation (1: as it is).
Image8 Oriented(Image8 image, int orientation) {
  if (orientation <= 1) return image;
  const cv::Mat in(static_cast<int>(image.height), static_cast<int>(image.width), CV_8U, image.pixels.data());
  const bool transposed = orientation >= 5;
  Image8 out = AllocateImage(transposed ? image.width : image.height, transposed ? image.height : image.width, 1);
  cv::Mat result(static_cast<int>(out.height), static_cast<int>(out.width), CV_8U, out.pixels.data());
  // As OpenCV's imdecode turns them.
  switch (orientation) {
    case 2: cv::flip(in, result, 1); break;
    case 3: cv::flip(in, result, -1); break;
    case 4: cv::flip(in, result, 0); break;
    case 5: cv::transpose(in, result); break;
    case 6: cv::transpose(in, result); cv::flip(result, result, 1); break;
    case 7: cv::transpose(in, result); cv::flip(result, result, -1); break;
    default: cv::transpose(in, result); cv::flip(result, result, 0); break;
  }
  return out;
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
  // Decoded straight into the result's pixels, allocated once the codec
  // has read the size (and refused over the limit before any pixel).
  Image8 out;
  const Allocate allocate = [&](std::uint64_t w, std::uint64_t h) {
    if (w == 0 || h == 0) throw Error(what + ": the image is empty (" + std::to_string(w) + " x " + std::to_string(h) + " px)");
    if (w * h > options.max_pixels) {
      throw Error(what + ": the image is " + std::to_string(w) + " x " + std::to_string(h) +
                  " px, over the limit of " + std::to_string(options.max_pixels) + " pixels");
    }
    out = AllocateImage(h, w, 1);
    return out.pixels.data();
  };
  int orientation = 1;
  const std::string failure = mime == "image/jpeg"  ? DecodeJpegGray(bytes, allocate, &orientation)
                              : mime == "image/png" ? DecodePngGray(bytes, allocate)
                                                    : DecodeTiffGray(bytes, what, allocate);
  if (!failure.empty()) throw Error(what + ": cannot decode the image (corrupt " + mime + "): " + failure);
  return Oriented(std::move(out), orientation);
}

Image8 ReadPhotoGray(const std::string& path, const DecodeOptions& options) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) {
    throw Error(path + (std::filesystem::exists(path, error) ? ": not a regular file" : ": no such image file"));
  }
  return DecodePhotoGray(ReadFileBytes(path), path, options);
}

std::vector<std::uint8_t> EncodePng(const Image8& image, int compression) {
  CheckEncodable(image);
  std::vector<std::uint8_t> bytes;
  bytes.reserve(image.pixels.size() / 2);
  if (const std::string failure = EncodePngBytes(image, std::clamp(compression, 0, 9), &bytes); !failure.empty()) {
    throw Error("photo: encoding a " + std::to_string(image.width) + " x " + std::to_string(image.height) +
                " image as PNG failed: " + failure);
  }
  return bytes;
}

std::vector<std::uint8_t> EncodeJpeg(const Image8& image, int quality) {
  if (quality < 1 || quality > 100) throw Error("photo: jpeg quality must be in [1, 100]");
  CheckEncodable(image);
  std::vector<std::uint8_t> bytes;
  if (const std::string failure = EncodeJpegBytes(image, quality, &bytes); !failure.empty()) {
    throw Error("photo: encoding a " + std::to_string(image.width) + " x " + std::to_string(image.height) +
                " image as JPEG failed: " + failure);
  }
  return bytes;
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
