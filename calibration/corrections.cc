#include "calibration/corrections.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "datasets/error.h"
#include "datasets/provenance.h"
#include "datasets/session.h"
#include "datasets/session_journal.h"

namespace brushlab {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.push_back(field);
      field.clear();
    } else if (c != '\r') {
      field += c;
    }
  }
  out.push_back(field);
  return out;
}

std::string Trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  return s.substr(a, s.find_last_not_of(" \t") - a + 1);
}

double ParseNumber(const std::string& text, const std::string& where, const std::string& column) {
  const std::string t = Trim(text);
  std::size_t used = 0;
  double value = kNaN;
  try {
    value = std::stod(t, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (t.empty() || used != t.size() || !std::isfinite(value)) {
    throw Error(where + ": " + column + " '" + t + "' is not a finite number");
  }
  return value;
}

Point2 Vertex(const std::vector<double>& v, std::size_t stroke, int k) {
  return {v[(stroke * 8 + static_cast<std::size_t>(k)) * 2], v[(stroke * 8 + static_cast<std::size_t>(k)) * 2 + 1]};
}

}  // namespace

std::vector<Correction> ReadCorrectionsCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open the corrections file");
  std::string line;
  int number = 0;
  std::map<std::string, std::size_t> column;
  std::vector<Correction> out;
  while (std::getline(in, line)) {
    ++number;
    // A UTF-8 byte-order mark, as spreadsheet programs write, is no part of
    // the first column's name.
    if (number == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
    const std::string where = path + " line " + std::to_string(number);
    if (Trim(line).empty() || Trim(line)[0] == '#') continue;
    const std::vector<std::string> fields = SplitCsv(line);
    if (column.empty()) {
      for (std::size_t i = 0; i < fields.size(); ++i) column[Trim(fields[i])] = i;
      for (const char* required : {"stroke", "vertex", "u_mm", "v_mm"}) {
        if (!column.count(required)) {
          throw Error(where + ": the header lacks column '" + required +
                      "' (expected stroke,vertex,u_mm,v_mm,note)");
        }
      }
      continue;
    }
    const auto get = [&](const std::string& name) -> std::string {
      const auto it = column.find(name);
      if (it == column.end()) return "";
      if (it->second >= fields.size()) throw Error(where + ": no value for column '" + name + "'");
      return fields[it->second];
    };
    Correction c;
    c.origin = where;
    const double stroke = ParseNumber(get("stroke"), where, "stroke");
    const double vertex = ParseNumber(get("vertex"), where, "vertex");
    // Checked before it is narrowed: 1e10 must not wrap into another stroke.
    if (stroke != std::floor(stroke) || stroke < 0 || stroke > std::numeric_limits<std::int32_t>::max()) {
      throw Error(where + ": stroke '" + Trim(get("stroke")) + "' is not a stroke number (an integer 0..N-1)");
    }
    if (vertex != std::floor(vertex) || vertex < 0 || vertex > 8) {
      throw Error(where + ": vertex must be 1..8 (or 0 to reject the footprint)");
    }
    c.stroke = static_cast<int>(stroke);
    c.vertex = static_cast<int>(vertex);
    if (c.vertex != 0) {
      c.u_mm = ParseNumber(get("u_mm"), where, "u_mm");
      c.v_mm = ParseNumber(get("v_mm"), where, "v_mm");
    } else {
      c.u_mm = c.v_mm = kNaN;
    }
    c.note = column.count("note") ? get("note") : "";
    out.push_back(c);
  }
  if (column.empty()) throw Error(path + ": empty corrections file (expected a header stroke,vertex,u_mm,v_mm,note)");
  return out;
}

std::vector<std::vector<Point2>> ReadOutlines(const h5::Group& root, std::size_t n) {
  std::vector<std::vector<Point2>> out(n);
  if (!root.IsDataset("/footprints/auto/outlines")) return out;
  const h5::Dataset d = root.OpenDataset("/footprints/auto/outlines");
  const std::vector<OutlinePointRecord> points = OutlinePointTable().Read(d);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const OutlinePointRecord& p = points[i];
    if (p.stroke < 0 || static_cast<std::size_t>(p.stroke) >= n) {
      throw Error(d.Where() + ": row " + std::to_string(i) + " names stroke " +
                  std::to_string(p.stroke) + ", which the plan does not have");
    }
    out[static_cast<std::size_t>(p.stroke)].push_back({p.u_mm, p.v_mm});
  }
  return out;
}

void WriteOutlines(const h5::Group& root, const std::vector<std::vector<Point2>>& outlines) {
  std::vector<OutlinePointRecord> points;
  for (std::size_t s = 0; s < outlines.size(); ++s) {
    for (const Point2& p : outlines[s]) points.push_back({static_cast<std::int32_t>(s), p.u, p.v});
  }
  OutlinePointTable().Write(root.OpenOrCreateGroup("/footprints/auto"), "outlines", points);
}

std::vector<CorrectionRecord> ReadCorrectionLog(const h5::Group& root) {
  if (!root.IsDataset("/footprints/corrections")) return {};
  return CorrectionLogTable().Read(root.OpenDataset("/footprints/corrections"));
}

namespace {
void WriteCorrectionLog(const h5::Group& root, const std::vector<CorrectionRecord>& log) {
  CorrectionLogTable().Write(root.OpenOrCreateGroup("/footprints"), "corrections", log);
}
}  // namespace

FinalFootprints BuildFinalFootprints(const AutoFootprints& automatic,
                                     const std::vector<std::vector<Point2>>& outlines,
                                     const std::vector<CorrectionRecord>& log) {
  const std::size_t n = automatic.size();
  FinalFootprints f;
  f.vertices_mm = automatic.vertices_mm;
  f.source.assign(n, FootprintSource::kAuto);
  for (std::size_t s = 0; s < n; ++s) {
    if (!std::isfinite(f.vertices_mm[s * 16])) f.source[s] = FootprintSource::kMissing;
  }
  // Per stroke: latest tip/bottom, latest other vertices, rejected.
  std::map<int, std::map<int, Point2>> moved;
  std::map<int, bool> rejected;
  for (const auto& r : log) {
    if (r.stroke < 0 || static_cast<std::size_t>(r.stroke) >= n) continue;
    if (r.vertex >= 1 && r.vertex <= 8) {
      if (std::isfinite(r.new_u_mm) && std::isfinite(r.new_v_mm)) {
        moved[r.stroke][r.vertex] = {r.new_u_mm, r.new_v_mm};
      } else {
        moved[r.stroke].erase(r.vertex);
      }
    }
    rejected[r.stroke] = r.vertex == kCodeReject;
  }
  for (const auto& [stroke, vertices] : moved) {
    if (vertices.empty()) continue;
    const std::size_t s = static_cast<std::size_t>(stroke);
    FootprintVertices current;
    for (int k = 0; k < 8; ++k) current[static_cast<std::size_t>(k)] = Vertex(f.vertices_mm, s, k);
    const bool has_ends = vertices.count(1) || vertices.count(5);
    if (has_ends) {
      const Point2 tip = vertices.count(1) ? vertices.at(1) : current[0];
      const Point2 bottom = vertices.count(5) ? vertices.at(5) : current[4];
      if (const auto rebuilt = ConstructVertices(outlines[s], tip, bottom)) current = *rebuilt;
      current[0] = tip;
      current[4] = bottom;
    }
    for (const auto& [k, point] : vertices) current[static_cast<std::size_t>(k - 1)] = point;
    for (int k = 0; k < 8; ++k) {
      f.vertices_mm[(s * 8 + static_cast<std::size_t>(k)) * 2] = current[static_cast<std::size_t>(k)].u;
      f.vertices_mm[(s * 8 + static_cast<std::size_t>(k)) * 2 + 1] = current[static_cast<std::size_t>(k)].v;
    }
    const bool complete = std::all_of(current.begin(), current.end(), [](const Point2& p) {
      return std::isfinite(p.u) && std::isfinite(p.v);
    });
    f.source[s] = complete ? FootprintSource::kCorrected : FootprintSource::kMissing;
  }
  for (const auto& [stroke, is_rejected] : rejected) {
    if (!is_rejected) continue;
    const std::size_t s = static_cast<std::size_t>(stroke);
    f.source[s] = FootprintSource::kRejected;
    std::fill(f.vertices_mm.begin() + static_cast<std::ptrdiff_t>(s * 16),
              f.vertices_mm.begin() + static_cast<std::ptrdiff_t>(s * 16 + 16), kNaN);
  }
  return f;
}

std::string CorrectionSummary::BriefReport() const {
  return std::to_string(applied) + " corrections applied; " + std::to_string(corrected_strokes) +
         " strokes corrected, " + std::to_string(rejected_strokes) + " rejected";
}

void RebuildFinalFootprints(const h5::Group& root) {
  const auto automatic = ReadAutoFootprints(root);
  if (!automatic) return;
  WriteFinalFootprints(root, BuildFinalFootprints(*automatic, ReadOutlines(root, automatic->size()),
                                                  ReadCorrectionLog(root)));
}

std::vector<CorrectionRecord> ResolveCorrections(const AutoFootprints& automatic,
                                                 const std::vector<std::vector<Point2>>& outlines,
                                                 const std::vector<CorrectionRecord>& existing_log,
                                                 const std::vector<Correction>& corrections,
                                                 const std::string& operator_name,
                                                 double max_distance_mm, const std::string& now) {
  const std::size_t n = automatic.size();
  std::vector<CorrectionRecord> log = existing_log;
  for (const Correction& c : corrections) {
    if (c.stroke < 0 || static_cast<std::size_t>(c.stroke) >= n) {
      throw Error(c.origin + ": unknown stroke " + std::to_string(c.stroke) + " (the session has " +
                  std::to_string(n) + " strokes, 0.." + std::to_string(n - 1) + ")");
    }
    const FinalFootprints current = BuildFinalFootprints(automatic, outlines, log);
    const std::size_t s = static_cast<std::size_t>(c.stroke);
    CorrectionRecord r;
    r.stroke = c.stroke;
    r.vertex = c.vertex;
    r.operator_name = operator_name;
    r.time_utc = now;
    r.note = c.note;
    r.new_u_mm = c.u_mm;
    r.new_v_mm = c.v_mm;
    const bool revert = c.vertex >= 1 && !(std::isfinite(c.u_mm) && std::isfinite(c.v_mm));
    if (c.vertex < kCodeClearVerdict || c.vertex > 8) {
      throw Error(c.origin + ": vertex " + std::to_string(c.vertex) +
                  " is neither 1..8 nor a verdict code (0 reject, -1 accept, -2 flag, -3 clear)");
    }
    if (c.vertex <= 0) {
      r.old_u_mm = r.old_v_mm = kNaN;
      r.new_u_mm = r.new_v_mm = kNaN;
    } else if (revert) {
      const Point2 old = Vertex(current.vertices_mm, s, c.vertex - 1);
      r.old_u_mm = old.u;
      r.old_v_mm = old.v;
      r.new_u_mm = r.new_v_mm = kNaN;
    } else {
      const Point2 old = Vertex(current.vertices_mm, s, c.vertex - 1);
      r.old_u_mm = old.u;
      r.old_v_mm = old.v;
      // The new vertex must lie near the stroke's footprint (its outline, or
      // its current vertices).
      std::vector<Point2> near = outlines[s];
      for (int k = 0; k < 8; ++k) {
        const Point2 p = Vertex(current.vertices_mm, s, k);
        if (std::isfinite(p.u)) near.push_back(p);
      }
      if (near.empty() && c.vertex != 0) {
        const bool all_given = [&] {
          std::vector<bool> seen(9, false);
          for (const Correction& o : corrections) if (o.stroke == c.stroke && o.vertex > 0) seen[static_cast<std::size_t>(o.vertex)] = true;
          return std::all_of(seen.begin() + 1, seen.end(), [](bool b) { return b; });
        }();
        if (!all_given) {
          throw Error(c.origin + ": stroke " + std::to_string(c.stroke) +
                      " has no automatic footprint or outline; give all 8 vertices");
        }
      } else {
        double best = std::numeric_limits<double>::infinity();
        for (const Point2& p : near) best = std::min(best, std::hypot(p.u - c.u_mm, p.v - c.v_mm));
        if (best > max_distance_mm) {
          std::ostringstream out;
          out << c.origin << ": vertex " << c.vertex << " of stroke " << c.stroke << " at ("
              << c.u_mm << ", " << c.v_mm << ") mm is " << best
              << " mm from the stroke's footprint: outside the stroke";
          throw Error(out.str());
        }
      }
    }
    log.push_back(r);
    // Tip before bottom along the stroke after this correction.
    const FinalFootprints after = BuildFinalFootprints(automatic, outlines, log);
    if (c.vertex == 1 || c.vertex == 5) {
      const Point2 tip = Vertex(after.vertices_mm, s, 0), bottom = Vertex(after.vertices_mm, s, 4);
      if (std::isfinite(tip.v) && std::isfinite(bottom.v) && !(tip.v < bottom.v)) {
        throw Error(c.origin + ": stroke " + std::to_string(c.stroke) +
                    ": the tip (vertex 1) must have a smaller v than the bottom (vertex 5)");
      }
    }
  }
  return std::vector<CorrectionRecord>(log.begin() + static_cast<std::ptrdiff_t>(existing_log.size()), log.end());
}

void AppendCorrectionRecords(const h5::Group& root, const std::vector<CorrectionRecord>& records) {
  const auto automatic = ReadAutoFootprints(root);
  if (!automatic) {
    throw Error(root.file_name() + ": no automatic footprints to correct (run brushlab calibrate first)");
  }
  std::vector<CorrectionRecord> log = ReadCorrectionLog(root);
  log.insert(log.end(), records.begin(), records.end());
  WriteCorrectionLog(root, log);
  WriteFinalFootprints(root, BuildFinalFootprints(*automatic, ReadOutlines(root, automatic->size()), log));
}

namespace {
using Json = nlohmann::json;

Json Number(double value) { return std::isfinite(value) ? Json(value) : Json(nullptr); }

double NumberOf(const Json& json, const char* name) {
  const Json& value = json.at(name);
  return value.is_null() ? kNaN : value.get<double>();
}

// Journal records of kind kCorrectionJournalKind fold in as one
// AppendCorrectionRecords of them all: one read and one write of the log
// and the final footprints, however many edits a review saved.
const bool kCorrectionJournalRegistered = [] {
  RegisterJournalBatchApplier(kCorrectionJournalKind, [](h5::File& file, const std::vector<std::string>& payloads) {
    std::vector<CorrectionRecord> records;
    for (const std::string& payload : payloads) {
      std::vector<CorrectionRecord> more = DecodeCorrectionRecords(payload);
      records.insert(records.end(), std::make_move_iterator(more.begin()), std::make_move_iterator(more.end()));
    }
    AppendCorrectionRecords(file, records);
  });
  return true;
}();
}  // namespace

std::string EncodeCorrectionRecords(const std::vector<CorrectionRecord>& records) {
  Json out = Json::array();
  for (const CorrectionRecord& r : records) {
    out.push_back({{"stroke", r.stroke}, {"vertex", r.vertex},
                   {"old_u_mm", Number(r.old_u_mm)}, {"old_v_mm", Number(r.old_v_mm)},
                   {"new_u_mm", Number(r.new_u_mm)}, {"new_v_mm", Number(r.new_v_mm)},
                   {"operator", r.operator_name}, {"time_utc", r.time_utc}, {"note", r.note}});
  }
  return out.dump();
}

std::vector<CorrectionRecord> DecodeCorrectionRecords(const std::string& payload) {
  std::vector<CorrectionRecord> records;
  try {
    for (const Json& j : Json::parse(payload)) {
      CorrectionRecord r;
      r.stroke = j.at("stroke").get<int>();
      r.vertex = j.at("vertex").get<int>();
      r.old_u_mm = NumberOf(j, "old_u_mm");
      r.old_v_mm = NumberOf(j, "old_v_mm");
      r.new_u_mm = NumberOf(j, "new_u_mm");
      r.new_v_mm = NumberOf(j, "new_v_mm");
      r.operator_name = j.at("operator").get<std::string>();
      r.time_utc = j.at("time_utc").get<std::string>();
      r.note = j.at("note").get<std::string>();
      records.push_back(std::move(r));
    }
  } catch (const Json::exception& e) {
    throw Error(std::string("malformed correction records: ") + e.what());
  }
  return records;
}

std::int64_t JournalCorrectionRecords(SessionWriter& writer, const std::vector<CorrectionRecord>& records) {
  (void)kCorrectionJournalRegistered;
  return writer.Journal(kCorrectionJournalKind, EncodeCorrectionRecords(records));
}

CorrectionSummary ApplyCorrections(const h5::Group& root, const std::vector<Correction>& corrections,
                                   const std::string& operator_name, double max_distance_mm) {
  const auto automatic = ReadAutoFootprints(root);
  if (!automatic) {
    throw Error(root.file_name() + ": no automatic footprints to correct (run brushlab calibrate first)");
  }
  const std::size_t n = automatic->size();
  // A registration mark's row is no footprint of the brush (its residual is
  // its sheet's registration): a correction to it would enter the model.
  const Plan plan = ReadPlan(root);
  for (const Correction& c : corrections) {
    if (c.stroke < 0 || static_cast<std::size_t>(c.stroke) >= plan.strokes.size()) continue;
    const PlannedStroke& p = plan.strokes[static_cast<std::size_t>(c.stroke)];
    if (p.role != StrokeRole::kGrid) {
      throw Error(c.origin + ": stroke " + std::to_string(c.stroke) + " is a registration mark of sheet " +
                  std::to_string(p.sheet) +
                  ", not a footprint of the grid (its residual is in the sheet's registration: brushlab "
                  "report calibration)");
    }
  }
  const auto outlines = ReadOutlines(root, n);
  std::vector<CorrectionRecord> log = ReadCorrectionLog(root);
  const std::vector<CorrectionRecord> added =
      ResolveCorrections(*automatic, outlines, log, corrections, operator_name, max_distance_mm, UtcNowIso8601());
  log.insert(log.end(), added.begin(), added.end());
  CorrectionSummary summary;
  summary.applied = static_cast<int>(added.size());
  const FinalFootprints final_footprints = BuildFinalFootprints(*automatic, outlines, log);
  // No corrections, no change: the file is left as it was (an empty log is
  // not written where there was none).
  if (!added.empty()) {
    WriteCorrectionLog(root, log);
    WriteFinalFootprints(root, final_footprints);
  }
  for (FootprintSource s : final_footprints.source) {
    summary.corrected_strokes += s == FootprintSource::kCorrected;
    summary.rejected_strokes += s == FootprintSource::kRejected;
  }
  return summary;
}

}  // namespace brushlab
