#include "planner/image_input.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>

#include "datasets/error.h"
#include "imaging/photo_io.h"
#include "planner/thinning.h"

namespace brushlab {
namespace {

constexpr int kDx[8] = {1, 1, 0, -1, -1, -1, 0, 1};
constexpr int kDy[8] = {0, 1, 1, 1, 0, -1, -1, -1};

struct Path {
  std::vector<cv::Point> pixels;
  bool free_end = false;  // starts or ends at an end point (a spur if short)
};

class Skeleton {
 public:
  explicit Skeleton(const cv::Mat& skeleton) : s_(skeleton), visited_(skeleton.size(), CV_8U, cv::Scalar(0)) {}

  bool On(int x, int y) const {
    return x >= 0 && y >= 0 && x < s_.cols && y < s_.rows && s_.at<std::uint8_t>(y, x) != 0;
  }
  int Degree(int x, int y) const {
    int n = 0;
    for (int k = 0; k < 8; ++k) n += On(x + kDx[k], y + kDy[k]);
    return n;
  }
  bool Node(int x, int y) const { return Degree(x, y) != 2; }

  std::vector<Path> Paths() {
    std::vector<Path> paths;
    // Walks from every node along each unvisited branch.
    for (int y = 0; y < s_.rows; ++y) {
      for (int x = 0; x < s_.cols; ++x) {
        if (!On(x, y) || !Node(x, y)) continue;
        for (int k = 0; k < 8; ++k) {
          const cv::Point next(x + kDx[k], y + kDy[k]);
          if (!On(next.x, next.y) || (Visited(next) && !Node(next.x, next.y))) continue;
          Path p = Walk(cv::Point(x, y), next);
          if (p.pixels.size() >= 2) paths.push_back(std::move(p));
        }
      }
    }
    // Loops without nodes (a ring).
    for (int y = 0; y < s_.rows; ++y) {
      for (int x = 0; x < s_.cols; ++x) {
        if (!On(x, y) || Visited(cv::Point(x, y))) continue;
        for (int k = 0; k < 8; ++k) {
          const cv::Point next(x + kDx[k], y + kDy[k]);
          if (On(next.x, next.y)) {
            Path p = Walk(cv::Point(x, y), next);
            if (p.pixels.size() >= 2) paths.push_back(std::move(p));
            break;
          }
        }
      }
    }
    return paths;
  }

 private:
  bool Visited(const cv::Point& p) const { return visited_.at<std::uint8_t>(p.y, p.x) != 0; }

  Path Walk(cv::Point from, cv::Point at) {
    Path p;
    p.pixels = {from, at};
    p.free_end = Degree(from.x, from.y) == 1;
    visited_.at<std::uint8_t>(from.y, from.x) = 1;
    cv::Point previous = from;
    while (!Node(at.x, at.y) && !Visited(at)) {
      visited_.at<std::uint8_t>(at.y, at.x) = 1;
      cv::Point next(-1, -1);
      for (int k = 0; k < 8; ++k) {
        const cv::Point q(at.x + kDx[k], at.y + kDy[k]);
        if (On(q.x, q.y) && q != previous && (q != from || p.pixels.size() > 2)) {
          next = q;
          break;
        }
      }
      if (next.x < 0) break;
      previous = at;
      at = next;
      p.pixels.push_back(at);
    }
    if (Degree(at.x, at.y) == 1) p.free_end = true;
    return p;
  }

  const cv::Mat& s_;
  cv::Mat visited_;
};

// A closed contour through the centres of boundary pixels moved by `px`
// along its vertex normals, out of the polygon for px > 0: onto the edge of
// the pixels it runs through (half a pixel out for an outer contour, half a
// pixel in for a hole's).
std::vector<cv::Point2d> Offset(const std::vector<cv::Point>& contour, double px) {
  const std::size_t n = contour.size();
  std::vector<cv::Point2d> out(contour.begin(), contour.end());
  if (n < 3) return out;
  double area = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    const cv::Point& a = contour[i];
    const cv::Point& b = contour[(i + 1) % n];
    area += static_cast<double>(a.x) * b.y - static_cast<double>(b.x) * a.y;
  }
  const double sign = area > 0 ? 1.0 : -1.0;
  const auto normal = [&](const cv::Point& a, const cv::Point& b) {
    const cv::Point2d e(b.x - a.x, b.y - a.y);
    const double l = std::hypot(e.x, e.y);
    return l > 0 ? cv::Point2d(sign * e.y / l, -sign * e.x / l) : cv::Point2d(0, 0);
  };
  for (std::size_t i = 0; i < n; ++i) {
    const cv::Point2d n1 = normal(contour[(i + n - 1) % n], contour[i]);
    const cv::Point2d n2 = normal(contour[i], contour[(i + 1) % n]);
    cv::Point2d v = n1 + n2;
    const double l = std::hypot(v.x, v.y);
    if (l < 1e-9) continue;
    v /= l;
    // The edges move by px: the vertex by px / cos(half the turn), at most 2 px.
    const double along = px / std::max(0.5, v.dot(n1));
    out[i] += along * v;
  }
  return out;
}

double Length(const std::vector<cv::Point>& pixels) {
  double l = 0.0;
  for (std::size_t i = 1; i < pixels.size(); ++i) l += cv::norm(pixels[i] - pixels[i - 1]);
  return l;
}

// The character in a grey image; `path` names it in errors.
Character CharacterFromMat(const cv::Mat& grey, const std::string& name, const std::string& path,
                           const ImageInputOptions& options) {
  cv::Mat ink;
  const double used = options.threshold < 0
                          ? cv::threshold(grey, ink, 0, 255, cv::THRESH_BINARY_INV | cv::THRESH_OTSU)
                          : cv::threshold(grey, ink, options.threshold, 255, cv::THRESH_BINARY_INV);
  // Specks out; the blobs that stay define the outlines.
  cv::Mat labels, stats, centroids;
  const int blobs = cv::connectedComponentsWithStats(ink, labels, stats, centroids, 8);
  cv::Mat kept(ink.size(), CV_8U, cv::Scalar(0));
  int kept_blobs = 0;
  for (int b = 1; b < blobs; ++b) {
    if (stats.at<int>(b, cv::CC_STAT_AREA) < options.min_blob_px2) continue;
    kept.setTo(255, labels == b);
    ++kept_blobs;
  }
  // An image without contrast is all ink or no ink.
  const double mean_ink = cv::countNonZero(kept) / static_cast<double>(kept.total());
  if (kept_blobs == 0 || mean_ink > 0.9) {
    throw Error(path + ": no ink found (threshold " + std::to_string(static_cast<int>(used)) +
                "): give a scan with dark strokes on light paper");
  }
  for (int x = 0; x < kept.cols; ++x) {
    for (int y : {0, kept.rows - 1}) {
      if (kept.at<std::uint8_t>(y, x)) {
        throw Error(path + ": the ink touches the image border at pixel (" + std::to_string(x) +
                    ", " + std::to_string(y) + "): the character may be cut off; scan it with a margin");
      }
    }
  }
  for (int y = 0; y < kept.rows; ++y) {
    for (int x : {0, kept.cols - 1}) {
      if (kept.at<std::uint8_t>(y, x)) {
        throw Error(path + ": the ink touches the image border at pixel (" + std::to_string(x) +
                    ", " + std::to_string(y) + "): the character may be cut off; scan it with a margin");
      }
    }
  }
  cv::Mat distance;
  cv::distanceTransform(kept, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  const cv::Mat skeleton = ThinZhangSuen(kept);

  // Two levels: outer contours of the blobs, and the holes of each (a blob
  // inside a hole is an outer contour again).
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> hierarchy;
  cv::findContours(kept, contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_SIMPLE);
  if (options.outline_tolerance_px > 0.0) {
    for (std::vector<cv::Point>& c : contours) {
      std::vector<cv::Point> simple;
      cv::approxPolyDP(c, simple, options.outline_tolerance_px, true);
      if (simple.size() >= 3) c = std::move(simple);
    }
  }
  // A blob inside another's hole is smaller: drawn later, it keeps its pixels.
  std::vector<std::size_t> outer;
  for (std::size_t c = 0; c < contours.size(); ++c) {
    if (hierarchy[c][3] < 0) outer.push_back(c);
  }
  std::sort(outer.begin(), outer.end(), [&](std::size_t a, std::size_t b) {
    return cv::contourArea(contours[a]) > cv::contourArea(contours[b]);
  });
  cv::Mat blob_of(kept.size(), CV_32S, cv::Scalar(-1));
  for (std::size_t c : outer) {
    cv::drawContours(blob_of, contours, static_cast<int>(c), cv::Scalar(static_cast<int>(c)), cv::FILLED);
  }

  const double scale = kEmUnits / std::max(kept.cols, kept.rows);
  const double centre_y = kEmBottom + kEmUnits / 2.0;
  const auto em = [&](double x, double y) {
    return Vec2(kEmUnits / 2.0 + (x + 0.5 - kept.cols / 2.0) * scale,
                centre_y - (y + 0.5 - kept.rows / 2.0) * scale);
  };

  Skeleton graph(skeleton);
  // Junction pixels that touch form one junction.
  cv::Mat junction_mask(skeleton.size(), CV_8U, cv::Scalar(0));
  for (int y = 0; y < skeleton.rows; ++y) {
    for (int x = 0; x < skeleton.cols; ++x) {
      if (graph.On(x, y) && graph.Degree(x, y) >= 3) junction_mask.at<std::uint8_t>(y, x) = 255;
    }
  }
  cv::Mat junction;
  cv::connectedComponents(junction_mask, junction, 8, CV_32S);
  const auto key = [&](const cv::Point& p) {
    const int j = junction.at<int>(p.y, p.x);
    return j > 0 ? -static_cast<long>(j) : (static_cast<long>(p.y) << 32) | p.x;
  };
  std::vector<Path> paths;
  // Spurs: free-ended paths shorter than the ink is wide where they leave
  // the skeleton (thinning leaves them at square corners and blunt ends).
  for (Path& p : graph.Paths()) {
    const double length = Length(p.pixels);
    // Links between the pixels of one junction are no strokes.
    if (length < 2.0 || (key(p.pixels.front()) == key(p.pixels.back()) &&
                         length < options.min_path_px)) {
      continue;
    }
    if (p.free_end) {
      const cv::Point a = p.pixels.front(), b = p.pixels.back();
      const double width = 2.0 * std::max(distance.at<float>(a.y, a.x), distance.at<float>(b.y, b.x));
      if (length < std::max(options.min_path_px, 1.2 * width)) continue;
    }
    paths.push_back(std::move(p));
  }
  // Two paths that meet where no third one does are one path.
  for (bool merged = true; merged;) {
    merged = false;
    std::map<long, std::vector<std::size_t>> ends;
    for (std::size_t i = 0; i < paths.size(); ++i) {
      ends[key(paths[i].pixels.front())].push_back(i);
      if (key(paths[i].pixels.back()) != key(paths[i].pixels.front())) {
        ends[key(paths[i].pixels.back())].push_back(i);
      }
    }
    for (const auto& [node, at] : ends) {
      if (at.size() != 2 || at[0] == at[1]) continue;
      Path& a = paths[at[0]];
      Path b = paths[at[1]];
      if (key(a.pixels.front()) == node) std::reverse(a.pixels.begin(), a.pixels.end());
      if (key(b.pixels.back()) == node) std::reverse(b.pixels.begin(), b.pixels.end());
      a.pixels.insert(a.pixels.end(), b.pixels.begin() + 1, b.pixels.end());
      a.free_end = a.free_end || b.free_end;
      paths.erase(paths.begin() + static_cast<long>(at[1]));
      merged = true;
      break;
    }
  }
  std::vector<Path> strokes;
  for (Path& p : paths) {
    const cv::Point a = p.pixels.front(), b = p.pixels.back();
    const bool horizontal = std::abs(b.x - a.x) > std::abs(b.y - a.y);
    if ((horizontal && b.x < a.x) || (!horizontal && b.y < a.y)) {
      std::reverse(p.pixels.begin(), p.pixels.end());
    }
    strokes.push_back(std::move(p));
  }
  const double band = 0.05 * kept.rows;
  std::sort(strokes.begin(), strokes.end(), [&](const Path& p, const Path& q) {
    const cv::Point a = p.pixels.front(), b = q.pixels.front();
    if (std::abs(a.y - b.y) > band) return a.y < b.y;
    return a.x < b.x;
  });
  if (strokes.empty()) throw Error(path + ": the ink has no strokes long enough to write");

  Character character;
  character.name = name;
  character.source = path;
  for (const Path& p : strokes) {
    CharacterStroke s;
    // Every third skeleton pixel is plenty for a medial axis (resampled later).
    for (std::size_t i = 0; i < p.pixels.size(); i += 3) {
      const cv::Point q = p.pixels[i];
      s.median.push_back(em(q.x, q.y));
      s.median_width.push_back(2.0 * distance.at<float>(q.y, q.x) * scale);
    }
    if ((p.pixels.size() - 1) % 3 != 0) {
      const cv::Point q = p.pixels.back();
      s.median.push_back(em(q.x, q.y));
      s.median_width.push_back(2.0 * distance.at<float>(q.y, q.x) * scale);
    }
    const cv::Point mid = p.pixels[p.pixels.size() / 2];
    const int blob = blob_of.at<int>(mid.y, mid.x);
    if (blob < 0) continue;
    for (const cv::Point2d& q : Offset(contours[static_cast<std::size_t>(blob)], 0.5)) {
      s.outline.push_back(em(q.x, q.y));
    }
    for (int h = hierarchy[static_cast<std::size_t>(blob)][2]; h >= 0;
         h = hierarchy[static_cast<std::size_t>(h)][0]) {
      Polyline2 hole;
      for (const cv::Point2d& q : Offset(contours[static_cast<std::size_t>(h)], -0.5)) {
        hole.push_back(em(q.x, q.y));
      }
      if (hole.size() >= 3) s.holes.push_back(std::move(hole));
    }
    if (s.median.size() < 2 || s.outline.size() < 3) continue;
    character.strokes.push_back(std::move(s));
  }
  if (character.strokes.empty()) throw Error(path + ": the ink has no strokes long enough to write");
  return character;
}

}  // namespace

void ImageInputOptions::Check() const {
  if (threshold > 255.0) throw Error("--threshold must be at most 255 (or < 0 for Otsu)");
  if (!(min_path_px >= 0.0) || !(min_blob_px2 >= 0.0) || !(outline_tolerance_px >= 0.0)) {
    throw Error("image input: min_path_px, min_blob_px2 and outline_tolerance_px must be >= 0");
  }
}

Character LoadCharacterImage(const std::string& path, const ImageInputOptions& options) {
  options.Check();
  const Image8 grey = ReadPhotoGray(path);
  const cv::Mat view(static_cast<int>(grey.height), static_cast<int>(grey.width), CV_8U,
                     const_cast<std::uint8_t*>(grey.pixels.data()));
  return CharacterFromMat(view, std::filesystem::path(path).stem().string(), path, options);
}

Character CharacterFromGrey(const Image8& grey, const std::string& name, const std::string& source,
                            const ImageInputOptions& options) {
  options.Check();
  if (grey.channels != 1 || grey.width == 0 || grey.height == 0 ||
      grey.pixels.size() != grey.width * grey.height) {
    throw Error(source + ": expected a non-empty one-channel grey image");
  }
  const cv::Mat view(static_cast<int>(grey.height), static_cast<int>(grey.width), CV_8U,
                     const_cast<std::uint8_t*>(grey.pixels.data()));
  return CharacterFromMat(view, name, source, options);
}

}  // namespace brushlab
