// Sensor faults inside the filter: an IMU gap is not integrated across (the filter resets and
// initialises again from the following frames), a broken covariance is reported as a
// divergence and reset instead of being clamped, and the estimate after recovery is sound.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "tests/msckf/msckf_runner.h"

using namespace esvio;
using namespace esvio::test;

TEST(MsckfFaults, ImuGapResetsAndTheFilterRecovers) {
  World w = makeWorld(handheld(14.0, 5));
  const double t_gap = w.t_begin + 5.0, gap = 0.5;
  std::vector<core::ImuSample> imu;
  for (const core::ImuSample& m : w.imu)
    if (m.t < t_gap || m.t > t_gap + gap) imu.push_back(m);
  ASSERT_LT(imu.size(), w.imu.size());
  msckf::Msckf filter(msckf::MsckfOptions{}, w.rig);
  filter.initialize(w.trueState(w.t_begin + 0.1), msckf::Mat15::Identity() * 1e-8);
  size_t k = 0;
  std::vector<Vec3> est, gt;
  double t_reinit = -1.0;
  for (const Frame& f : w.frames) {
    while (k < imu.size() && imu[k].t <= f.t_cam + 0.01) filter.feedImu(imu[k++]);
    if (f.t_cam < w.t_begin + 0.15) continue;
    const bool ok = filter.feedFrame(f.t_cam, f.obs);
    const msckf::State& s = filter.state();
    if (filter.initialized()) {
      ASSERT_TRUE(s.imu.p_IinG.allFinite()) << f.t_cam;
      ASSERT_TRUE(s.P.allFinite()) << f.t_cam;
    }
    if (ok && f.t_cam > t_gap + gap) {
      if (t_reinit < 0) t_reinit = f.t_cam;
      est.push_back(s.imu.p_IinG);
      gt.push_back(w.traj.pose(s.imu.t).p);
    }
  }
  const msckf::MsckfStats& st = filter.stats();
  std::printf(
      "gap %.1f s at %.1f s: gaps %llu resets %llu (%s); initialised again %.2f s after "
      "the gap (%s)\n",
      gap, t_gap - w.t_begin, static_cast<unsigned long long>(st.imu_gaps),
      static_cast<unsigned long long>(st.resets), st.last_fault.c_str(), t_reinit - (t_gap + gap),
      msckf::toString(st.init_method));
  EXPECT_EQ(st.imu_gaps, 1u);
  EXPECT_EQ(st.resets, 1u);
  EXPECT_EQ(st.divergences, 0u);
  EXPECT_NE(st.last_fault.find("IMU gap of 0.5"), std::string::npos) << st.last_fault;
  // The dynamic initialiser needs its 2 s window of frames after the gap.
  ASSERT_GT(t_reinit, 0.0) << "never initialised again";
  EXPECT_LT(t_reinit - (t_gap + gap), 3.0);
  // After recovery: its own frame (aligned separately), hand-held accuracy.
  double dist = 0.0;
  for (size_t i = 1; i < gt.size(); ++i) dist += (gt[i] - gt[i - 1]).norm();
  const double ate = ateRmse(est, gt);
  std::printf("after recovery: %zu poses, %.1f m, ATE %.4f m (%.3f %%)\n", est.size(), dist, ate,
              100 * ate / dist);
  EXPECT_GT(dist, 4.0);
  EXPECT_LT(ate, 0.005 * dist);  // 0.5 % of the distance (measured value printed above)
}

TEST(MsckfFaults, PropagatorRefusesToIntegrateAcrossAGap) {
  msckf::PropagatorOptions po;
  msckf::Propagator p(po);
  for (int i = 0; i <= 100; ++i) {
    const double t = i < 50 ? 0.005 * i : 0.005 * i + 0.3;  // 0.305 s between samples 49 and 50
    core::ImuSample m;
    m.t = t;
    m.a = Vec3(0, 0, 9.81);
    ASSERT_TRUE(p.feedImu(m));
  }
  EXPECT_NEAR(p.largestGap(0.0, 0.2), 0.005, 1e-12);
  EXPECT_NEAR(p.largestGap(0.2, 0.6), 0.305, 1e-12);
  msckf::State s;
  s.P = Eigen::MatrixXd::Identity(15, 15) * 1e-6;
  s.imu.t = 0.1;
  EXPECT_TRUE(p.propagateTo(s, 0.2));
  EXPECT_FALSE(p.propagateTo(s, 0.6));
  EXPECT_DOUBLE_EQ(s.imu.t, 0.2);  // untouched
  // The mean-only prediction refuses the same gap, also when both ends lie inside it.
  msckf::ImuState x;
  EXPECT_TRUE(p.predictMean(s.imu, 0.24, &x));
  EXPECT_FALSE(p.predictMean(s.imu, 0.6, &x));
  msckf::ImuState in_gap = s.imu;
  in_gap.t = 0.3;
  EXPECT_FALSE(p.predictMean(in_gap, 0.35, &x));
  msckf::PropagatorOptions loose = po;
  loose.max_gap = 0.5;
  msckf::Propagator q(loose);
  for (const core::ImuSample& m : p.buffer()) q.feedImu(m);
  EXPECT_TRUE(q.predictMean(in_gap, 0.35, &x));
  EXPECT_TRUE(q.propagateTo(s, 0.6));
  po.max_gap = 0.0;
  EXPECT_NE(po.validate().find("max_gap"), std::string::npos);
}

// Copies of a filter are independent: two copies of one initialised filter (with map points and
// a 2-thread updater) run the same frames on two threads at once and end bit-identical to a run
// of the original alone. (The updater's scratch was shared by copies before: a data race.)
TEST(MsckfFaults, CopiesOfAFilterRunOnTwoThreadsWithoutSharingState) {
  const World w = makeWorld(handheld(4.0, 8));
  msckf::MsckfOptions mo;
  mo.map_points.enabled = true;
  mo.updater.threads = 2;
  msckf::Msckf base(mo, w.rig);
  base.initialize(w.trueState(w.t_begin + 0.1), msckf::Mat15::Identity() * 1e-8);
  auto run = [&](msckf::Msckf* f) {
    size_t k = 0;
    for (const Frame& fr : w.frames) {
      while (k < w.imu.size() && w.imu[k].t <= fr.t_cam + 0.01) f->feedImu(w.imu[k++]);
      if (fr.t_cam < w.t_begin + 0.15) continue;
      f->feedFrame(fr.t_cam, fr.obs);
    }
  };
  msckf::Msckf a = base, b = base;
  std::thread ta(run, &a), tb(run, &b);
  ta.join();
  tb.join();
  run(&base);
  EXPECT_GT(base.stats().updates, 50u);
  EXPECT_GT(base.mapPoints()->stats().points_used, 100u);
  for (const msckf::Msckf* f : {&a, &b}) {
    EXPECT_EQ(f->state().imu.p_IinG, base.state().imu.p_IinG);
    EXPECT_EQ(f->state().P, base.state().P);
    EXPECT_EQ(f->mapPoints()->map().size(), base.mapPoints()->map().size());
  }
}
