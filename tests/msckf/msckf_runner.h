#pragma once
// Runs the Msckf facade on a synthetic World and collects the error statistics the system tests
// assert on: ATE after rigid alignment, final drift, NEES of orientation and position, the
// smallest eigenvalue of P, and the final calibration.
#include <Eigen/Dense>
#include <algorithm>
#include <random>
#include <vector>

#include "estimator/msckf/msckf.h"
#include "tests/msckf/synthetic_world.h"

namespace esvio::test {

struct RunResult {
  double ate = 0.0;          ///< m
  double distance = 0.0;     ///< m travelled during the run
  double final_error = 0.0;  ///< m, |p_est - p_true| at the end (no alignment)
  double max_error = 0.0;    ///< m, over the run (no alignment)
  double nees_rot = 0.0;     ///< mean over frames after the first second
  double nees_pos = 0.0;
  double min_eig = 0.0;  ///< smallest eigenvalue of P seen (checked every 20 frames)
  /// Same, without the IMU pose rows: right after a keyframe clone the newest clone duplicates
  /// the IMU pose exactly, so the full P is only positive semi-definite; the rest must be PD.
  double min_eig_reduced = 0.0;
  double max_eig = 0.0;
  double max_asym = 0.0;  ///< max |P - P^T| seen
  int frames = 0;
  msckf::MsckfStats stats;
  msckf::MapPointStats maps;  ///< with map points on
  /// Share of the registered map points (history, if kept, and the final map) within
  /// max(2 cm, 1 % of depth) of their true 3D point, relative to the pose; -1 without map points.
  double map_purity = -1.0;
  int map_points_total = 0;
  msckf::State final_state;
  /// Per frame after the first second: time since the start, orientation and position NEES,
  /// and the mean distance of the window's clones from their first estimates (position, m),
  /// which is how far FEJ's Jacobians are from the current linearisation point.
  struct Sample {
    double t = 0, nees_rot = 0, nees_pos = 0, fej_gap = 0;
  };
  std::vector<Sample> samples;
};

struct RunOptions {
  bool init_exact = false;      ///< true: start at the true state (tiny P0); else sample from P0
  double sigma_theta0 = 0.005;  ///< rad, initial orientation std (when not exact)
  double sigma_v0 = 0.02;       ///< m/s
  uint64_t seed = 1;
  /// Calibration the filter starts from (default: the true rig).
  const core::RigCalibration* initial_rig = nullptr;
};

inline RunResult runMsckf(const World& w, const msckf::MsckfOptions& mo, const RunOptions& ro) {
  msckf::Msckf filter(mo, w.rig);
  if (ro.initial_rig) filter.setInitialCalibration(*ro.initial_rig);
  std::mt19937_64 rng(ro.seed * 31 + 7);
  std::normal_distribution<double> N(0.0, 1.0);
  const double t0 = w.imu.front().t + 0.1;
  msckf::ImuState x0 = w.trueState(t0);
  msckf::Mat15 P0 = msckf::Mat15::Zero();
  if (ro.init_exact) {
    P0.diagonal().setConstant(1e-10);
  } else {
    P0.diagonal().segment<3>(0).setConstant(ro.sigma_theta0 * ro.sigma_theta0);
    P0.diagonal().segment<3>(3).setConstant(1e-6);
    P0.diagonal().segment<3>(6).setConstant(ro.sigma_v0 * ro.sigma_v0);
    P0.diagonal().segment<3>(9).setConstant(0.005 * 0.005);
    P0.diagonal().segment<3>(12).setConstant(0.05 * 0.05);
    // Draws in named locals, last argument first: the order gcc evaluated the former
    // Vec3(N(rng), N(rng), N(rng)) in (argument order is unspecified: clang goes left to right),
    // so the data stay gcc's on every compiler.
    const double tz = N(rng), ty = N(rng), tx = N(rng);
    x0.q_ItoG = x0.q_ItoG * core::expQuat(ro.sigma_theta0 * Vec3(tx, ty, tz));
    const double vz = N(rng), vy = N(rng), vx = N(rng);
    x0.v_IinG += ro.sigma_v0 * Vec3(vx, vy, vz);
    x0.bg.setZero();  // true biases are drawn by the world: the filter starts at zero
    x0.ba.setZero();
  }
  filter.initialize(x0, P0);

  RunResult res;
  res.min_eig = res.min_eig_reduced = 1e300;
  std::vector<Vec3> est, gt;
  size_t k_imu = 0;
  double nr = 0, np = 0;
  int nn = 0;
  for (const Frame& f : w.frames) {
    const double tau = f.t_cam + w.rig.timeshift_cam_imu;
    while (k_imu < w.imu.size() && w.imu[k_imu].t <= tau + 0.01) filter.feedImu(w.imu[k_imu++]);
    if (tau < t0 + 0.05) continue;
    filter.feedFrame(f.t_cam, f.obs);
    const msckf::State& s = filter.state();
    const msckf::ImuState truth = w.trueState(s.imu.t);
    est.push_back(s.imu.p_IinG);
    gt.push_back(truth.p_IinG);
    const double e = (s.imu.p_IinG - truth.p_IinG).norm();
    res.max_error = std::max(res.max_error, e);
    res.final_error = e;
    if (s.imu.t > t0 + 1.0) {
      const Vec3 eth = core::logSO3(s.imu.R_ItoG().transpose() * truth.R_ItoG());
      const Vec3 ep = truth.p_IinG - s.imu.p_IinG;
      RunResult::Sample smp;
      smp.t = s.imu.t - t0;
      smp.nees_rot = eth.dot(s.P.block<3, 3>(0, 0).ldlt().solve(eth));
      smp.nees_pos = ep.dot(s.P.block<3, 3>(3, 3).ldlt().solve(ep));
      for (const auto& [tc, cl] : s.clones)
        smp.fej_gap += (cl.T_ItoG.p - cl.T_ItoG_fej.p).norm() / s.clones.size();
      res.samples.push_back(smp);
      nr += smp.nees_rot;
      np += smp.nees_pos;
      ++nn;
    }
    if (res.frames++ % 20 == 0) {
      const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(s.P).eigenvalues();
      res.min_eig = std::min(res.min_eig, ev(0));
      res.max_eig = std::max(res.max_eig, ev(ev.size() - 1));
      const int n = s.dim() - 6;
      res.min_eig_reduced =
          std::min(res.min_eig_reduced,
                   Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(s.P.bottomRightCorner(n, n))
                       .eigenvalues()(0));
      res.max_asym = std::max(res.max_asym, (s.P - s.P.transpose()).cwiseAbs().maxCoeff());
    }
  }
  res.ate = ateRmse(est, gt);
  for (size_t i = 1; i < gt.size(); ++i) res.distance += (gt[i] - gt[i - 1]).norm();
  res.nees_rot = nn ? nr / nn : 0;
  res.nees_pos = nn ? np / nn : 0;
  res.stats = filter.stats();
  if (const msckf::MapPointSystem* mp = filter.mapPoints()) {
    res.maps = mp->stats();
    // Judged in the IMU frame of the moment the point left (the final pose for the points still
    // in the map): a point is good within max(2 cm, 1 % of its distance) of the truth.
    int good = 0;
    auto judge = [&](uint64_t id, const Vec3& p, const Pose& T_ItoG, double t) {
      auto it = w.point_of_id.find(id);
      if (it == w.point_of_id.end()) return;
      ++res.map_points_total;
      const Vec3 p_est = T_ItoG.inverse() * p;
      const Vec3 p_true = w.traj.pose(t).inverse() * w.points[it->second];
      good += (p_est - p_true).norm() <= std::max(0.02, 0.01 * p_true.norm());
    };
    for (const msckf::RetiredPoint& r : mp->history()) judge(r.id, r.p_FinG, r.T_ItoG, r.t_imu);
    const msckf::State& s = filter.state();
    mp->map().forEachPoint(
        [&](const voxelmap::MapPoint& m) { judge(m.id, m.p_FinG, s.imu.T_ItoG(), s.imu.t); });
    if (res.map_points_total > 0) res.map_purity = double(good) / res.map_points_total;
  }
  res.final_state = filter.state();
  return res;
}

inline void printResult(const char* name, const RunResult& r) {
  std::printf(
      "[%s] frames %d dist %.2f m ATE %.4f m (%.4f %%) final %.4f m max %.4f m NEES rot %.2f pos "
      "%.2f min_eig %.3g (reduced %.3g) used %llu chi2-rej %llu tri-rej %llu kf %llu\n",
      name, r.frames, r.distance, r.ate, 100.0 * r.ate / std::max(r.distance, 1e-9), r.final_error,
      r.max_error, r.nees_rot, r.nees_pos, r.min_eig, r.min_eig_reduced,
      static_cast<unsigned long long>(r.stats.features_used),
      static_cast<unsigned long long>(r.stats.features_rejected_chi2),
      static_cast<unsigned long long>(r.stats.features_rejected_triangulation),
      static_cast<unsigned long long>(r.stats.keyframes));
}

}  // namespace esvio::test
