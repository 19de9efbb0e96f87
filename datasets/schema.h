#pragma once

// The schema of brushlab's HDF5 files, as data: one table per file kind, from
// which both the validator and the schema document (docs/schema.md) are made,
// so that the document cannot drift from what the code checks and writes.

#include <cstdint>
#include <string>
#include <vector>

#include "datasets/file_kind.h"
#include "datasets/record_table.h"

namespace brushlab {

struct SchemaEntry {
  enum class Kind { kGroup, kDataset, kAttribute };
  Kind kind = Kind::kDataset;
  // Absolute HDF5 path; a component "<k>" stands for numbered children
  // 0, 1, 2, ..., a component "<name>" for children of any name. For an
  // attribute, the path of the object carrying it.
  std::string path;
  // Attribute name (kAttribute only).
  std::string attribute;
  // "float64", "int32", "int64", "uint8", "uint32", "string", "compound";
  // empty for groups. Integer specs accept any integer width on reading,
  // float specs any float width (files written by other tools).
  std::string dtype;
  // Dimensions: a number, or a symbol bound on first use and checked on every
  // later use ("N" = strokes, "n_theta", "n_d", ...), or "*" for any size. A
  // symbol ending in "<k>" ("S<k>") is bound once per parent group.
  std::vector<std::string> shape;
  // Required value of the `units` attribute (datasets of numbers only).
  std::string units;
  // Required whenever the parent group exists.
  bool required = false;
  std::string description;
  // Compound datasets: the fields a reader relies on (more may exist).
  std::vector<FieldSpec> fields;
};

const std::vector<SchemaEntry>& SchemaEntries(FileKind kind);

// The schema document (Markdown) for every file kind, as docs/schema.md holds it.
std::string SchemaDocument();

struct ValidationIssue {
  enum class Severity { kError, kWarning };
  Severity severity = Severity::kError;
  // HDF5 path the problem is at ("/" for the file as a whole).
  std::string path;
  std::string message;

  std::string ToString() const;  // "error: /plan/strokes: ..."
};

struct ValidationReport {
  std::string file;
  FileKind kind = FileKind::kSession;
  // False if the file could not be read as a brushlab file at all.
  bool readable = false;
  std::int64_t schema_version = 0;
  std::vector<ValidationIssue> issues;

  int NumErrors() const;
  int NumWarnings() const;
  bool IsValid() const { return readable && NumErrors() == 0; }
  std::string BriefReport() const;  // one line: file, kind, errors, warnings
};

// Validates any brushlab file: the header (schema name, version), then every
// schema entry (presence, type, shape, units), then the content hash and the
// cross-checks of its kind. Finds every problem; never throws for a bad file.
ValidationReport ValidateFile(const std::string& path);

}  // namespace brushlab
