#include "modeling/offset_order.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <vector>

#include "datasets/error.h"
#include "datasets/statistics.h"

namespace brushlab {
namespace {

// Columns of u3 and u7 in (u1, v1, ..., u8, v8), as modeling/sideways_offset.cc.
constexpr int kU3 = 4;
constexpr int kU7 = 12;

// A centre estimate of row k: a vertex's u, or the midpoint of a pair's.
double Estimate(const CoordinateMatrix& c, Eigen::Index k, int estimate) {
  const auto [a, b] = kCentreEstimateColumns[static_cast<std::size_t>(estimate)];
  return 0.5 * (c(k, a) + c(k, b));
}

// `data`'s variables with `value` per row in every column.
FootprintData EveryColumn(const FootprintData& data, const std::vector<double>& value) {
  FootprintData out = data;
  for (Eigen::Index k = 0; k < out.coordinates_mm.rows(); ++k) {
    out.coordinates_mm.row(k).setConstant(value[static_cast<std::size_t>(k)]);
  }
  return out;
}

// The rows of `data` in `rows`, all of them when `rows` is empty.
FootprintData Rows(const FootprintData& data, const std::vector<std::size_t>& rows) {
  return rows.empty() ? data : data.Subset(rows);
}

// A model like `like` (orders, ranges, covariance) with coefficients `a`
// and `sigma_mm` as its residual standard deviation per coordinate (empty:
// like's).
FootprintModel WithCoefficients(const FootprintModel& like, const Eigen::Matrix<double, 16, Eigen::Dynamic>& a,
                                const std::vector<double>& sigma_mm) {
  std::vector<double> coefficients(static_cast<std::size_t>(a.size()));
  Eigen::Map<Eigen::Matrix<double, 16, Eigen::Dynamic, Eigen::RowMajor>>(coefficients.data(), 16, a.cols()) = a;
  std::vector<double> sigma = sigma_mm;
  if (sigma.empty() && like.sigma_mm().size() == 16) sigma.assign(like.sigma_mm().data(), like.sigma_mm().data() + 16);
  return FootprintModel(like.order_d(), like.order_theta(), like.pressure_range_mm(), like.inclination_range_deg(),
                        coefficients, like.CovarianceRowMajor(), sigma);
}

}  // namespace

std::string OffsetCentreToString(OffsetCentre centre) {
  return centre == OffsetCentre::kWholeFootprint ? "whole_footprint" : "width_line";
}

OffsetCentre StringToOffsetCentre(const std::string& text) {
  if (text == "whole_footprint") return OffsetCentre::kWholeFootprint;
  if (text == "width_line") return OffsetCentre::kWidthLine;
  throw Error("offset centre '" + text + "': expected whole_footprint or width_line");
}

std::string CentreEstimateName(int estimate) {
  static const char* const kNames[kCentreEstimates] = {"u1", "u5", "2-8", "3-7", "4-6"};
  if (estimate < 0 || estimate >= kCentreEstimates)
    throw Error("offset order: no centre estimate " + std::to_string(estimate));
  return kNames[estimate];
}

void OffsetOrderOptions::Check() const {
  if (max_folds < 2) throw Error("offset order: the cross-validation needs at least 2 folds");
}

std::array<double, kCentreEstimates> CentreWeights(const FootprintData& data, int order_d, int order_theta,
                                                   std::array<double, kCentreEstimates>* scatter_mm) {
  data.Check();
  const Eigen::Index n = data.coordinates_mm.rows();
  std::vector<double> median(static_cast<std::size_t>(n));
  for (Eigen::Index k = 0; k < n; ++k) {
    std::vector<double> e;
    for (int q = 0; q < kCentreEstimates; ++q) e.push_back(Estimate(data.coordinates_mm, k, q));
    median[static_cast<std::size_t>(k)] = Median(e);
  }
  FitOptions fit;
  fit.order_d = order_d;
  fit.order_theta = order_theta;
  std::array<double, kCentreEstimates> scatter{};
  for (int q = 0; q < kCentreEstimates; ++q) {
    std::vector<double> departure(static_cast<std::size_t>(n));
    for (Eigen::Index k = 0; k < n; ++k) {
      departure[static_cast<std::size_t>(k)] =
          Estimate(data.coordinates_mm, k, q) - median[static_cast<std::size_t>(k)];
    }
    const FootprintData d = EveryColumn(data, departure);
    std::vector<double> residual(departure);
    if (static_cast<int>(data.size()) > fit.NumTerms()) {
      const CoordinateMatrix r = Residuals(FitFootprintModel(d, fit), d);
      for (Eigen::Index k = 0; k < n; ++k) residual[static_cast<std::size_t>(k)] = r(k, 0);
    }
    scatter[static_cast<std::size_t>(q)] = RobustSigma(residual, UpperMedian(residual));
  }
  if (scatter_mm != nullptr) *scatter_mm = scatter;
  std::array<double, kCentreEstimates> w{};
  double sum = 0.0;
  for (int q = 0; q < kCentreEstimates; ++q) {
    const double s = scatter[static_cast<std::size_t>(q)];
    w[static_cast<std::size_t>(q)] = 1.0 / std::max(s * s, kMinCentreScatterMm * kMinCentreScatterMm);
    sum += w[static_cast<std::size_t>(q)];
  }
  for (double& x : w) x /= sum;
  return w;
}

SplitOffset SplitSidewaysOffset(const FootprintData& data, OffsetCentre centre, int order_d, int order_theta) {
  data.Check();
  SplitOffset out;
  const Eigen::Index n = data.coordinates_mm.rows();
  std::vector<double> c(static_cast<std::size_t>(n));
  if (centre == OffsetCentre::kWidthLine) {
    out.weights = {0.0, 0.0, 0.0, 1.0, 0.0};
    for (Eigen::Index k = 0; k < n; ++k) c[static_cast<std::size_t>(k)] = Estimate(data.coordinates_mm, k, 3);
  } else {
    out.weights = CentreWeights(data, order_d, order_theta, &out.scatter_mm);
    for (Eigen::Index k = 0; k < n; ++k) {
      double sum = 0.0;
      for (int q = 0; q < kCentreEstimates; ++q)
        sum += out.weights[static_cast<std::size_t>(q)] * Estimate(data.coordinates_mm, k, q);
      c[static_cast<std::size_t>(k)] = sum;
    }
    for (int q = 0; q < kCentreEstimates; ++q) {
      std::vector<double> departure(static_cast<std::size_t>(n));
      for (Eigen::Index k = 0; k < n; ++k) {
        departure[static_cast<std::size_t>(k)] = Estimate(data.coordinates_mm, k, q) - c[static_cast<std::size_t>(k)];
      }
      out.departures.push_back(EveryColumn(data, departure));
    }
  }
  out.offset = EveryColumn(data, c);
  out.shape = data;
  for (Eigen::Index k = 0; k < n; ++k) {
    for (int i = 0; i < 8; ++i) out.shape.coordinates_mm(k, 2 * i) -= c[static_cast<std::size_t>(k)];
  }
  return out;
}

std::string OffsetOrderChoice::BriefReport() const {
  std::ostringstream out;
  if (!own_orders) {
    out << "sideways offset at the shape's order (" << order_d << ", " << order_theta << ")";
    return out.str();
  }
  out << "sideways offset at order (" << order_d << ", " << order_theta << ") by cross-validation of the centres ("
      << cv.folds << " folds)";
  if (cv.best >= 0) {
    const OrderScore& b = cv.scores[static_cast<std::size_t>(cv.best)];
    out << std::setprecision(3) << " (best (" << b.order_d << ", " << b.order_theta << ") " << b.rms_mm << " ± "
        << b.standard_error_mm << " mm)";
  }
  out << ", " << (loss == RobustLoss::kNone ? "least squares" : RobustLossToString(loss)) << " fit";
  if (centre == OffsetCentre::kWholeFootprint) {
    out << std::fixed << std::setprecision(2) << "; centre from the whole footprint (weights";
    for (int q = 0; q < kCentreEstimates; ++q)
      out << " " << CentreEstimateName(q) << " " << weights[static_cast<std::size_t>(q)];
    out << "), departures at";
    for (std::size_t q = 0; q < departure_orders.size(); ++q) {
      out << (q == 0 ? " (" : ", (") << departure_orders[q].first << ", " << departure_orders[q].second << ")";
    }
  }
  return out.str();
}

OffsetOrderChoice ChooseOffsetOrders(const FootprintData& offset, int max_order_d, int max_order_theta,
                                     const OffsetOrderOptions& options) {
  options.Check();
  OffsetOrderChoice choice;
  choice.order_d = max_order_d;
  choice.order_theta = max_order_theta;
  CrossValidationOptions cv;
  cv.method = CrossValidationMethod::kKFold;
  cv.folds = static_cast<int>(std::min<std::size_t>(offset.size(), static_cast<std::size_t>(options.max_folds)));
  cv.seed = options.seed;
  cv.min_order = 0;
  cv.max_order = std::max(max_order_d, max_order_theta);
  try {
    choice.cv = CrossValidateOrders(offset, cv);
  } catch (const Error&) {
    return choice;  // too few footprints for the folds: the shape's orders
  }
  // Of the square of orders tried, those under the shape's.
  std::vector<OrderScore> under;
  for (const OrderScore& s : choice.cv.scores) {
    if (s.order_d <= max_order_d && s.order_theta <= max_order_theta) under.push_back(s);
  }
  choice.cv.scores = under;
  ChooseByOneStandardError(&choice.cv);
  if (!choice.cv.IsUsable()) return choice;
  const OrderScore& chosen = choice.cv.scores[static_cast<std::size_t>(choice.cv.chosen)];
  choice.order_d = chosen.order_d;
  choice.order_theta = chosen.order_theta;
  choice.own_orders = true;
  choice.loss = options.loss;
  return choice;
}

FootprintModel FitOffset(const FootprintData& offset, const FitOptions& fit, const OffsetOrderChoice& choice,
                         const OffsetOrderOptions& options) {
  FitOptions at = fit;
  at.order_d = choice.order_d;
  at.order_theta = choice.order_theta;
  if (!choice.own_orders || options.loss == RobustLoss::kNone) return FitFootprintModel(offset, at);
  RobustFitOptions robust;
  robust.loss = options.loss;
  return RobustFitFootprintModel(offset, at, robust);
}

FootprintModel JoinSidewaysOffset(const FootprintModel& shape, const FootprintModel& offset,
                                  const std::vector<double>& sigma_mm) {
  if (offset.order_d() > shape.order_d() || offset.order_theta() > shape.order_theta()) {
    throw Error("offset order: the offset's orders exceed the shape's");
  }
  const auto same = [](const VariableRange& a, const VariableRange& b) { return a.min == b.min && a.max == b.max; };
  if (!same(shape.pressure_range_mm(), offset.pressure_range_mm()) ||
      !same(shape.inclination_range_deg(), offset.inclination_range_deg())) {
    throw Error("offset order: the offset and the shape were fitted over different ranges");
  }
  Eigen::Matrix<double, 16, Eigen::Dynamic> a = shape.coefficients();
  const int nt = shape.order_theta() + 1;
  const int offset_nt = offset.order_theta() + 1;
  for (int i = 0; i <= offset.order_d(); ++i) {
    for (int j = 0; j <= offset.order_theta(); ++j) {
      const double c = offset.coefficients()(kU3, i * offset_nt + j);
      for (int v = 0; v < 8; ++v) a(2 * v, i * nt + j) += c;
    }
  }
  return WithCoefficients(shape, a, sigma_mm);
}

std::vector<double> ResidualSigma(const FootprintModel& model, const FootprintData& data) {
  const CoordinateMatrix r = Residuals(model, data);
  const double dof = static_cast<double>(data.size()) - model.num_terms();
  std::vector<double> sigma(16, std::numeric_limits<double>::quiet_NaN());
  if (dof <= 0) return sigma;
  for (int c = 0; c < 16; ++c) sigma[static_cast<std::size_t>(c)] = std::sqrt(r.col(c).squaredNorm() / dof);
  return sigma;
}

FitSummary JoinedFitSummary(const FootprintModel& joined, const FootprintData& data, const FitSummary& shape_summary) {
  FitSummary s = shape_summary;
  const CoordinateMatrix r = Residuals(joined, data);
  const double n = static_cast<double>(data.size());
  const std::vector<double> sigma = ResidualSigma(joined, data);
  s.rms_mm.assign(16, 0.0);
  s.sigma_mm = sigma;
  double total = 0.0;
  for (int c = 0; c < 16; ++c) {
    const double rss = r.col(c).squaredNorm();
    s.rms_mm[static_cast<std::size_t>(c)] = std::sqrt(rss / n);
    total += rss;
  }
  s.total_rms_mm = std::sqrt(total / (16.0 * n));
  return s;
}

FootprintModel SmoothDepartures(const FootprintModel& shape, const std::vector<FootprintModel>& departures) {
  if (static_cast<int>(departures.size()) != kCentreEstimates) {
    throw Error("offset order: " + std::to_string(departures.size()) + " departures, expected " +
                std::to_string(kCentreEstimates));
  }
  Eigen::Matrix<double, 16, Eigen::Dynamic> a = shape.coefficients();
  const int nt = shape.order_theta() + 1;
  for (int q = 0; q < kCentreEstimates; ++q) {
    const FootprintModel& part = departures[static_cast<std::size_t>(q)];
    // Its orders and range checked as the offset's are.
    JoinSidewaysOffset(shape, part);
    const auto [i, j] = kCentreEstimateColumns[static_cast<std::size_t>(q)];
    const Eigen::RowVectorXd half = 0.5 * (a.row(j) - a.row(i));
    Eigen::RowVectorXd mid = Eigen::RowVectorXd::Zero(a.cols());
    const int part_nt = part.order_theta() + 1;
    for (int di = 0; di <= part.order_d(); ++di) {
      for (int tj = 0; tj <= part.order_theta(); ++tj) mid(di * nt + tj) = part.coefficients()(0, di * part_nt + tj);
    }
    a.row(i) = mid - half;
    a.row(j) = mid + half;  // i == j: a vertex's own u, its half-width zero
  }
  return WithCoefficients(shape, a, {});
}

FootprintModel JoinOffsetToShape(const SplitOffset& split, const FootprintModel& shape, const FitOptions& fit,
                                 const OffsetOrderOptions& options, const std::vector<std::size_t>& cv_rows,
                                 OffsetOrderChoice* choice) {
  OffsetOrderChoice local;
  OffsetOrderChoice& chosen = choice != nullptr ? *choice : local;
  chosen = ChooseOffsetOrders(Rows(split.offset, cv_rows), fit.order_d, fit.order_theta, options);
  chosen.centre = split.departures.empty() ? OffsetCentre::kWidthLine : OffsetCentre::kWholeFootprint;
  chosen.weights = split.weights;
  const FootprintModel offset = FitOffset(split.offset, fit, chosen, options);
  FootprintModel smoothed = shape;
  if (!split.departures.empty()) {
    std::vector<FootprintModel> departures;
    for (const FootprintData& departure : split.departures) {
      const OffsetOrderChoice at = ChooseOffsetOrders(Rows(departure, cv_rows), fit.order_d, fit.order_theta, options);
      chosen.departure_orders.emplace_back(at.order_d, at.order_theta);
      departures.push_back(FitOffset(departure, fit, at, options));
    }
    smoothed = SmoothDepartures(shape, departures);
  }
  return JoinSidewaysOffset(smoothed, offset);
}

FootprintModel FitFootprintModelWithOffsetOrder(const FootprintData& data, const FitOptions& fit,
                                                const OffsetOrderOptions& options, FitSummary* summary,
                                                OffsetOrderChoice* choice) {
  options.Check();
  OffsetOrderChoice local;
  OffsetOrderChoice& chosen = choice != nullptr ? *choice : local;
  chosen = OffsetOrderChoice();
  chosen.order_d = fit.order_d;
  chosen.order_theta = fit.order_theta;
  if (!options.enabled) return FitFootprintModel(data, fit, summary);
  // 1. Split.
  const SplitOffset split = SplitSidewaysOffset(data, options.centre, fit.order_d, fit.order_theta);
  // 2-4. The shape at its orders, the offset and the departures at theirs, joined.
  FitSummary shape_summary;
  const FootprintModel shape = FitFootprintModel(split.shape, fit, &shape_summary);
  const FootprintModel joined = JoinOffsetToShape(split, shape, fit, options, {}, &chosen);
  // With its residuals over the footprints as they are.
  const FootprintModel out = WithCoefficients(joined, joined.coefficients(), ResidualSigma(joined, data));
  if (summary != nullptr) *summary = JoinedFitSummary(out, data, shape_summary);
  return out;
}

}  // namespace brushlab
