#pragma once

// One description per record type of an HDF5 table: each column's name,
// stored type, units, meaning and accessor, written once. The writer
// (records -> compound dataset), the reader (compound dataset -> records)
// and the schema entry (datasets/schema.cc, and from it docs/schema.md) are
// all made from it, so that adding a column is one edit (plus its test) and
// the three cannot drift apart.
//
//   const RecordTable<Marker> kMarkers({
//       MakeColumn("id", &Marker::id, "1", "Marker id in the dictionary."),
//       MakeColumn("x_mm", &Marker::x_mm, "mm", "Marker centre, sheet frame."),
//   });
//   kMarkers.Write(group, "markers", markers);
//   std::vector<Marker> back = kMarkers.Read(group.OpenDataset("markers"));
//
// Stored types: double -> float64, std::int32_t (and bool, as 0/1) -> int32,
// std::int64_t -> int64, std::string -> variable-length UTF-8 string (no
// units). Readers find fields by name and convert any stored width, as
// h5::Dataset::Read*Field do.

#include <cstdint>
#include <functional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "datasets/error.h"
#include "datasets/h5.h"

namespace brushlab {

// A field of a table as the schema document and the validator see it.
struct FieldSpec {
  std::string name;
  // "float64", "int32", "int64", "string".
  std::string dtype;
  std::string units;
  std::string description;
  // False for a field added later: tables written before it lack it, and
  // readers leave the record's default there.
  bool required = true;
};

template <typename Record>
struct RecordColumn {
  FieldSpec spec;
  // Appends this column of `records` to `table`.
  std::function<void(const std::vector<Record>& records, h5::Table& table)> write;
  // Sets this field of every record from `dataset` (records.size() rows).
  // Throws brushlab::Error naming the dataset and the row.
  std::function<void(const h5::Dataset& dataset, std::vector<Record>& records)> read;
};

namespace record_table_internal {

template <typename T>
struct Stored;
template <>
struct Stored<double> {
  static constexpr const char* kDtype = "float64";
};
template <>
struct Stored<std::int32_t> {
  static constexpr const char* kDtype = "int32";
};
template <>
struct Stored<bool> {
  static constexpr const char* kDtype = "int32";
};
template <>
struct Stored<std::int64_t> {
  static constexpr const char* kDtype = "int64";
};
template <>
struct Stored<std::string> {
  static constexpr const char* kDtype = "string";
};

template <typename T>
void AddColumn(h5::Table& table, const FieldSpec& spec, std::vector<T> values) {
  if constexpr (std::is_same_v<T, std::string>) {
    table.Add(spec.name, std::move(values));
  } else if constexpr (std::is_same_v<T, bool>) {
    table.Add(spec.name, std::vector<std::int32_t>(values.begin(), values.end()), spec.units);
  } else {
    table.Add(spec.name, std::move(values), spec.units);
  }
}

template <typename T>
std::vector<T> ReadColumn(const h5::Dataset& dataset, const std::string& name) {
  if constexpr (std::is_same_v<T, std::string>) {
    return dataset.ReadStringField(name);
  } else if constexpr (std::is_same_v<T, double>) {
    return dataset.ReadDoubleField(name);
  } else {
    const std::vector<std::int64_t> stored = dataset.ReadIntField(name);
    std::vector<T> values;
    values.reserve(stored.size());
    for (std::int64_t v : stored) {
      if constexpr (std::is_same_v<T, bool>) {
        values.push_back(v != 0);
      } else {
        values.push_back(static_cast<T>(v));
      }
    }
    return values;
  }
}

// Whether the compound `dataset` has the field `name`.
inline bool HasField(const h5::Dataset& dataset, const std::string& name) {
  const h5::TypeInfo type = dataset.type();
  for (const std::string& field : type.field_names) {
    if (field == name) return true;
  }
  return false;
}

}  // namespace record_table_internal

// A column stored as T (double, std::int32_t, bool, std::int64_t or
// std::string), read and written through `get` and `set`: for a field that
// is converted on the way (an enum stored as its name, a ratio). `units` is
// ignored for strings. A `set` that throws brushlab::Error is reported with
// the dataset and the row.
template <typename T, typename Record>
RecordColumn<Record> MakeColumn(std::string name, std::string units, std::string description,
                                std::function<T(const Record&)> get,
                                std::function<void(Record&, T)> set, bool required = true) {
  namespace rti = record_table_internal;
  RecordColumn<Record> column;
  column.spec = {std::move(name), rti::Stored<T>::kDtype,
                 std::is_same_v<T, std::string> ? "" : std::move(units), std::move(description),
                 required};
  column.write = [spec = column.spec, get](const std::vector<Record>& records, h5::Table& table) {
    std::vector<T> values;
    values.reserve(records.size());
    for (const Record& r : records) values.push_back(get(r));
    rti::AddColumn(table, spec, std::move(values));
  };
  column.read = [spec = column.spec, set](const h5::Dataset& dataset, std::vector<Record>& records) {
    if (!spec.required && !rti::HasField(dataset, spec.name)) return;
    std::vector<T> values = rti::ReadColumn<T>(dataset, spec.name);
    for (std::size_t i = 0; i < records.size() && i < values.size(); ++i) {
      try {
        set(records[i], std::move(values[i]));
      } catch (const Error& e) {
        throw Error(dataset.Where() + ": row " + std::to_string(i) + ": " + e.what());
      }
    }
  };
  return column;
}

// A column holding the member `member` as it is. An `int` member is an
// std::int32_t on every platform brushlab builds on.
template <typename Record, typename T>
RecordColumn<Record> MakeColumn(std::string name, T Record::*member, std::string units,
                                std::string description, bool required = true) {
  return MakeColumn<T, Record>(
      std::move(name), std::move(units), std::move(description),
      [member](const Record& r) { return r.*member; },
      [member](Record& r, T value) { r.*member = std::move(value); }, required);
}

// A column holding the row number 0, 1, ... (int32); not read back: the row
// is the record's place in the vector.
template <typename Record>
RecordColumn<Record> MakeRowNumberColumn(std::string name, std::string description) {
  RecordColumn<Record> column;
  column.spec = {std::move(name), "int32", "1", std::move(description), true};
  column.write = [spec = column.spec](const std::vector<Record>& records, h5::Table& table) {
    std::vector<std::int32_t> rows(records.size());
    for (std::size_t i = 0; i < rows.size(); ++i) rows[i] = static_cast<std::int32_t>(i);
    table.Add(spec.name, std::move(rows), spec.units);
  };
  column.read = [](const h5::Dataset&, std::vector<Record>&) {};
  return column;
}

// The columns of one record type, in stored order.
template <typename Record>
class RecordTable {
 public:
  explicit RecordTable(std::vector<RecordColumn<Record>> columns) : columns_(std::move(columns)) {}

  // The fields, for the schema.
  std::vector<FieldSpec> Fields() const {
    std::vector<FieldSpec> fields;
    for (const auto& column : columns_) fields.push_back(column.spec);
    return fields;
  }

  h5::Table ToTable(const std::vector<Record>& records) const {
    h5::Table table;
    for (const auto& column : columns_) column.write(records, table);
    return table;
  }

  // Writes (or replaces) the compound dataset `name` of `group`, with its
  // per-field `units` attribute.
  h5::Dataset Write(const h5::Group& group, const std::string& name,
                    const std::vector<Record>& records) const {
    return group.WriteTable(name, ToTable(records));
  }

  // One record per row, each field from the column of its name (a missing
  // optional field leaves the record's default). Throws brushlab::Error
  // naming the dataset for a missing required field, a dataset that is not
  // a 1-D table, or a value its column refuses.
  std::vector<Record> Read(const h5::Dataset& dataset) const {
    if (dataset.shape().size() != 1) throw Error(dataset.Where() + ": expected a 1-D table");
    std::vector<Record> records(dataset.num_elements());
    for (const auto& column : columns_) column.read(dataset, records);
    return records;
  }

 private:
  std::vector<RecordColumn<Record>> columns_;
};

}  // namespace brushlab
