#pragma once
// The front-end's record of feature tracks: per track its observations (normalised and raw pixel
// coordinates in both cameras, with timestamps), with queries for keyframe selection and for
// handing finished tracks to the back-end. Memory is bounded: observations older than
// `window` seconds before the newest frame are pruned, each track keeps at most
// `max_observations_per_track` (the newest), and empty tracks are dropped.
#include <cstddef>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "estimator/frontend/tracked_frame.h"

namespace esvio::frontend {

struct FeatureDatabaseOptions {
  double window = 5.0;                  ///< s of observations kept behind the newest frame
  int max_observations_per_track = 200;
  /// Empty when valid, else "field: reason".
  std::string validate() const;
};

struct FeatureObservation {
  double t = 0.0;
  core::Vec2 uv[2] = {core::Vec2::Zero(), core::Vec2::Zero()};  ///< raw pixels, left/right
  core::Vec2 xn[2] = {core::Vec2::Zero(), core::Vec2::Zero()};  ///< normalised undistorted
  bool has_right = false;
};

struct FeatureTrack {
  uint64_t id = 0;
  std::vector<FeatureObservation> obs;  ///< increasing t
  double firstTime() const { return obs.front().t; }
  double lastTime() const { return obs.back().t; }
};

class FeatureDatabase {
 public:
  explicit FeatureDatabase(const FeatureDatabaseOptions& options = {});

  /// Adds every feature of the frame (frames must come in increasing t), then prunes.
  /// Throws std::invalid_argument for a frame not newer than the last one.
  void addFrame(const TrackedFrame& frame);

  std::size_t numTracks() const { return tracks_.size(); }
  std::size_t numObservations() const;
  const FeatureTrack* find(uint64_t id) const;
  const std::map<uint64_t, FeatureTrack>& tracks() const { return tracks_; }
  /// Frame times currently in the window, increasing.
  std::vector<double> frameTimes() const { return {times_.begin(), times_.end()}; }

  /// Tracks observed at both frame times.
  int covisibility(double t_a, double t_b) const;
  /// Ids of tracks seen at the frame before the newest one but not at the newest (lost now).
  std::vector<uint64_t> lostAtNewest() const;
  /// Ids of tracks that have an observation at at least `min_count` of the given frame times
  /// (min_count <= 0: at all of them), increasing id.
  std::vector<uint64_t> seenIn(const std::vector<double>& times, int min_count = 0) const;
  /// Up to n ids, most observations first (ties: lower id first).
  std::vector<uint64_t> longest(std::size_t n) const;

  /// Removes the track (e.g. once the back-end has used it).
  void erase(uint64_t id) { tracks_.erase(id); }

 private:
  void prune();
  static bool has(const FeatureTrack& tr, double t);

  FeatureDatabaseOptions opt_;
  std::map<uint64_t, FeatureTrack> tracks_;
  std::set<double> times_;
};

}  // namespace esvio::frontend
