#include "planner/plan_writing.h"

#include <sstream>

#include "datasets/error.h"
#include "datasets/file_transaction.h"
#include "planner/plan_file.h"

namespace brushlab {
namespace {

// The writing record in the plan file, committed by a new version of the
// whole file; the write lock is held for the run, so that `plan --force`
// or a second `write` cannot replace the file meanwhile.
class PlanRecordStore : public RunRecordStore {
 public:
  explicit PlanRecordStore(const std::string& path)
      : path_(path), lock_(WriteLock::Acquire(path)) {
    RemoveStaleTemporaries(path_, lock_);
  }
  const std::string& path() const override { return path_; }
  void Commit(const AcquisitionRecord& record) override {
    WriteTransaction(path_, lock_, [&](h5::File& file) {
      if (file.Exists(kPlanWritingGroup)) file.Remove(kPlanWritingGroup);
      WriteAcquisition(file, record, kPlanWritingGroup);
    });
  }

 private:
  std::string path_;
  WriteLock lock_;
};

}  // namespace

std::string PlanSheetPlacement(const std::string& plan_path) {
  const PlanFileData plan = ReadPlanFile(plan_path);
  if (!plan.has_sheet) return "";
  std::ostringstream out;
  out << "sheet " << plan.sheet_width_mm << " x " << plan.sheet_height_mm
      << " mm, lower-left corner at x " << plan.sheet_origin_x_mm << ", y "
      << plan.sheet_origin_y_mm << " mm of the machine frame";
  return out.str();
}

RunSummary WritePlan(const std::string& plan_path, const RunOptions& options) {
  options.Check();
  PlanRecordStore store(plan_path);
  const PlanFileData plan = ReadPlanFile(plan_path);
  if (plan.program.empty()) {
    throw Error(plan_path + ": the plan has no robot program (/program): plan it again with " +
                "this brushlab ('brushlab plan ... -o " + plan_path + " --force')");
  }
  ProgramJob job;
  job.stroke_sheets.assign(plan.strokes.size(), 0);
  job.existing = plan.writing;
  return RunProgram(store, job, plan.program, options);
}

}  // namespace brushlab
