// calibrate benchmark: the footprint extraction measured against the
// virtual robot's ground truth on photos rendered here, one scenario at a
// time (default photos, harder photos, placement error, the worn brush).

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <random>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "acquisition/brush_profile.h"
#include "acquisition/grid_plan.h"
#include "acquisition/sheet_renderer.h"
#include "acquisition/synthetic_ink.h"
#include "acquisition/virtual_brush.h"
#include "calibration/footprint_extraction.h"
#include "calibration/sheet_homography.h"
#include "cli/commands.h"
#include "datasets/error.h"

namespace brushlab::cli {
namespace {

constexpr double kRad = 3.14159265358979323846 / 180.0;

struct Scenario {
  std::string name;
  std::string what;
  std::string brush = "fresh";
  PhotoOptions photo;
  double placement_sigma_mm = 0.0;
  double dwell_contrast = -1.0;  // < 0: the brush's own
};

std::vector<Scenario> Scenarios() {
  std::vector<Scenario> all;
  {
    Scenario s;
    s.name = "default";
    s.what = "side-view camera (30 deg), blur, uneven light, noise, JPEG";
    all.push_back(s);
  }
  {
    Scenario s;
    s.name = "hard";
    s.what = "stronger perspective (50 deg), lighting gradient, footprint only slightly darker";
    s.photo.tilt_deg = 50.0;
    s.photo.light_gradient = 0.4;
    s.photo.vignette = 0.35;
    s.dwell_contrast = 0.12;
    all.push_back(s);
  }
  {
    Scenario s;
    s.name = "placement";
    s.what = "default photos, robot placement error along the stroke (sigma 0.3 mm)";
    s.placement_sigma_mm = 0.3;
    all.push_back(s);
  }
  {
    Scenario s;
    s.name = "worn";
    s.what = "default photos, the worn brush (asymmetric, bent tip)";
    s.brush = "worn";
    all.push_back(s);
  }
  {
    Scenario s;
    s.name = "camera";
    s.what = "another camera and light: 12 MP, camera from the other side (20 deg), more blur "
             "and noise, greyer paper, lower JPEG quality";
    s.photo.width_px = 4240;
    s.photo.height_px = 2832;
    s.photo.tilt_deg = 20.0;
    s.photo.azimuth_deg = 90.0;
    s.photo.roll_deg = -2.0;
    s.photo.blur_sigma_px = 1.6;
    s.photo.noise_sigma = 4.0;
    s.photo.paper_level = 200.0;
    s.photo.black_level = 30.0;
    s.photo.light_gradient = 0.25;
    s.photo.light_gradient_deg = 200.0;
    s.photo.jpeg_quality = 80;
    all.push_back(s);
  }
  {
    Scenario s;
    s.name = "lens";
    s.what = "wide-angle lens (20 mm on APS-C), barrel distortion 1.5 % at the photo's corners";
    s.photo.focal_length_mm = 20.0;
    s.photo.k1 = -0.0301;
    all.push_back(s);
  }
  {
    Scenario s;
    s.name = "cockled";
    s.what = "default photos of cockled paper (height waves of 0.5 mm, 100 mm long)";
    s.photo.cockle_amplitude_mm = 0.5;
    s.photo.cockle_wavelength_mm = 100.0;
    all.push_back(s);
  }
  {
    Scenario s;
    s.name = "clean";
    s.what = "diagnostic: camera straight above, light blur, no noise, even light, PNG";
    s.photo.tilt_deg = 0.0;
    s.photo.blur_sigma_px = 1.0;
    s.photo.noise_sigma = 0.0;
    s.photo.paper_texture = 0.0;
    s.photo.vignette = 0.0;
    s.photo.light_gradient = 0.0;
    s.photo.format = PhotoFormat::kPng;
    all.push_back(s);
  }
  return all;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(q * (v.size() - 1) + 0.5));
  return v[i];
}

struct BenchmarkArgs {
  std::vector<std::string> scenarios = {"default", "hard", "placement"};
  int sheets = 0;
  double bad_mm = 0.5;
  std::uint64_t seed = 1;
  bool per_stroke = false;
  std::string dump_dir;
  ExtractionOptions extraction;
};

// A close-up of one footprint: the photo resampled in the true footprint
// frame, the true outline and vertices in green, the extracted in red.
void DumpOverlay(const Image8& gray, const SheetHomography& h, const PlannedStroke& s,
                 double along_mm, const BrushProfile& profile, const FootprintExtraction& e,
                 const std::string& path) {
  const std::vector<Point2> truth_outline = FootprintOutline(profile, s.pressure_mm, s.inclination_deg, 256);
  double u_lo = 1e9, u_hi = -1e9, v_lo = 1e9, v_hi = -1e9;
  for (const Point2& q : truth_outline) {
    u_lo = std::min(u_lo, q.u);
    u_hi = std::max(u_hi, q.u);
    v_lo = std::min(v_lo, q.v);
    v_hi = std::max(v_hi, q.v);
  }
  u_lo -= 1.0, u_hi += 1.0, v_lo -= 1.5, v_hi += 1.0;
  const double px = 60.0;
  const int cols = static_cast<int>((u_hi - u_lo) * px), rows = static_cast<int>((v_hi - v_lo) * px);
  const double phi = s.direction_deg * kRad;
  const double tx = std::cos(phi), ty = std::sin(phi), rx = std::sin(phi), ry = -std::cos(phi);
  const double X = s.x_mm + along_mm * tx, Y = s.y_mm + along_mm * ty;
  // image (col, row): u = u_lo + col / px, v = v_hi - row / px.
  const cv::Matx33d sheet_from_out(rx / px, -tx / px, X + u_lo * rx + v_hi * tx,
                                   ry / px, -ty / px, Y + u_lo * ry + v_hi * ty, 0, 0, 1);
  cv::Matx33d image_from_sheet;
  for (int i = 0; i < 9; ++i) image_from_sheet.val[i] = h.image_from_sheet[static_cast<std::size_t>(i)];
  const cv::Mat src(static_cast<int>(gray.height), static_cast<int>(gray.width), CV_8UC1,
                    const_cast<std::uint8_t*>(gray.pixels.data()));
  cv::Mat out;
  cv::warpPerspective(src, out, cv::Mat(image_from_sheet * sheet_from_out), cv::Size(cols, rows),
                      cv::INTER_LINEAR | cv::WARP_INVERSE_MAP);
  cv::normalize(out, out, 0, 255, cv::NORM_MINMAX);
  cv::cvtColor(out, out, cv::COLOR_GRAY2BGR);
  const auto to_px = [&](const Point2& q) {
    return cv::Point(static_cast<int>(std::lround((q.u - u_lo) * px * 16)),
                     static_cast<int>(std::lround((v_hi - q.v) * px * 16)));
  };
  const auto draw = [&](const std::vector<Point2>& outline, const FootprintVertices& v, cv::Scalar colour) {
    std::vector<cv::Point> poly;
    for (const Point2& q : outline) poly.push_back(to_px(q));
    if (!poly.empty()) cv::polylines(out, poly, true, colour, 1, cv::LINE_AA, 4);
    for (const Point2& q : v) {
      if (std::isfinite(q.u)) cv::circle(out, to_px(q), 3 * 16, colour, 1, cv::LINE_AA, 4);
    }
  };
  draw(truth_outline, TrueVertices(profile, s.pressure_mm, s.inclination_deg), cv::Scalar(0, 200, 0));
  draw(e.outline, e.vertices, cv::Scalar(0, 0, 255));
  cv::imwrite(path, out);
}

void RunScenario(const Scenario& scenario, const BenchmarkArgs& args) {
  const Plan plan = MakeGridPlan(GridOptions(), LayoutOptions());
  const LayoutOptions layout = LayoutOptions::FromNamedValues(plan.layout);
  BrushProfile profile = LoadBrushProfile(scenario.brush);
  if (scenario.dwell_contrast >= 0.0) profile.ink.dwell_contrast = scenario.dwell_contrast;
  std::mt19937_64 random(args.seed);
  std::normal_distribution<double> along(0.0, 1.0);
  const int sheets = args.sheets > 0 ? std::min<int>(args.sheets, plan.sheets.size())
                                     : static_cast<int>(plan.sheets.size());
  std::cout << "scenario " << scenario.name << ": " << scenario.what << "\n";
  std::vector<double> errors, unflagged_errors;
  std::vector<std::vector<double>> du(8), dv(8);
  int strokes = 0, found = 0, unflagged = 0, silent_bad = 0;
  std::vector<int> silent_bad_strokes;
  double total_decode = 0, total_markers = 0, total_extract = 0;
  for (int sheet = 0; sheet < sheets; ++sheet) {
    std::vector<InkTrace> traces = SynthesizePlanInk(plan, sheet);
    // Placement error: the stroke and its reference line move together
    // along the stroke (the line is drawn at the dwell point as reached).
    std::map<int, double> offset;
    for (const PlannedStroke& s : plan.strokes) {
      if (s.sheet == sheet) offset[s.stroke] = scenario.placement_sigma_mm * along(random);
    }
    for (InkTrace& t : traces) {
      const PlannedStroke& s = plan.strokes[static_cast<std::size_t>(t.stroke)];
      const double delta = offset[t.stroke];
      for (ContactSample& c : t.samples) {
        c.x_mm += delta * std::cos(s.direction_deg * kRad);
        c.y_mm += delta * std::sin(s.direction_deg * kRad);
      }
    }
    PhotoOptions photo = scenario.photo;
    photo.seed = args.seed + static_cast<std::uint64_t>(sheet);
    const RenderedPhoto rendered = RenderSheetPhoto(plan.sheets[sheet], traces, profile, photo);
    const std::vector<std::uint8_t> bytes = EncodePhoto(rendered.image, photo.format, photo.jpeg_quality);
    const auto t0 = std::chrono::steady_clock::now();
    const Image8 gray = DecodePhotoGray(bytes, "sheet-" + std::to_string(sheet));
    const auto t1 = std::chrono::steady_clock::now();
    const SheetHomography h = EstimateSheetHomography(gray, plan.sheets[sheet], "sheet-" + std::to_string(sheet));
    const auto t2 = std::chrono::steady_clock::now();
    std::vector<PlannedStroke> on_sheet;
    for (const PlannedStroke& s : plan.strokes) {
      if (s.sheet == sheet) on_sheet.push_back(s);
    }
    const std::vector<FootprintExtraction> extracted =
        ExtractFootprints(gray, h, on_sheet, layout.reference_offset_mm, layout.reference_length_mm,
                          args.extraction);
    const auto t3 = std::chrono::steady_clock::now();
    const auto seconds = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
    total_decode += seconds(t0, t1);
    total_markers += seconds(t1, t2);
    total_extract += seconds(t2, t3);
    std::cout << std::fixed << std::setprecision(3) << "  sheet " << sheet << ": "
              << h.BriefReport(static_cast<int>(plan.sheets[sheet].markers.size())) << "; "
              << ExtractionBriefReport(extracted) << "; decode " << seconds(t0, t1) << " s, markers+homography "
              << seconds(t1, t2) << " s, extraction " << seconds(t2, t3) << " s\n";
    for (std::size_t i = 0; i < extracted.size(); ++i) {
      const FootprintExtraction& e = extracted[i];
      const PlannedStroke& s = on_sheet[i];
      ++strokes;
      if (!e.found) {
        if (args.per_stroke) {
          std::cout << "    stroke " << s.stroke << " d " << s.pressure_mm << " theta " << s.inclination_deg
                    << " flags " << FootprintFlagsToString(e.flags) << " | why: " << e.why << "\n";
        }
        continue;
      }
      ++found;
      const FootprintVertices truth = TrueVertices(profile, s.pressure_mm, s.inclination_deg);
      double worst = 0;
      std::ostringstream line;
      line << std::setprecision(2);
      for (int k = 0; k < 8; ++k) {
        const double err = std::hypot(e.vertices[k].u - truth[k].u, e.vertices[k].v - truth[k].v);
        errors.push_back(err);
        du[k].push_back(e.vertices[k].u - truth[k].u);
        dv[k].push_back(e.vertices[k].v - truth[k].v);
        if (e.flags == 0) unflagged_errors.push_back(err);
        worst = std::max(worst, err);
        line << " " << err;
      }
      if (e.flags == 0) ++unflagged;
      if (e.flags == 0 && worst > args.bad_mm) {
        ++silent_bad;
        silent_bad_strokes.push_back(s.stroke);
      }
      if (args.per_stroke) {
        // Diagnostics: the tip's error along the stroke; the signed distance
        // of the extracted outline's points to the true outline (> 0
        // outside), median over its front half and its back half; the dwell
        // position's error; the vertices' common shift and the largest
        // error left once it is taken out.
        double mu = 0, mv = 0;
        for (int k = 0; k < 8; ++k) {
          mu += du[k].back() / 8;
          mv += dv[k].back() / 8;
        }
        double shape = 0;
        for (int k = 0; k < 8; ++k) shape = std::max(shape, std::hypot(du[k].back() - mu, dv[k].back() - mv));
        std::vector<cv::Point2f> true_outline;
        for (const Point2& q : FootprintOutline(profile, s.pressure_mm, s.inclination_deg, 256)) {
          true_outline.emplace_back(static_cast<float>(q.u), static_cast<float>(q.v));
        }
        const double vmid = 0.5 * (truth[0].v + truth[4].v);
        std::vector<double> front_d, back_d;
        for (const Point2& q : e.outline) {
          const double inside = cv::pointPolygonTest(
              true_outline, cv::Point2f(static_cast<float>(q.u), static_cast<float>(q.v)), true);
          (q.v > vmid ? front_d : back_d).push_back(-inside);
        }
        line << " | tip dv " << dv[0].back() << " | outline front " << Percentile(front_d, 0.5) << " back "
             << Percentile(back_d, 0.5) << " | dwell " << e.offset_along_mm - offset[s.stroke] << " "
             << e.offset_across_mm << " | shift " << mu << " " << mv << " shape max " << shape;
      }
      if (!args.dump_dir.empty()) {
        DumpOverlay(gray, h, s, offset[s.stroke], profile, e,
                    args.dump_dir + "/" + scenario.name + "-stroke-" + std::to_string(s.stroke) + ".png");
      }
      if (args.per_stroke) {
        std::cout << "    stroke " << s.stroke << " d " << s.pressure_mm << " theta " << s.inclination_deg
                  << " flags " << FootprintFlagsToString(e.flags) << " errors" << line.str()
                  << (e.why.empty() ? "" : " | why: " + e.why) << "\n";
      }
    }
  }
  std::cout << std::fixed << std::setprecision(3) << "  " << found << "/" << strokes << " found, "
            << unflagged << " unflagged (" << std::setprecision(1) << 100.0 * unflagged / std::max(1, strokes)
            << " %)" << std::setprecision(3) << "; vertex error median " << Percentile(errors, 0.5)
            << " mm, p95 " << Percentile(errors, 0.95) << " mm, max " << Percentile(errors, 1.0)
            << " mm; unflagged median " << Percentile(unflagged_errors, 0.5) << " mm, p95 "
            << Percentile(unflagged_errors, 0.95) << " mm; unflagged over " << args.bad_mm
            << " mm: " << silent_bad;
  for (int s : silent_bad_strokes) std::cout << " " << s;
  std::cout << "\n  median signed error per vertex (du, dv), mm:";
  for (int k = 0; k < 8; ++k) std::cout << " " << k + 1 << " (" << Percentile(du[k], 0.5) << ", " << Percentile(dv[k], 0.5) << ")";
  std::cout << "\n  per sheet: decode " << total_decode / sheets << " s, markers+homography "
            << total_markers / sheets << " s, extraction " << total_extract / sheets << " s\n";
}

}  // namespace

void AddCalibrateBenchmark(CLI::App* calibrate) {
  auto args = std::make_shared<BenchmarkArgs>();
  CLI::App* bench = calibrate->add_subcommand(
      "benchmark",
      "Footprint extraction against the virtual robot's ground truth on freshly rendered photos: "
      "figures per scenario.");
  std::string names;
  for (const Scenario& s : Scenarios()) names += "\n  " + s.name + ": " + s.what;
  bench->add_option("--scenario", args->scenarios, "Scenarios to run:" + names)
      ->capture_default_str()
      ->delimiter(',');
  bench->add_option("--sheets", args->sheets, "Only the first N sheets (0 = all).")->capture_default_str();
  bench->add_option("--bad-mm", args->bad_mm, "A footprint worse than this must be flagged.")
      ->capture_default_str();
  bench->add_option("--seed", args->seed, "Seed of the photos and the placement errors.")
      ->capture_default_str();
  bench->add_flag("--per-stroke", args->per_stroke, "Print every stroke's vertex errors.");
  bench->add_flag("--across-from-plan", args->extraction.across_from_plan,
                  "The footprint frame's origin across the stroke on the planned path, not the "
                  "body's centre line.");
  bench->add_option("--dump", args->dump_dir,
                    "Write a close-up per footprint to this folder: the photo in the true footprint "
                    "frame, the true outline and vertices (green) and the extracted ones (red).");
  bench->footer(
      "Examples:\n"
      "  brushlab calibrate benchmark                       # default, hard, placement\n"
      "  brushlab calibrate benchmark --scenario worn --sheets 1 --per-stroke");
  bench->callback([args] {
    const std::vector<Scenario> all = Scenarios();
    for (const std::string& name : args->scenarios) {
      const auto it = std::find_if(all.begin(), all.end(), [&](const Scenario& s) { return s.name == name; });
      if (it == all.end()) throw Error("calibrate benchmark: no scenario '" + name + "'");
      RunScenario(*it, *args);
    }
  });
}

}  // namespace brushlab::cli
