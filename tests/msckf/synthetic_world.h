#pragma once
// Synthetic ground truth for the MSCKF tests: a stereo rig (640x480, fx = fy = 320, baseline
// 0.17 m, small radtan distortion), 3D points on the walls/floor/ceiling of a room (hand-held) or
// on building facades and the road along a driving route, a ground-truth motion with exact IMU
// (simulator/motion: Se3Spline + ImuSynthesizer), and an emulated feature tracker (tracks persist
// while visible in the left camera, random track loss, a cap on tracked features, optional pixel
// noise). Everything is deterministic for a given seed.
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <vector>

#include "estimator/core/rig.h"
#include "estimator/msckf/feature_database.h"
#include "estimator/msckf/state.h"
#include "simulator/motion/imu_synthesizer.h"
#include "simulator/motion/se3_spline.h"
#include "simulator/motion/trajectory_generators.h"

namespace esvio::test {

using core::Mat3;
using core::Pose;
using core::Quat;
using core::Vec3;

/// Cameras look along the IMU x axis (x forward, y left, z up): camera z = I x, camera x = -I y,
/// camera y = -I z, plus a small fixed misalignment so that nothing is exactly axis-aligned.
inline core::RigCalibration makeRig(double baseline = 0.17, double focal = 320.0) {
  Mat3 R_CtoI_base;
  R_CtoI_base.col(0) = Vec3(0, -1, 0);
  R_CtoI_base.col(1) = Vec3(0, 0, -1);
  R_CtoI_base.col(2) = Vec3(1, 0, 0);
  core::RigCalibration rig;
  const core::Vec4 F(focal, focal, 320.0, 240.0);
  const core::Vec4 D(-0.03, 0.005, 2e-4, -1e-4);
  for (int i = 0; i < 2; ++i) {
    rig.cam[i].model = core::CameraModel(640, 480, F, core::DistortionModel::kRadTan, D);
    const Vec3 tilt = i == 0 ? Vec3(0.01, -0.02, 0.015) : Vec3(-0.012, 0.018, -0.01);
    const double side = i == 0 ? 0.5 : -0.5;
    rig.cam[i].T_CtoI = Pose(Mat3(R_CtoI_base * core::expSO3(tilt)),
                             Vec3(0.04, side * baseline, 0.02));
  }
  rig.timeshift_cam_imu = 0.0;
  return rig;
}

struct WorldOptions {
  enum class Kind { kHandheld, kDriving } kind = Kind::kHandheld;
  double duration = 20.0;       ///< s
  double imu_rate = 200.0;      ///< Hz
  double cam_rate = 20.0;       ///< Hz
  bool imu_noise = true;        ///< white noise + bias walk (Kalibr defaults of core::ImuNoise)
  double pixel_sigma = 1.0;     ///< px, 0 = exact tracks
  int max_tracks = 120;         ///< features tracked per frame
  double track_loss = 0.02;     ///< per-frame probability a track is lost (re-detected, new id)
  bool stable_ids = false;      ///< a point's feature id is always the same (ids come back)
  double time_offset = 0.0;     ///< true timeshift_cam_imu (t_imu = t_cam + td)
  double max_depth = 40.0;      ///< m, visibility
  int num_points = 2500;        ///< room points (hand-held)
  double points_per_metre = 8;  ///< scene points per metre of road (driving)
  double angular_speed = 1.0;   ///< rad/s, RMS body rotation rate (hand-held)
  double baseline = 0.17;       ///< m, stereo baseline (VECtor-like; DSEC's car rig: 0.6)
  double focal = 320.0;         ///< px, fx = fy at 640x480 (90 deg FOV; DSEC: 553, 60 deg)
  uint64_t seed = 1;
};

struct Frame {
  double t_cam = 0.0;
  std::vector<msckf::FeatureObservation> obs;
};

struct World {
  core::RigCalibration rig;
  sim::Se3Spline traj;
  std::vector<core::ImuSample> imu;
  std::vector<sim::ImuBias> biases;
  std::vector<Vec3> points;
  std::map<uint64_t, size_t> point_of_id;  ///< feature id -> index into points
  std::vector<Frame> frames;
  double t_begin = 0.0;  ///< first IMU time

  /// Ground-truth navigation state at IMU time t (bias from the synthesizer's record).
  msckf::ImuState trueState(double t) const {
    const sim::Kinematics k = traj.evaluate(t);
    msckf::ImuState s;
    s.t = t;
    s.q_ItoG = k.T_ItoG.q;
    s.p_IinG = k.T_ItoG.p;
    s.v_IinG = k.v_IinG;
    const double rate = 1.0 / (imu[1].t - imu[0].t);
    size_t i = static_cast<size_t>(std::clamp((t - imu.front().t) * rate, 0.0,
                                              static_cast<double>(biases.size() - 1)));
    s.bg = biases[i].bg;
    s.ba = biases[i].ba;
    return s;
  }
  double distance() const {
    double d = 0.0;
    for (double t = traj.t0(); t + 0.05 <= traj.t1(); t += 0.05)
      d += (traj.position(t + 0.05) - traj.position(t)).norm();
    return d;
  }
};

/// The hand-held room world of the given duration [s] and seed, other options at their defaults.
inline WorldOptions handheld(double duration, uint64_t seed) {
  WorldOptions wo;
  wo.kind = WorldOptions::Kind::kHandheld;
  wo.duration = duration;
  wo.seed = seed;
  return wo;
}

inline World makeWorld(const WorldOptions& o) {
  World w;
  w.rig = makeRig(o.baseline, o.focal);
  w.rig.timeshift_cam_imu = o.time_offset;
  std::mt19937_64 rng(o.seed * 7919 + 13);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::normal_distribution<double> N(0.0, 1.0);

  const Mat3 R_CtoI = w.rig.cam[0].T_CtoI.R();
  if (o.kind == WorldOptions::Kind::kHandheld) {
    sim::HandheldOptions h;
    h.duration = o.duration + 1.0;
    h.angular_speed = o.angular_speed;
    h.look_axis_in_I = R_CtoI * Vec3(0, 0, 1);
    h.up_axis_in_I = R_CtoI * Vec3(0, -1, 0);
    w.traj = sim::handheldTrajectory(h, o.seed);
    // Room 8 x 8 x 3.2 m around the motion box (centre (0, 0, 1.4)): walls, floor, ceiling.
    const Vec3 lo(-4.0, -4.0, 0.0), hi(4.0, 4.0, 3.2);
    const double area[6] = {8 * 3.2, 8 * 3.2, 8 * 3.2, 8 * 3.2, 64, 64};
    double total = 0;
    for (double a : area) total += a;
    for (int i = 0; i < o.num_points; ++i) {
      double r = U(rng) * total;
      int face = 0;
      while (face < 5 && r > area[face]) r -= area[face++];
      // Draws in named locals, last argument first: the order gcc evaluated the former
      // Vec3(lo.x() + U(rng) * ..., ...) in (argument order is unspecified: clang goes left to
      // right), so the data stay gcc's on every compiler.
      const double uz = U(rng), uy = U(rng), ux = U(rng);
      Vec3 p(lo.x() + ux * (hi.x() - lo.x()), lo.y() + uy * (hi.y() - lo.y()),
             lo.z() + uz * (hi.z() - lo.z()));
      if (face == 0) p.x() = lo.x();
      if (face == 1) p.x() = hi.x();
      if (face == 2) p.y() = lo.y();
      if (face == 3) p.y() = hi.y();
      if (face == 4) p.z() = lo.z();
      if (face == 5) p.z() = hi.z();
      w.points.push_back(p);
    }
  } else {
    sim::DrivingOptions d;
    d.duration = o.duration + 5.0;  // scene points ahead of the vehicle until the end
    w.traj = sim::drivingTrajectory(d, o.seed);
    // Facades 6-12 m either side of the route, 0-8 m high, and road points 1.5-5 m to the side.
    for (double t = w.traj.t0(); t <= w.traj.t1(); t += 0.1) {
      const Pose T = w.traj.pose(t);
      Vec3 fwd = T.R().col(0);
      fwd.z() = 0;
      fwd.normalize();
      const Vec3 left(-fwd.y(), fwd.x(), 0.0);
      const double step = w.traj.velocity(t).norm() * 0.1;
      const int n = static_cast<int>(std::round(step * o.points_per_metre));
      for (int k = 0; k < n; ++k) {
        const double side = U(rng) < 0.5 ? -1.0 : 1.0;
        const double along = U(rng) * step;
        Vec3 base = T.p + fwd * along;
        base.z() = 0.0;
        if (U(rng) < 0.75) {
          // gcc evaluated the right operand of the former a + b(U) + c(U) first.
          const double height = U(rng), offset = U(rng);
          w.points.push_back(base + left * side * (6.0 + 6.0 * offset) + Vec3(0, 0, 8.0 * height));
        } else {
          w.points.push_back(base + left * side * (1.5 + 3.5 * U(rng)));
        }
      }
    }
  }

  sim::ImuSynthOptions io;
  io.rate = o.imu_rate;
  io.enable_noise = o.imu_noise;
  io.enable_bias_walk = o.imu_noise;
  io.initial_bg = o.imu_noise ? Vec3(0.002, -0.003, 0.001) : Vec3::Zero();
  io.initial_ba = o.imu_noise ? Vec3(0.02, -0.01, 0.03) : Vec3::Zero();
  io.seed = o.seed;
  io.gravity_G = Vec3(0, 0, -w.rig.imu.gravity_magnitude);
  const double t_end = std::min(w.traj.t1(), w.traj.t0() + o.duration + 0.5);
  sim::ImuSynthResult imu = sim::ImuSynthesizer(io).synthesize(w.traj, w.traj.t0(), t_end);
  w.imu = std::move(imu.samples);
  w.biases = std::move(imu.biases);
  w.t_begin = w.imu.front().t;

  // Frames: true instant tau (IMU clock), stamped t_cam = tau - td.
  std::map<size_t, uint64_t> tracked;  // point index -> current feature id
  uint64_t next_id = 1;
  const double margin = 0.25;
  for (int k = 1;; ++k) {
    const double tau = w.t_begin + margin + k / o.cam_rate;
    if (tau > w.t_begin + o.duration) break;
    const Pose T_ItoG = w.traj.pose(tau);
    const Pose T_GtoC[2] = {(T_ItoG * w.rig.cam[0].T_CtoI).inverse(),
                            (T_ItoG * w.rig.cam[1].T_CtoI).inverse()};
    Frame f;
    f.t_cam = tau - o.time_offset;
    std::vector<size_t> visible;
    std::map<size_t, core::Vec2> uv_of[2];
    for (size_t i = 0; i < w.points.size(); ++i) {
      if ((w.points[i] - T_ItoG.p).squaredNorm() > o.max_depth * o.max_depth) continue;
      for (int c = 0; c < 2; ++c) {
        const Vec3 pc = T_GtoC[c] * w.points[i];
        core::Vec2 uv;
        if (pc.z() < 0.3 || pc.z() > o.max_depth || !w.rig.cam[c].model.project(pc, &uv) ||
            !w.rig.cam[c].model.inImage(uv, 4.0))
          continue;
        uv_of[c][i] = uv;
      }
      if (uv_of[0].count(i)) visible.push_back(i);
    }
    // Keep surviving tracks, then fill up with new ones in random order.
    std::map<size_t, uint64_t> next;
    for (const auto& [i, id] : tracked)
      if (uv_of[0].count(i) && U(rng) >= o.track_loss) next[i] = id;
    std::shuffle(visible.begin(), visible.end(), rng);
    for (size_t i : visible) {
      if (static_cast<int>(next.size()) >= o.max_tracks) break;
      if (!next.count(i)) {
        const uint64_t id = o.stable_ids ? static_cast<uint64_t>(i) + 1 : next_id++;
        w.point_of_id[id] = i;
        next[i] = id;
      }
    }
    tracked = next;
    for (const auto& [i, id] : tracked)
      for (int c = 0; c < 2; ++c) {
        auto it = uv_of[c].find(i);
        if (it == uv_of[c].end()) continue;
        msckf::FeatureObservation ob;
        ob.id = id;
        ob.cam = c;
        ob.t = f.t_cam;
        const double nv = N(rng), nu = N(rng);  // gcc's order of Vec2(N(rng), N(rng))
        ob.uv = it->second + o.pixel_sigma * core::Vec2(nu, nv);
        f.obs.push_back(ob);
      }
    w.frames.push_back(std::move(f));
  }
  return w;
}

/// Rigid (rotation + translation, no scale) alignment of est onto gt (Umeyama/Horn) and the RMSE
/// of the aligned positions: the absolute trajectory error.
inline double ateRmse(const std::vector<Vec3>& est, const std::vector<Vec3>& gt) {
  const size_t n = est.size();
  if (n < 3 || gt.size() != n) return NAN;
  Vec3 me = Vec3::Zero(), mg = Vec3::Zero();
  for (size_t i = 0; i < n; ++i) {
    me += est[i];
    mg += gt[i];
  }
  me /= n;
  mg /= n;
  Mat3 C = Mat3::Zero();
  for (size_t i = 0; i < n; ++i) C += (gt[i] - mg) * (est[i] - me).transpose();
  Eigen::JacobiSVD<Mat3> svd(C, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 S = Mat3::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) S(2, 2) = -1;
  const Mat3 R = svd.matrixU() * S * svd.matrixV().transpose();  // gt ~ R est + t
  const Vec3 t = mg - R * me;
  double se = 0.0;
  for (size_t i = 0; i < n; ++i) se += (R * est[i] + t - gt[i]).squaredNorm();
  return std::sqrt(se / n);
}

}  // namespace esvio::test
