#pragma once

// The chunks of a deflated dataset, compressed and decompressed by brushlab
// itself instead of HDF5's filter pipeline: HDF5 runs zlib on one core, one
// chunk after the other, and the top views (12 MB each, read back for every
// content hash) made that most of a calibration's write. Here the chunks
// travel through H5Dread_chunk / H5Dwrite_chunk and libdeflate codes them
// on every core. The file is the same as HDF5 writes it: standard zlib
// streams in standard chunks, with the dataset's own filter pipeline
// (shuffle, deflate) recorded, so every HDF5 reader reads it as before.
//
// Internal to datasets/ (it includes hdf5.h).

#include <hdf5.h>

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace brushlab::h5 {

// A chunked dataset whose filters are deflate, possibly after shuffle, and
// whose stored type is `memory_type` itself (no conversion).
struct DeflatedChunkLayout {
  std::vector<hsize_t> dims;   // the dataset's shape
  std::vector<hsize_t> chunk;  // one chunk's shape
  std::size_t element_size = 0;
  // Position in the pipeline of each filter (-1: not there), for the
  // per-chunk masks of skipped filters.
  int shuffle_index = -1;
  int deflate_index = -1;
  // Bytes of a whole chunk (edge chunks are stored whole too).
  std::size_t ChunkBytes() const;
};

// The layout if `dataset` is such a dataset, nullopt otherwise (the caller
// then reads or writes through HDF5 as usual).
std::optional<DeflatedChunkLayout> FindDeflatedChunkLayout(hid_t dataset, hid_t memory_type);

// Reads the whole dataset, in C order, into `out`. False, with nothing to
// report, when a chunk is not stored (the fill value stands for it) or was
// stored with filters this reader does not know: read through HDF5 then.
// Throws Error naming `where` for a damaged chunk.
bool ReadDeflatedChunks(hid_t dataset, const DeflatedChunkLayout& layout, void* out,
                        const std::string& where);

// Writes every chunk of the (new) dataset from `in`, in C order, deflated
// at `level`; a chunk that deflate would not shrink is stored as it is,
// and marked so, as HDF5 does. Throws Error naming `where`.
void WriteDeflatedChunks(hid_t dataset, const DeflatedChunkLayout& layout, int level,
                         const void* in, const std::string& where);

}  // namespace brushlab::h5
