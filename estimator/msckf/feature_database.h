#pragma once
// Feature tracks inside the sliding window: pixel observations of each feature id, keyed by the
// camera timestamp of the clone they belong to, for both cameras of the stereo rig.
#include <cstdint>
#include <map>
#include <vector>

#include "estimator/core/camera.h"

namespace esvio::msckf {

/// One tracked feature seen by camera `cam` (0 = left, 1 = right) at camera time t, raw
/// (distorted) pixel coordinates.
struct FeatureObservation {
  uint64_t id = 0;
  int cam = 0;
  core::Vec2 uv = core::Vec2::Zero();
  double t = 0.0;
};

struct StereoUv {
  core::Vec2 uv[2];
  bool has[2] = {false, false};
  int count() const { return int(has[0]) + int(has[1]); }
};

struct FeatureTrack {
  uint64_t id = 0;
  std::map<double, StereoUv> obs;  ///< camera time -> observations
  int numMeasurements() const;
};

class FeatureDatabase {
 public:
  /// Adds an observation (caller has validated it). A repeated (id, cam, t) replaces the old one.
  void add(const FeatureObservation& o);
  /// Removes every observation at camera time t (the clone at t left the window).
  void removeTime(double t);
  /// Removes observations older than t (strictly).
  void removeBefore(double t);
  void erase(uint64_t id) { tracks_.erase(id); }
  const FeatureTrack* find(uint64_t id) const;
  const std::map<uint64_t, FeatureTrack>& tracks() const { return tracks_; }
  /// Ids of the features that have an observation at time t.
  std::vector<uint64_t> observedAt(double t) const;
  size_t size() const { return tracks_.size(); }

 private:
  std::map<uint64_t, FeatureTrack> tracks_;
};

}  // namespace esvio::msckf
