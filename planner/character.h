#pragma once

// Characters to write: stroke outlines (closed polygons) and medial axes
// (polylines in stroke direction), in stroke order.
//
// Sources:
//  - hanzi-writer-data (npm, derived from Make Me a Hanzi): one JSON per
//    character, `strokes` = SVG path outlines, `medians` = point lists, in a
//    1024-unit em box with y up, from 900 (top) down to -124 (bottom);
//  - a JSON file in that format (`--json FILE`);
//  - an image of calligraphy (planner/image_input.h).
//
// Em coordinates are mapped to the sheet frame (docs/design.md: mm, x right, y
// away from the operator) by a CharacterPlacement: the em box, 1024 units
// square, becomes size_mm square with its centre at (x_mm, y_mm). Both frames
// have y up, so no flip is needed.

#include <Eigen/Core>

#include <string>
#include <vector>

namespace brushlab {

using Vec2 = Eigen::Vector2d;
using Polyline2 = std::vector<Vec2>;

// The em box of hanzi-writer-data: 1024 units, y from -124 to 900.
inline constexpr double kEmUnits = 1024.0;
inline constexpr double kEmBottom = -124.0;

struct CharacterStroke {
  // Closed outline, first point not repeated, counter-clockwise or
  // clockwise as the source has it.
  Polyline2 outline;
  // Closed outlines of the holes inside it (the counters of 口, 日, 国 when
  // the stroke's region comes from an image), not ink; may be empty.
  std::vector<Polyline2> holes;
  // Medial axis from the stroke's start to its end (at least 2 points).
  Polyline2 median;
  // The stroke's width at each median point, when the source knows it (an
  // image's distance transform); empty = measure chords of the outline.
  std::vector<double> median_width;
};

struct Character {
  // The character as UTF-8 (e.g. "永"), or a name for an image.
  std::string name;
  // Where it came from: a file path, for errors and provenance.
  std::string source;
  std::vector<CharacterStroke> strokes;
};

struct SvgPathOptions {
  // Largest distance between a flattened curve and the true curve, in the
  // path's units (em units for hanzi-writer-data: 0.25 = 0.025 mm at 100 mm),
  // > 0.
  double tolerance = 0.25;

  void Check() const;
};

// The subpaths of an SVG path's `d` string as polylines: M/m, L/l, H/h,
// V/v, Q/q, C/c, Z/z (curves flattened to options.tolerance). A closed
// subpath does not repeat its first point. Throws brushlab::Error naming
// `where` and the character offset of a bad command or number.
std::vector<Polyline2> ParseSvgPath(const std::string& d, const std::string& where,
                                    const SvgPathOptions& options = {});

// A character from JSON text in the hanzi-writer-data format (em units).
// `source` names it in errors. Throws brushlab::Error for bad JSON, missing
// or mismatched `strokes`/`medians`, a broken path or a median with fewer
// than 2 points, naming the stroke.
Character ParseCharacterJson(const std::string& json_text, const std::string& name,
                             const std::string& source, const SvgPathOptions& options = {});

// The folder of hanzi-writer-data's per-character JSON files: `option`
// when given, else $BRUSHLAB_HANZI_DATA, else node_modules/hanzi-writer-data
// in the folder of the executable or one above it (a build tree inside the
// source tree), the current folder or one above it, or the source tree the
// program was built from. Throws brushlab::Error listing where it looked.
std::string FindHanziDataDir(const std::string& option = "");

// Reads `<data_dir>/<character>.json`. Throws brushlab::Error if the
// character is not in the data ("'X' (U+0058) is not in hanzi-writer-data
// at DIR").
Character LoadHanziCharacter(const std::string& character, const std::string& data_dir,
                             const SvgPathOptions& options = {});
// Every character of the UTF-8 `text`, in order, as LoadHanziCharacter.
std::vector<Character> LoadHanziCharacters(const std::string& text, const std::string& data_dir,
                                           const SvgPathOptions& options = {});
Character LoadCharacterJson(const std::string& path, const SvgPathOptions& options = {});

// The UTF-8 characters of `text` (each a string), spaces and controls
// dropped. Throws brushlab::Error for invalid UTF-8.
std::vector<std::string> SplitUtf8(const std::string& text);
// "U+6C38".
std::string CodePointName(const std::string& character);

// Where a character's em box goes on the sheet.
struct CharacterPlacement {
  // Centre of the em box, sheet frame, mm.
  double x_mm = 0.0;
  double y_mm = 0.0;
  // Side of the em box, mm, > 0.
  double size_mm = 100.0;
};

// Em units to sheet millimetres.
Vec2 SheetFromEm(const CharacterPlacement& placement, const Vec2& p_in_em);
Character PlaceCharacter(const Character& em, const CharacterPlacement& placement);

struct PassageLayoutOptions {
  // Side of each character's em box, mm.
  double size_mm = 100.0;
  // Gap between neighbouring em boxes in a column and between columns, mm.
  double gap_mm = 10.0;
  // Characters per column; 0 = as many as fit between the first
  // character's top and the sheet's bottom margin.
  int per_column = 0;
  // Centre of the first character (top of the rightmost column), sheet
  // frame, mm.
  double first_x_mm = 210.0;
  double first_y_mm = 148.5;
  // Sheet bottom margin for per_column = 0, mm.
  double bottom_margin_mm = 10.0;

  void Check() const;
};

// Placements of `count` characters as a calligrapher writes a passage:
// columns top to bottom, columns from right to left.
std::vector<CharacterPlacement> LayoutPassage(int count, const PassageLayoutOptions& options);

// The first character's centre that centres the passage's block of em
// boxes on a sheet of that size.
Vec2 CentredFirstCharacter(int count, const PassageLayoutOptions& options, double sheet_width_mm,
                           double sheet_height_mm);

}  // namespace brushlab
