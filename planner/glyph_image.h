#pragma once

// Characters drawn from a font: a glyph rendered by FreeType (OpenCV's
// freetype module) as black ink on white paper, for the planner's image
// input (planner/image_input.h) and its evaluation on shapes it did not get
// as stroke outlines, holes included (the counters of 口, 日, 国).
//
// The glyph's ink is centred in a square image of side em_px + 2 margin_px;
// the image input maps that side to the em box, so a glyph planned at size S
// mm has its own em square at S * GlyphEmFraction(options).

#include <string>
#include <vector>

#include "datasets/session.h"
#include "planner/character.h"
#include "planner/image_input.h"

namespace brushlab {

struct GlyphImageOptions {
  // A TrueType/OpenType font or collection; empty = FindCjkFont().
  std::string font_path;
  // The face in a collection: 2 = Noto Serif CJK SC in Debian's
  // NotoSerifCJK-Regular.ttc (its faces: JP, KR, SC, TC), >= 0.
  int face_index = 2;
  // Side of the font's em square, px (800: 0.125 mm a pixel at 100 mm), >= 64.
  int em_px = 800;
  // Paper around the em square on every side, px, >= 2.
  int margin_px = 40;

  void Check() const;
};

// `option` when given, else $BRUSHLAB_CJK_FONT, else Noto Serif CJK of
// Debian's fonts-noto-cjk. Throws brushlab::Error saying which package to
// install.
std::string FindCjkFont(const std::string& option = "");

// The glyph of one character (UTF-8) as a grey image (paper 255, ink 0).
// Throws brushlab::Error naming the font when it cannot be read or has no
// glyph for the character (nothing drawn), or the glyph does not fit.
Image8 RenderGlyph(const std::string& character, const GlyphImageOptions& options);

// em_px / (em_px + 2 margin_px).
double GlyphEmFraction(const GlyphImageOptions& options);

// Each character of `text` rendered and read back by the image input.
std::vector<Character> GlyphCharacters(const std::string& text, const GlyphImageOptions& glyph,
                                       const ImageInputOptions& input = {});

}  // namespace brushlab
