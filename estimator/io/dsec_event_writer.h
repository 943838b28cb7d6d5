#pragma once
// DsecEventWriter: a DSEC events.h5, written incrementally. File layout, compression, atomic
// writing: dsec_h5.h.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "estimator/core/events.h"
#include "estimator/io/dsec_h5.h"

namespace esvio::io {

/// Writes one DSEC events.h5 incrementally: memory use is O(chunk_size), whatever the length.
class DsecEventWriter {
 public:
  struct Options {
    int width = 640;   ///< sensor columns; events need x < width
    int height = 480;  ///< sensor rows; events need y < height
    /// Events per HDF5 chunk (and per write). DSEC-style readers read whole chunks, so this is
    /// also the read granularity.
    std::size_t chunk_size = 1 << 16;
    H5Compression compression = H5Compression::kGzip;
    int level = 4;  ///< gzip 0..9, Blosc clevel 0..9
    /// /t_offset in microseconds. Unset: the first event's time, rounded to the microsecond, so
    /// the stored t starts at 0 as in DSEC.
    std::optional<int64_t> t_offset_us;
    /// Empty when valid, else "field: reason".
    std::string validate() const;
  };

  /// Creates "<path>.partial" (overwriting a stale one). Throws std::invalid_argument for bad
  /// options ("DsecEventWriter::Options.<field>: ..."), std::runtime_error if the file cannot be
  /// created or Blosc is unavailable.
  DsecEventWriter(const std::string& path, const Options& options);
  ~DsecEventWriter();
  DsecEventWriter(const DsecEventWriter&) = delete;
  DsecEventWriter& operator=(const DsecEventWriter&) = delete;

  /// Appends a time-sorted batch (t in seconds) that continues the previous ones. Throws
  /// std::invalid_argument, naming the file and the event, for a decreasing timestamp, an event
  /// before t_offset or more than 2^32 us after it (uint32), x/y outside the sensor, p not +-1.
  /// Nothing of a rejected batch is written.
  void append(const core::EventArray& events);

  /// Writes the buffered tail, /ms_to_idx, /t_offset and the attributes, closes and renames
  /// "<path>.partial" to path. Idempotent.
  void close();

  std::size_t size() const;  ///< events appended so far
  const std::string& path() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace esvio::io
