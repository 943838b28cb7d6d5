#pragma once
// Event files in the DSEC layout (Gehrig et al., RA-L 2021; github.com/uzh-rpg/DSEC README):
//
//   /events/p   uint8   polarity 0 (darker) or 1 (brighter)
//   /events/t   uint32  microseconds, relative to /t_offset, non-decreasing
//   /events/x   uint16  column, 0 = left
//   /events/y   uint16  row, 0 = top
//   /ms_to_idx  uint64  ms_to_idx[ms] = index of the first event with t >= ms * 1000, i.e.
//                       t[ms_to_idx[ms]] >= 1000 ms and t[ms_to_idx[ms] - 1] < 1000 ms;
//                       one entry per millisecond 0 .. floor(t_last / 1000)
//   /t_offset   int64   scalar, microseconds; t_offset + t is the time shared with the other
//                       camera, the images and the ground truth
//
// The writer produces exactly these dtypes (plus root attributes "width"/"height", which DSEC
// files do not have and the reader does not require). The reader accepts any integer dtype for
// every dataset, so files from other DSEC-style writers (int64 t, int8 p) read too.
//
// In memory, time is seconds as double: t = (t_offset + t_file) / 1e6, exact to the microsecond
// (the integer is exact in a double below 2^53 us = 285 years, and the division rounds once).
//
// Compression: none, gzip (built into HDF5) or Blosc (HDF5 filter 32001, what DSEC uses). Blosc is
// a dynamically loaded filter plugin; on Debian it comes from hdf5-filter-plugin-blosc-serial,
// installed at /usr/lib/<multiarch>/hdf5/serial/plugins/libH5Zblosc.so. That folder is HDF5's
// compiled-in default plugin path (H5_DEFAULT_PLUGINDIR), so HDF5 normally finds it by itself;
// but setting HDF5_PLUGIN_PATH in the environment *replaces* the default path, so before writing
// or reading Blosc data we check H5Zfilter_avail(32001) and, if it is missing, H5PLprepend() the
// default folder (prepend, because HDF5 1.10.8 stops searching at the first listed folder that
// does not exist; checked with HDF5_PLUGIN_PATH=/nonexistent). If it is still missing, writing
// throws and reading throws InputError naming the filter.
// Install: `apt-get install hdf5-filter-plugin-blosc-serial`.
//
// Labels: a per-event uint8 class (signal, shot noise, leak, hot pixel... as the simulator
// defines) lives in a separate file, e.g. labels_left.h5 beside events_left.h5, as one dataset
// /labels with the same length and order as /events/*; optional root string attribute "legend".
// Index ranges from DsecEventReader::indexRange() select the matching labels.
//
// Threads: Debian's serial HDF5 is built without thread safety, so use these classes (and any
// other HDF5 code in the process) from one thread at a time.
//
// All writers write "<path>.partial" and rename it to <path> in close(), so a crashed or
// interrupted run never leaves a complete-looking file. A writer destroyed without close()
// leaves only the .partial file.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "estimator/core/events.h"

namespace esvio::io {

enum class H5Compression { kNone, kGzip, kBlosc };

/// HDF5 filter id of Blosc, registered with the HDF Group.
inline constexpr int kBloscFilterId = 32001;

/// True if HDF5 can use the Blosc filter (after trying the default plugin folder, see above).
bool bloscAvailable();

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
    /// Throws std::invalid_argument naming the bad field.
    void validate() const;
  };

  /// Creates "<path>.partial" (overwriting a stale one). Throws std::invalid_argument for bad
  /// options, std::runtime_error if the file cannot be created or Blosc is unavailable.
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

/// Reads a DSEC events.h5 without loading it: only /ms_to_idx (8 bytes per millisecond) is
/// held in memory; events are read per request.
class DsecEventReader {
 public:
  /// Opens and validates the layout: all datasets present, 1-D and integer; /events/* of equal
  /// length; /t_offset present; /ms_to_idx non-decreasing, within [0, N], and spot-checked
  /// against t at its ends and at evenly spaced entries; root attributes width/height, if
  /// present, equal to the given sensor size. Throws InputError naming file and dataset.
  DsecEventReader(const std::string& path, int width, int height);
  /// The same on an HDF5 file image in memory (copied; HDF5's core driver, nothing touches the
  /// disk), `name` standing for the file in errors: for the fuzzer, and for files that arrive
  /// by other means than a path.
  DsecEventReader(const std::string& name, const void* image, std::size_t size, int width,
                  int height);
  ~DsecEventReader();
  DsecEventReader(DsecEventReader&&) noexcept;
  DsecEventReader& operator=(DsecEventReader&&) noexcept;

  std::size_t size() const;   ///< number of events N
  int64_t tOffsetUs() const;  ///< /t_offset
  double tFirst() const;      ///< first event time [s] (t_offset / 1e6 if the file is empty)
  double tLast() const;       ///< last event time [s]
  double duration() const { return tLast() - tFirst(); }
  const std::string& path() const;
  /// The whole /ms_to_idx, as stored.
  const std::vector<uint64_t>& msToIdx() const;

  /// [begin, end) indices of the events with t0 <= t < t1 (seconds, same time base as the
  /// returned events; empty if t1 <= t0). Seeks with /ms_to_idx, then reads only the t values
  /// of the two or three milliseconds around each bound.
  std::pair<std::size_t, std::size_t> indexRange(double t0, double t1);
  /// Events with t0 <= t < t1.
  core::EventArray read(double t0, double t1);
  /// Events [begin, end), validated (see next()).
  core::EventArray readIndexRange(std::size_t begin, std::size_t end);

  /// Streaming: the next at most max_events events after the previous call (or the start);
  /// false (and out empty) at the end. Every chunk is validated: non-decreasing t (also across
  /// chunks), x < width, y < height, p in {0, 1} (-> -1, +1), and every /ms_to_idx entry that
  /// points into the chunk; streaming the whole file therefore checks all of /ms_to_idx.
  bool next(core::EventArray& out, std::size_t max_events);
  /// Streaming by time: the events in [t, t + dt) where t starts at tFirst() and advances by dt
  /// per call; false at the end (after tLast()). Shares the cursor with next() only via rewind().
  bool nextWindow(core::EventArray& out, double dt);
  /// Back to the first event for next() and nextWindow().
  void rewind();
  std::size_t position() const;  ///< index of the event next() returns first

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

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
    void validate() const;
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
