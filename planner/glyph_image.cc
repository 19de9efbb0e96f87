#include "planner/glyph_image.h"

#include <opencv2/freetype.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdlib>
#include <filesystem>

#include "datasets/error.h"

namespace brushlab {

void GlyphImageOptions::Check() const {
  if (face_index < 0) throw Error("glyph image: face_index must be >= 0");
  if (em_px < 64) throw Error("glyph image: em_px must be >= 64");
  if (margin_px < 2) throw Error("glyph image: margin_px must be >= 2");
}

std::string FindCjkFont(const std::string& option) {
  if (!option.empty()) {
    if (!std::filesystem::is_regular_file(option)) throw Error(option + ": no such font file");
    return option;
  }
  if (const char* env = std::getenv("BRUSHLAB_CJK_FONT"); env != nullptr && *env != '\0') {
    if (!std::filesystem::is_regular_file(env)) {
      throw Error(std::string("BRUSHLAB_CJK_FONT=") + env + ": no such font file");
    }
    return env;
  }
  const std::string debian = "/usr/share/fonts/opentype/noto/NotoSerifCJK-Regular.ttc";
  if (std::filesystem::is_regular_file(debian)) return debian;
  throw Error("no CJK font found (" + debian + "): install Debian's fonts-noto-cjk (tools/setup), "
              "set BRUSHLAB_CJK_FONT or pass --font FILE");
}

double GlyphEmFraction(const GlyphImageOptions& options) {
  return static_cast<double>(options.em_px) / (options.em_px + 2 * options.margin_px);
}

Image8 RenderGlyph(const std::string& character, const GlyphImageOptions& options) {
  options.Check();
  const std::string font = FindCjkFont(options.font_path);
  cv::Ptr<cv::freetype::FreeType2> freetype = cv::freetype::createFreeType2();
  try {
    freetype->loadFontData(font, options.face_index);
  } catch (const cv::Exception& e) {
    throw Error(font + ": cannot load face " + std::to_string(options.face_index) + ": " + e.what());
  }
  // Drawn on a canvas twice the em, then the ink centred on the output.
  const int em = options.em_px;
  cv::Mat canvas(2 * em, 2 * em, CV_8UC3, cv::Scalar::all(255));
  freetype->putText(canvas, character, cv::Point(em / 2, em + em / 2), em, cv::Scalar::all(0), -1,
                    cv::LINE_AA, true);
  cv::Mat grey;
  cv::cvtColor(canvas, grey, cv::COLOR_BGR2GRAY);
  std::vector<cv::Point> ink;
  cv::findNonZero(grey < 128, ink);
  if (ink.empty()) {
    throw Error(font + ": no glyph for '" + character + "' (" + CodePointName(character) + ")");
  }
  const cv::Rect box = cv::boundingRect(ink);
  const int side = em + 2 * options.margin_px;
  if (box.width > side - 4 || box.height > side - 4) {
    throw Error(font + ": the glyph of '" + character + "' is larger than the image");
  }
  cv::Mat out(side, side, CV_8U, cv::Scalar(255));
  const int x = (side - box.width) / 2, y = (side - box.height) / 2;
  // Anti-aliased edges kept: the image input thresholds them.
  grey(box).copyTo(out(cv::Rect(x, y, box.width, box.height)));
  Image8 image;
  image.width = static_cast<std::uint64_t>(side);
  image.height = static_cast<std::uint64_t>(side);
  image.channels = 1;
  image.pixels.assign(out.datastart, out.dataend);
  return image;
}

std::vector<Character> GlyphCharacters(const std::string& text, const GlyphImageOptions& glyph,
                                       const ImageInputOptions& input) {
  std::vector<Character> out;
  const std::string font = std::filesystem::path(FindCjkFont(glyph.font_path)).filename().string();
  for (const std::string& c : SplitUtf8(text)) {
    const Image8 image = RenderGlyph(c, glyph);
    Character character = CharacterFromGrey(image, c, font + " glyph '" + c + "'", input);
    out.push_back(std::move(character));
  }
  return out;
}

}  // namespace brushlab
