#pragma once
// Ground-truth label of every simulated event, stored beside the streams (labels_left.h5 ...) so
// tests can count how much noise reaches the tracker and the map.
#include <cstdint>
#include <string>

namespace esvio::sim {

enum class EventLabel : uint8_t {
  kSignal = 0,    ///< a real log-intensity crossing of the scene
  kShot = 1,      ///< background activity / shot noise (both polarities)
  kLeak = 2,      ///< junction-leakage ON events
  kHotPixel = 3,  ///< a pixel that fires far above the background rate
};
constexpr int kNumEventLabels = 4;

inline std::string toString(EventLabel l) {
  switch (l) {
    case EventLabel::kSignal: return "signal";
    case EventLabel::kShot: return "shot";
    case EventLabel::kLeak: return "leak";
    case EventLabel::kHotPixel: return "hot_pixel";
  }
  return "unknown";
}

}  // namespace esvio::sim
