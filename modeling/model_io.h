#pragma once

// Between the in-memory model (modeling/) and the model file format
// (datasets/model_file.h).

#include "datasets/model_file.h"
#include "modeling/footprint_model.h"
#include "modeling/model_selection.h"
#include "modeling/robust_fit.h"

namespace brushlab {

// The file record of a fitted model: orders, scaling, coefficients, their
// covariance and standard errors, fit figures. Training set, brush, CV and
// outliers are filled by the caller (AddCrossValidation, AddOutliers).
ModelFileData MakeModelFileData(const FootprintModel& model, const FitSummary& summary,
                                const std::string& fit_method = "least_squares");
void AddCrossValidation(const CrossValidationSummary& cv, ModelFileData* file);
// Outliers name their session by id through `sessions` (indexed by
// Outlier::session).
void AddOutliers(const std::vector<Outlier>& outliers,
                 const std::vector<TrainingSession>& sessions, ModelFileData* file);

// The model a file holds (with standard errors when the file has them).
FootprintModel ModelFromFileData(const ModelFileData& file);

}  // namespace brushlab
