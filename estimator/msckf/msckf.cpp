#include "estimator/msckf/msckf.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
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
  if (!(e = map_points.validate()).empty()) return "map_points." + e;
  if (!(e = faults.validate()).empty()) return "faults." + e;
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
      initializer_(opt_.initializer),
      dynamic_initializer_(opt_.initializer.dynamic),
      monitor_(opt_.faults) {
  std::string e = opt_.validate();
  if (!e.empty()) throw std::invalid_argument("MsckfOptions." + e);
  e = rig.validate();
  if (!e.empty()) throw std::invalid_argument("rig." + e);
  if (opt_.map_points.enabled)
    maps_.emplace(opt_.map_points, opt_.updater);
}

bool Msckf::feedImu(const core::ImuSample& m) {
  const bool ok = propagator_.feedImu(m);
  ++(ok ? stats_.imu_accepted : stats_.imu_rejected);
  return ok;
}

void Msckf::initialize(const ImuState& imu, const Mat15& P0) {
  CalibrationPriorStds calib;
  calib.sigma_ext_rot = opt_.sigma_ext_rot;
  calib.sigma_ext_pos = opt_.sigma_ext_pos;
  calib.sigma_focal_center = opt_.sigma_focal_center;
  calib.sigma_distortion = opt_.sigma_distortion;
  calib.sigma_time_offset = opt_.sigma_time_offset;
  state_ = State(opt_.state, rig_, imu, P0, calib);
  initialized_ = true;
  monitor_.start(imu);
  init_frames_.clear();
  last_init_failure_.clear();
  stats_.init_method = InitMethod::kExternal;
  stats_.init_time = imu.t;
}

namespace {
/// Mean left-camera pixel motion of the features shared by the oldest frame at or after
/// t_from and the newest frame; *shared receives their number.
double restDisparity(const std::deque<InitFrame>& frames, double t_from, int* shared) {
  *shared = 0;
  if (frames.size() < 2) return 0.0;
  const InitFrame* first = nullptr;
  for (const InitFrame& f : frames)
    if (f.t_cam >= t_from) {
      first = &f;
      break;
    }
  const InitFrame& last = frames.back();
  if (!first || first == &last) return 0.0;
  std::map<uint64_t, core::Vec2> uv0;
  for (const FeatureObservation& o : first->obs)
    if (o.cam == 0) uv0.emplace(o.id, o.uv);
  double sum = 0.0;
  for (const FeatureObservation& o : last.obs) {
    if (o.cam != 0) continue;
    auto it = uv0.find(o.id);
    if (it == uv0.end()) continue;
    sum += (o.uv - it->second).norm();
    uv0.erase(it);  // duplicated observations count once
    ++*shared;
  }
  return *shared ? sum / *shared : 0.0;
}
}  // namespace

bool Msckf::tryInit(double t_cam, double t_imu, std::vector<FeatureObservation> obs) {
  const InitMode mode = opt_.initializer.mode;
  const DynamicInitializerOptions& dyn = opt_.initializer.dynamic;
  const double static_window = opt_.initializer.window;
  {
    // Bounded buffer: the longer of the dynamic window and the static one (the image check of
    // the static initialiser) in camera time, and at most kMaxInitFrames frames (a hard cap
    // against absurd frame rates; 1000 frames are 2 s at 500 Hz). A frame not after the
    // buffered ones (replayed or restarted stream) replaces them.
    constexpr size_t kMaxInitFrames = 1000;
    const double keep = std::max(mode != InitMode::kStatic ? dyn.window : 0.0, static_window);
    while (!init_frames_.empty() && !(init_frames_.back().t_cam < t_cam)) init_frames_.pop_back();
    init_frames_.push_back(InitFrame{t_cam, std::move(obs)});
    while (init_frames_.size() > 1 && (init_frames_.front().t_cam < t_cam - keep ||
                                       init_frames_.size() > kMaxInitFrames))
      init_frames_.pop_front();
  }
  ImuState imu;
  Mat15 P0;
  std::string why;
  InitMethod method = InitMethod::kNone;
  last_init_failure_.clear();
  if (mode != InitMode::kDynamic) {
    // The IMU alone cannot tell rest from constant velocity: the features must not move either.
    int shared = 0;
    const double disparity = restDisparity(init_frames_, t_cam - static_window + 1e-9, &shared);
    const double max_disparity = opt_.initializer.max_rest_disparity_px;
    if (max_disparity > 0.0 && shared >= opt_.initializer.min_rest_disparity_features &&
        disparity > max_disparity) {
      char msg[160];
      std::snprintf(msg, sizeof msg,
                    "static: image disparity %.1f px (%d features) above %.1f px: moving", disparity,
                    shared, max_disparity);
      last_init_failure_ = msg;
    } else if (initializer_.initialize(propagator_.buffer(), t_imu, rig_.imu.gravity_magnitude,
                                       &imu, &P0, &why)) {
      method = InitMethod::kStatic;
    } else {
      last_init_failure_ = "static: " + why;
    }
  }
  if (method == InitMethod::kNone && mode != InitMode::kStatic) {
    if (dynamic_initializer_.initialize(propagator_.buffer(), init_frames_, rig_, &imu, &P0, &why,
                                        &dynamic_report_))
      method = InitMethod::kDynamic;
    else
      last_init_failure_ += (last_init_failure_.empty() ? "dynamic: " : "; dynamic: ") + why;
  }
  if (method == InitMethod::kNone) {
    // Keep the IMU buffer bounded while waiting: the initialisers look back at most one window.
    propagator_.prune(t_imu - std::max(opt_.initializer.window, dyn.window) - 0.1);
    return false;
  }
  initialize(imu, P0);
  stats_.init_method = method;
  return true;
}

void Msckf::reset(double t_imu, const std::string& why) {
  ++stats_.resets;
  char at[48];
  std::snprintf(at, sizeof at, "t %.6f: ", t_imu);
  stats_.last_fault = at + why;
  if (stats_.fault_log.size() < MsckfStats::kMaxFaultLog)
    stats_.fault_log.push_back(stats_.last_fault);
  initialized_ = false;
  state_ = State();
  db_ = FeatureDatabase();
  keyframes_ = KeyframePolicy(opt_.keyframe);
  init_frames_.clear();
  if (maps_) maps_.emplace(opt_.map_points, opt_.updater);
}

bool Msckf::feedFrame(double t_cam, const std::vector<FeatureObservation>& obs) {
  if (!std::isfinite(t_cam) || t_cam <= last_frame_t_) {
    ++stats_.frames_dropped;
    return false;
  }
  const double t_imu = t_cam + (initialized_ ? state_.dt_cam_imu : rig_.timeshift_cam_imu);
  if (!initialized_) {
    // Invalid observations of a frame are counted once: here when the frame stays before
    // initialisation, below when it becomes the first clone.
    std::vector<FeatureObservation> valid;
    valid.reserve(obs.size());
    uint64_t invalid = 0;
    for (const FeatureObservation& o : obs) {
      if ((o.cam == 0 || o.cam == 1) && o.uv.allFinite() && std::abs(o.t - t_cam) <= 1e-9)
        valid.push_back(o);
      else
        ++invalid;
    }
    if (!tryInit(t_cam, t_imu, std::move(valid))) {
      ++stats_.frames_before_init;
      stats_.obs_dropped_invalid += invalid;
      return false;
    }
  }
  if (t_imu < state_.imu.t) {
    ++stats_.frames_dropped;
    return false;
  }
  // Degraded input: no camera gives a usable observation. The filter propagates through such
  // frames (IMU only, counted), for at most faults.max_featureless_time (the monitor below).
  std::size_t n_valid = 0;
  for (const FeatureObservation& o : obs)
    n_valid += (o.cam == 0 || o.cam == 1) && o.uv.allFinite() && std::abs(o.t - t_cam) <= 1e-9;
  const bool any_valid = n_valid > 0;
  if (!any_valid)
    stats_.imu_only_max_s = std::max(stats_.imu_only_max_s, t_imu - monitor_.lastFeatureTime());
  Vec3 w_hat;
  if (!propagator_.propagateTo(state_, t_imu, &w_hat)) {
    ++stats_.frames_dropped;
    const double gap = propagator_.largestGap(state_.imu.t, t_imu);
    if (gap > opt_.propagator.max_gap) {
      ++stats_.imu_gaps;
      char msg[128];
      std::snprintf(msg, sizeof msg, "IMU gap of %.3f s (bound propagator.max_gap %.3f s)", gap,
                    opt_.propagator.max_gap);
      reset(t_imu, msg);
    }
    return false;
  }
  // Dead reckoning on the IMU alone past the bound is no odometry: counted, reset.
  if (const std::string why = monitor_.checkFeatures(t_imu, n_valid); !why.empty()) {
    ++stats_.featureless;
    reset(t_imu, why);
    return false;
  }
  last_frame_t_ = t_cam;
  ++stats_.frames_processed;
  if (!any_valid) ++stats_.frames_imu_only;
  state_.augmentClone(t_cam, w_hat);

  std::map<uint64_t, core::Vec2> left_uv;
  std::vector<FeatureObservation> valid;
  valid.reserve(obs.size());
  for (FeatureObservation o : obs) {
    if ((o.cam != 0 && o.cam != 1) || !o.uv.allFinite() || std::abs(o.t - t_cam) > 1e-9) {
      ++stats_.obs_dropped_invalid;
      continue;
    }
    o.t = t_cam;
    db_.add(o);
    valid.push_back(o);
    if (o.cam == 0) left_uv[o.id] = o.uv;
  }
  if (maps_) {
    // A map point's observations go to the update with map points only.
    std::vector<uint64_t> observed;
    maps_->beginFrame(state_, t_cam, valid, &observed);
    for (uint64_t id : observed) db_.erase(id);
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
  // Tracks that span the window become map points (registered after the updates) instead of
  // entering the update without map points.
  std::vector<uint64_t> to_register;
  if (maps_ && window_full) {
    to_register = maps_->registrationCandidates(state_, db_, t_cam, t_oldest);
    if (!to_register.empty()) {
      std::set<uint64_t> reg(to_register.begin(), to_register.end());
      candidates.erase(std::remove_if(candidates.begin(), candidates.end(),
                                      [&](uint64_t id) { return reg.count(id) > 0; }),
                       candidates.end());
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

  if (maps_) {
    stats_.last_map_update = maps_->selectAndUpdate(state_, t_cam);
    maps_->registerNew(state_, db_, to_register, t_cam);
    for (uint64_t id : to_register) db_.erase(id);
  }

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
  const bool finite = state_.imu.p_IinG.allFinite() && state_.imu.v_IinG.allFinite() &&
                      state_.imu.q_ItoG.coeffs().allFinite();
  if (!state_.enforceSymmetry() || !finite) {
    // Numerical breakdown: a non-finite entry or a non-positive variance. Nothing downstream can
    // trust this state; start over rather than clamp the diagonal and run on.
    ++stats_.divergences;
    reset(t_imu, finite ? "covariance lost positivity or finiteness" : "state not finite");
    return false;
  }
  if (const std::string why = monitor_.checkMotion(state_.imu); !why.empty()) {
    ++stats_.divergences;
    ++stats_.pose_jumps;
    reset(t_imu, why);
    return false;
  }
  return true;
}

}  // namespace esvio::msckf
