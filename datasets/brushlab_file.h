#pragma once

// What every brushlab file shares, whatever its kind: the root header
// (schema, schema_version, ids, times, software version), the content hash,
// and opening with a check that the file is what the caller expects.

#include <string>

#include "datasets/h5.h"
#include "datasets/file_kind.h"

namespace brushlab {

// Checks that `path` names a readable HDF5 file and says in one line what is
// wrong otherwise: missing, a folder, not a regular file (a named pipe
// would block a reader forever), not HDF5, truncated or damaged.
void CheckReadableHdf5(const std::string& path);

// Opens `path` read-only and checks its header: `schema` is the expected
// kind, `schema_version` is not newer than this build's. Throws
// brushlab::Error ("written by a newer brushlab: schema_version 3 > 1").
h5::File OpenBrushlabFile(const std::string& path, FileKind expected);

// The header check alone, on an open file. Returns the file's version.
std::int64_t CheckHeader(const h5::File& file, FileKind expected, const std::string& path);

// The kind a file says it is, without checking anything else; throws if
// the file has no brushlab header.
FileKind ReadFileKind(const h5::File& file, const std::string& path);

// Throws brushlab::Error unless the existing file `path` is a brushlab file
// whose root attribute `schema` is `schema` ("brushlab.model",
// "brushlab.plan"): what --force may replace.
void RefuseToReplaceOtherKind(const std::string& path, const std::string& schema);

// SHA-256 over every dataset's path, type, shape and values, in path order.
// Attributes (times, free text, the hash itself) are not part of it, so two
// files with the same data have the same hash.
std::string ComputeContentHash(const h5::Group& root);

// Writes schema, schema_version, software_version, created_utc (when absent),
// modified_utc and content_sha256 on the root. The last step of every write.
// Returns the content hash.
std::string StampHeader(h5::File& file, FileKind kind);

}  // namespace brushlab
