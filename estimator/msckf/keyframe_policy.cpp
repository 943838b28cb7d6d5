#include "estimator/msckf/keyframe_policy.h"

#include <cmath>

namespace esvio::msckf {

std::string KeyframeOptions::validate() const {
  if (!(min_parallax_px >= 0.0) || !std::isfinite(min_parallax_px))
    return "min_parallax_px: must be finite and >= 0";
  if (min_shared_features < 1) return "min_shared_features: must be >= 1";
  return "";
}

double KeyframePolicy::parallax(const std::map<uint64_t, core::Vec2>& uv, int* shared) const {
  if (shared) *shared = 0;
  if (!have_) return -1.0;
  double sum = 0.0;
  int n = 0;
  // Both maps are sorted by id: a merge walk.
  auto a = uv.begin();
  auto b = last_.begin();
  while (a != uv.end() && b != last_.end()) {
    if (a->first < b->first) {
      ++a;
    } else if (b->first < a->first) {
      ++b;
    } else {
      sum += (a->second - b->second).norm();
      ++n;
      ++a;
      ++b;
    }
  }
  if (shared) *shared = n;
  return n > 0 ? sum / n : 0.0;
}

bool KeyframePolicy::isKeyframe(const std::map<uint64_t, core::Vec2>& uv) const {
  int shared = 0;
  const double p = parallax(uv, &shared);
  if (p < 0.0 || shared < opt_.min_shared_features) return true;
  return p > opt_.min_parallax_px;
}

}  // namespace esvio::msckf
