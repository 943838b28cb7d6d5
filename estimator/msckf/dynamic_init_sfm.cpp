#include "estimator/msckf/dynamic_init_sfm.h"

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <random>

#include "estimator/core/umeyama.h"
#include "estimator/msckf/dynamic_init_ba.h"

namespace esvio::msckf::dyninit {

using core::Vec2;

void StereoSfm::setFrames(const std::deque<InitFrame>& frames, const std::vector<size_t>& idx,
                          double shift) {
  const int n = static_cast<int>(idx.size());
  const StereoGeometry& geo = geo_;
  std::vector<FrameData>& fd = fd_;
  fd.assign(idx.size(), FrameData());
  tracks_.clear();
  for (int k = 0; k < n; ++k) {
    const InitFrame& f = frames[idx[k]];
    fd[k].t_cam = f.t_cam;
    fd[k].t_imu = f.t_cam + shift;
    for (const FeatureObservation& o : f.obs) {
      if ((o.cam != 0 && o.cam != 1) || !o.uv.allFinite() || !(std::abs(o.t - f.t_cam) <= 1e-9))
        continue;
      StereoUv& s = fd[k].uv[o.id];
      s.uv[o.cam] = o.uv;
      s.has[o.cam] = true;
    }
    for (const auto& [id, s] : fd[k].uv) {
      Vec3 X;
      if (s.count() == 2 && geo.triangulate(s.uv[0], s.uv[1], &X)) fd[k].stereo[id] = X;
    }
  }
}

void StereoSfm::addFrameObservations(int k) {
  std::vector<FrameData>& fd = fd_;
  TrackMap& tracks = tracks_;
  for (const auto& [id, s] : fd[k].uv)
    for (int c = 0; c < 2; ++c)
      if (s.has[c]) tracks[id].obs.push_back({k, c, s.uv[c]});
  const Pose T_C0toW = fd[k].T_WtoC0.inverse();
  for (const auto& [id, X] : fd[k].stereo) {
    Track& t = tracks[id];
    if (!t.has_point) {
      t.X_W = T_C0toW * X;
      t.has_point = true;
    }
  }
}

std::vector<PoseObs> StereoSfm::poseObservations(int k) const {
  const std::vector<FrameData>& fd = fd_;
  const TrackMap& tracks = tracks_;
  std::vector<PoseObs> po;
  for (const auto& [id, s] : fd[k].uv) {
    auto it = tracks.find(id);
    if (it == tracks.end() || !it->second.has_point) continue;
    for (int c = 0; c < 2; ++c)
      if (s.has[c]) po.push_back({it->second.X_W, c, s.uv[c]});
  }
  return po;
}

void StereoSfm::refineTrack(Track& t, double gate, int max_frame) const {
  const std::vector<FrameData>& fd = fd_;
  std::vector<PointObs> po;
  for (const Obs& o : t.obs)
    if (o.frame <= max_frame) po.push_back({&fd[o.frame].T_WtoC0, o.cam, o.uv});
  Vec3 X = t.X_W;
  if (geo_.refinePoint(po, gate, 5, &X)) t.X_W = X;
}

int StereoSfm::frameInliers(int k) const {
  const std::vector<FrameData>& fd = fd_;
  const TrackMap& tracks = tracks_;
  const StereoGeometry& geo = geo_;
  int count = 0;
  for (const auto& [id, s] : fd[k].uv) {
    auto it = tracks.find(id);
    if (it == tracks.end() || !it->second.has_point) continue;
    bool ok = true;
    for (int c = 0; c < 2 && ok; ++c) {
      if (!s.has[c]) continue;
      Vec2 r;
      ok = geo.residual(fd[k].T_WtoC0 * it->second.X_W, c, s.uv[c], &r, nullptr) &&
           r.norm() <= opt_.inlier_px;
    }
    count += ok;
  }
  return count;
}

std::string StereoSfm::poseIncrementally() {
  const int n = static_cast<int>(fd_.size());
  std::vector<FrameData>& fd = fd_;
  TrackMap& tracks = tracks_;
  const StereoGeometry& geo = geo_;
  char msg[160];
  std::mt19937_64 rng(0x5eed1u);
  fd[0].T_WtoC0 = Pose();
  addFrameObservations(0);
  for (int k = 1; k < n; ++k) {
    const std::vector<PoseObs> po = poseObservations(k);
    // 3D-3D pairs (map point, this frame's stereo point) for the minimal hypotheses.
    std::vector<Vec3> src, dst;
    for (const auto& [id, X] : fd[k].stereo) {
      auto it = tracks.find(id);
      if (it != tracks.end() && it->second.has_point) {
        src.push_back(it->second.X_W);
        dst.push_back(X);
      }
    }
    Pose best = fd[k - 1].T_WtoC0;  // constant-pose hypothesis
    int best_n = geo.countInliers(po, best, opt_.inlier_px);
    if (src.size() >= 3) {
      for (int it = 0; it < opt_.ransac_iterations; ++it) {
        const size_t m = src.size();
        const size_t a = rng() % m, b = rng() % m, c = rng() % m;
        if (a == b || b == c || a == c) continue;
        if ((src[b] - src[a]).cross(src[c] - src[a]).norm() < 1e-4) continue;  // collinear
        const Vec3 S[3] = {src[a], src[b], src[c]};
        const Vec3 D[3] = {dst[a], dst[b], dst[c]};
        core::Similarity T;  // D = R S + t
        if (core::umeyama(S, D, 3, false, &T) != core::UmeyamaResult::kOk || !T.R.allFinite() ||
            !T.t.allFinite())
          continue;
        const Pose hyp(T.R, T.t);
        const int cnt = geo.countInliers(po, hyp, opt_.inlier_px);
        if (cnt > best_n) {
          best_n = cnt;
          best = hyp;
        }
      }
    }
    geo.refinePose(po, 2.0 * opt_.inlier_px, 10, &best);
    geo.refinePose(po, opt_.inlier_px, 10, &best);
    fd[k].T_WtoC0 = best;
    const int inl = frameInliers(k);
    if (inl < opt_.min_pose_inliers) {
      std::snprintf(msg, sizeof msg, "frame %d of %d: only %d pose inliers (< %d)", k, n, inl,
                    opt_.min_pose_inliers);
      return msg;
    }
    addFrameObservations(k);
    for (const auto& [id, s] : fd[k].uv) {
      auto it = tracks.find(id);
      if (it != tracks.end() && it->second.has_point)
        refineTrack(it->second, 2.0 * opt_.inlier_px, k);
    }
  }
  return "";
}

void StereoSfm::motion(double* translation, double* rotation) const {
  const Pose T_CntoC0 = fd_.back().T_WtoC0.inverse();  // W = C0 of the oldest frame
  *translation = T_CntoC0.p.norm();
  *rotation = core::logSO3(T_CntoC0.R()).norm();
}

void StereoSfm::refine() {
  // Joint refinement (vision only): first with a loose gate (points that drifted during the
  // incremental pass come back), then with the inlier gate.
  for (int r = 0; r < opt_.refine_rounds; ++r) {
    const double gate = r + 1 < opt_.refine_rounds ? 2.0 * opt_.inlier_px : opt_.inlier_px;
    bundleAdjust(geo_, opt_.huber_px, gate, opt_.ba_iterations, &fd_, &tracks_, nullptr);
  }
}

void StereoSfm::reprojection(int* map_points, double* rms_px) const {
  const std::vector<FrameData>& fd = fd_;
  const StereoGeometry& geo = geo_;
  int points = 0;
  double se = 0.0;
  int ne = 0;
  for (const auto& [id, t] : tracks_) {
    if (!t.has_point) continue;
    ++points;
    for (const Obs& o : t.obs) {
      Vec2 r;
      if (geo.residual(fd[o.frame].T_WtoC0 * t.X_W, o.cam, o.uv, &r, nullptr) &&
          r.norm() <= opt_.inlier_px) {
        se += r.squaredNorm();
        ne += 2;
      }
    }
  }
  *map_points = points;
  *rms_px = ne ? std::sqrt(se / ne) : 0.0;
}

}  // namespace esvio::msckf::dyninit
