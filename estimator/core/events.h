#pragma once
// Event storage sized for millions of events: structure of arrays, 15 bytes per event.
// Time is in seconds (double) in memory; the DSEC files store microseconds plus an offset and the
// readers convert. A double keeps sub-microsecond resolution for recordings of days.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace esvio::core {

/// One event (for APIs that hand single events around; storage uses EventArray).
struct Event {
  double t = 0.0;  ///< seconds
  uint16_t x = 0;  ///< column, 0 = left
  uint16_t y = 0;  ///< row, 0 = top
  int8_t p = 0;    ///< polarity, +1 (brighter) or -1 (darker)
};

/// Structure-of-arrays event buffer, sorted by time when produced by a reader or the simulator.
struct EventArray {
  std::vector<double> t;
  std::vector<uint16_t> x;
  std::vector<uint16_t> y;
  std::vector<int8_t> p;

  std::size_t size() const { return t.size(); }
  bool empty() const { return t.empty(); }
  void clear() {
    t.clear();
    x.clear();
    y.clear();
    p.clear();
  }
  void reserve(std::size_t n) {
    t.reserve(n);
    x.reserve(n);
    y.reserve(n);
    p.reserve(n);
  }
  void push_back(const Event& e) {
    t.push_back(e.t);
    x.push_back(e.x);
    y.push_back(e.y);
    p.push_back(e.p);
  }
  Event operator[](std::size_t i) const { return Event{t[i], x[i], y[i], p[i]}; }
  /// Appends all events of another array (no re-sorting).
  void append(const EventArray& o);
};

}  // namespace esvio::core
