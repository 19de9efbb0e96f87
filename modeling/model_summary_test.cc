// model show's and fit's description of a model file, against a record
// whose every figure the test chose.

#include "modeling/model_summary.h"

#include <gtest/gtest.h>

namespace brushlab {
namespace {

ModelFileData Record() {
  ModelFileData m;
  m.model_id = "0b5c6e0e-model";
  m.created_utc = "2026-12-17T10:00:00Z";
  m.software_version = "brushlab 9.9";
  m.brush = "virtual brush 'fresh'";
  m.order_d = 2;
  m.order_theta = 1;
  m.pressure_min_mm = 1.0;
  m.pressure_max_mm = 15.0;
  m.inclination_min_deg = 5.0;
  m.inclination_max_deg = 50.0;
  m.rms_mm.assign(16, 0.0);
  m.rms_mm[0] = 0.01234;
  m.rms_mm[15] = 0.5;
  m.rank = 6;
  m.condition_number = 51.26;
  m.footprints = 149;
  m.training = {{"s-1", "0123456789abcdef0123", "a.h5", 149}};
  m.cv_method = "kfold";
  m.cv_folds = 5;
  m.cross_validation = {{1, 1, 0.2, 0.01}, {2, 1, 0.1, 0.005}};
  m.outliers = {{"s-1", 17, 0.123456, 4.56789}};
  return m;
}

TEST(ModelSummary, DescribesEveryPartOfTheFile) {
  const std::string text = FormatModelFile("m.h5", Record());
  const auto has = [&](const std::string& line) {
    EXPECT_NE(text.find(line), std::string::npos) << "no '" << line << "' in\n" << text;
  };
  has("m.h5: brushlab model 0b5c6e0e-model\n");
  has("  created 2026-12-17T10:00:00Z by brushlab 9.9\n");
  has("  brush: virtual brush 'fresh'\n");
  has("  orders (d, theta): (2, 1), 6 terms, fitted by least_squares\n");
  has("  training range: pressure 1.000..15.000 mm, inclination 5.000..50.000 deg\n");
  has("  fit: 149 footprints, rank 6, condition 51.3\n");
  // 16 coordinates, 8 to a line, named as the file names them.
  has("  RMS residual (mm):\n    u1_mm=0.0123 ");
  has(" v8_mm=0.5000\n");
  has("    s-1  a.h5  149 footprints  sha256 0123456789abcdef\n");
  has("    (1, 1)  0.2000 ± 0.0100\n");
  has("    (2, 1)  0.1000 ± 0.0050  <- fitted\n");
  has("  outliers: 1\n    session s-1 stroke 17: RMS 0.1235 mm (4.6 sigma)\n");
  EXPECT_EQ(text.find("residual sigma"), std::string::npos);  // none in the record
}

TEST(ModelSummary, OutliersWithThreeSignificantDigits) {
  EXPECT_EQ(FormatOutliers(Record()), "  outlier: session s-1 stroke 17: RMS 0.123 mm (4.57 sigma)\n");
  EXPECT_EQ(FormatOutliers(ModelFileData()), "");
}

}  // namespace
}  // namespace brushlab
