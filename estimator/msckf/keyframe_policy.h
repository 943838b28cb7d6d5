#pragma once
// Keyframe selection (paper Sec. "Keyframe Selection and Marginalization"): a frame is a
// keyframe when the mean pixel parallax of the features it shares with the last keyframe
// (left camera) exceeds a threshold (20 px in the paper), or when too few features are shared to
// measure it. A keyframe stays in the window (the oldest clone is marginalised when the window is
// full); a non-keyframe is dropped after its update.
#include <cstdint>
#include <map>
#include <string>

#include "estimator/core/camera.h"

namespace esvio::msckf {

struct KeyframeOptions {
  double min_parallax_px = 20.0;
  int min_shared_features = 8;  ///< fewer shared features with the last keyframe -> keyframe
  std::string validate() const;
};

class KeyframePolicy {
 public:
  explicit KeyframePolicy(const KeyframeOptions& opt = {}) : opt_(opt) {}
  /// Mean parallax [px] of `uv` (id -> left pixel of the current frame) w.r.t. the last
  /// keyframe; shared receives the number of common ids. Negative when there is no keyframe.
  double parallax(const std::map<uint64_t, core::Vec2>& uv, int* shared = nullptr) const;
  bool isKeyframe(const std::map<uint64_t, core::Vec2>& uv) const;
  void setKeyframe(const std::map<uint64_t, core::Vec2>& uv) {
    last_ = uv;
    have_ = true;
  }
  bool haveKeyframe() const { return have_; }

 private:
  KeyframeOptions opt_;
  std::map<uint64_t, core::Vec2> last_;
  bool have_ = false;
};

}  // namespace esvio::msckf
