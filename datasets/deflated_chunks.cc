#include "datasets/deflated_chunks.h"

#include <libdeflate.h>

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <mutex>
#include <thread>

#include "datasets/error.h"
#include "datasets/h5.h"

namespace brushlab::h5 {
namespace {

// The offsets of every chunk, in C order of the chunk grid.
std::vector<std::vector<hsize_t>> ChunkOffsets(const DeflatedChunkLayout& layout) {
  std::vector<std::vector<hsize_t>> offsets;
  const std::size_t rank = layout.dims.size();
  std::vector<hsize_t> offset(rank, 0);
  for (;;) {
    offsets.push_back(offset);
    std::size_t d = rank;
    while (d > 0) {
      --d;
      offset[d] += layout.chunk[d];
      if (offset[d] < layout.dims[d]) break;
      offset[d] = 0;
      if (d == 0) return offsets;
    }
  }
}

// Calls copy(chunk_byte, data_byte, bytes) for each run of the chunk at
// `offset` that lies inside the dataset (edge chunks stick out of it), the
// first a byte offset in the whole chunk, the second in the C-order data.
void ForEachRun(const DeflatedChunkLayout& layout, const std::vector<hsize_t>& offset,
                const std::function<void(std::size_t, std::size_t, std::size_t)>& copy) {
  const std::size_t rank = layout.dims.size();
  const std::size_t last = rank - 1;
  const hsize_t run = std::min(layout.chunk[last], layout.dims[last] - offset[last]);
  std::vector<hsize_t> inside(rank);  // index within the chunk
  for (;;) {
    std::size_t in_chunk = 0, in_data = 0;
    for (std::size_t d = 0; d < rank; ++d) {
      in_chunk = in_chunk * layout.chunk[d] + inside[d];
      in_data = in_data * layout.dims[d] + offset[d] + inside[d];
    }
    copy(in_chunk * layout.element_size, in_data * layout.element_size,
         run * layout.element_size);
    // The next run: the dimensions before the last, as an odometer.
    std::size_t d = last;
    while (d > 0) {
      --d;
      if (++inside[d] < layout.chunk[d] && offset[d] + inside[d] < layout.dims[d]) break;
      inside[d] = 0;
      if (d == 0) return;
    }
    if (last == 0) return;
  }
}

// HDF5's shuffle filter: byte b of element i goes to b * n + i.
void Shuffle(const unsigned char* in, std::size_t bytes, std::size_t element_size,
             unsigned char* out) {
  const std::size_t n = bytes / element_size;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t b = 0; b < element_size; ++b) out[b * n + i] = in[i * element_size + b];
  }
  std::memcpy(out + n * element_size, in + n * element_size, bytes - n * element_size);
}

void Unshuffle(const unsigned char* in, std::size_t bytes, std::size_t element_size,
               unsigned char* out) {
  const std::size_t n = bytes / element_size;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t b = 0; b < element_size; ++b) out[i * element_size + b] = in[b * n + i];
  }
  std::memcpy(out + n * element_size, in + n * element_size, bytes - n * element_size);
}

bool Skipped(std::uint32_t mask, int filter_index) {
  return filter_index >= 0 && (mask & (1u << filter_index)) != 0;
}

// Runs work(i) for i in [0, n) on every core, the calling thread one of
// them; the first exception is rethrown once all are done.
template <typename State>
void ParallelFor(std::size_t n, const std::function<State()>& make_state,
                 const std::function<void(std::size_t, State&)>& work) {
  const std::size_t threads =
      std::clamp<std::size_t>(std::thread::hardware_concurrency(), 1, std::max<std::size_t>(n, 1));
  std::atomic<std::size_t> next{0};
  std::mutex mutex;
  std::exception_ptr failure;
  const auto run = [&] {
    try {
      State state = make_state();
      for (std::size_t i = next++; i < n; i = next++) work(i, state);
    } catch (...) {
      const std::lock_guard<std::mutex> hold(mutex);
      if (!failure) failure = std::current_exception();
      next = n;
    }
  };
  std::vector<std::thread> pool;
  for (std::size_t t = 1; t < threads; ++t) pool.emplace_back(run);
  run();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
}

struct Decoder {
  std::unique_ptr<libdeflate_decompressor, void (*)(libdeflate_decompressor*)> inflate{
      libdeflate_alloc_decompressor(), libdeflate_free_decompressor};
  std::vector<unsigned char> inflated, unshuffled;
};

struct Encoder {
  std::unique_ptr<libdeflate_compressor, void (*)(libdeflate_compressor*)> deflate{
      nullptr, libdeflate_free_compressor};
  std::vector<unsigned char> chunk, shuffled;
};

}  // namespace

std::size_t DeflatedChunkLayout::ChunkBytes() const {
  std::size_t bytes = element_size;
  for (hsize_t c : chunk) bytes *= c;
  return bytes;
}

std::optional<DeflatedChunkLayout> FindDeflatedChunkLayout(hid_t dataset, hid_t memory_type) {
  const Id dcpl(H5Dget_create_plist(dataset), Id::Kind::kPropertyList);
  if (!dcpl.valid() || H5Pget_layout(dcpl.get()) != H5D_CHUNKED) return std::nullopt;
  DeflatedChunkLayout layout;
  const int nfilters = H5Pget_nfilters(dcpl.get());
  for (int i = 0; i < nfilters; ++i) {
    unsigned flags = 0;
    std::size_t num_values = 0;
    const H5Z_filter_t filter = H5Pget_filter2(dcpl.get(), static_cast<unsigned>(i), &flags,
                                               &num_values, nullptr, 0, nullptr, nullptr);
    if (filter == H5Z_FILTER_SHUFFLE && i == 0) {
      layout.shuffle_index = i;
    } else if (filter == H5Z_FILTER_DEFLATE && i == nfilters - 1) {
      layout.deflate_index = i;
    } else {
      return std::nullopt;
    }
  }
  if (layout.deflate_index < 0) return std::nullopt;
  const Id stored(H5Dget_type(dataset), Id::Kind::kDatatype);
  if (!stored.valid() || H5Tequal(stored.get(), memory_type) <= 0) return std::nullopt;
  layout.element_size = H5Tget_size(stored.get());
  const Id space(H5Dget_space(dataset), Id::Kind::kDataspace);
  const int rank = space.valid() ? H5Sget_simple_extent_ndims(space.get()) : -1;
  if (rank < 1) return std::nullopt;
  layout.dims.resize(static_cast<std::size_t>(rank));
  layout.chunk.resize(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space.get(), layout.dims.data(), nullptr);
  if (H5Pget_chunk(dcpl.get(), rank, layout.chunk.data()) != rank) return std::nullopt;
  for (std::size_t d = 0; d < layout.dims.size(); ++d) {
    if (layout.dims[d] == 0 || layout.chunk[d] == 0) return std::nullopt;
  }
  return layout;
}

bool ReadDeflatedChunks(hid_t dataset, const DeflatedChunkLayout& layout, void* out,
                        const std::string& where) {
  const std::vector<std::vector<hsize_t>> offsets = ChunkOffsets(layout);
  // HDF5 itself is not to be called from several threads: the stored bytes
  // first, then the decoding in parallel.
  std::vector<std::vector<unsigned char>> stored(offsets.size());
  std::vector<std::uint32_t> masks(offsets.size(), 0);
  for (std::size_t i = 0; i < offsets.size(); ++i) {
    hsize_t bytes = 0;
    if (H5Dget_chunk_storage_size(dataset, offsets[i].data(), &bytes) < 0 || bytes == 0) {
      H5Eclear2(H5E_DEFAULT);
      return false;
    }
    stored[i].resize(bytes);
    if (H5Dread_chunk(dataset, H5P_DEFAULT, offsets[i].data(), &masks[i], stored[i].data()) < 0) {
      H5Eclear2(H5E_DEFAULT);
      return false;
    }
    const std::uint32_t known = (layout.shuffle_index >= 0 ? 1u << layout.shuffle_index : 0u) |
                                (1u << layout.deflate_index);
    if ((masks[i] & ~known) != 0) return false;
  }
  const std::size_t chunk_bytes = layout.ChunkBytes();
  auto* data = static_cast<unsigned char*>(out);
  ParallelFor<Decoder>(
      offsets.size(), [] { return Decoder(); },
      [&](std::size_t i, Decoder& decoder) {
        if (!decoder.inflate) throw Error(where + ": out of memory to inflate its chunks");
        const unsigned char* chunk = stored[i].data();
        if (!Skipped(masks[i], layout.deflate_index)) {
          decoder.inflated.resize(chunk_bytes);
          std::size_t inflated = 0;
          if (libdeflate_zlib_decompress(decoder.inflate.get(), stored[i].data(), stored[i].size(),
                                         decoder.inflated.data(), chunk_bytes,
                                         &inflated) != LIBDEFLATE_SUCCESS ||
              inflated != chunk_bytes) {
            throw Error(where + ": a chunk does not inflate: the file is damaged");
          }
          chunk = decoder.inflated.data();
        } else if (stored[i].size() != chunk_bytes) {
          throw Error(where + ": a chunk has the wrong size: the file is damaged");
        }
        if (layout.shuffle_index >= 0 && !Skipped(masks[i], layout.shuffle_index) &&
            layout.element_size > 1) {
          decoder.unshuffled.resize(chunk_bytes);
          Unshuffle(chunk, chunk_bytes, layout.element_size, decoder.unshuffled.data());
          chunk = decoder.unshuffled.data();
        }
        ForEachRun(layout, offsets[i], [&](std::size_t in_chunk, std::size_t in_data,
                                           std::size_t bytes) {
          std::memcpy(data + in_data, chunk + in_chunk, bytes);
        });
      });
  return true;
}

void WriteDeflatedChunks(hid_t dataset, const DeflatedChunkLayout& layout, int level,
                         const void* in, const std::string& where) {
  const std::vector<std::vector<hsize_t>> offsets = ChunkOffsets(layout);
  const std::size_t chunk_bytes = layout.ChunkBytes();
  const auto* data = static_cast<const unsigned char*>(in);
  std::vector<std::vector<unsigned char>> stored(offsets.size());
  std::vector<std::uint32_t> masks(offsets.size(), 0);
  ParallelFor<Encoder>(
      offsets.size(),
      [level] {
        Encoder encoder;
        encoder.deflate.reset(libdeflate_alloc_compressor(level));
        return encoder;
      },
      [&](std::size_t i, Encoder& encoder) {
        if (!encoder.deflate) throw Error(where + ": out of memory to deflate its chunks");
        // The parts of an edge chunk outside the dataset are zeros.
        encoder.chunk.assign(chunk_bytes, 0);
        ForEachRun(layout, offsets[i], [&](std::size_t in_chunk, std::size_t in_data,
                                           std::size_t bytes) {
          std::memcpy(encoder.chunk.data() + in_chunk, data + in_data, bytes);
        });
        const unsigned char* chunk = encoder.chunk.data();
        if (layout.shuffle_index >= 0 && layout.element_size > 1) {
          encoder.shuffled.resize(chunk_bytes);
          Shuffle(chunk, chunk_bytes, layout.element_size, encoder.shuffled.data());
          chunk = encoder.shuffled.data();
        }
        // As HDF5's deflate filter: no room beyond the chunk's own size.
        stored[i].resize(chunk_bytes);
        const std::size_t deflated = libdeflate_zlib_compress(encoder.deflate.get(), chunk,
                                                              chunk_bytes, stored[i].data(),
                                                              chunk_bytes);
        if (deflated > 0) {
          stored[i].resize(deflated);
        } else {
          std::memcpy(stored[i].data(), chunk, chunk_bytes);
          masks[i] = 1u << layout.deflate_index;
        }
      });
  for (std::size_t i = 0; i < offsets.size(); ++i) {
    if (H5Dwrite_chunk(dataset, H5P_DEFAULT, masks[i], offsets[i].data(), stored[i].size(),
                       stored[i].data()) < 0) {
      throw Error(where + ": cannot write a chunk");
    }
  }
}

}  // namespace brushlab::h5
