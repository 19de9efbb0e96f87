#include "planner/character.h"

#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "datasets/error.h"

namespace brushlab {
namespace {

namespace fs = std::filesystem;

class SvgPathReader {
 public:
  SvgPathReader(const std::string& d, const std::string& where, double tolerance)
      : d_(d), where_(where), tolerance_(tolerance) {}

  std::vector<Polyline2> Read() {
    char command = 0;
    SkipSeparators();
    while (pos_ < d_.size()) {
      const char c = d_[pos_];
      if (std::isalpha(static_cast<unsigned char>(c))) {
        if (std::string("MmLlHhVvQqCcZz").find(c) == std::string::npos) {
          Fail(std::string("unsupported command '") + c + "'");
        }
        command = c;
        ++pos_;
        if (command == 'Z' || command == 'z') {
          Close();
          command = 0;
        }
      } else if (command == 0) {
        Fail("a number where a command is expected");
      }
      if (command != 0) Segment(command);
      // An implicit repeat of M is L (SVG 1.1, 8.3.2).
      if (command == 'M') command = 'L';
      if (command == 'm') command = 'l';
      SkipSeparators();
    }
    Flush();
    return std::move(paths_);
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const {
    throw Error(where_ + ": bad SVG path at character " + std::to_string(pos_) + ": " + what);
  }

  void SkipSeparators() {
    while (pos_ < d_.size() &&
           (std::isspace(static_cast<unsigned char>(d_[pos_])) || d_[pos_] == ',')) {
      ++pos_;
    }
  }

  double Number() {
    SkipSeparators();
    if (pos_ >= d_.size()) Fail("the path ends where a number is expected");
    const char* begin = d_.c_str() + pos_;
    char* end = nullptr;
    const double value = std::strtod(begin, &end);
    if (end == begin || !std::isfinite(value)) Fail("expected a number");
    pos_ += static_cast<std::size_t>(end - begin);
    return value;
  }

  Vec2 Point(bool relative) {
    const double x = Number();
    const double y = Number();
    return relative ? Vec2(current_ + Vec2(x, y)) : Vec2(x, y);
  }

  void Segment(char command) {
    const bool relative = std::islower(static_cast<unsigned char>(command)) != 0;
    switch (std::toupper(static_cast<unsigned char>(command))) {
      case 'M': {
        Flush();
        current_ = Point(relative);
        start_ = current_;
        open_.push_back(current_);
        break;
      }
      case 'L':
        LineTo(Point(relative));
        break;
      case 'H': {
        const double x = Number();
        LineTo(Vec2(relative ? current_.x() + x : x, current_.y()));
        break;
      }
      case 'V': {
        const double y = Number();
        LineTo(Vec2(current_.x(), relative ? current_.y() + y : y));
        break;
      }
      case 'Q': {
        const Vec2 p1 = Point(relative);
        const Vec2 p2 = Point(relative);
        RequireStart();
        const Vec2 p0 = current_;
        // Chords of n equal parameter steps stay within |P0 - 2P1 + P2| / (4 n^2).
        const int n = Steps((p0 - 2 * p1 + p2).norm() / 4.0);
        for (int i = 1; i <= n; ++i) {
          const double t = static_cast<double>(i) / n, s = 1.0 - t;
          open_.push_back(s * s * p0 + 2 * s * t * p1 + t * t * p2);
        }
        current_ = p2;
        break;
      }
      case 'C': {
        const Vec2 p1 = Point(relative);
        const Vec2 p2 = Point(relative);
        const Vec2 p3 = Point(relative);
        RequireStart();
        const Vec2 p0 = current_;
        // |B''| <= 6 max(|P0 - 2P1 + P2|, |P1 - 2P2 + P3|); chord error <= |B''| / (8 n^2).
        const double m = std::max((p0 - 2 * p1 + p2).norm(), (p1 - 2 * p2 + p3).norm());
        const int n = Steps(6.0 * m / 8.0);
        for (int i = 1; i <= n; ++i) {
          const double t = static_cast<double>(i) / n, s = 1.0 - t;
          open_.push_back(s * s * s * p0 + 3 * s * s * t * p1 + 3 * s * t * t * p2 +
                          t * t * t * p3);
        }
        current_ = p3;
        break;
      }
    }
  }

  int Steps(double error_at_one_step) const {
    return std::clamp(static_cast<int>(std::ceil(std::sqrt(error_at_one_step / tolerance_))), 1,
                      1000);
  }

  void RequireStart() const {
    if (open_.empty()) Fail("a segment before the first M");
  }

  void LineTo(const Vec2& p) {
    RequireStart();
    open_.push_back(p);
    current_ = p;
  }

  void Close() {
    RequireStart();
    if (open_.size() > 1 && (open_.back() - open_.front()).norm() < 1e-9) open_.pop_back();
    current_ = start_;
    Flush();
  }

  void Flush() {
    if (open_.size() > 1) paths_.push_back(std::move(open_));
    open_.clear();
  }

  const std::string& d_;
  const std::string& where_;
  const double tolerance_;
  std::size_t pos_ = 0;
  Vec2 current_ = Vec2::Zero();
  Vec2 start_ = Vec2::Zero();
  Polyline2 open_;
  std::vector<Polyline2> paths_;
};

double SignedArea(const Polyline2& ring) {
  double a = 0.0;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const Vec2& p = ring[i];
    const Vec2& q = ring[(i + 1) % ring.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

// Even-odd test of p against a closed ring.
bool InsideRing(const Vec2& p, const Polyline2& ring) {
  bool inside = false;
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const Vec2& a = ring[j];
    const Vec2& b = ring[i];
    if ((b.y() > p.y()) != (a.y() > p.y()) &&
        p.x() < (a.x() - b.x()) * (p.y() - b.y()) / (a.y() - b.y()) + b.x()) {
      inside = !inside;
    }
  }
  return inside;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": cannot open");
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string ExecutableDir() {
  std::error_code error;
  const fs::path exe = fs::read_symlink("/proc/self/exe", error);
  return error ? std::string() : exe.parent_path().string();
}

}  // namespace

void SvgPathOptions::Check() const {
  if (!(tolerance > 0.0) || !std::isfinite(tolerance)) {
    throw Error("SVG flattening tolerance must be > 0, got " + std::to_string(tolerance));
  }
}

std::vector<Polyline2> ParseSvgPath(const std::string& d, const std::string& where,
                                    const SvgPathOptions& options) {
  options.Check();
  return SvgPathReader(d, where, options.tolerance).Read();
}

Character ParseCharacterJson(const std::string& json_text, const std::string& name,
                             const std::string& source, const SvgPathOptions& options) {
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::parse_error& e) {
    throw Error(source + ": not valid JSON: " + e.what());
  }
  if (!root.is_object() || !root.contains("strokes") || !root["strokes"].is_array() ||
      !root.contains("medians") || !root["medians"].is_array()) {
    throw Error(source + ": expected an object with arrays 'strokes' and 'medians' "
                "(the hanzi-writer-data format)");
  }
  const auto& strokes = root["strokes"];
  const auto& medians = root["medians"];
  if (strokes.empty()) throw Error(source + ": 'strokes' is empty");
  if (strokes.size() != medians.size()) {
    throw Error(source + ": " + std::to_string(strokes.size()) + " strokes but " +
                std::to_string(medians.size()) + " medians");
  }
  Character character;
  character.name = name;
  character.source = source;
  for (std::size_t k = 0; k < strokes.size(); ++k) {
    const std::string where = source + ": stroke " + std::to_string(k + 1);
    if (!strokes[k].is_string()) throw Error(where + ": the outline is not an SVG path string");
    std::vector<Polyline2> rings = ParseSvgPath(strokes[k].get<std::string>(), where, options);
    if (rings.empty()) throw Error(where + ": the SVG path draws no outline");
    // A stroke is one closed outline; should a path hold more, the largest is it.
    const auto largest = std::max_element(rings.begin(), rings.end(), [](const auto& a, const auto& b) {
      return std::abs(SignedArea(a)) < std::abs(SignedArea(b));
    });
    if (largest->size() < 3 || std::abs(SignedArea(*largest)) <= 0.0) {
      throw Error(where + ": the outline encloses no area");
    }
    CharacterStroke stroke;
    // The other rings that lie inside it are its holes.
    for (auto ring = rings.begin(); ring != rings.end(); ++ring) {
      if (ring == largest || ring->size() < 3 || std::abs(SignedArea(*ring)) <= 0.0) continue;
      if (InsideRing(ring->front(), *largest)) stroke.holes.push_back(*ring);
    }
    stroke.outline = std::move(*largest);
    const auto& median = medians[k];
    if (!median.is_array() || median.size() < 2) {
      throw Error(where + ": the median needs at least 2 points");
    }
    for (std::size_t i = 0; i < median.size(); ++i) {
      const auto& p = median[i];
      if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number()) {
        throw Error(where + ": median point " + std::to_string(i + 1) + " is not [x, y]");
      }
      const Vec2 q(p[0].get<double>(), p[1].get<double>());
      if (!stroke.median.empty() && (q - stroke.median.back()).norm() < 1e-9) continue;
      stroke.median.push_back(q);
    }
    if (stroke.median.size() < 2) throw Error(where + ": the median has no length");
    character.strokes.push_back(std::move(stroke));
  }
  return character;
}

std::string FindHanziDataDir(const std::string& option) {
  const auto has_data = [](const fs::path& dir) {
    std::error_code error;
    return fs::is_directory(dir, error) && fs::exists(dir / "package.json", error);
  };
  if (!option.empty()) {
    if (!fs::is_directory(option)) throw Error("--data-dir " + option + ": not a folder");
    return option;
  }
  if (const char* env = std::getenv("BRUSHLAB_HANZI_DATA"); env != nullptr && *env != '\0') {
    if (!fs::is_directory(env)) {
      throw Error(std::string("BRUSHLAB_HANZI_DATA=") + env + ": not a folder");
    }
    return env;
  }
  std::vector<fs::path> roots;
  const std::string exe = ExecutableDir();
  if (!exe.empty()) {
    fs::path p = exe;
    for (int up = 0; up < 3 && !p.empty(); ++up, p = p.parent_path()) roots.push_back(p);
  }
  std::error_code error;
  fs::path cwd = fs::current_path(error);
  for (int up = 0; up < 2 && !error && !cwd.empty(); ++up, cwd = cwd.parent_path()) {
    roots.push_back(cwd);
  }
#ifdef BRUSHLAB_SOURCE_TREE
  roots.push_back(BRUSHLAB_SOURCE_TREE);
#endif
  for (const fs::path& root : roots) {
    const fs::path dir = root / "node_modules" / "hanzi-writer-data";
    if (has_data(dir)) return dir.string();
  }
  throw Error("hanzi-writer-data not found (looked for node_modules/hanzi-writer-data beside "
              "the program, in the current folder and in the source tree): run tools/setup, "
              "set BRUSHLAB_HANZI_DATA or pass --data-dir");
}

std::vector<std::string> SplitUtf8(const std::string& text) {
  std::vector<std::string> out;
  std::size_t i = 0;
  while (i < text.size()) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    int length = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : (c >> 3) == 0x1E ? 4 : 0;
    if (length == 0 || i + static_cast<std::size_t>(length) > text.size()) {
      throw Error("the text is not valid UTF-8 at byte " + std::to_string(i));
    }
    for (int k = 1; k < length; ++k) {
      if ((static_cast<unsigned char>(text[i + k]) >> 6) != 0x2) {
        throw Error("the text is not valid UTF-8 at byte " + std::to_string(i + k));
      }
    }
    if (!(length == 1 && (std::isspace(c) || std::iscntrl(c)))) out.push_back(text.substr(i, length));
    i += static_cast<std::size_t>(length);
  }
  return out;
}

std::string CodePointName(const std::string& character) {
  if (character.empty()) return "U+0000";
  const unsigned char c = static_cast<unsigned char>(character[0]);
  std::uint32_t code = 0;
  int length = c < 0x80 ? 1 : (c >> 5) == 0x6 ? 2 : (c >> 4) == 0xE ? 3 : 4;
  code = length == 1 ? c : length == 2 ? (c & 0x1F) : length == 3 ? (c & 0x0F) : (c & 0x07);
  for (int k = 1; k < length && k < static_cast<int>(character.size()); ++k) {
    code = (code << 6) | (static_cast<unsigned char>(character[k]) & 0x3F);
  }
  char buffer[16];
  std::snprintf(buffer, sizeof(buffer), "U+%04X", code);
  return buffer;
}

Character LoadHanziCharacter(const std::string& character, const std::string& data_dir,
                             const SvgPathOptions& options) {
  if (character.empty() || character.find('/') != std::string::npos ||
      character.find('\0') != std::string::npos || character == "." || character == "..") {
    throw Error("'" + character + "' is not a character");
  }
  const fs::path path = fs::path(data_dir) / (character + ".json");
  if (!fs::is_regular_file(path)) {
    throw Error("'" + character + "' (" + CodePointName(character) +
                ") is not in hanzi-writer-data at " + data_dir);
  }
  return ParseCharacterJson(ReadText(path.string()), character, path.string(), options);
}

std::vector<Character> LoadHanziCharacters(const std::string& text, const std::string& data_dir,
                                           const SvgPathOptions& options) {
  std::vector<Character> characters;
  for (const std::string& c : SplitUtf8(text)) {
    characters.push_back(LoadHanziCharacter(c, data_dir, options));
  }
  return characters;
}

Character LoadCharacterJson(const std::string& path, const SvgPathOptions& options) {
  return ParseCharacterJson(ReadText(path), fs::path(path).stem().string(), path, options);
}

Vec2 SheetFromEm(const CharacterPlacement& placement, const Vec2& p_in_em) {
  const double scale = placement.size_mm / kEmUnits;
  const double centre_y = kEmBottom + kEmUnits / 2.0;
  return Vec2(placement.x_mm + scale * (p_in_em.x() - kEmUnits / 2.0),
              placement.y_mm + scale * (p_in_em.y() - centre_y));
}

Character PlaceCharacter(const Character& em, const CharacterPlacement& placement) {
  if (!(placement.size_mm > 0.0) || !std::isfinite(placement.size_mm)) {
    throw Error("--size-mm must be > 0, got " + std::to_string(placement.size_mm));
  }
  Character out = em;
  for (CharacterStroke& s : out.strokes) {
    for (Vec2& p : s.outline) p = SheetFromEm(placement, p);
    for (Vec2& p : s.median) p = SheetFromEm(placement, p);
    for (Polyline2& hole : s.holes) {
      for (Vec2& p : hole) p = SheetFromEm(placement, p);
    }
    for (double& w : s.median_width) w *= placement.size_mm / kEmUnits;
  }
  return out;
}

void PassageLayoutOptions::Check() const {
  if (!(size_mm > 0.0) || !std::isfinite(size_mm)) {
    throw Error("--size-mm must be > 0, got " + std::to_string(size_mm));
  }
  if (!(gap_mm >= 0.0)) throw Error("the gap between characters must be >= 0 mm");
  if (per_column < 0) throw Error("--per-column must be >= 0 (0 = as many as fit)");
}

std::vector<CharacterPlacement> LayoutPassage(int count, const PassageLayoutOptions& options) {
  options.Check();
  int per_column = options.per_column;
  const double pitch = options.size_mm + options.gap_mm;
  if (per_column == 0) {
    const double room = options.first_y_mm - options.size_mm / 2.0 - options.bottom_margin_mm;
    per_column = std::max(1, 1 + static_cast<int>(std::floor(room / pitch + 1e-9)));
  }
  std::vector<CharacterPlacement> out;
  for (int i = 0; i < count; ++i) {
    CharacterPlacement p;
    p.size_mm = options.size_mm;
    p.x_mm = options.first_x_mm - (i / per_column) * pitch;
    p.y_mm = options.first_y_mm - (i % per_column) * pitch;
    out.push_back(p);
  }
  return out;
}

Vec2 CentredFirstCharacter(int count, const PassageLayoutOptions& options, double sheet_width_mm,
                           double sheet_height_mm) {
  options.Check();
  const double pitch = options.size_mm + options.gap_mm;
  int per_column = options.per_column;
  if (per_column == 0) {
    const double room = sheet_height_mm - 2.0 * options.bottom_margin_mm - options.size_mm;
    per_column = std::max(1, 1 + static_cast<int>(std::floor(room / pitch + 1e-9)));
  }
  const int rows = std::min(std::max(count, 1), per_column);
  const int columns = (std::max(count, 1) + per_column - 1) / per_column;
  const double block_w = columns * pitch - options.gap_mm;
  const double block_h = rows * pitch - options.gap_mm;
  return Vec2(sheet_width_mm / 2.0 + block_w / 2.0 - options.size_mm / 2.0,
              sheet_height_mm / 2.0 + block_h / 2.0 - options.size_mm / 2.0);
}

}  // namespace brushlab
