#include "estimator/msckf/msckf.h"

#include <cmath>
#include <set>
#include <stdexcept>

namespace esvio::msckf {

std::string MsckfOptions::validate() const {
  std::string e;
  if (!(e = state.validate()).empty()) return "state." + e;
  if (!(e = propagator.validate()).empty()) return "propagator." + e;
  if (!(e = updater.validate()).empty()) return "updater." + e;
  if (!(e = keyframe.validate()).empty()) return "keyframe." + e;
  if (!(e = initializer.validate()).empty()) return "initializer." + e;
  if (max_clones < 2) return "max_clones: must be >= 2";
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!pos(sigma_ext_rot)) return "sigma_ext_rot: must be > 0";
  if (!pos(sigma_ext_pos)) return "sigma_ext_pos: must be > 0";
  if (!pos(sigma_focal_center)) return "sigma_focal_center: must be > 0";
  if (!pos(sigma_distortion)) return "sigma_distortion: must be > 0";
  if (!pos(sigma_time_offset)) return "sigma_time_offset: must be > 0";
  return "";
}

namespace {
MsckfOptions withRigNoise(MsckfOptions o, const core::RigCalibration& rig) {
  o.propagator.noise = rig.imu;
  return o;
}
}  // namespace

Msckf::Msckf(const MsckfOptions& opt, const core::RigCalibration& rig)
    : opt_(withRigNoise(opt, rig)),
      rig_(rig),
      propagator_(opt_.propagator),
      updater_(opt_.updater),
      keyframes_(opt_.keyframe),
      initializer_(opt_.initializer) {
  std::string e = opt_.validate();
  if (!e.empty()) throw std::invalid_argument("MsckfOptions." + e);
  e = rig.validate();
  if (!e.empty()) throw std::invalid_argument("rig." + e);
}

bool Msckf::feedImu(const core::ImuSample& m) {
  const bool ok = propagator_.feedImu(m);
  ++(ok ? stats_.imu_accepted : stats_.imu_rejected);
  return ok;
}

void Msckf::initialize(const ImuState& imu, const Mat15& P0) {
  state_ = State(opt_.state, rig_, imu, P0, opt_.sigma_ext_rot, opt_.sigma_ext_pos,
                 opt_.sigma_focal_center, opt_.sigma_distortion, opt_.sigma_time_offset);
  initialized_ = true;
}

bool Msckf::tryStaticInit(double t_imu) {
  ImuState imu;
  Mat15 P0;
  if (!initializer_.initialize(propagator_.buffer(), t_imu, rig_.imu.gravity_magnitude, &imu,
                               &P0))
    return false;
  initialize(imu, P0);
  return true;
}

bool Msckf::feedFrame(double t_cam, const std::vector<FeatureObservation>& obs) {
  if (!std::isfinite(t_cam) || t_cam <= last_frame_t_) {
    ++stats_.frames_dropped;
    return false;
  }
  const double t_imu = t_cam + (initialized_ ? state_.dt_cam_imu : rig_.timeshift_cam_imu);
  if (!initialized_) {
    if (!tryStaticInit(t_imu)) {
      ++stats_.frames_before_init;
      return false;
    }
  }
  if (t_imu < state_.imu.t) {
    ++stats_.frames_dropped;
    return false;
  }
  Vec3 w_hat;
  if (!propagator_.propagateTo(state_, t_imu, &w_hat)) {
    ++stats_.frames_dropped;
    return false;
  }
  last_frame_t_ = t_cam;
  ++stats_.frames_processed;
  state_.augmentClone(t_cam, w_hat);

  std::map<uint64_t, core::Vec2> left_uv;
  for (FeatureObservation o : obs) {
    if ((o.cam != 0 && o.cam != 1) || !o.uv.allFinite() || std::abs(o.t - t_cam) > 1e-9) {
      ++stats_.obs_dropped_invalid;
      continue;
    }
    o.t = t_cam;
    db_.add(o);
    if (o.cam == 0) left_uv[o.id] = o.uv;
  }

  const bool keyframe = keyframes_.isKeyframe(left_uv);
  const bool window_full = keyframe && static_cast<int>(state_.clones.size()) > opt_.max_clones;
  const double t_oldest = state_.clones.begin()->first;

  // Candidates: tracks lost in this frame, and, when the oldest clone leaves, its features.
  std::vector<uint64_t> lost, candidates;
  for (const auto& [id, f] : db_.tracks()) {
    const bool seen_now = f.obs.count(t_cam) > 0;
    if (!seen_now) {
      lost.push_back(id);
      candidates.push_back(id);
    } else if (window_full && f.obs.count(t_oldest)) {
      candidates.push_back(id);
    }
  }
  std::vector<uint64_t> used;
  if (!candidates.empty()) {
    const UpdateStats us = updater_.update(state_, db_, candidates, &used);
    stats_.last_update = us;
    ++stats_.updates;
    stats_.features_used += us.used;
    stats_.features_rejected_chi2 += us.rejected_chi2;
    stats_.features_rejected_triangulation += us.rejected_triangulation;
  }
  // A measurement may be used once: tracks that took part in the update are consumed, lost tracks
  // that did not are useless.
  for (uint64_t id : used) db_.erase(id);
  for (uint64_t id : lost) db_.erase(id);

  if (map_updater_) map_updater_->update(state_, db_);

  if (keyframe) {
    ++stats_.keyframes;
    keyframes_.setKeyframe(left_uv);
    while (static_cast<int>(state_.clones.size()) > opt_.max_clones) {
      const double t0 = state_.clones.begin()->first;
      state_.marginalizeClone(t0);
      db_.removeTime(t0);
    }
  } else {
    state_.marginalizeClone(t_cam);
    db_.removeTime(t_cam);
  }
  if (!state_.enforceSymmetry()) {
    // Non-positive diagonal: numerical breakdown. Clamp to keep running (counted; tests assert 0).
    ++stats_.covariance_repairs;
    for (int i = 0; i < state_.dim(); ++i)
      if (!(state_.P(i, i) > 0.0) || !std::isfinite(state_.P(i, i))) state_.P(i, i) = 1e-12;
  }
  return true;
}

}  // namespace esvio::msckf
