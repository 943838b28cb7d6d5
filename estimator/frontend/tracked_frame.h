#pragma once
// What the front-end hands to the back-end per stereo frame.
#include <cstdint>
#include <vector>

#include "estimator/core/camera.h"

namespace esvio::frontend {

struct TrackedFeature {
  uint64_t id = 0;      ///< one id for the whole track, in both cameras
  core::Vec2 uv[2] = {core::Vec2::Zero(), core::Vec2::Zero()};  ///< raw (distorted) pixels: [0] left, [1] right (valid if has_right)
  core::Vec2 xn[2] = {core::Vec2::Zero(), core::Vec2::Zero()};  ///< the same points normalised and undistorted (x/z, y/z)
  bool has_right = false;
  int age = 1;          ///< frames this track has been seen, this one included (1 = new)
};

struct TrackedFrame {
  /// Camera clock [s]: the time the features describe. From EventFrontend, the frame (render)
  /// time minus EventFrontendOptions::latency; from StereoTracker::track, the time it was given.
  double t = 0.0;
  std::vector<TrackedFeature> features;
};

}  // namespace esvio::frontend
