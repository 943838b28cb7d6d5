// Initialisation of the MSCKF (issue #6): the dynamic (moving-start) initialiser against ground
// truth, the facade's automatic choice between static and dynamic, rejections, and a full run
// that starts moving and never sees ground truth. Worlds: synthetic_world.h (sim_motion
// handheld trajectories, exact or Kalibr-default IMU noise, emulated stereo tracker).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <deque>
#include <random>

#include "estimator/eval/alignment.h"
#include "estimator/msckf/dynamic_initializer.h"
#include "estimator/msckf/msckf.h"
#include "tests/msckf/msckf_runner.h"
#include "tests/msckf/synthetic_world.h"

using namespace esvio;
using namespace esvio::test;

namespace {

constexpr double kDeg = M_PI / 180.0;

WorldOptions handheld(double duration, uint64_t seed, bool noisy) {
  WorldOptions wo;
  wo.kind = WorldOptions::Kind::kHandheld;
  wo.duration = duration;
  wo.seed = seed;
  wo.imu_noise = noisy;
  wo.pixel_sigma = noisy ? 1.0 : 0.0;
  wo.track_loss = noisy ? 0.02 : 0.0;
  return wo;
}

/// The rig on `traj` (valid from t = 0) in the hand-held room of `base`: IMU from the
/// synthesizer (noise as in makeWorld), frames with every visible point tracked (id = index + 1).
World makeWorldOnSpline(const World& base, sim::Se3Spline traj, double duration, bool noisy,
                        uint64_t seed) {
  World w;
  w.rig = base.rig;
  w.points = base.points;
  w.traj = std::move(traj);
  sim::ImuSynthOptions io;
  io.rate = 200.0;
  io.enable_noise = io.enable_bias_walk = noisy;
  io.initial_bg = noisy ? Vec3(0.002, -0.003, 0.001) : Vec3::Zero();
  io.initial_ba = noisy ? Vec3(0.02, -0.01, 0.03) : Vec3::Zero();
  io.seed = seed;
  io.gravity_G = Vec3(0, 0, -w.rig.imu.gravity_magnitude);
  sim::ImuSynthResult imu = sim::ImuSynthesizer(io).synthesize(w.traj, 0.0, duration + 0.2);
  w.imu = std::move(imu.samples);
  w.biases = std::move(imu.biases);
  w.t_begin = w.imu.front().t;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> N(0.0, 1.0);
  for (double t = 0.05; t <= duration; t += 0.05) {
    const Pose T = w.traj.pose(t);
    const Pose T_GtoC[2] = {(T * w.rig.cam[0].T_CtoI).inverse(),
                            (T * w.rig.cam[1].T_CtoI).inverse()};
    Frame f;
    f.t_cam = t;
    int tracked = 0;
    for (size_t i = 0; i < w.points.size() && tracked < 120; ++i) {
      core::Vec2 uv[2];
      bool ok[2];
      for (int c = 0; c < 2; ++c) {
        const Vec3 pc = T_GtoC[c] * w.points[i];
        ok[c] = pc.z() > 0.3 && pc.z() < 40.0 && w.rig.cam[c].model.project(pc, &uv[c]) &&
                w.rig.cam[c].model.inImage(uv[c], 4.0);
      }
      if (!ok[0]) continue;
      ++tracked;
      for (int c = 0; c < 2; ++c)
        if (ok[c]) {
          msckf::FeatureObservation o;
          o.id = i + 1;
          o.cam = c;
          o.t = t;
          // Draws in named locals, last argument first: the order gcc evaluated the former
          // Vec2(N(rng), N(rng)) in (argument order is unspecified: clang goes left to right),
          // so the data stay gcc's on every compiler.
          const double nv = N(rng), nu = N(rng);
          o.uv = uv[c] + (noisy ? 1.0 : 0.0) * core::Vec2(nu, nv);
          f.obs.push_back(o);
        }
    }
    w.frames.push_back(std::move(f));
  }
  return w;
}

/// The rig at rest (one pose for the whole run).
World makeRestingWorld(const World& base, double duration, bool noisy, uint64_t seed) {
  const Pose T = base.traj.pose(base.traj.t0() + 1.0);
  return makeWorldOnSpline(
      base,
      sim::Se3Spline::fromControlPoses(
          0.0, 0.1, std::vector<Pose>(static_cast<size_t>(duration / 0.1) + 8, T)),
      duration, noisy, seed);
}

/// Constant velocity v_IinG, no rotation: the accelerometer reads -g and the gyro zero, exactly
/// as at rest; only the images show the motion.
World makeConstantVelocityWorld(const World& base, double duration, const Vec3& v_IinG, bool noisy,
                                uint64_t seed) {
  const Pose T0 = base.traj.pose(base.traj.t0() + 1.0);
  std::vector<Pose> knots;
  for (size_t i = 0; i < static_cast<size_t>(duration / 0.1) + 8; ++i)
    knots.emplace_back(T0.q, T0.p + v_IinG * (0.1 * (static_cast<double>(i) - 1.0)));
  return makeWorldOnSpline(base, sim::Se3Spline::fromControlPoses(0.0, 0.1, knots), duration, noisy,
                           seed);
}

struct InitErrors {
  bool ok = false;
  std::string why;
  double gravity_deg = 0.0;  ///< angle between estimated and true "up" in the IMU frame
  double velocity = 0.0;     ///< m/s, |v_est - v_true| in the IMU frame (yaw-free)
  double bg = 0.0;           ///< rad/s, |bg_est - bg_true|
  msckf::DynamicInitReport report;
};

/// Errors of an initial state against the truth, in yaw-independent (IMU-frame) terms.
void compareToTruth(const World& w, const msckf::ImuState& s, InitErrors* e) {
  const msckf::ImuState truth = w.trueState(s.t);
  const Vec3 up_est = s.q_ItoG.conjugate() * Vec3::UnitZ();
  const Vec3 up_true = truth.q_ItoG.conjugate() * Vec3::UnitZ();
  e->gravity_deg = std::acos(std::clamp(up_est.dot(up_true), -1.0, 1.0)) / kDeg;
  e->velocity = (s.q_ItoG.conjugate() * s.v_IinG - truth.q_ItoG.conjugate() * truth.v_IinG).norm();
  e->bg = (s.bg - truth.bg).norm();
}

/// Runs the DynamicInitializer directly on the frames of w whose camera time is <= t_newest
/// (only the last `window` seconds are used), with the IMU up to the newest frame + 10 ms.
InitErrors dynamicInitAt(const World& w, double t_newest,
                         const msckf::DynamicInitializerOptions& o = {}) {
  std::deque<core::ImuSample> imu;
  std::deque<msckf::InitFrame> frames;
  for (const Frame& f : w.frames)
    if (f.t_cam <= t_newest + 1e-9) frames.push_back({f.t_cam, f.obs});
  const double tau = frames.back().t_cam + w.rig.timeshift_cam_imu;
  for (const core::ImuSample& m : w.imu)
    if (m.t <= tau + 0.01) imu.push_back(m);
  msckf::ImuState s;
  msckf::Mat15 P0;
  InitErrors e;
  e.ok = msckf::DynamicInitializer(o).initialize(imu, frames, w.rig, &s, &P0, &e.why, &e.report);
  if (!e.ok) return e;
  EXPECT_NEAR(s.t, tau, 1e-12);
  EXPECT_EQ(s.p_IinG, Vec3::Zero());
  EXPECT_TRUE(P0.allFinite());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<msckf::Mat15>(P0).eigenvalues()(0), 0.0);
  compareToTruth(w, s, &e);
  return e;
}

void printInit(const char* name, double t, const InitErrors& e) {
  std::printf(
      "[%s] t %.2f: gravity %.4f deg, velocity %.4f m/s, bg %.5f rad/s | frames %d points %d "
      "inliers>=%d reproj %.3f px rot-res %.5f rad |g| %.4f motion %.3f m %.1f deg\n",
      name, t, e.gravity_deg, e.velocity, e.bg, e.report.frames, e.report.map_points,
      e.report.min_inliers, e.report.reproj_rms_px, e.report.rotation_residual,
      e.report.gravity_magnitude, e.report.translation, e.report.rotation / kDeg);
}

/// Feeds the world's IMU (up to each frame + 10 ms) and frames into f until it is initialised
/// (or the frames run out). Returns the index of the frame that initialised it, -1 if none.
int feedUntilInitialised(msckf::Msckf& f, const World& w, size_t* k_imu) {
  for (size_t i = 0; i < w.frames.size(); ++i) {
    const double tau = w.frames[i].t_cam + w.rig.timeshift_cam_imu;
    while (*k_imu < w.imu.size() && w.imu[*k_imu].t <= tau + 0.01) f.feedImu(w.imu[(*k_imu)++]);
    f.feedFrame(w.frames[i].t_cam, w.frames[i].obs);
    if (f.initialized()) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace

// (1) Exact tracks and IMU: the vision poses, the bias and the linear solve are exact up to the
// IMU discretisation (trapezoidal model at 200 Hz against the spline).
TEST(DynamicInit, NoiseFreeMovingStartIsAccurate) {
  const World w = makeWorld(handheld(8.0, 21, false));
  double worst_g = 0, worst_v = 0, worst_bg = 0;
  for (double t : {2.2, 3.0, 3.8, 4.6, 5.4, 6.2, 7.9}) {
    const InitErrors e = dynamicInitAt(w, t);
    ASSERT_TRUE(e.ok) << "t " << t << ": " << e.why;
    printInit("noise-free", t, e);
    worst_g = std::max(worst_g, e.gravity_deg);
    worst_v = std::max(worst_v, e.velocity);
    worst_bg = std::max(worst_bg, e.bg);
    EXPECT_LT(e.report.reproj_rms_px, 1e-3);
  }
  std::printf("noise-free worst: gravity %.5f deg velocity %.5f m/s bg %.2e rad/s\n", worst_g,
              worst_v, worst_bg);
  EXPECT_LT(worst_g, 0.1);
  EXPECT_LT(worst_v, 0.01);
  EXPECT_LT(worst_bg, 1e-3);
}

// (2) 1 px pixel noise and Kalibr-default IMU noise (with the synthesizer's biases bg ~ 3.7e-3
// rad/s, ba ~ 0.037 m/s^2, which the initialiser does not estimate).
TEST(DynamicInit, NoisyMovingStartWithinBounds) {
  double worst_g = 0, worst_v = 0, worst_bg = 0, sum_g = 0, sum_v = 0, sum_bg = 0;
  int n = 0;
  for (uint64_t seed : {31, 32, 33}) {
    const World w = makeWorld(handheld(7.0, seed, true));
    for (double t : {2.2, 3.1, 4.0, 4.9, 6.8}) {
      const InitErrors e = dynamicInitAt(w, t);
      ASSERT_TRUE(e.ok) << "seed " << seed << " t " << t << ": " << e.why;
      printInit("noisy", t, e);
      worst_g = std::max(worst_g, e.gravity_deg);
      worst_v = std::max(worst_v, e.velocity);
      worst_bg = std::max(worst_bg, e.bg);
      sum_g += e.gravity_deg;
      sum_v += e.velocity;
      sum_bg += e.bg;
      ++n;
    }
  }
  std::printf(
      "noisy (%d windows): mean gravity %.3f deg velocity %.4f m/s bg %.5f rad/s; worst "
      "gravity %.3f deg velocity %.4f m/s bg %.5f rad/s\n",
      n, sum_g / n, sum_v / n, sum_bg / n, worst_g, worst_v, worst_bg);
  // Bounds of the issue: gravity < 1 deg, velocity < 5 cm/s. Measured with the 2 s window and ba
  // estimated: worst 0.19 deg, 2.3 cm/s; mean 0.11 deg, 1.0 cm/s (1 s window without ba: worst
  // 0.38 deg, 3.3 cm/s, mean 0.16 deg, 1.6 cm/s; 2 s without ba: mean 0.12 deg, 2.5 cm/s). The gyro
  // bias is weakly observable from vision: errors are of the order of the bias itself (mean
  // ~1e-3, worst 3e-3 rad/s; prior sigma_bg 3e-3); the filter refines it.
  EXPECT_LT(worst_g, 1.0);
  EXPECT_LT(worst_v, 0.05);
  EXPECT_LT(sum_g / n, 0.2);
  EXPECT_LT(sum_v / n, 0.015);
  EXPECT_LT(sum_bg / n, 0.002);
  EXPECT_LT(worst_bg, 0.006);
}

// (2b) Driving start: far points, forward motion, almost no rotation. The 0.8 s window of the
// first version left 0.35-1.7 deg of tilt on these worlds (0.9 deg on the bundled street drive);
// with the 2 s window and ba in the linear solve it is 0.06-0.43 deg.
TEST(DynamicInit, DrivingStartTiltBelowHalfADegree) {
  double worst = 0.0, sum = 0.0;
  int n = 0;
  for (uint64_t seed : {1, 2, 3, 4, 5}) {
    WorldOptions wo;
    wo.kind = WorldOptions::Kind::kDriving;
    wo.duration = 8.0;
    wo.seed = seed;
    const World w = makeWorld(wo);
    for (double t : {2.3, 5.0, 7.7}) {
      const InitErrors e = dynamicInitAt(w, t);
      ASSERT_TRUE(e.ok) << "seed " << seed << ": " << e.why;
      printInit("driving", t, e);
      worst = std::max(worst, e.gravity_deg);
      sum += e.gravity_deg;
      ++n;
      // Speed is 10-15 m/s; vision velocities from far points: measured up to 0.18 m/s.
      EXPECT_LT(e.velocity, 0.3);
    }
  }
  std::printf("driving (%d windows): mean tilt %.3f deg, worst %.3f deg\n", n, sum / n, worst);
  // Measured mean 0.23 deg, worst 0.43 deg over 15 windows.
  EXPECT_LT(sum / n, 0.3);
  EXPECT_LT(worst, 0.6);
}

// (3) auto mode: a resting start uses the static initialiser, a moving one the dynamic one.
TEST(MsckfInit, AutoModePicksStaticAtRestAndDynamicWhenMoving) {
  const World moving = makeWorld(handheld(4.0, 41, true));
  const World rest = makeRestingWorld(moving, 3.0, true, 41);
  {
    msckf::Msckf f(msckf::MsckfOptions{}, rest.rig);
    size_t k = 0;
    const int i = feedUntilInitialised(f, rest, &k);
    ASSERT_GE(i, 0) << f.lastInitFailure();
    EXPECT_EQ(f.stats().init_method, msckf::InitMethod::kStatic);
    // The static window is 1 s of IMU: frames before it are buffered and counted.
    EXPECT_EQ(f.stats().frames_before_init, static_cast<uint64_t>(i));
    EXPECT_GE(rest.frames[i].t_cam, 1.0 - 1e-9);
    EXPECT_NEAR(f.stats().init_time, rest.frames[i].t_cam, 1e-12);
    InitErrors e;
    compareToTruth(rest, f.state().imu, &e);
    std::printf("[auto/rest] frame %d: static, gravity %.4f deg velocity %.4f m/s\n", i,
                e.gravity_deg, e.velocity);
    EXPECT_LT(e.gravity_deg, 0.5);
  }
  {
    msckf::Msckf f(msckf::MsckfOptions{}, moving.rig);
    size_t k = 0;
    const int i = feedUntilInitialised(f, moving, &k);
    ASSERT_GE(i, 0) << f.lastInitFailure();
    EXPECT_EQ(f.stats().init_method, msckf::InitMethod::kDynamic);
    EXPECT_EQ(f.stats().frames_before_init, static_cast<uint64_t>(i));
    InitErrors e;
    compareToTruth(moving, f.state().imu, &e);
    std::printf("[auto/moving] frame %d (t %.2f): dynamic, gravity %.4f deg velocity %.4f m/s\n", i,
                moving.frames[i].t_cam, e.gravity_deg, e.velocity);
    EXPECT_LT(e.gravity_deg, 1.0);
    EXPECT_LT(e.velocity, 0.05);
    // The initialising frame became the first clone and the filter goes on with the next ones.
    EXPECT_EQ(f.stats().frames_processed, 1u);
    const size_t before = f.stats().frames_processed;
    for (size_t j = i + 1; j < moving.frames.size(); ++j) {
      const double tau = moving.frames[j].t_cam;
      while (k < moving.imu.size() && moving.imu[k].t <= tau + 0.01) f.feedImu(moving.imu[k++]);
      EXPECT_TRUE(f.feedFrame(moving.frames[j].t_cam, moving.frames[j].obs));
    }
    EXPECT_EQ(f.stats().frames_processed, before + (moving.frames.size() - i - 1));
  }
  {
    // Static mode on the moving start never initialises; it says why.
    msckf::MsckfOptions mo;
    mo.initializer.mode = msckf::InitMode::kStatic;
    msckf::Msckf f(mo, moving.rig);
    size_t k = 0;
    EXPECT_EQ(feedUntilInitialised(f, moving, &k), -1);
    EXPECT_NE(f.lastInitFailure().find("static: "), std::string::npos) << f.lastInitFailure();
    EXPECT_EQ(f.lastInitFailure().find("dynamic"), std::string::npos);
  }
}

// (3b) A start at constant velocity without rotation passes the IMU's at-rest test (the
// accelerometer reads -g, the gyro zero); the image check must refuse the static initialiser,
// and auto mode must then initialise dynamically with the true velocity.
TEST(MsckfInit, ConstantVelocityStartIsNotTakenForRest) {
  const World base = makeWorld(handheld(4.0, 42, true));
  const Vec3 v(0.3, -0.2, 0.05);  // m/s, in G
  const World w = makeConstantVelocityWorld(base, 4.0, v, true, 42);
  {
    msckf::MsckfOptions mo;
    mo.initializer.mode = msckf::InitMode::kStatic;
    msckf::Msckf f(mo, w.rig);
    size_t k = 0;
    EXPECT_EQ(feedUntilInitialised(f, w, &k), -1);
    EXPECT_EQ(f.lastInitFailure().rfind("static: image disparity", 0), 0u) << f.lastInitFailure();
    // The IMU alone would have accepted: with the check off the static initialiser runs and
    // starts at zero velocity (0.37 m/s off).
    mo.initializer.max_rest_disparity_px = 0.0;
    msckf::Msckf g(mo, w.rig);
    k = 0;
    ASSERT_GE(feedUntilInitialised(g, w, &k), 0) << g.lastInitFailure();
    EXPECT_EQ(g.stats().init_method, msckf::InitMethod::kStatic);
    EXPECT_NEAR((g.state().imu.v_IinG - v).norm(), v.norm(), 1e-9);
  }
  {
    msckf::Msckf f(msckf::MsckfOptions{}, w.rig);
    size_t k = 0;
    const int i = feedUntilInitialised(f, w, &k);
    ASSERT_GE(i, 0) << f.lastInitFailure();
    EXPECT_EQ(f.stats().init_method, msckf::InitMethod::kDynamic);
    InitErrors e;
    compareToTruth(w, f.state().imu, &e);
    std::printf(
        "[constant velocity] frame %d (t %.2f): dynamic, gravity %.4f deg velocity %.4f "
        "m/s\n",
        i, w.frames[i].t_cam, e.gravity_deg, e.velocity);
    EXPECT_LT(e.gravity_deg, 1.0);
    EXPECT_LT(e.velocity, 0.05);
  }
  {
    // At rest the check passes (1 px noise: ~1.8 px mean disparity) and static is used.
    const World rest = makeRestingWorld(base, 3.0, true, 42);
    msckf::Msckf f(msckf::MsckfOptions{}, rest.rig);
    size_t k = 0;
    ASSERT_GE(feedUntilInitialised(f, rest, &k), 0) << f.lastInitFailure();
    EXPECT_EQ(f.stats().init_method, msckf::InitMethod::kStatic);
  }
}

// (4) Rejections: no motion in dynamic mode, too few features, garbage input.
TEST(DynamicInit, RejectsNoMotionTooFewFeaturesAndGarbage) {
  const World moving = makeWorld(handheld(4.0, 51, false));
  {
    const World rest = makeRestingWorld(moving, 3.0, false, 51);
    msckf::MsckfOptions mo;
    mo.initializer.mode = msckf::InitMode::kDynamic;
    msckf::Msckf f(mo, rest.rig);
    size_t k = 0;
    EXPECT_EQ(feedUntilInitialised(f, rest, &k), -1);
    EXPECT_EQ(f.stats().frames_before_init, rest.frames.size());
    EXPECT_EQ(f.lastInitFailure().rfind("dynamic: too little motion", 0), 0u)
        << f.lastInitFailure();
  }
  {
    // Few features: 8 tracks per frame (stereo points < min_stereo_features = 20).
    WorldOptions wo = handheld(4.0, 52, false);
    wo.max_tracks = 8;
    const InitErrors e = dynamicInitAt(makeWorld(wo), 2.5);
    EXPECT_FALSE(e.ok);
    EXPECT_EQ(e.why.rfind("too few stereo features", 0), 0u) << e.why;
  }
  {
    // Too few frames, and an IMU stream that does not reach the frames.
    std::deque<msckf::InitFrame> frames;
    for (size_t i = 0; i < 3; ++i) frames.push_back({moving.frames[i].t_cam, moving.frames[i].obs});
    std::deque<core::ImuSample> imu(moving.imu.begin(), moving.imu.end());
    msckf::ImuState s;
    msckf::Mat15 P0;
    std::string why;
    const msckf::DynamicInitializer init;
    EXPECT_FALSE(init.initialize(imu, frames, moving.rig, &s, &P0, &why));
    EXPECT_EQ(why.rfind("too few frames", 0), 0u) << why;
    frames.clear();
    for (size_t i = 0; i < 41; ++i)  // a window's worth of frames (2 s at 20 Hz)
      frames.push_back({moving.frames[i].t_cam, moving.frames[i].obs});
    std::deque<core::ImuSample> late;
    for (const auto& m : moving.imu)
      if (m.t > frames[3].t_cam) late.push_back(m);
    EXPECT_FALSE(init.initialize(late, frames, moving.rig, &s, &P0, &why));
    EXPECT_EQ(why, "IMU data does not cover the frame window");
    // A 0.15 s dropout inside the window (core::collectImu's gap rule, kMaxImuGap = 0.1 s), and
    // the same stream with only 0.08 s missing, which is bridged.
    for (double hole : {0.15, 0.08}) {
      std::deque<core::ImuSample> holed;
      for (const auto& m : moving.imu)
        if (!(m.t > 1.0 && m.t < 1.0 + hole)) holed.push_back(m);
      const bool ok = init.initialize(holed, frames, moving.rig, &s, &P0, &why);
      if (hole > 0.1) {
        EXPECT_FALSE(ok);
        EXPECT_EQ(why, "IMU data does not cover the frame window");
      } else {
        EXPECT_TRUE(ok) << why;
      }
    }
    EXPECT_FALSE(init.initialize(imu, {}, moving.rig, &s, &P0, &why));
    std::swap(frames[2], frames[3]);
    EXPECT_FALSE(init.initialize(imu, frames, moving.rig, &s, &P0, &why));
    EXPECT_EQ(why, "frames not in time order");
  }
  {
    // Garbage: NaN / inf / far-outside pixels, wrong camera indices and times, random pixels
    // under real ids (outliers), duplicated observations. The facade must neither crash nor
    // produce a non-finite state; with 15 % outliers the dynamic initialiser still succeeds.
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    World w = moving;
    for (Frame& fr : w.frames) {
      for (size_t j = 0; j < fr.obs.size(); ++j) {
        msckf::FeatureObservation& o = fr.obs[j];
        const double r = U(rng);
        if (r < 0.15) {
          const double uv_ = U(rng), uu = U(rng);
          o.uv = core::Vec2(640 * uu, 480 * uv_);
        } else if (r < 0.17)
          o.uv.x() = NAN;
        else if (r < 0.19)
          o.uv.y() = INFINITY;
        else if (r < 0.21)
          o.uv = core::Vec2(1e12, -1e12);
        else if (r < 0.22)
          o.cam = -3;
        else if (r < 0.23)
          o.t += 0.5;
      }
      std::vector<msckf::FeatureObservation> dup(fr.obs.begin(),
                                                 fr.obs.begin() + fr.obs.size() / 10);
      fr.obs.insert(fr.obs.end(), dup.begin(), dup.end());
    }
    msckf::MsckfOptions mo;
    mo.initializer.mode = msckf::InitMode::kDynamic;
    msckf::Msckf f(mo, w.rig);
    size_t k = 0;
    const int i = feedUntilInitialised(f, w, &k);
    ASSERT_GE(i, 0) << f.lastInitFailure();
    EXPECT_EQ(f.stats().init_method, msckf::InitMethod::kDynamic);
    EXPECT_GT(f.stats().obs_dropped_invalid, 0u);
    InitErrors e;
    compareToTruth(w, f.state().imu, &e);
    std::printf("[garbage] frame %d: gravity %.4f deg velocity %.4f m/s\n", i, e.gravity_deg,
                e.velocity);
    EXPECT_LT(e.gravity_deg, 1.0);
    EXPECT_LT(e.velocity, 0.05);
    // Frames of pure garbage (every pixel random): rejected, never a crash or a NaN state.
    std::deque<msckf::InitFrame> frames;
    std::deque<core::ImuSample> imu(moving.imu.begin(), moving.imu.end());
    for (size_t fi = 0; fi < 41; ++fi) {
      msckf::InitFrame fr{moving.frames[fi].t_cam, moving.frames[fi].obs};
      for (auto& o : fr.obs) {
        const double uv_ = U(rng), uu = U(rng);
        o.uv = core::Vec2(640 * uu, 480 * uv_);
      }
      frames.push_back(fr);
    }
    msckf::ImuState s;
    msckf::Mat15 P0;
    std::string why;
    EXPECT_FALSE(msckf::DynamicInitializer().initialize(imu, frames, moving.rig, &s, &P0, &why));
    std::printf("[pure garbage] rejected: %s\n", why.c_str());
  }
}

// Options: validate() names the bad field, through the facade's prefix as well.
TEST(DynamicInit, OptionsValidateNamesTheBadField) {
  msckf::MsckfOptions mo;
  EXPECT_EQ(mo.validate(), "");
  mo.initializer.dynamic.min_frames = 1;
  EXPECT_EQ(mo.validate().rfind("initializer.dynamic.min_frames", 0), 0u) << mo.validate();
  mo = {};
  mo.initializer.dynamic.prior.sigma_velocity = NAN;
  EXPECT_EQ(mo.validate().rfind("initializer.dynamic.sigma_velocity", 0), 0u);
  mo = {};
  mo.initializer.dynamic.min_span = mo.initializer.dynamic.window + 0.1;
  EXPECT_EQ(mo.validate().rfind("initializer.dynamic.min_span", 0), 0u);
  mo = {};
  mo.initializer.mode = static_cast<msckf::InitMode>(7);
  EXPECT_EQ(mo.validate().rfind("initializer.mode", 0), 0u);
  EXPECT_THROW(msckf::Msckf(mo, makeRig()), std::invalid_argument);
}

// (5) Full runs from a moving start: auto init (dynamic), no ground truth anywhere in the
// filter; ATE after position + yaw alignment (roll/pitch are observable, so an initial gravity
// error stays in the result). Measured 0.034-0.041 % (2 s window), bound 0.1 %. Reference: the same
// world run from the perturbed true state (msckf_runner.h, sigma 0.29 deg / 2 cm/s; the system
// tests bound that ATE at 0.05 %): the self-initialised run must stay within 2x of it.
TEST(MsckfInit, FullRunFromMovingStartWithAutoInit) {
  for (uint64_t seed : {61, 62, 63}) {
    const World w = makeWorld(handheld(25.0, seed, true));
    msckf::Msckf f(msckf::MsckfOptions{}, w.rig);
    size_t k = 0;
    const int i0 = feedUntilInitialised(f, w, &k);
    ASSERT_GE(i0, 0) << f.lastInitFailure();
    ASSERT_EQ(f.stats().init_method, msckf::InitMethod::kDynamic);
    EXPECT_EQ(f.stats().frames_before_init, static_cast<uint64_t>(i0));
    InitErrors e0;
    compareToTruth(w, f.state().imu, &e0);
    std::vector<Vec3> est, gt;
    est.push_back(f.state().imu.p_IinG);
    gt.push_back(w.trueState(f.state().imu.t).p_IinG);
    for (size_t j = i0 + 1; j < w.frames.size(); ++j) {
      const double tau = w.frames[j].t_cam + w.rig.timeshift_cam_imu;
      while (k < w.imu.size() && w.imu[k].t <= tau + 0.01) f.feedImu(w.imu[k++]);
      ASSERT_TRUE(f.feedFrame(w.frames[j].t_cam, w.frames[j].obs)) << "frame " << j;
      est.push_back(f.state().imu.p_IinG);
      gt.push_back(w.trueState(f.state().imu.t).p_IinG);
    }
    double dist = 0.0;
    for (size_t j = 1; j < gt.size(); ++j) dist += (gt[j] - gt[j - 1]).norm();
    const eval::Alignment al = eval::alignPosYaw(est, gt);
    double se = 0.0;
    for (size_t j = 0; j < est.size(); ++j) se += (al.apply(est[j]) - gt[j]).squaredNorm();
    const double ate = std::sqrt(se / est.size());
    InitErrors e;
    compareToTruth(w, f.state().imu, &e);
    std::printf(
        "[full run seed %llu] init at frame %d (t %.2f; gravity %.3f deg, velocity %.4f "
        "m/s), %zu frames, %.2f m: ATE posyaw %.4f m (%.4f %%); final gravity %.4f deg "
        "velocity %.4f m/s\n",
        static_cast<unsigned long long>(seed), i0, w.frames[i0].t_cam, e0.gravity_deg, e0.velocity,
        est.size(), dist, ate, 100.0 * ate / dist, e.gravity_deg, e.velocity);
    if (seed == 61) {
      // Reference on one world only (runtime under the sanitizers): measured 0.034 % there, and
      // 0.029 / 0.040 % on seeds 62 / 63 (README).
      const RunResult ref = runMsckf(w, msckf::MsckfOptions{}, RunOptions{});
      std::printf("  from the perturbed true state: ATE %.4f m (%.4f %%)\n", ref.ate,
                  100.0 * ref.ate / ref.distance);
      EXPECT_LT(ate, 2.0 * ref.ate);
    }
    EXPECT_GT(dist, 15.0);
    EXPECT_LT(ate, 0.001 * dist);  // 0.1 % of the distance
    EXPECT_LT(e.gravity_deg, 0.5);
    EXPECT_EQ(f.stats().divergences, 0u);
  }
}

// Same input, same result (RANSAC has a fixed seed).
TEST(DynamicInit, Deterministic) {
  const World w = makeWorld(handheld(3.0, 71, true));
  const InitErrors a = dynamicInitAt(w, 2.5), b = dynamicInitAt(w, 2.5);
  ASSERT_TRUE(a.ok && b.ok);
  ASSERT_EQ(a.report.T_ItoW.size(), b.report.T_ItoW.size());
  for (size_t i = 0; i < a.report.T_ItoW.size(); ++i) {
    EXPECT_EQ(a.report.T_ItoW[i].p, b.report.T_ItoW[i].p);
    EXPECT_EQ(a.report.v_IinW[i], b.report.v_IinW[i]);
  }
  EXPECT_EQ(a.report.g_W, b.report.g_W);
}

TEST(MsckfInit, ImuBufferStaysBoundedWhileInitialisationFails) {
  // Dynamic mode on a resting rig never initialises; 60 s of 200 Hz IMU must not pile up (the
  // initialisers look back one window, propagation keeps buffer_keep behind the state).
  msckf::MsckfOptions mo;
  mo.initializer.mode = msckf::InitMode::kDynamic;
  core::RigCalibration rig = test::makeRig();
  msckf::Msckf f(mo, rig);
  for (int k = 0; k <= 60 * 200; ++k) {
    const double t = k / 200.0;
    ASSERT_TRUE(f.feedImu({t, Vec3::Zero(), Vec3(0.0, 0.0, rig.imu.gravity_magnitude)}));
    if (k % 10 == 0 && t > 0.0) {
      EXPECT_FALSE(f.feedFrame(t - rig.timeshift_cam_imu, {}));
    }
  }
  EXPECT_FALSE(f.initialized());
  EXPECT_EQ(f.stats().frames_before_init, 1200u);
  // Window 2 s + 0.1 s margin + buffer_keep 1 s behind the newest frame, plus the 50 ms of
  // samples after it: about 3.15 s = 630 samples.
  EXPECT_LE(f.imuBufferSize(), 640u);
  EXPECT_GE(f.imuBufferSize(), 600u);
}
