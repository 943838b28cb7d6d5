#include "estimator/frontend/feature_database.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace esvio::frontend {

std::string FeatureDatabaseOptions::validate() const {
  if (!(std::isfinite(window) && window > 0.0)) return "window: must be a positive duration [s]";
  if (max_observations_per_track < 1) return "max_observations_per_track: must be at least 1";
  return "";
}

FeatureDatabase::FeatureDatabase(const FeatureDatabaseOptions& options) : opt_(options) {
  if (const std::string e = opt_.validate(); !e.empty())
    throw std::invalid_argument("FeatureDatabaseOptions." + e);
}

void FeatureDatabase::addFrame(const TrackedFrame& f) {
  if (!times_.empty() && !(f.t > *times_.rbegin()))
    throw std::invalid_argument("FeatureDatabase::addFrame: frame time " + std::to_string(f.t) +
                                " is not after the last one");
  times_.insert(f.t);
  for (const TrackedFeature& feat : f.features) {
    FeatureTrack& tr = tracks_[feat.id];
    tr.id = feat.id;
    FeatureObservation o;
    o.t = f.t;
    o.has_right = feat.has_right;
    for (int i = 0; i < 2; ++i) {
      o.uv[i] = feat.uv[i];
      o.xn[i] = feat.xn[i];
    }
    tr.obs.push_back(o);
  }
  prune();
}

void FeatureDatabase::prune() {
  const double t_min = *times_.rbegin() - opt_.window;
  times_.erase(times_.begin(), times_.lower_bound(t_min));
  const size_t cap = static_cast<size_t>(opt_.max_observations_per_track);
  for (auto it = tracks_.begin(); it != tracks_.end();) {
    auto& obs = it->second.obs;
    auto first = std::lower_bound(obs.begin(), obs.end(), t_min,
                                  [](const FeatureObservation& o, double t) { return o.t < t; });
    if (static_cast<size_t>(obs.end() - first) > cap) first = obs.end() - cap;
    obs.erase(obs.begin(), first);
    if (obs.empty()) it = tracks_.erase(it);
    else ++it;
  }
}

std::size_t FeatureDatabase::numObservations() const {
  std::size_t n = 0;
  for (const auto& [id, tr] : tracks_) n += tr.obs.size();
  return n;
}

const FeatureTrack* FeatureDatabase::find(uint64_t id) const {
  auto it = tracks_.find(id);
  return it == tracks_.end() ? nullptr : &it->second;
}

bool FeatureDatabase::has(const FeatureTrack& tr, double t) {
  auto it = std::lower_bound(tr.obs.begin(), tr.obs.end(), t,
                             [](const FeatureObservation& o, double x) { return o.t < x; });
  return it != tr.obs.end() && it->t == t;
}

int FeatureDatabase::covisibility(double t_a, double t_b) const {
  int n = 0;
  for (const auto& [id, tr] : tracks_) n += has(tr, t_a) && has(tr, t_b);
  return n;
}

std::vector<uint64_t> FeatureDatabase::lostAtNewest() const {
  std::vector<uint64_t> out;
  if (times_.size() < 2) return out;
  const double t_new = *times_.rbegin(), t_prev = *std::next(times_.rbegin());
  for (const auto& [id, tr] : tracks_)
    if (tr.lastTime() == t_prev && tr.lastTime() != t_new) out.push_back(id);
  return out;
}

std::vector<uint64_t> FeatureDatabase::seenIn(const std::vector<double>& times,
                                              int min_count) const {
  const int need = min_count <= 0 ? static_cast<int>(times.size()) : min_count;
  std::vector<uint64_t> out;
  for (const auto& [id, tr] : tracks_) {
    int c = 0;
    for (double t : times) c += has(tr, t);
    if (c >= need) out.push_back(id);
  }
  return out;
}

std::vector<uint64_t> FeatureDatabase::longest(std::size_t n) const {
  std::vector<std::pair<std::size_t, uint64_t>> v;
  v.reserve(tracks_.size());
  for (const auto& [id, tr] : tracks_) v.emplace_back(tr.obs.size(), id);
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) {
    return a.first != b.first ? a.first > b.first : a.second < b.second;
  });
  std::vector<uint64_t> out;
  for (std::size_t k = 0; k < std::min(n, v.size()); ++k) out.push_back(v[k].second);
  return out;
}

}  // namespace esvio::frontend
