#include "modeling/training_set.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "datasets/brushlab_file.h"
#include "datasets/error.h"
#include "datasets/provenance.h"
#include "datasets/session.h"
#include "datasets/session_journal.h"

namespace brushlab {
namespace {

bool IsSessionFile(const std::filesystem::path& path) {
  try {
    CheckReadableHdf5(path.string());
    const h5::File file = h5::File::Open(path.string(), h5::File::Access::kReadOnly);
    return ReadFileKind(file, path.string()) == FileKind::kSession;
  } catch (const std::exception&) {
    return false;
  }
}

std::string Range(const std::vector<double>& values, const std::string& unit) {
  if (values.empty()) return "none";
  std::ostringstream out;
  out << values.front();
  if (values.size() > 1) out << ".." << values.back();
  out << " " << unit;
  return out.str();
}

}  // namespace

std::string DescribeGrid(const Grid& grid) {
  return std::to_string(grid.inclinations_deg.size()) + " inclinations " +
         Range(grid.inclinations_deg, "deg") + " x " + std::to_string(grid.pressures_mm.size()) +
         " pressures " + Range(grid.pressures_mm, "mm");
}

bool TrainingSet::GridsDiffer() const {
  for (const Grid& g : grids) {
    if (g.inclinations_deg != grids.front().inclinations_deg ||
        g.pressures_mm != grids.front().pressures_mm) {
      return true;
    }
  }
  return false;
}

std::vector<std::string> ExpandSessionPaths(const std::vector<std::string>& inputs) {
  namespace fs = std::filesystem;
  if (inputs.empty()) throw Error("no sessions given: name session files or folders of them");
  std::vector<std::string> paths;
  for (const std::string& input : inputs) {
    std::error_code ec;
    if (fs::is_directory(input, ec)) {
      std::vector<std::string> found;
      for (auto it = fs::recursive_directory_iterator(input, ec);
           !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
        if (!it->is_regular_file()) continue;
        const std::string ext = it->path().extension().string();
        if (ext != ".h5" && ext != ".hdf5") continue;
        if (IsSessionFile(it->path())) found.push_back(it->path().string());
      }
      if (ec) throw Error(input + ": cannot list the folder: " + ec.message());
      if (found.empty()) throw Error(input + ": no session file under this folder");
      std::sort(found.begin(), found.end());
      paths.insert(paths.end(), found.begin(), found.end());
    } else if (fs::exists(input, ec)) {
      paths.push_back(input);
    } else {
      throw Error(input + ": no such file or folder");
    }
  }
  return paths;
}

namespace {

// A session read while its journal holds saved review edits the file lacks
// would be fitted without them: fold them in first (or refuse).
void FoldPendingJournal(const std::string& path, const TrainingSetOptions& options, TrainingSet& set) {
  std::size_t unfolded = 0;
  {
    const h5::File file = OpenSessionFile(path);
    unfolded = UnfoldedJournalRecords(path, file).size();
  }
  if (unfolded == 0) return;
  const std::string message = UnfoldedJournalMessage(path, unfolded);
  if (!options.fold_journals) throw Error(path + ": " + message);
  try {
    SessionWriterOptions writer_options;
    writer_options.accept_changed_content = options.accept_changed_content;
    const SessionWriter writer(path, writer_options);  // folds the journal in
  } catch (const Error& e) {
    throw Error(path + ": " + std::to_string(unfolded) + " saved review edits are not folded into the file "
                "yet, and fit cannot fold them in: " + e.what());
  }
  set.folded_journals.push_back(path + ": " + std::to_string(unfolded) + " saved review edit" +
                                (unfolded == 1 ? "" : "s") + " folded in from its journal before fitting");
}

}  // namespace

TrainingSet ReadTrainingSet(const std::vector<std::string>& paths,
                            const TrainingSetOptions& options,
                            const TrainingProgress& progress) {
  options.Check();
  if (paths.empty()) throw Error("no sessions to fit");
  TrainingSet set;
  std::vector<double> pressure, inclination, coordinates;
  std::vector<int> session, stroke;
  for (std::size_t s = 0; s < paths.size(); ++s) {
    const std::string& path = paths[s];
    FoldPendingJournal(path, options, set);
    const h5::File file = OpenSessionFile(path);
    const std::string changed = ChangedContentNote(file);
    if (!changed.empty()) {
      if (!options.accept_changed_content) {
        throw Error(path + ": " + changed + ": the file was changed outside brushlab (or is damaged) "
                    "since brushlab last wrote it, so a model could not name the data it was fitted "
                    "on; check it (brushlab dataset validate) and pass --accept-changed to fit on it "
                    "as it is (recorded in the model)");
      }
      set.changed_content_accepted.push_back(std::filesystem::path(path).filename().string() + ": " +
                                             UtcNowIso8601() + ": " + changed + "; fitted on as it was");
    }
    const SessionMetadata metadata = ReadSessionMetadata(file);
    const Plan plan = ReadPlan(file);
    const std::optional<FinalFootprints> final = ReadFinalFootprints(file);
    if (!final) {
      throw Error(path + ": /footprints/final is missing: the session has no final footprints "
                         "yet (calibrate it and review the footprints first)");
    }
    if (final->size() != plan.strokes.size() ||
        final->vertices_mm.size() != 16 * final->size()) {
      throw Error(path + ": /footprints/final holds " + std::to_string(final->size()) +
                  " footprints but /plan/strokes " + std::to_string(plan.strokes.size()) +
                  " strokes");
    }
    if (s == 0) {
      set.brush = metadata.brush;
    } else if (metadata.brush != set.brush) {
      const std::string message = path + ": brush '" + metadata.brush +
                                  "' differs from the first session's '" + set.brush + "'";
      if (options.strict_brush) throw Error(message + " (strict)");
      set.warnings.push_back(message);
    }
    if (s > 0 && (plan.grid.inclinations_deg != set.grids.front().inclinations_deg ||
                  plan.grid.pressures_mm != set.grids.front().pressures_mm)) {
      const std::string message = path + ": grid (" + DescribeGrid(plan.grid) +
                                  ") differs from the first session's (" +
                                  DescribeGrid(set.grids.front()) + ")";
      if (options.strict_grid) {
        throw Error(message + "; give --pool-grids to fit them together over (d, θ)");
      }
      set.warnings.push_back(message + ": footprints pooled over (d, θ)");
    }
    std::int64_t used = 0, grid_footprints = 0;
    for (std::size_t k = 0; k < final->size(); ++k) {
      const FootprintSource source = final->source[k];
      // A registration mark's footprint would weigh its one (d, θ) many
      // times over: marks tell where the robot drew, the grid is fitted.
      if (k < plan.strokes.size() && plan.strokes[k].role != StrokeRole::kGrid) continue;
      ++grid_footprints;
      if (source == FootprintSource::kRejected) {
        ++set.rejected;
        continue;
      }
      if (source == FootprintSource::kMissing) {
        ++set.missing;
        continue;
      }
      const PlannedStroke& planned = plan.strokes[k];
      if (!std::isfinite(planned.pressure_mm) || !std::isfinite(planned.inclination_deg)) {
        throw Error(path + ": /plan/strokes: stroke " + std::to_string(k) +
                    ": pressure or inclination is not finite");
      }
      for (int c = 0; c < 16; ++c) {
        const double value = final->vertices_mm[16 * k + c];
        if (!std::isfinite(value)) {
          throw Error(path + ": /footprints/final/vertices: stroke " + std::to_string(k) +
                      " (source " + FootprintSourceToString(source) + "): " +
                      ModelCoordinateNames()[static_cast<std::size_t>(c)] +
                      " is NaN or infinite; reject the footprint or correct it");
        }
        coordinates.push_back(value);
      }
      pressure.push_back(planned.pressure_mm);
      inclination.push_back(planned.inclination_deg);
      session.push_back(static_cast<int>(s));
      stroke.push_back(static_cast<int>(k));
      ++used;
    }
    if (used == 0) {
      throw Error(path + ": all " + std::to_string(grid_footprints) +
                  " footprints are rejected or missing: nothing to fit from this session");
    }
    TrainingSession record;
    record.session_id = metadata.session_id;
    // The hash of the data fitted on (the stored one, unless it was stale).
    record.content_sha256 = changed.empty() ? (file.HasAttribute("content_sha256")
                                                   ? file.GetStringAttribute("content_sha256")
                                                   : "")
                                            : ComputeContentHash(file);
    record.file_name = std::filesystem::path(path).filename().string();
    record.footprints = used;
    set.sessions.push_back(record);
    set.grids.push_back(plan.grid);
    if (progress) progress(s + 1, paths.size(), path);
  }
  set.data.pressure_mm = std::move(pressure);
  set.data.inclination_deg = std::move(inclination);
  set.data.session = std::move(session);
  set.data.stroke = std::move(stroke);
  set.data.coordinates_mm = Eigen::Map<const CoordinateMatrix>(
      coordinates.data(), static_cast<Eigen::Index>(set.data.pressure_mm.size()), 16);
  return set;
}

}  // namespace brushlab
