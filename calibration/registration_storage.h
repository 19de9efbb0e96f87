#pragma once

// A sheet's registration in the session file, written and read back:
// /calibration/sheets/<k>/sheet_from_robot (the 3x3 transform, its
// parameters, uncertainty, status and reason as attributes) and
// /calibration/sheets/<k>/mark_residuals (one row per registration mark).
// docs/schema.md documents both (datasets/schema.cc).

#include <optional>

#include "calibration/sheet_registration.h"
#include "datasets/h5.h"

namespace brushlab {

// Replaces the sheet group's registration with `registration`.
void WriteSheetRegistration(const h5::Group& sheet_group, const SheetRegistration& registration);

// The registration stored in the sheet group; nullopt for a sheet
// calibrated before registration was. Throws brushlab::Error naming the
// HDF5 path for a malformed one.
std::optional<SheetRegistration> ReadSheetRegistration(const h5::Group& sheet_group);

}  // namespace brushlab
