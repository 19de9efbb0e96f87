#include "calibration/extraction/footprint_refinement.h"

#include <cmath>
#include <numbers>
#include <random>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "acquisition/virtual/brush_profile.h"
#include "acquisition/virtual/sheet_renderer.h"
#include "acquisition/virtual/virtual_brush.h"
#include "datasets/footprint.h"

namespace brushlab {
namespace {

// A patch drawn independently of the model: the true outline filled at 8x
// the patch's resolution, the body as the footprint swept back along -v, the
// footprint darker, an optional halo of ink feathered into the paper,
// area-averaged to the patch, blurred by OpenCV, noise added.
struct PatchSpec {
  double pressure_mm = 6.0;
  double inclination_deg = 25.0;
  double blur_px = 1.2;  // patch px
  double noise = 0.01;
  double body = 0.35, footprint = 0.22;
  double halo = 0.0, halo_mm = 0.2;
  double px_per_mm = 16.0;
  // The outline sheared across, u += shear * v: a lopsided footprint whose
  // two sides peak at different rows (a bent or asymmetric brush's).
  double shear = 0.0;
  std::uint64_t seed = 1;
};

struct SyntheticPatch {
  cv::Mat reflectance;
  double u0 = 0, v0 = 0, s = 16;  // col = (u - u0) s, row = (v - v0) s
  std::vector<Point2> truth;
  cv::Point2d ToPx(const Point2& q) const { return {(q.u - u0) * s, (q.v - v0) * s}; }
  Point2 ToMm(const cv::Point2d& q) const { return {q.x / s + u0, q.y / s + v0}; }
};

SyntheticPatch Draw(const PatchSpec& spec) {
  SyntheticPatch patch;
  patch.s = spec.px_per_mm;
  const BrushProfile profile = ShippedBrushProfile("fresh");
  patch.truth = FootprintOutline(profile, spec.pressure_mm, spec.inclination_deg, 512);
  for (Point2& q : patch.truth) q.u += spec.shear * q.v;
  double u_lo = 1e9, u_hi = -1e9, v_lo = 1e9, v_hi = -1e9;
  for (const Point2& q : patch.truth) {
    u_lo = std::min(u_lo, q.u);
    u_hi = std::max(u_hi, q.u);
    v_lo = std::min(v_lo, q.v);
    v_hi = std::max(v_hi, q.v);
  }
  patch.u0 = u_lo - 3.0;
  patch.v0 = v_lo - 6.0;
  const int cols = static_cast<int>((u_hi - u_lo + 6.0) * patch.s);
  const int rows = static_cast<int>((v_hi - v_lo + 9.0) * patch.s);
  constexpr int kSuper = 8;
  const double fine = patch.s * kSuper;
  cv::Mat ink(rows * kSuper, cols * kSuper, CV_8U, cv::Scalar(0));
  cv::Mat foot = ink.clone();
  const auto polygon = [&](double dv) {
    std::vector<cv::Point> p;
    for (const Point2& q : patch.truth) {
      // Patch pixel c, centred at u0 + c / s, is fine pixels 8c..8c+7:
      // fine pixel j is centred at ((j + 0.5) / 8 - 0.5) / s.
      p.emplace_back(static_cast<int>(std::lround((((q.u - patch.u0) * patch.s + 0.5) * kSuper - 0.5) * 16)),
                     static_cast<int>(std::lround((((q.v + dv - patch.v0) * patch.s + 0.5) * kSuper - 0.5) * 16)));
    }
    return p;
  };
  cv::fillPoly(foot, std::vector<std::vector<cv::Point>>{polygon(0.0)}, cv::Scalar(255), cv::LINE_8, 4);
  {
    // The droplet is convex: its sweep is the hull of its two ends.
    std::vector<cv::Point> both = polygon(0.0), end = polygon(-12.0), hull;
    both.insert(both.end(), end.begin(), end.end());
    cv::convexHull(both, hull);
    cv::fillPoly(ink, std::vector<std::vector<cv::Point>>{hull}, cv::Scalar(255), cv::LINE_8, 4);
  }
  cv::Mat value(ink.size(), CV_32F, cv::Scalar(1.0));
  value.setTo(spec.body, ink);
  value.setTo(spec.footprint, foot);
  if (spec.halo > 0) {
    cv::Mat distance;
    cv::distanceTransform(~ink, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);
    cv::Mat halo;
    cv::exp(-distance / (spec.halo_mm * fine), halo);
    halo.setTo(0.0, ink);
    value -= spec.halo * halo;
  }
  cv::Mat coarse;
  cv::resize(value, coarse, cv::Size(cols, rows), 0, 0, cv::INTER_AREA);
  cv::GaussianBlur(coarse, patch.reflectance, cv::Size(0, 0), spec.blur_px);
  std::mt19937_64 random(spec.seed);
  std::normal_distribution<float> noise(0.0f, static_cast<float>(spec.noise));
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) patch.reflectance.at<float>(r, c) += noise(random);
  }
  return patch;
}

// The true outline displaced smoothly along its normals and its tip rounded
// (as blur rounds it: a moving average over +-`round_mm` of arc), in patch
// px; the tip first.
std::vector<cv::Point2d> Perturbed(const SyntheticPatch& patch, double amplitude_mm, double round_mm) {
  const std::vector<Point2>& t = patch.truth;
  const std::size_t n = t.size();
  std::vector<Point2> moved(n);
  for (std::size_t i = 0; i < n; ++i) {
    const Point2& a = t[(i + n - 1) % n];
    const Point2& b = t[(i + 1) % n];
    double nu = b.v - a.v, nv = -(b.u - a.u);
    const double g = std::hypot(nu, nv);
    const double phase = 2.0 * std::numbers::pi * static_cast<double>(i) / n;
    const double d = amplitude_mm * std::sin(3.0 * phase + 0.5);
    moved[i] = {t[i].u - nu / g * d, t[i].v - nv / g * d};
  }
  std::vector<cv::Point2d> out;
  for (std::size_t i = 0; i < n; ++i) {
    // Neighbours within round_mm of arc, either way.
    double su = moved[i].u, sv = moved[i].v, count = 1;
    for (int dir : {-1, 1}) {
      double arc = 0;
      std::size_t j = i;
      for (std::size_t step = 0; step < n / 2; ++step) {
        const std::size_t k = (j + n + dir) % n;
        arc += std::hypot(moved[k].u - moved[j].u, moved[k].v - moved[j].v);
        if (arc > round_mm) break;
        su += moved[k].u;
        sv += moved[k].v;
        ++count;
        j = k;
      }
    }
    out.push_back(patch.ToPx({su / count, sv / count}));
  }
  return out;
}

double DistanceToTruth(const SyntheticPatch& patch, const Point2& q) {
  std::vector<cv::Point2f> poly;
  for (const Point2& p : patch.truth) poly.emplace_back(static_cast<float>(p.u), static_cast<float>(p.v));
  return std::abs(cv::pointPolygonTest(poly, cv::Point2f(static_cast<float>(q.u), static_cast<float>(q.v)), true));
}

RefinementProblem Problem(const SyntheticPatch& patch, const std::vector<cv::Point2d>& outline,
                          double blur_px) {
  RefinementProblem problem;
  problem.reflectance = patch.reflectance;
  problem.px_per_mm = patch.s;
  problem.outline = outline;
  problem.tip = 0;
  double u_lo = 1e9, u_hi = -1e9;
  for (const Point2& q : patch.truth) {
    u_lo = std::min(u_lo, q.u);
    u_hi = std::max(u_hi, q.u);
  }
  problem.left = {(u_lo - patch.u0) * patch.s, 0.0};
  problem.right = {(u_hi - patch.u0) * patch.s, 0.0};
  problem.blur_col_px = problem.blur_row_px = blur_px;
  problem.photo_px_per_patch_px = 1.0;
  return problem;
}

struct Errors {
  double outline_max = 0;   // away from the tip, mm
  double vertex_max = 0;    // mm
};

Errors Measure(const SyntheticPatch& patch, const RefinementResult& r) {
  Errors e;
  std::vector<Point2> outline;
  for (const cv::Point2d& q : r.outline) outline.push_back(patch.ToMm(q));
  const double v_tip = patch.truth[0].v;
  for (const Point2& q : outline) {
    if (q.v > v_tip + 0.5) e.outline_max = std::max(e.outline_max, DistanceToTruth(patch, q));
  }
  const auto found = ConstructVertices(outline);
  const auto truth = ConstructVertices(patch.truth);
  EXPECT_TRUE(found.has_value());
  if (!found || !truth) return e;
  for (int k = 0; k < 8; ++k) {
    // The bottom's u is the extreme point of a blunt front: ill-defined
    // along it (the extraction fits a parabola there); its v is compared.
    const double du = k == 4 ? 0.0 : (*found)[k].u - (*truth)[k].u;
    e.vertex_max = std::max(e.vertex_max, std::hypot(du, (*found)[k].v - (*truth)[k].v));
  }
  return e;
}

Errors MeasureStart(const SyntheticPatch& patch, const std::vector<cv::Point2d>& start) {
  RefinementResult r;
  r.outline = start;
  return Measure(patch, r);
}

struct Case {
  const char* name;
  PatchSpec spec;
  double outline_tolerance_mm;
  double vertex_tolerance_mm;
};

class RefinementCase : public ::testing::TestWithParam<Case> {};

TEST_P(RefinementCase, RecoversTheTrueOutline) {
  const Case& c = GetParam();
  const SyntheticPatch patch = Draw(c.spec);
  // Off by up to 0.08 mm, its tip rounded as a blurred one's outline is.
  const std::vector<cv::Point2d> start = Perturbed(patch, 0.08, 0.25);
  const Errors before = MeasureStart(patch, start);
  // The blur as measured on the body's edges is never exact.
  const RefinementResult r = RefineFootprintOutline(Problem(patch, start, 1.2 * c.spec.blur_px + 0.2));
  ASSERT_TRUE(r.ok) << r.failure;
  const Errors after = Measure(patch, r);
  std::cout << c.name << ": start outline " << before.outline_max << " vertices " << before.vertex_max
            << "; refined outline " << after.outline_max << " vertices " << after.vertex_max
            << "; iterations " << r.iterations << ", blur x" << r.blur_scale << ", halo "
            << r.halo_amplitude << " / " << r.halo_length_mm << " mm, scale " << r.residual_scale
            << ", tip se " << r.normal_se_px[0] / patch.s << " mm, side se " << r.normal_se_px[r.normal_se_px.size() / 4] / patch.s << ", levels " << r.paper_level << " " << r.body_level << " " << r.footprint_level << "\n";
  EXPECT_LT(after.outline_max, c.outline_tolerance_mm);
  EXPECT_LT(after.vertex_max, c.vertex_tolerance_mm);
  EXPECT_NEAR(r.body_level, c.spec.body, 0.03);
  EXPECT_NEAR(r.footprint_level, c.spec.footprint, 0.03);
  if (c.spec.halo > 0) {
    EXPECT_NEAR(r.halo_amplitude, c.spec.halo, 0.3 * c.spec.halo);
  }
}

INSTANTIATE_TEST_SUITE_P(
    Patches, RefinementCase,
    ::testing::Values(
        // Tolerances: the outline away from the tip, and the vertices (the
        // tip, located along its axis from a thin wedge's end, is the least
        // certain: its standard error is 0.015-0.1 mm here).
        Case{"nominal", PatchSpec{}, 0.02, 0.04},
        Case{"sharp", [] { PatchSpec s; s.blur_px = 0.4; return s; }(), 0.02, 0.04},
        Case{"soft", [] { PatchSpec s; s.blur_px = 3.5; return s; }(), 0.03, 0.06},
        Case{"halo", [] { PatchSpec s; s.halo = 0.12; s.halo_mm = 0.25; return s; }(), 0.02, 0.04},
        Case{"low_contrast", [] { PatchSpec s; s.footprint = 0.31; s.noise = 0.015; return s; }(), 0.04, 0.06},
        Case{"small", [] { PatchSpec s; s.pressure_mm = 1.5; s.inclination_deg = 10; return s; }(), 0.02, 0.05},
        Case{"large", [] { PatchSpec s; s.pressure_mm = 14; s.inclination_deg = 45; return s; }(), 0.02, 0.04}),
    [](const ::testing::TestParamInfo<Case>& info) { return std::string(info.param.name); });

// Without the halo in the model, feathered ink pulls the edges outward;
// with it, the mark's own edge is found.
TEST(Refinement, HaloDoesNotBiasTheEdge) {
  PatchSpec spec;
  spec.halo = 0.15;
  spec.halo_mm = 0.3;
  const SyntheticPatch patch = Draw(spec);
  const std::vector<cv::Point2d> start = Perturbed(patch, 0.05, 0.25);
  RefinementOptions without;
  without.fit_halo = false;
  const RefinementResult plain = RefineFootprintOutline(Problem(patch, start, 1.4), without);
  const RefinementResult modelled = RefineFootprintOutline(Problem(patch, start, 1.4));
  ASSERT_TRUE(plain.ok && modelled.ok);
  const Errors e_plain = Measure(patch, plain), e_modelled = Measure(patch, modelled);
  EXPECT_LT(e_modelled.outline_max, 0.02);
  EXPECT_GT(e_plain.outline_max, 1.5 * e_modelled.outline_max);
}

// The standard errors follow the contrast and the noise, and cover the
// errors actually made.
TEST(Refinement, StandardErrorsAreHonest) {
  PatchSpec clear, faint;
  faint.footprint = 0.32;
  faint.noise = 0.02;
  const SyntheticPatch a = Draw(clear), b = Draw(faint);
  const RefinementResult ra = RefineFootprintOutline(Problem(a, Perturbed(a, 0.05, 0.25), 1.4));
  const RefinementResult rb = RefineFootprintOutline(Problem(b, Perturbed(b, 0.05, 0.25), 1.4));
  ASSERT_TRUE(ra.ok && rb.ok);
  const auto median = [](std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  const double se_a = median(ra.normal_se_px) / a.s, se_b = median(rb.normal_se_px) / b.s;
  EXPECT_GT(se_b, 3.0 * se_a);
  // The faint footprint's points: most within 3 standard errors of the
  // true outline (away from the tip, whose error is along its axis).
  int within = 0, counted = 0;
  for (std::size_t i = 0; i < rb.outline.size(); ++i) {
    const Point2 q = b.ToMm(rb.outline[i]);
    if (q.v < b.truth[0].v + 0.5) continue;
    ++counted;
    within += DistanceToTruth(b, q) <= 3.0 * rb.normal_se_px[i] / b.s + 0.005;
  }
  EXPECT_GT(within, 0.9 * counted);
}

// A blot of other ink touching the footprint's side is not explained by the
// model: the misfit there stands out, elsewhere it is about 1.
TEST(Refinement, MisfitMarksWhatTheModelDoesNotExplain) {
  PatchSpec spec;
  SyntheticPatch patch = Draw(spec);
  // A dark blot on the paper just beside the right side at the widest part.
  const auto found = ConstructVertices(patch.truth);
  ASSERT_TRUE(found.has_value());
  const Point2 side = (*found)[6];  // vertex 7
  const cv::Point2d centre = patch.ToPx({side.u + 0.45, side.v});
  cv::circle(patch.reflectance, cv::Point(static_cast<int>(centre.x), static_cast<int>(centre.y)), 4,
             cv::Scalar(0.45), cv::FILLED);
  const RefinementResult r = RefineFootprintOutline(Problem(patch, Perturbed(patch, 0.03, 0.25), 1.4));
  ASSERT_TRUE(r.ok);
  double near_blot = 0, elsewhere = 0;
  int n_else = 0;
  for (std::size_t i = 0; i < r.outline.size(); ++i) {
    const double d = cv::norm(r.outline[i] - centre);
    if (d < 8) near_blot = std::max(near_blot, r.misfit[i]);
    if (d > 30) {
      elsewhere += r.misfit[i];
      ++n_else;
    }
  }
  EXPECT_GT(near_blot, 3.0);
  EXPECT_LT(elsewhere / n_else, 1.5);
  // The verdict: most of the outline explained, not the stretch by the blot.
  const RefinementVerdict verdict = JudgeRefinement(r, patch.s);
  EXPECT_GT(verdict.explained_fraction, 0.8) << verdict.BriefReport();
  EXPECT_LT(verdict.explained_fraction, 0.99) << verdict.BriefReport();
  EXPECT_GT(verdict.longest_unexplained_mm, 0.2) << verdict.BriefReport();
}

// Paper whose texture is several times the ink's noise (fibres, noise
// growing with the level) is not something the model fails to explain:
// the residuals beside an edge facing paper are judged against the paper's
// noise, and the outline is explained all round. A blot on that paper still
// stands out.
TEST(Refinement, MisfitIsJudgedAgainstTheNoiseOfEachInk) {
  PatchSpec spec;
  spec.noise = 0.006;
  SyntheticPatch patch = Draw(spec);
  const auto found = ConstructVertices(patch.truth);
  ASSERT_TRUE(found.has_value());
  // Texture four times the noise on the paper (the ink keeps the plain
  // noise).
  std::mt19937_64 random(7);
  std::normal_distribution<float> texture(0.0f, 0.024f);
  cv::Mat textured = patch.reflectance.clone();
  for (int r = 0; r < textured.rows; ++r) {
    for (int c = 0; c < textured.cols; ++c) {
      if (patch.reflectance.at<float>(r, c) > 0.6f) textured.at<float>(r, c) += texture(random);
    }
  }
  patch.reflectance = textured;
  const std::vector<cv::Point2d> start = Perturbed(patch, 0.03, 0.25);
  const RefinementResult r = RefineFootprintOutline(Problem(patch, start, 1.4));
  ASSERT_TRUE(r.ok) << r.failure;
  const Errors e = Measure(patch, r);
  EXPECT_LT(e.outline_max, 0.03);
  const RefinementVerdict verdict = JudgeRefinement(r, patch.s);
  EXPECT_TRUE(verdict.explains_outline) << verdict.BriefReport();
  // The same blot as above, beside vertex 7.
  const Point2 side = (*found)[6];
  const cv::Point2d centre = patch.ToPx({side.u + 0.45, side.v});
  cv::circle(patch.reflectance, cv::Point(static_cast<int>(centre.x), static_cast<int>(centre.y)), 4,
             cv::Scalar(0.45), cv::FILLED);
  const RefinementVerdict blotted = JudgeRefinement(RefineFootprintOutline(Problem(patch, start, 1.4)), patch.s);
  EXPECT_FALSE(blotted.explains_outline) << blotted.BriefReport();
}

// A lopsided footprint: its left side peaks well ahead of its right, and
// the body swept behind it runs straight back from each side's outermost
// point. The model's body ends there on each side, not at one row: the
// outline is found and explained all round.
TEST(Refinement, LopsidedFootprintIsExplained) {
  PatchSpec spec;
  spec.pressure_mm = 8.0;
  spec.shear = 0.3;
  const SyntheticPatch patch = Draw(spec);
  const RefinementResult r = RefineFootprintOutline(Problem(patch, Perturbed(patch, 0.03, 0.25), 1.4));
  ASSERT_TRUE(r.ok) << r.failure;
  const Errors e = Measure(patch, r);
  EXPECT_LT(e.outline_max, 0.02);
  // The vertices as the low-contrast case's: the sheared tip is a thinner
  // wedge on one side.
  EXPECT_LT(e.vertex_max, 0.06);
  const RefinementVerdict verdict = JudgeRefinement(r, patch.s);
  EXPECT_TRUE(verdict.explains_outline) << verdict.BriefReport();
}

// A clean footprint is explained all round; one whose edges are uncertain
// beyond the limit is not.
TEST(Refinement, VerdictFollowsTheFit) {
  const SyntheticPatch patch = Draw(PatchSpec{});
  const RefinementResult r = RefineFootprintOutline(Problem(patch, Perturbed(patch, 0.03, 0.25), 1.4));
  ASSERT_TRUE(r.ok);
  const RefinementVerdict clear = JudgeRefinement(r, patch.s);
  EXPECT_GT(clear.explained_fraction, 0.97) << clear.BriefReport();
  EXPECT_LT(clear.longest_unexplained_mm, 0.5) << clear.BriefReport();
  RefinementVerdictOptions strict;
  strict.max_normal_se_mm = 0.2 * clear.median_normal_se_mm;
  EXPECT_LT(JudgeRefinement(r, patch.s, strict).explained_fraction, 0.2);
}

// A blot of other ink at the tip is a short stretch of the outline: most of
// it is explained, but not the tip, vertex 1, and the verdict does not let
// the share of its length clear it.
TEST(Refinement, VerdictJudgesTheTipItself) {
  PatchSpec spec;
  SyntheticPatch patch = Draw(spec);
  const auto found = ConstructVertices(patch.truth);
  ASSERT_TRUE(found.has_value());
  const Point2 tip = (*found)[0];
  const cv::Point2d centre = patch.ToPx({tip.u + 0.25, tip.v - 0.25});
  cv::circle(patch.reflectance, cv::Point(static_cast<int>(centre.x), static_cast<int>(centre.y)), 3,
             cv::Scalar(0.45), cv::FILLED);
  const RefinementResult r = RefineFootprintOutline(Problem(patch, Perturbed(patch, 0.03, 0.25), 1.4));
  ASSERT_TRUE(r.ok);
  const RefinementVerdict verdict = JudgeRefinement(r, patch.s);
  EXPECT_GT(verdict.tip_misfit, RefinementVerdictOptions().max_misfit) << verdict.BriefReport();
  EXPECT_FALSE(verdict.explains_tip) << verdict.BriefReport();
  EXPECT_FALSE(verdict.explains_outline) << verdict.BriefReport();
  // Without the blot the tip is explained.
  const SyntheticPatch clean = Draw(spec);
  const RefinementVerdict clear =
      JudgeRefinement(RefineFootprintOutline(Problem(clean, Perturbed(clean, 0.03, 0.25), 1.4)), clean.s);
  EXPECT_TRUE(clear.explains_tip) << clear.BriefReport();
}

// The virtual robot's own renderer (its clean top view: ink rasterised at
// the patch's resolution, then blurred here): started on the true outline,
// the fit stays on it.
TEST(Refinement, StaysOnTheTruthOfTheRenderer) {
  const BrushProfile profile = ShippedBrushProfile("fresh");
  const double d = 8.0, theta = 5.0, x = 30.0, y_end = 60.0;
  InkTrace trace;
  trace.stroke = 0;
  for (double y = 10.0; y <= y_end + 1e-9; y += 0.5) {
    ContactSample c;
    c.x_mm = x;
    c.y_mm = y;
    c.pressure_mm = d;
    c.inclination_deg = theta;
    c.heading_deg = 90.0;
    c.dwell_s = y >= y_end - 1e-9 ? 5.0 : 0.0;
    trace.samples.push_back(c);
  }
  SheetPlan sheet;
  sheet.width_mm = 60.0;
  sheet.height_mm = 80.0;
  TopViewOptions top;
  top.px_per_mm = 16.0;
  const RenderedPhoto view = RenderTopView(sheet, {trace}, profile, top);
  // Patch: rows up in y (v), columns in x (u); top-view pixel (c, r) is
  // centred at x = (c + 0.5) / s, y = height - (r + 0.5) / s.
  const int cols = static_cast<int>(view.image.width), rows = static_cast<int>(view.image.height);
  cv::Mat r(rows, cols, CV_32F);
  for (int row = 0; row < rows; ++row) {
    for (int c = 0; c < cols; ++c) {
      r.at<float>(rows - 1 - row, c) = view.image.pixels[static_cast<std::size_t>(row) * cols + c] / 255.0f;
    }
  }
  cv::GaussianBlur(r, r, cv::Size(0, 0), 1.2);
  SyntheticPatch patch;
  patch.s = 16.0;
  patch.reflectance = r;
  // u = x - 30, v = y - 60: col = (u + 30) s - 0.5, row = (v + 60) s - 0.5
  patch.u0 = -x + 0.5 / patch.s;
  patch.v0 = -y_end + 0.5 / patch.s;
  patch.truth = FootprintOutline(profile, d, theta, 512);
  const RefinementResult res = RefineFootprintOutline(Problem(patch, Perturbed(patch, 0.0, 0.0), 1.2));
  ASSERT_TRUE(res.ok);
  const Errors e = Measure(patch, res);
  std::cout << "renderer: outline " << e.outline_max << " vertices " << e.vertex_max << " blur x" << res.blur_scale
            << " halo " << res.halo_amplitude << "\n";
  EXPECT_LT(e.outline_max, 0.02);
  EXPECT_LT(e.vertex_max, 0.03);
}

}  // namespace
}  // namespace brushlab
