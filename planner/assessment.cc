#include "planner/assessment.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <iomanip>
#include <limits>
#include <numbers>
#include <sstream>

#include "acquisition/grid_plan.h"
#include "calibration/lens_resampling.h"
#include "datasets/error.h"
#include "datasets/provenance.h"
#include "imaging/photo_io.h"

namespace brushlab {
namespace {

// Normalised brightness histogram: bins over [0, kHistogramTop).
constexpr int kHistogramBins = 600;
constexpr double kHistogramTop = 1.5;

int Bin(float v) {
  return std::clamp(static_cast<int>(v / kHistogramTop * kHistogramBins), 0, kHistogramBins - 1);
}
double BinCentre(int b) { return (b + 0.5) * kHistogramTop / kHistogramBins; }

// Otsu's threshold of a histogram (between-class variance at its largest).
double OtsuThreshold(const std::vector<double>& histogram) {
  double total = 0.0, sum = 0.0;
  for (int b = 0; b < kHistogramBins; ++b) {
    total += histogram[b];
    sum += histogram[b] * BinCentre(b);
  }
  double best = -1.0, threshold = 0.5, w0 = 0.0, sum0 = 0.0;
  for (int b = 0; b + 1 < kHistogramBins; ++b) {
    w0 += histogram[b];
    sum0 += histogram[b] * BinCentre(b);
    const double w1 = total - w0;
    if (w0 <= 0.0 || w1 <= 0.0) continue;
    const double m0 = sum0 / w0, m1 = (sum - sum0) / w1;
    const double between = w0 * w1 * (m0 - m1) * (m0 - m1);
    if (between > best) {
      best = between;
      threshold = 0.5 * (BinCentre(b) + BinCentre(b + 1));
    }
  }
  return threshold;
}

// The most frequent level of the pixels where `where` is set (a histogram
// smoothed over a few bins); NaN when there are none.
double Mode(const cv::Mat& normalised, const cv::Mat& where) {
  std::vector<double> histogram(kHistogramBins, 0.0);
  std::int64_t count = 0;
  for (int r = 0; r < normalised.rows; ++r) {
    const float* n = normalised.ptr<float>(r);
    const std::uint8_t* w = where.ptr<std::uint8_t>(r);
    for (int c = 0; c < normalised.cols; ++c) {
      if (w[c] == 0) continue;
      histogram[Bin(n[c])] += 1.0;
      ++count;
    }
  }
  if (count == 0) return std::numeric_limits<double>::quiet_NaN();
  constexpr int kHalfWindow = 3;
  int best = 0;
  double best_value = -1.0;
  for (int b = 0; b < kHistogramBins; ++b) {
    double s = 0.0;
    for (int k = std::max(0, b - kHalfWindow); k <= std::min(kHistogramBins - 1, b + kHalfWindow); ++k) {
      s += histogram[k];
    }
    if (s > best_value) {
      best_value = s;
      best = b;
    }
  }
  return BinCentre(best);
}

// The light over the raster: the paper's blocks around each point, smoothed.
cv::Mat PaperLevel(const cv::Mat& grey, double px_per_mm, const InkSegmentationOptions& o) {
  const int block = std::max(1, static_cast<int>(std::lround(o.background_block_mm * px_per_mm)));
  const cv::Size small((grey.cols + block - 1) / block, (grey.rows + block - 1) / block);
  cv::Mat blocks;
  cv::resize(grey, blocks, small, 0, 0, cv::INTER_AREA);
  const int radius = std::max(1, static_cast<int>(std::lround(o.background_radius_mm / o.background_block_mm)));
  // A closing (the brightest within the radius, then the darkest of those):
  // the ink is taken out, a change of the light is kept where a dilation
  // alone would carry the brighter side over.
  cv::Mat brightest;
  cv::morphologyEx(blocks, brightest, cv::MORPH_CLOSE,
                   cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * radius + 1, 2 * radius + 1)),
                   cv::Point(-1, -1), 1, cv::BORDER_REPLICATE);
  cv::GaussianBlur(brightest, brightest, cv::Size(), 0.5 * radius, 0.5 * radius, cv::BORDER_REPLICATE);
  cv::Mat level;
  cv::resize(brightest, level, grey.size(), 0, 0, cv::INTER_LINEAR);
  return level;
}

cv::Mat Interior(const cv::Mat& mask, int px) {
  cv::Mat out;
  cv::erode(mask, out, cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(2 * px + 1, 2 * px + 1)),
            cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

std::string Fixed(double v, int digits) {
  std::ostringstream out;
  out << std::fixed << std::setprecision(digits) << v;
  return out.str();
}

std::vector<cv::Point> ToPixels(const RasterFrame& f, const Polyline2& points) {
  constexpr int kShift = 8;
  std::vector<cv::Point> out;
  for (const Vec2& p : points) {
    const Vec2 q = f.PixelFromSheet(p);
    out.emplace_back(static_cast<int>(std::lround(q.x() * (1 << kShift))),
                     static_cast<int>(std::lround(q.y() * (1 << kShift))));
  }
  return out;
}

// The stroke's region (outline less holes) as 0/1.
cv::Mat RegionMask(const RasterFrame& f, const StrokeTrajectory& s) {
  cv::Mat one(f.height_px, f.width_px, CV_8U, cv::Scalar(0));
  std::vector<std::vector<cv::Point>> polygons{ToPixels(f, s.outline)};
  for (const Polyline2& hole : s.holes) polygons.push_back(ToPixels(f, hole));
  cv::fillPoly(one, polygons, cv::Scalar(1), cv::LINE_8, 8);
  return one;
}

// Where each sample lies along its stroke, with hooks (simulation.h
// ClassifySamples; StrokePart and AssessedPart share their first five).
std::vector<std::vector<AssessedPart>> SampleParts(const std::vector<StrokeTrajectory>& strokes,
                                                   const AssessmentOptions& o) {
  PartCostOptions options = o.parts;
  options.hook_length_mm = o.hook_length_mm;
  std::vector<std::vector<AssessedPart>> parts;
  for (const std::vector<StrokePart>& stroke : ClassifySamples(strokes, options)) {
    parts.emplace_back();
    for (StrokePart p : stroke) parts.back().push_back(static_cast<AssessedPart>(static_cast<int>(p)));
  }
  return parts;
}

void AddFigures(RegionAssessment* to, const RegionAssessment& from) {
  to->metrics.target_mm2 += from.metrics.target_mm2;
  to->metrics.ink_mm2 += from.metrics.ink_mm2;
  to->metrics.covered_mm2 += from.metrics.covered_mm2;
  to->metrics.outlying_mm2 += from.metrics.outlying_mm2;
  to->metrics.missed_mm2 += from.metrics.missed_mm2;
  for (int p = 0; p < kAssessedParts; ++p) {
    to->missed_mm2[p] += from.missed_mm2[p];
    to->outlying_mm2[p] += from.outlying_mm2[p];
  }
}

}  // namespace

void InkSegmentationOptions::Check() const {
  if (!(background_block_mm > 0.0)) throw Error("InkSegmentationOptions: background_block_mm must be > 0");
  if (!(background_radius_mm >= background_block_mm)) {
    throw Error("InkSegmentationOptions: background_radius_mm must be >= background_block_mm");
  }
  if (!(smoothing_sigma_px >= 0.0)) throw Error("InkSegmentationOptions: smoothing_sigma_px must be >= 0");
  if (interior_px < 1) throw Error("InkSegmentationOptions: interior_px must be >= 1");
  if (!(min_contrast > 0.0 && min_contrast < 1.0)) {
    throw Error("InkSegmentationOptions: min_contrast must be in (0, 1)");
  }
}

Mask SegmentInk(const RasterFrame& frame, const std::vector<float>& grey_values,
                const InkSegmentationOptions& options, const std::string& what,
                InkLevels* levels) {
  options.Check();
  THROW_CHECK(grey_values.size() == static_cast<std::size_t>(frame.width_px) * frame.height_px);
  cv::Mat grey(frame.height_px, frame.width_px, CV_32F);
  std::copy(grey_values.begin(), grey_values.end(), grey.ptr<float>());
  cv::Mat missing = grey != grey;
  grey.setTo(0.0f, missing);
  const cv::Mat light = PaperLevel(grey, frame.px_per_mm, options);
  cv::Mat normalised;
  cv::divide(grey, cv::max(light, 1.0), normalised);
  // Where the photo has no pixel: paper.
  normalised.setTo(1.0f, missing);
  if (options.smoothing_sigma_px > 0.0) {
    cv::GaussianBlur(normalised, normalised, cv::Size(), options.smoothing_sigma_px,
                     options.smoothing_sigma_px, cv::BORDER_REPLICATE);
  }
  std::vector<double> histogram(kHistogramBins, 0.0);
  for (int r = 0; r < normalised.rows; ++r) {
    const float* n = normalised.ptr<float>(r);
    for (int c = 0; c < normalised.cols; ++c) histogram[Bin(n[c])] += 1.0;
  }
  InkLevels l;
  l.otsu_threshold = OtsuThreshold(histogram);
  double threshold = l.otsu_threshold;
  cv::Mat ink;
  // Two rounds: the first split from Otsu's threshold, the second from the
  // levels' half way.
  for (int round = 0; round < 2; ++round) {
    ink = normalised < threshold;
    cv::Mat paper = normalised >= threshold;
    paper.setTo(0, missing);
    const double ink_level = Mode(normalised, Interior(ink, options.interior_px));
    const double paper_level = Mode(normalised, Interior(paper, options.interior_px));
    if (!std::isfinite(ink_level) || !std::isfinite(paper_level)) {
      throw Error(what + ": no ink found on the plan's part of the sheet (a blank sheet, or a "
                  "photo of another sheet?)");
    }
    l.ink = ink_level;
    l.paper = paper_level;
    if (l.Contrast() < options.min_contrast) {
      throw Error(what + ": the ink and the paper differ by " + Fixed(100.0 * l.Contrast(), 1) +
                  " % in brightness, less than " + Fixed(100.0 * options.min_contrast, 1) +
                  " %: no written ink on the plan's part of the sheet");
    }
    threshold = 0.5 * (l.ink + l.paper);
  }
  l.threshold = threshold;
  ink = normalised < threshold;
  Mask mask;
  mask.frame = frame;
  mask.pixels.resize(static_cast<std::size_t>(frame.width_px) * frame.height_px);
  for (int r = 0; r < frame.height_px; ++r) {
    const std::uint8_t* m = ink.ptr<std::uint8_t>(r);
    for (int c = 0; c < frame.width_px; ++c) {
      mask.pixels[static_cast<std::size_t>(r) * frame.width_px + c] = m[c] != 0 ? 1 : 0;
    }
  }
  l.ink_fraction = static_cast<double>(mask.Count()) / static_cast<double>(mask.pixels.size());
  if (levels != nullptr) *levels = l;
  return mask;
}

std::string AssessedPartToString(AssessedPart part) {
  switch (part) {
    case AssessedPart::kStart: return "start";
    case AssessedPart::kBody: return "body";
    case AssessedPart::kEnd: return "end";
    case AssessedPart::kTurn: return "turn";
    case AssessedPart::kHook: return "hook";
    case AssessedPart::kCrossing: return "crossing";
  }
  return "?";
}

AssessedPart StringToAssessedPart(const std::string& text) {
  for (int p = 0; p < kAssessedParts; ++p) {
    if (AssessedPartToString(static_cast<AssessedPart>(p)) == text) return static_cast<AssessedPart>(p);
  }
  throw Error("'" + text + "' is not a part (start, body, end, turn, hook, crossing)");
}

void AssessmentOptions::Check() const {
  SimulationOptions s;
  s.px_per_mm = px_per_mm;
  s.margin_mm = margin_mm;
  s.Check();
  homography.Check();
  ink.Check();
  if (!(hook_length_mm >= 0.0)) throw Error("AssessmentOptions: hook_length_mm must be >= 0");
  if (!(max_outside_photo >= 0.0 && max_outside_photo <= 1.0)) {
    throw Error("AssessmentOptions: max_outside_photo must be in [0, 1]");
  }
}

PhotoRegistration RegisterByMarkers(const Image8& grey, const SheetPlan& sheet,
                                    const std::string& what, const HomographyOptions& options) {
  SheetHomography h;
  try {
    h = EstimateSheetHomography(grey, sheet, what, options);
  } catch (const Error& e) {
    throw Error(std::string(e.what()) + " (is it a photo of the plan's sheet, markers in view?)");
  }
  if (!h.foreign_markers.empty() && h.foreign_markers.size() >= h.markers_found.size()) {
    std::string ids;
    for (int id : h.foreign_markers) ids += (ids.empty() ? "" : ",") + std::to_string(id);
    throw Error(what + ": the photo shows markers " + ids + " of another sheet, more than of "
                "the plan's own: a photo of another sheet");
  }
  PhotoRegistration r;
  r.image_from_sheet = h.image_from_sheet;
  r.camera = h.camera;
  r.method = "markers";
  r.markers_found = static_cast<int>(h.markers_found.size());
  r.markers_planned = static_cast<int>(sheet.markers.size());
  r.rms_px = h.rms_px;
  r.summary = h.BriefReport(r.markers_planned);
  return r;
}

SheetPlan PlanSheet(const PlanFileData& plan, const std::string& plan_path) {
  if (!plan.has_sheet) {
    throw Error(plan_path + ": the plan does not say where its sheet lies (/sheet): plan it "
                "again with this brushlab");
  }
  LayoutOptions layout;
  layout.sheet_width_mm = plan.sheet_width_mm;
  layout.sheet_height_mm = plan.sheet_height_mm;
  const Plan grid = MakeGridPlan(GridOptions(), layout);
  THROW_CHECK(!grid.sheets.empty());
  return grid.sheets.front();
}

void CompareWithTargets(const std::vector<StrokeTrajectory>& strokes, int characters,
                        const AssessmentOptions& options, Assessment* a) {
  const RasterFrame& f = a->frame;
  const std::vector<std::vector<AssessedPart>> parts = SampleParts(strokes, options);
  // Seeds: the samples' centres, labelled 1 + their index in a flat list.
  std::vector<std::pair<int, int>> sample_of_label(1, {-1, -1});
  cv::Mat seeds(f.height_px, f.width_px, CV_8U, cv::Scalar(1));
  cv::Mat seed_label(f.height_px, f.width_px, CV_32S, cv::Scalar(0));
  cv::Mat overlap(f.height_px, f.width_px, CV_8U, cv::Scalar(0));
  a->samples.clear();
  for (std::size_t k = 0; k < strokes.size(); ++k) {
    const bool same_stroke = k > 0 && strokes[k - 1].character == strokes[k].character &&
                             strokes[k - 1].stroke == strokes[k].stroke;
    if (!same_stroke) overlap += RegionMask(f, strokes[k]);
    for (std::size_t i = 0; i < strokes[k].samples.size(); ++i) {
      const Vec2 q = f.PixelFromSheet(strokes[k].samples[i].centre);
      const int c = std::clamp(static_cast<int>(std::lround(q.x())), 0, f.width_px - 1);
      const int r = std::clamp(static_cast<int>(std::lround(q.y())), 0, f.height_px - 1);
      seeds.at<std::uint8_t>(r, c) = 0;
      seed_label.at<int>(r, c) = static_cast<int>(a->samples.size());
      SampleAssessment s;
      s.stroke = static_cast<int>(k);
      s.sample = static_cast<int>(i);
      s.part = parts[k][i];
      a->samples.push_back(s);
    }
  }
  if (a->samples.empty()) throw Error("the plan has no planned samples to compare with");
  cv::Mat distance, nearest;
  cv::distanceTransform(seeds, distance, nearest, cv::DIST_L2, cv::DIST_MASK_5, cv::DIST_LABEL_PIXEL);
  // DIST_LABEL_PIXEL numbers the zero pixels in scan order from 1.
  std::vector<int> sample_of_seed(1, -1);
  for (int r = 0; r < f.height_px; ++r) {
    for (int c = 0; c < f.width_px; ++c) {
      if (seeds.at<std::uint8_t>(r, c) == 0) sample_of_seed.push_back(seed_label.at<int>(r, c));
    }
  }
  a->strokes.assign(strokes.size(), RegionAssessment());
  const double px2 = 1.0 / (f.px_per_mm * f.px_per_mm);
  for (int r = 0; r < f.height_px; ++r) {
    const int* near = nearest.ptr<int>(r);
    const std::uint8_t* over = overlap.ptr<std::uint8_t>(r);
    for (int c = 0; c < f.width_px; ++c) {
      const std::size_t idx = static_cast<std::size_t>(r) * f.width_px + c;
      const bool t = a->target.pixels[idx] != 0, i = a->ink.pixels[idx] != 0;
      if (!t && !i) continue;
      const int n = near[c];
      if (n <= 0 || n >= static_cast<int>(sample_of_seed.size())) continue;
      SampleAssessment& s = a->samples[static_cast<std::size_t>(sample_of_seed[n])];
      RegionAssessment& region = a->strokes[static_cast<std::size_t>(s.stroke)];
      const PlannedSample& planned = strokes[s.stroke].samples[s.sample];
      const double h = planned.heading_deg * std::numbers::pi / 180.0;
      const Vec2 p = f.SheetFromPixel(c, r);
      const bool right = (p - planned.centre).dot(Vec2(std::sin(h), -std::cos(h))) > 0.0;
      const double along = (p - planned.centre).dot(Vec2(std::cos(h), std::sin(h)));
      const bool beyond = (s.sample == 0 && along < 0.0) ||
                          (s.sample + 1 == static_cast<int>(strokes[s.stroke].samples.size()) && along > 0.0);
      if (t) region.metrics.target_mm2 += px2;
      if (i) region.metrics.ink_mm2 += px2;
      if (t && i) {
        region.metrics.covered_mm2 += px2;
      } else if (t) {
        region.metrics.missed_mm2 += px2;
        const AssessedPart part = over[c] >= 2 ? AssessedPart::kCrossing : s.part;
        region.missed_mm2[static_cast<int>(part)] += px2;
        (beyond ? s.missed_beyond_mm2 : right ? s.missed_right_mm2 : s.missed_left_mm2) += px2;
      } else {
        region.metrics.outlying_mm2 += px2;
        region.outlying_mm2[static_cast<int>(s.part)] += px2;
        (beyond ? s.outlying_beyond_mm2 : right ? s.outlying_right_mm2 : s.outlying_left_mm2) += px2;
      }
    }
  }
  a->sheet = RegionAssessment();
  a->characters.assign(static_cast<std::size_t>(std::max(0, characters)), RegionAssessment());
  for (std::size_t k = 0; k < strokes.size(); ++k) {
    AddFigures(&a->sheet, a->strokes[k]);
    const int c = strokes[k].character;
    if (c >= 0 && c < characters) AddFigures(&a->characters[static_cast<std::size_t>(c)], a->strokes[k]);
  }
  // The sheet's figures count every pixel of the raster, also ink nearest
  // to no sample (none: every pixel has a nearest seed).
  a->sheet.metrics = CompareMasks(a->target, a->ink);
}

Assessment AssessRegisteredPhoto(const PlanFileData& plan, const Image8& grey,
                                 const PhotoRegistration& registration, const std::string& what,
                                 const AssessmentOptions& options) {
  options.Check();
  bool any_outline = false;
  for (const StrokeTrajectory& s : plan.strokes) any_outline = any_outline || s.outline.size() >= 3;
  if (!any_outline) {
    throw Error("the plan " + (plan.plan_id.empty() ? std::string() : plan.plan_id + " ") +
                "has no target outlines (/strokes/<k>/outline): nothing to assess against");
  }
  THROW_CHECK(grey.channels == 1);
  Assessment a;
  a.photo_file = what;
  a.plan_id = plan.plan_id;
  a.created_utc = UtcNowIso8601();
  a.registration = registration;
  SimulationOptions simulation;
  simulation.px_per_mm = options.px_per_mm;
  simulation.margin_mm = options.margin_mm;
  a.frame = FrameFor(plan.strokes, simulation);
  const RasterFrame& f = a.frame;
  a.target = RasteriseTarget(plan.strokes, f);

  // Raster pixel -> sheet mm -> undistorted photo px.
  const double s = f.px_per_mm;
  const cv::Matx33d sheet_from_raster(1.0 / s, 0.0, f.min_x_mm + 0.5 / s, 0.0, -1.0 / s,
                                      f.max_y_mm - 0.5 / s, 0.0, 0.0, 1.0);
  cv::Matx33d image_from_sheet;
  for (int i = 0; i < 9; ++i) image_from_sheet.val[i] = registration.image_from_sheet[static_cast<std::size_t>(i)];
  const cv::Matx33d image_from_raster = image_from_sheet * sheet_from_raster;
  const cv::Mat photo(static_cast<int>(grey.height), static_cast<int>(grey.width), CV_8U,
                      const_cast<std::uint8_t*>(grey.pixels.data()));
  // The photo's region the raster's box falls in.
  double x_lo = 1e18, x_hi = -1e18, y_lo = 1e18, y_hi = -1e18;
  for (const auto& [c, r] : std::vector<std::pair<double, double>>{
           {0, 0}, {f.width_px, 0}, {0, f.height_px}, {f.width_px, f.height_px}}) {
    const cv::Vec3d q = image_from_raster * cv::Vec3d(c, r, 1.0);
    double x = q[0] / q[2], y = q[1] / q[2];
    registration.camera.Distort(x, y, &x, &y);
    x_lo = std::min(x_lo, x);
    x_hi = std::max(x_hi, x);
    y_lo = std::min(y_lo, y);
    y_hi = std::max(y_hi, y);
  }
  constexpr int kPad = 40;
  const int x0 = std::clamp(static_cast<int>(std::floor(x_lo)) - kPad, 0, photo.cols - 1);
  const int y0 = std::clamp(static_cast<int>(std::floor(y_lo)) - kPad, 0, photo.rows - 1);
  const int x1 = std::clamp(static_cast<int>(std::ceil(x_hi)) + kPad, x0 + 1, photo.cols);
  const int y1 = std::clamp(static_cast<int>(std::ceil(y_hi)) + kPad, y0 + 1, photo.rows);
  cv::Mat roi;
  photo(cv::Rect(x0, y0, x1 - x0, y1 - y0)).convertTo(roi, CV_32F);
  cv::Mat rectified;
  ResamplePatch(photo, roi, x0, y0, image_from_raster, registration.camera,
                cv::Size(f.width_px, f.height_px), &rectified);
  std::vector<float> values(rectified.ptr<float>(), rectified.ptr<float>() + rectified.total());
  const auto outside = std::count_if(values.begin(), values.end(), [](float v) { return v != v; });
  const double outside_fraction = static_cast<double>(outside) / static_cast<double>(values.size());
  if (outside_fraction > options.max_outside_photo) {
    throw Error(what + ": " + Fixed(100.0 * outside_fraction, 1) +
                " % of the plan's part of the sheet lies outside the photo");
  }
  a.ink = SegmentInk(f, values, options.ink, what, &a.levels);
  CompareWithTargets(plan.strokes, static_cast<int>(plan.placements.size()), options, &a);
  return a;
}

Assessment AssessPlanPhoto(const PlanFileData& plan, const SheetPlan& sheet,
                           const std::vector<std::uint8_t>& photo_bytes, const std::string& what,
                           const AssessmentOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  const std::clock_t cpu_start = std::clock();
  options.Check();
  const Image8 grey = DecodePhotoGray(photo_bytes, what);
  const PhotoRegistration registration = RegisterByMarkers(grey, sheet, what, options.homography);
  Assessment a = AssessRegisteredPhoto(plan, grey, registration, what, options);
  a.photo_sha256 = Sha256Hex(photo_bytes.data(), photo_bytes.size());
  a.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  a.cpu_seconds = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  return a;
}

std::string Assessment::Report() const {
  std::ostringstream out;
  out << "registration (" << registration.method << "): " << registration.summary << "\n";
  out << std::fixed << std::setprecision(3) << "ink levels (paper = 1 after the light): paper "
      << levels.paper << ", body " << levels.ink << ", threshold " << levels.threshold << " (Otsu's "
      << levels.otsu_threshold << ")\n";
  out << "sheet: " << BriefReport() << "\n";
  for (std::size_t c = 0; c < characters.size(); ++c) {
    out << "character " << c << ": " << characters[c].metrics.BriefReport() << "\n";
  }
  out << "stroke | coverage outlying  IoU  | missed mm^2 start body end turn hook crossing | "
         "outlying mm^2 start body end turn hook\n";
  for (std::size_t k = 0; k < strokes.size(); ++k) {
    const RegionAssessment& r = strokes[k];
    out << std::setw(6) << k << " | " << std::setprecision(3) << std::setw(8) << r.metrics.coverage()
        << " " << std::setw(8) << r.metrics.outlying() << " " << std::setw(5) << r.metrics.iou() << " |"
        << std::setprecision(1);
    for (int p = 0; p < kAssessedParts; ++p) out << " " << std::setw(5) << r.missed_mm2[p];
    out << " |";
    for (int p = 0; p < kAssessedParts - 1; ++p) out << " " << std::setw(5) << r.outlying_mm2[p];
    out << "\n";
  }
  out << std::setprecision(3) << "assessed in " << seconds << " s (CPU " << cpu_seconds << " s)\n";
  return out.str();
}

std::string Assessment::BriefReport() const {
  std::ostringstream out;
  out << sheet.metrics.BriefReport();
  // The two parts that lost most.
  std::vector<std::pair<double, std::string>> lost;
  for (int p = 0; p < kAssessedParts; ++p) {
    const std::string name = AssessedPartToString(static_cast<AssessedPart>(p));
    if (sheet.missed_mm2[p] > 0) lost.push_back({sheet.missed_mm2[p], "missed at " + name});
    if (sheet.outlying_mm2[p] > 0) lost.push_back({sheet.outlying_mm2[p], "outlying at " + name});
  }
  std::sort(lost.rbegin(), lost.rend());
  for (std::size_t i = 0; i < lost.size() && i < 2; ++i) {
    out << (i == 0 ? "; most " : ", ") << lost[i].second << " " << Fixed(lost[i].first, 1) << " mm^2";
  }
  return out.str();
}

std::vector<std::uint8_t> Assessment::OverlayRgb() const { return OverlayImage(target, ink); }

}  // namespace brushlab
