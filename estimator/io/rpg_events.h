#pragma once
// rpg text events (the IJRR event-camera dataset's events.txt, ESIM's and rpg_e2vid's text
// output): one event per line "t x y p", t in seconds, x column and y row in pixels, p = 0 (darker)
// or 1 (brighter); optionally a first line "width height" giving the sensor size.
// Streamed in batches into core::EventArray (p mapped to -1/+1): such files hold 10^7+ events.
#include <cstddef>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "estimator/core/events.h"

namespace esvio::io {

class LineReader;

struct RpgEventsOptions {
  /// Sensor size when the file has no "width height" line. 0 = take it from the file, which then
  /// must have one. When both are given they must agree.
  int width = 0;
  int height = 0;

  /// Empty when valid, else "field: reason".
  std::string validate() const;
};

/// Throws InputError "path:LINE: what" for a missing file, a missing sensor size, missing
/// columns, trailing garbage, non-numbers, NaN/inf or negative t, non-integer or out-of-sensor
/// pixels, polarity other than 0/1, decreasing t. A last line without an end of line is read
/// (text_parse.h). Equal timestamps are legal: sensors emit many events in the same microsecond.
class RpgEventReader {
 public:
  explicit RpgEventReader(const std::string& path, const RpgEventsOptions& options = {});
  ~RpgEventReader();
  RpgEventReader(RpgEventReader&&) noexcept;
  RpgEventReader& operator=(RpgEventReader&&) noexcept;

  int width() const { return width_; }
  int height() const { return height_; }
  const std::string& path() const;

  /// Replaces *out with the next at most max_events events. Returns out->size(); 0 at the end.
  std::size_t next(std::size_t max_events, core::EventArray* out);
  /// Replaces *out with every remaining event with t <= t_end.
  std::size_t nextUntil(double t_end, core::EventArray* out);

 private:
  bool fill();  // parses one event into pending_ unless one is queued
  std::unique_ptr<LineReader> reader_;
  int width_ = 0;
  int height_ = 0;
  core::Event pending_;
  bool have_pending_ = false;
  bool have_prev_ = false;
  double prev_t_ = 0.0;
  std::vector<std::string_view> fields_;  // reused: no allocation per line
};

}  // namespace esvio::io
