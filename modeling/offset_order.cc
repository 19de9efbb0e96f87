#include "modeling/offset_order.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <vector>

#include "datasets/error.h"

namespace brushlab {
namespace {

// Columns of u3 and u7 in (u1, v1, ..., u8, v8), as modeling/sideways_offset.cc.
constexpr int kU3 = 4;
constexpr int kU7 = 12;

}  // namespace

void OffsetOrderOptions::Check() const {
  if (max_folds < 2) throw Error("offset order: the cross-validation needs at least 2 folds");
}

SplitOffset SplitSidewaysOffset(const FootprintData& data) {
  data.Check();
  SplitOffset out;
  out.offset = data;
  out.shape = data;
  for (Eigen::Index k = 0; k < data.coordinates_mm.rows(); ++k) {
    const double c = 0.5 * (data.coordinates_mm(k, kU3) + data.coordinates_mm(k, kU7));
    out.offset.coordinates_mm.row(k).setConstant(c);
    for (int i = 0; i < 8; ++i) out.shape.coordinates_mm(k, 2 * i) -= c;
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
  std::vector<double> coefficients(static_cast<std::size_t>(a.size()));
  Eigen::Map<Eigen::Matrix<double, 16, Eigen::Dynamic, Eigen::RowMajor>>(coefficients.data(), 16, a.cols()) = a;
  std::vector<double> sigma = sigma_mm;
  if (sigma.empty() && shape.sigma_mm().size() == 16) {
    sigma.assign(shape.sigma_mm().data(), shape.sigma_mm().data() + 16);
  }
  return FootprintModel(shape.order_d(), shape.order_theta(), shape.pressure_range_mm(),
                        shape.inclination_range_deg(), coefficients, shape.CovarianceRowMajor(), sigma);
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
  const SplitOffset split = SplitSidewaysOffset(data);
  // 2. The offset's orders.
  chosen = ChooseOffsetOrders(split.offset, fit.order_d, fit.order_theta, options);
  // 3. Each part at its orders.
  FitSummary shape_summary;
  const FootprintModel shape = FitFootprintModel(split.shape, fit, &shape_summary);
  const FootprintModel offset = FitOffset(split.offset, fit, chosen, options);
  // 4. Joined, with its residuals over the footprints as they are.
  const FootprintModel joined = JoinSidewaysOffset(shape, offset);
  const FootprintModel out = JoinSidewaysOffset(shape, offset, ResidualSigma(joined, data));
  if (summary != nullptr) *summary = JoinedFitSummary(out, data, shape_summary);
  return out;
}

}  // namespace brushlab
