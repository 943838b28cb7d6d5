#include "estimator/msckf/feature_database.h"

namespace esvio::msckf {

int FeatureTrack::numMeasurements() const {
  int n = 0;
  for (const auto& [t, s] : obs) n += s.count();
  return n;
}

void FeatureDatabase::add(const FeatureObservation& o) {
  FeatureTrack& f = tracks_[o.id];
  f.id = o.id;
  StereoUv& s = f.obs[o.t];
  s.uv[o.cam] = o.uv;
  s.has[o.cam] = true;
}

void FeatureDatabase::removeTime(double t) {
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    it->second.obs.erase(t);
    it = it->second.obs.empty() ? tracks_.erase(it) : std::next(it);
  }
}

void FeatureDatabase::removeBefore(double t) {
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    auto& obs = it->second.obs;
    obs.erase(obs.begin(), obs.lower_bound(t));
    it = obs.empty() ? tracks_.erase(it) : std::next(it);
  }
}

const FeatureTrack* FeatureDatabase::find(uint64_t id) const {
  auto it = tracks_.find(id);
  return it == tracks_.end() ? nullptr : &it->second;
}

std::vector<uint64_t> FeatureDatabase::observedAt(double t) const {
  std::vector<uint64_t> ids;
  for (const auto& [id, f] : tracks_)
    if (f.obs.count(t)) ids.push_back(id);
  return ids;
}

}  // namespace esvio::msckf
