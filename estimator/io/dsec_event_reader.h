#pragma once
// DsecEventReader: a DSEC events.h5 (or its file image in memory), read by time windows, index
// ranges or streaming, every event validated. File layout and compression: dsec_h5.h.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "estimator/core/events.h"
#include "estimator/io/dsec_h5.h"

namespace esvio::io {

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

}  // namespace esvio::io
