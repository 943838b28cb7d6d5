#pragma once
// The per-event label file beside an events.h5 (/labels, uint8, same order as /events/*):
// DsecLabelWriter and DsecLabelReader. File layout, compression, atomic writing: dsec_h5.h.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "estimator/io/dsec_h5.h"

namespace esvio::io {

/// Writes a per-event uint8 label file (/labels), incrementally and atomically like
/// DsecEventWriter.
class DsecLabelWriter {
 public:
  struct Options {
    std::size_t chunk_size = 1 << 16;
    H5Compression compression = H5Compression::kGzip;
    int level = 4;
    /// Stored as root attribute "legend" when non-empty, e.g. "0 signal, 1 shot, 2 leak, 3 hot".
    std::string legend;
    /// Empty when valid, else "field: reason".
    std::string validate() const;
  };
  DsecLabelWriter(const std::string& path, const Options& options);
  ~DsecLabelWriter();
  DsecLabelWriter(const DsecLabelWriter&) = delete;
  DsecLabelWriter& operator=(const DsecLabelWriter&) = delete;

  void append(const std::vector<uint8_t>& labels);
  void close();
  std::size_t size() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Reads /labels of a label file by index range.
class DsecLabelReader {
 public:
  /// Throws InputError if the file or /labels is missing, not 1-D or not integer.
  explicit DsecLabelReader(const std::string& path);
  ~DsecLabelReader();
  DsecLabelReader(DsecLabelReader&&) noexcept;
  DsecLabelReader& operator=(DsecLabelReader&&) noexcept;

  std::size_t size() const;
  std::string legend() const;  ///< "" if absent
  /// Labels [begin, end); InputError for a range past the end or a value outside 0..255.
  std::vector<uint8_t> read(std::size_t begin, std::size_t end);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace esvio::io
