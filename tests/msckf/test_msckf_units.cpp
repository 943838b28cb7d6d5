// Unit tests of the MSCKF building blocks: chi-square table, propagation Jacobian and noise,
// clone augmentation / marginalisation, measurement Jacobians, triangulation, nullspace
// projection, keyframe policy, static initialiser.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>

#include "estimator/msckf/chi_square.h"
#include "estimator/msckf/initializer.h"
#include "estimator/msckf/keyframe_policy.h"
#include "estimator/msckf/measurement.h"
#include "estimator/msckf/propagator.h"
#include "estimator/msckf/triangulator.h"
#include "estimator/msckf/updater_msckf.h"
#include "tests/msckf/synthetic_world.h"

using namespace esvio;
using namespace esvio::msckf;
using core::ImuSample;

namespace {

Vec3 rnd(std::mt19937& g, double s) {
  std::uniform_real_distribution<double> u(-1, 1);
  // Draws in named locals, last argument first: the order gcc evaluated the former
  // Vec3(u(g), u(g), u(g)) in (argument order is unspecified: clang goes left to right),
  // so the data stay gcc's on every compiler.
  const double z = u(g), y = u(g), x = u(g);
  return s * Vec3(x, y, z);
}

ImuState randomImu(std::mt19937& g) {
  ImuState x;
  x.q_ItoG = core::expQuat(rnd(g, 2.0));
  x.p_IinG = rnd(g, 3.0);
  x.v_IinG = rnd(g, 2.0);
  x.bg = rnd(g, 0.02);
  x.ba = rnd(g, 0.2);
  return x;
}

Eigen::MatrixXd randomSpd(std::mt19937& g, int n, double scale) {
  std::normal_distribution<double> N(0, 1);
  Eigen::MatrixXd A(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A(i, j) = N(g);
  return scale * (A * A.transpose() / n + 0.1 * Eigen::MatrixXd::Identity(n, n));
}

}  // namespace

TEST(ChiSquare, QuantilesMatchReferenceValues) {
  // Reference 95 % quantiles; even dof verified independently with the closed form
  // P(m, y) = 1 - e^-y sum_{j<m} y^j / j! in 50-digit decimal arithmetic.
  const std::pair<int, double> ref[] = {{1, 3.841458820694124},    {2, 5.991464547107979},
                                        {3, 7.814727903251178},    {4, 9.487729036781154},
                                        {10, 18.307038053275146},  {50, 67.504806549541200},
                                        {100, 124.342113404004082}};
  ChiSquareTable table(0.95, 200);
  for (const auto& [k, q] : ref) {
    EXPECT_NEAR(table(k), q, 1e-9 * q) << "dof " << k;
    EXPECT_NEAR(chiSquareCdf(q, k), 0.95, 1e-12) << "dof " << k;
  }
  // Beyond the table: computed on the fly, still consistent with the CDF.
  EXPECT_NEAR(chiSquareCdf(table(700), 700), 0.95, 1e-10);
  EXPECT_NEAR(chiSquareQuantile(0.5, 2), 2.0 * std::log(2.0), 1e-12);
}

TEST(Propagator, PhiMatchesFiniteDifferencesOfTheMeanStep) {
  std::mt19937 g(3);
  for (int trial = 0; trial < 20; ++trial) {
    const ImuState x = randomImu(g);
    ImuSample m0{0.0, rnd(g, 2.0), Vec3(0, 0, 9.81) + rnd(g, 3.0)};
    ImuSample m1{0.005, m0.w + rnd(g, 0.3), m0.a + rnd(g, 0.5)};
    if (trial % 2) m1.t = 0.05;  // long step: rotation coupling terms matter
    Mat15 Phi;
    const ImuState y = Propagator::step(x, m0, m1, 9.81, nullptr, &Phi, nullptr);
    const double eps = 1e-6;
    Mat15 Phi_fd;
    for (int i = 0; i < 15; ++i) {
      Vec15 d = Vec15::Zero();
      d(i) = eps;
      const ImuState yp = Propagator::step(x.boxplus(d), m0, m1, 9.81, nullptr, nullptr, nullptr);
      const ImuState ym = Propagator::step(x.boxplus(-d), m0, m1, 9.81, nullptr, nullptr, nullptr);
      Phi_fd.col(i) = (imuBoxminus(yp, y) - imuBoxminus(ym, y)) / (2 * eps);
    }
    EXPECT_LT((Phi - Phi_fd).cwiseAbs().maxCoeff(), 1e-7) << "trial " << trial;
  }
}

TEST(Propagator, DiscreteNoiseMatchesMonteCarlo) {
  // Propagate 1 s of a rotating, accelerating motion with noisy measurements many times from the
  // same start; the sample covariance of the end state must match P = sum Phi Q Phi^T.
  core::ImuNoise noise;
  noise.gyroscope_noise_density = 2e-3;
  noise.accelerometer_noise_density = 2e-2;
  noise.gyroscope_random_walk = 1e-3;
  noise.accelerometer_random_walk = 1e-2;
  const double rate = 200.0;
  std::vector<ImuSample> ideal;
  for (int k = 0; k <= 200; ++k) {
    const double t = k / rate;
    ideal.push_back({t, Vec3(0.3 * std::sin(t), 0.5, -0.2 * std::cos(2 * t)),
                     Vec3(0.5 * std::cos(3 * t), 0.2, 9.81 + 0.3 * std::sin(t))});
  }
  ImuState x0;
  PropagatorOptions po;
  po.noise = noise;
  Propagator prop(po);
  for (const auto& m : ideal) prop.feedImu(m);
  State s(StateOptions{}, test::makeRig(), x0, Mat15::Zero());
  ASSERT_TRUE(prop.propagateTo(s, 1.0));
  const ImuState ref = s.imu;

  std::mt19937 g(5);
  std::normal_distribution<double> N(0, 1);
  const int runs = 1500;
  Eigen::Matrix<double, 15, Eigen::Dynamic> E(15, runs);
  for (int r = 0; r < runs; ++r) {
    ImuState x = x0;
    Vec3 bg = Vec3::Zero(), ba = Vec3::Zero();
    for (size_t k = 1; k < ideal.size(); ++k) {
      const double dt = ideal[k].t - ideal[k - 1].t;
      // Same noise on both ends of the step (the model's piecewise-constant noise).
      const double wz = N(g), wy = N(g), wx = N(g);
      const Vec3 nw = noise.gyroscope_noise_density / std::sqrt(dt) * Vec3(wx, wy, wz);
      const double az = N(g), ay = N(g), ax = N(g);
      const Vec3 na = noise.accelerometer_noise_density / std::sqrt(dt) * Vec3(ax, ay, az);
      ImuSample a = ideal[k - 1], b = ideal[k];
      a.w += nw + bg;
      b.w += nw + bg;
      a.a += na + ba;
      b.a += na + ba;
      x = Propagator::step(x, a, b, 9.81, nullptr, nullptr, nullptr);
      const double gz = N(g), gy = N(g), gx = N(g);
      bg += noise.gyroscope_random_walk * std::sqrt(dt) * Vec3(gx, gy, gz);
      const double bz = N(g), by = N(g), bx = N(g);
      ba += noise.accelerometer_random_walk * std::sqrt(dt) * Vec3(bx, by, bz);
    }
    // The estimator's biases stay 0; the true ones walked: error = -(true - est) convention.
    x.bg = -bg;
    x.ba = -ba;
    E.col(r) = imuBoxminus(x, ref);
  }
  const Mat15 C = E * E.transpose() / runs;
  for (int i = 0; i < 15; ++i) {
    const double rel = C(i, i) / s.P(i, i);
    EXPECT_GT(rel, 0.85) << "diag " << i;
    EXPECT_LT(rel, 1.15) << "diag " << i;
  }
}

TEST(Propagator, MeanMatchesGroundTruthAndRejectsBadSamples) {
  test::WorldOptions wo;
  wo.imu_noise = false;
  wo.duration = 5.0;
  wo.num_points = 10;
  const test::World w = test::makeWorld(wo);
  Propagator prop;
  for (const auto& m : w.imu) ASSERT_TRUE(prop.feedImu(m));
  EXPECT_FALSE(prop.feedImu(w.imu[10]));  // out of order
  EXPECT_FALSE(prop.feedImu({w.imu.back().t + 1, Vec3(NAN, 0, 0), Vec3::Zero()}));
  const double t0 = w.imu.front().t + 0.0013, t1 = t0 + 4.0;  // off-sample start/end times
  ImuState x;
  ASSERT_TRUE(prop.predictMean(w.trueState(t0), t1, &x));
  const ImuState gt = w.trueState(t1);
  // Trapezoidal rule at 200 Hz over 4 s of hand-held motion.
  EXPECT_LT((x.p_IinG - gt.p_IinG).norm(), 5e-3);
  EXPECT_LT((x.v_IinG - gt.v_IinG).norm(), 2e-3);
  EXPECT_LT(core::logSO3(gt.R_ItoG().transpose() * x.R_ItoG()).norm(), 2e-4);
  // Propagating in two pieces gives the same result as one.
  State s(StateOptions{}, w.rig, w.trueState(t0), Mat15::Identity() * 1e-4);
  State s2 = s;
  Propagator prop2 = prop;  // propagateTo prunes the buffer behind the state time
  ASSERT_TRUE(prop.propagateTo(s, t1));
  prop = prop2;
  ASSERT_TRUE(prop.propagateTo(s2, t0 + 1.234));
  ASSERT_TRUE(prop.propagateTo(s2, t1));
  // (Not bit-equal: the split adds an interpolated sample, i.e. a different trapezoid partition.)
  EXPECT_LT(imuBoxminus(s.imu, s2.imu).norm(), 1e-6);
  EXPECT_LT((s.P - s2.P).norm(), 1e-6 * s.P.norm());
  EXPECT_FALSE(prop.propagateTo(s2, t1 + 10.0));  // beyond the data
}

TEST(Propagator, FejKeepsTheYawNullspaceAfterAnUpdate) {
  // After an update moved the estimate away from its first estimate, the FEJ transition must
  // still map the unobservable yaw direction of the first estimate onto that of the propagated
  // state: Phi N(x_fej) = N(x_1) with N(x) = [R^T e_z; -[p]x e_z; -[v]x e_z; 0; 0]. Checked
  // through P: start from P = N N^T (no process noise worth mentioning) and compare.
  test::WorldOptions wo;
  wo.imu_noise = false;
  wo.duration = 3.0;
  wo.num_points = 10;
  const test::World w = test::makeWorld(wo);
  PropagatorOptions po;
  po.noise.gyroscope_noise_density = po.noise.accelerometer_noise_density = 1e-12;
  po.noise.gyroscope_random_walk = po.noise.accelerometer_random_walk = 1e-12;
  auto N = [](const ImuState& x) {
    Vec15 n = Vec15::Zero();
    const Vec3 ez(0, 0, 1);
    n.segment<3>(0) = x.R_ItoG().transpose() * ez;
    n.segment<3>(3) = -core::skew(x.p_IinG) * ez;
    n.segment<3>(6) = -core::skew(x.v_IinG) * ez;
    return n;
  };
  const double t0 = w.imu.front().t + 0.5, t1 = t0 + 0.05;
  double err[2] = {0, 0};
  for (const bool fej : {true, false}) {
    Propagator prop(po);
    for (const auto& m : w.imu) ASSERT_TRUE(prop.feedImu(m));
    StateOptions so;
    so.fej = fej;
    State s(so, w.rig, w.trueState(t0), Mat15::Identity());
    // An "update" moved the estimate: 0.05 rad, 0.2 m, 0.3 m/s away from the first estimate.
    const ImuState x_fej = s.imu;
    Vec15 dx = Vec15::Zero();
    dx.segment<3>(0) = Vec3(0.03, -0.02, 0.05);
    dx.segment<3>(3) = Vec3(0.2, -0.1, 0.05);
    dx.segment<3>(6) = Vec3(0.3, 0.1, -0.2);
    s.imu = s.imu.boxplus(dx);
    const Vec15 n0 = N(x_fej);
    s.P = n0 * n0.transpose();
    ASSERT_TRUE(prop.propagateTo(s, t1));
    const Vec15 n1 = N(s.imu);
    err[fej ? 0 : 1] = (s.P.block<15, 15>(0, 0) - n1 * n1.transpose()).norm() / n1.squaredNorm();
  }
  EXPECT_LT(err[0], 1e-9);
  EXPECT_GT(err[1], 1e-3);  // the standard Jacobian at the updated estimate does not
}

TEST(State, CloneTimeOffsetJacobianMatchesFiniteDifferences) {
  test::WorldOptions wo;
  wo.imu_noise = false;
  wo.duration = 3.0;
  wo.num_points = 10;
  const test::World w = test::makeWorld(wo);
  Propagator prop;
  for (const auto& m : w.imu) prop.feedImu(m);
  const double t0 = w.imu.front().t + 0.5, tc = t0 + 1.0;
  StateOptions so;
  so.calib_time_offset = true;
  State s(so, w.rig, w.trueState(t0), Mat15::Identity() * 1e-4,
          CalibrationPriorStds{.sigma_time_offset = 1e-3});
  Vec3 w_hat;
  ASSERT_TRUE(prop.propagateTo(s, tc, &w_hat));
  ASSERT_TRUE(s.augmentClone(tc, w_hat));
  // Finite differences of the clone pose w.r.t. the time at which it is taken.
  const double eps = 1e-4;
  ImuState xp, xm;
  ASSERT_TRUE(prop.predictMean(w.trueState(t0), tc + eps, &xp));
  ASSERT_TRUE(prop.predictMean(w.trueState(t0), tc - eps, &xm));
  Eigen::Matrix<double, 6, 1> fd;
  fd.head<3>() = core::logSO3(xm.R_ItoG().transpose() * xp.R_ItoG()) / (2 * eps);
  fd.tail<3>() = (xp.p_IinG - xm.p_IinG) / (2 * eps);
  Eigen::Matrix<double, 6, 1> J;
  J << w_hat, s.imu.v_IinG;
  // (1e-4: the discrete model's last step averages the rate over the step.)
  EXPECT_LT((J - fd).norm(), 1e-4 * fd.norm());
  // And the covariance carries exactly that Jacobian: P(clone, dt) = J P(dt, dt) + P(imu, dt).
  const int oc = s.clones.at(tc).block.offset, ot = s.time_offset.offset;
  Eigen::Matrix<double, 6, 1> expect;
  expect.head<3>() = s.P.block<3, 1>(0, ot) + w_hat * s.P(ot, ot);
  expect.tail<3>() = s.P.block<3, 1>(3, ot) + s.imu.v_IinG * s.P(ot, ot);
  EXPECT_LT((s.P.block<6, 1>(oc, ot) - expect).norm(), 1e-15);
}

TEST(State, MarginalizeRemovesRowsAndShiftsOffsets) {
  std::mt19937 g(11);
  StateOptions so;
  so.calib_extrinsics = so.calib_intrinsics = so.calib_time_offset = true;
  State s(so, test::makeRig(), randomImu(g), Mat15::Identity() * 0.01,
          CalibrationPriorStds{.sigma_ext_rot = 0.01,
                               .sigma_ext_pos = 0.01,
                               .sigma_focal_center = 1,
                               .sigma_distortion = 0.01,
                               .sigma_time_offset = 0.001});
  for (int k = 0; k < 4; ++k) {
    s.imu.p_IinG += Vec3(0.1, 0, 0);
    ASSERT_TRUE(s.augmentClone(k * 0.1, Vec3(0.1, 0.2, 0.3)));
  }
  EXPECT_FALSE(s.augmentClone(0.1, Vec3::Zero()));
  ASSERT_TRUE(s.addMapPoint(7, Vec3(1, 2, 3), Eigen::MatrixXd(), Eigen::Matrix3d::Identity()));
  EXPECT_EQ(s.dim(), 15 + 2 * 14 + 1 + 4 * 6 + 3);
  s.P = randomSpd(g, s.dim(), 1.0);
  const Eigen::MatrixXd P0 = s.P;
  const int o = s.clones.at(0.1).block.offset;
  const int o2 = s.clones.at(0.2).block.offset;
  const int omp = s.map_points.at(7).block.offset;
  ASSERT_TRUE(s.marginalizeClone(0.1));
  EXPECT_EQ(s.dim(), P0.rows() - 6);
  EXPECT_EQ(s.clones.at(0.2).block.offset, o2 - 6);
  EXPECT_EQ(s.map_points.at(7).block.offset, omp - 6);
  std::vector<int> keep;
  for (int i = 0; i < P0.rows(); ++i)
    if (i < o || i >= o + 6) keep.push_back(i);
  EXPECT_EQ((s.P - P0(keep, keep)).norm(), 0.0);
  // Every remaining block tiles [0, dim) without gaps.
  std::vector<int> cover(s.dim(), 0);
  s.forEachBlock([&](const Block& b) {
    for (int k = 0; k < b.dim; ++k) ++cover[b.offset + k];
  });
  for (int c : cover) EXPECT_EQ(c, 1);
  EXPECT_TRUE(s.marginalizeMapPoint(7));
  EXPECT_FALSE(s.marginalizeClone(0.1));
}

TEST(Measurement, JacobiansMatchFiniteDifferences) {
  std::mt19937 g(21);
  StateOptions so;
  so.calib_extrinsics = so.calib_intrinsics = true;
  for (int trial = 0; trial < 10; ++trial) {
    State s(so, test::makeRig(), randomImu(g), Mat15::Identity(),
            CalibrationPriorStds{.sigma_ext_rot = 1,
                                 .sigma_ext_pos = 1,
                                 .sigma_focal_center = 1,
                                 .sigma_distortion = 1});
    s.imu.q_ItoG = core::expQuat(rnd(g, 1.0));
    ASSERT_TRUE(s.augmentClone(1.0, Vec3::Zero()));
    const int cam = trial % 2;
    const Pose T_CtoG = s.clones.at(1.0).T_ItoG * s.cam[cam].T_CtoI;
    const Vec3 p_FinG = T_CtoG * Vec3(0.4 * (trial - 5) / 5.0, 0.3, 3.0 + trial);
    core::Vec2 uv;
    ProjectionJacobians J;
    ASSERT_TRUE(projectFeature(s.clones.at(1.0).T_ItoG, s.cam[cam], p_FinG, &uv, &J));
    auto proj = [&](const State& st, const Vec3& pf) {
      core::Vec2 u;
      EXPECT_TRUE(projectFeature(st.clones.at(1.0).T_ItoG, st.cam[cam], pf, &u));
      return u;
    };
    const double eps = 1e-6;
    auto fdBlock = [&](const Block& b) {
      Eigen::MatrixXd H(2, b.dim);
      for (int k = 0; k < b.dim; ++k) {
        Eigen::VectorXd d = Eigen::VectorXd::Zero(s.dim());
        d(b.offset + k) = eps;
        State sp = s, sm = s;
        sp.boxplus(d);
        sm.boxplus(-d);
        H.col(k) = (proj(sp, p_FinG) - proj(sm, p_FinG)) / (2 * eps);
      }
      return H;
    };
    const double tol = 1e-5 * 320;
    EXPECT_LT((fdBlock(s.clones.at(1.0).block) - J.H_clone).cwiseAbs().maxCoeff(), tol);
    EXPECT_LT((fdBlock(s.cam[cam].extrinsics) - J.H_ext).cwiseAbs().maxCoeff(), tol);
    EXPECT_LT((fdBlock(s.cam[cam].intrinsics) - J.H_intr).cwiseAbs().maxCoeff(), tol);
    Eigen::Matrix<double, 2, 3> Hf;
    for (int k = 0; k < 3; ++k) {
      Vec3 d = Vec3::Zero();
      d(k) = eps;
      Hf.col(k) = (proj(s, p_FinG + d) - proj(s, p_FinG - d)) / (2 * eps);
    }
    EXPECT_LT((Hf - J.H_f).cwiseAbs().maxCoeff(), tol);
  }
}

namespace {
// A window of clones looking at a feature, observed without noise by both cameras.
struct Scene {
  State s;
  FeatureTrack f;
  Vec3 p_FinG;
};
const CalibrationPriorStds kSceneCalibStds{.sigma_ext_rot = 1e-3,
                                           .sigma_ext_pos = 1e-3,
                                           .sigma_focal_center = 0.5,
                                           .sigma_distortion = 1e-3};

Scene makeScene(int clones, double spacing, const Vec3& p_FinG, bool calib = false) {
  StateOptions so;
  so.calib_extrinsics = so.calib_intrinsics = calib;
  Scene sc{State(so, test::makeRig(), ImuState{}, Mat15::Identity() * 1e-4, kSceneCalibStds),
           FeatureTrack{}, p_FinG};
  sc.f.id = 1;
  for (int k = 0; k < clones; ++k) {
    sc.s.imu.p_IinG = Vec3(0, spacing * k, 0.05 * k);
    sc.s.imu.q_ItoG = core::expQuat(Vec3(0.01 * k, -0.02 * k, 0.03 * k));
    const Vec3 w(0.1, -0.2, 0.1);
    sc.s.augmentClone(k * 0.1, w);
    for (int c = 0; c < 2; ++c) {
      core::Vec2 uv;
      if (projectFeature(sc.s.clones.at(k * 0.1).T_ItoG, sc.s.cam[c], p_FinG, &uv)) {
        sc.f.obs[k * 0.1].uv[c] = uv;
        sc.f.obs[k * 0.1].has[c] = true;
      }
    }
  }
  return sc;
}
}  // namespace

TEST(Triangulator, RecoversExactPointAndRejectsBadGeometry) {
  Triangulator tri;
  for (double depth : {1.0, 4.0, 15.0}) {
    Scene sc = makeScene(5, 0.1, Vec3(depth, 0.3, -0.2));
    Vec3 p;
    ASSERT_EQ(tri.triangulate(sc.s, sc.f, &p), TriangulationResult::kOk) << depth;
    EXPECT_LT((p - sc.p_FinG).norm(), 1e-7 * depth) << depth;
  }
  {  // One corrupted observation: large reprojection error.
    Scene sc = makeScene(5, 0.1, Vec3(4.0, 0.3, -0.2));
    sc.f.obs.begin()->second.uv[0] += core::Vec2(30, -20);
    Vec3 p;
    EXPECT_EQ(tri.triangulate(sc.s, sc.f, &p), TriangulationResult::kLargeReprojection);
  }
  {  // Rays that meet behind the cameras: right camera sees the point further right.
    Scene sc = makeScene(1, 0.0, Vec3(4.0, 0.3, -0.2));
    StereoUv& o = sc.f.obs.begin()->second;
    o.uv[1] = o.uv[0] + core::Vec2(20.0, 0.0);
    Vec3 p;
    const TriangulationResult r = tri.triangulate(sc.s, sc.f, &p);
    EXPECT_TRUE(r == TriangulationResult::kBadDepth || r == TriangulationResult::kIllConditioned)
        << toString(r);
  }
  {  // A single camera observation, and a far point seen by one camera from a tiny baseline.
    Scene sc = makeScene(1, 0.0, Vec3(4.0, 0.3, -0.2));
    sc.f.obs.begin()->second.has[1] = false;
    Vec3 p;
    EXPECT_EQ(tri.triangulate(sc.s, sc.f, &p), TriangulationResult::kTooFewObservations);
    Scene far = makeScene(3, 0.001, Vec3(60.0, 0.3, -0.2));
    for (auto& [t, o] : far.f.obs) o.has[1] = false;
    EXPECT_EQ(tri.triangulate(far.s, far.f, &p), TriangulationResult::kLowParallax);
  }
}

TEST(UpdaterMsckf, NullspaceProjectionRemovesTheFeature) {
  Scene sc = makeScene(6, 0.15, Vec3(3.0, 0.5, 0.2), /*calib=*/true);
  UpdaterMsckf up;
  FeatureSystem sys;
  ASSERT_TRUE(up.linearize(sc.s, sc.f, sc.p_FinG, &sys));
  EXPECT_LT(sys.r.norm(), 1e-9);  // exact observations at the true point
  // Append H_f as extra state columns: after projection those columns must vanish.
  FeatureSystem aug = sys;
  aug.H_x.conservativeResize(Eigen::NoChange, sys.H_x.cols() + 3);
  aug.H_x.rightCols<3>() = sys.H_f;
  ASSERT_TRUE(UpdaterMsckf::nullspaceProject(&aug));
  EXPECT_EQ(aug.r.size(), sys.r.size() - 3);
  EXPECT_LT(aug.H_x.rightCols<3>().norm(), 1e-10 * sys.H_f.norm());
  // The projected residual does not depend on where the feature is taken to be (to first order):
  // shifting the linearisation point by 1 cm changes the raw residual by pixels, the projected
  // one only at second order.
  FeatureSystem a = sys, b;
  ASSERT_TRUE(up.linearize(sc.s, sc.f, sc.p_FinG + Vec3(0.01, -0.01, 0.01), &b));
  const double raw_change = (b.r - a.r).norm();
  ASSERT_TRUE(UpdaterMsckf::nullspaceProject(&a));
  // Project b's residual with a's nullspace (same H_f up to second order).
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(sys.H_f);
  const Eigen::VectorXd rb = (qr.householderQ().adjoint() * b.r).tail(b.r.size() - 3);
  EXPECT_GT(raw_change, 1.0);
  EXPECT_LT((rb - a.r).norm(), 0.02 * raw_change);
}

TEST(UpdaterMsckf, UpdateCorrectsClonesAndGatesOutliers) {
  // Perturb the clone positions of a well-observed window; an update with several features must
  // move them towards the truth and keep P symmetric positive definite; an outlier feature must
  // fail the chi-square gate.
  std::mt19937 g(4);
  Scene sc = makeScene(6, 0.2, Vec3(3.0, 0.5, 0.2));
  FeatureDatabase db;
  std::vector<uint64_t> ids;
  const State truth = sc.s;
  for (int i = 0; i < 30; ++i) {
    // Close points (1.5-2.5 m): the stereo baseline fixes the scale of the window well.
    const Vec3 pf(1.5 + (i % 10) * 0.1, -0.8 + 0.08 * i, 0.5 * std::sin(i));
    for (const auto& [t, c] : truth.clones)
      for (int cam = 0; cam < 2; ++cam) {
        core::Vec2 uv;
        if (projectFeature(c.T_ItoG, truth.cam[cam], pf, &uv))
          db.add(FeatureObservation{static_cast<uint64_t>(i + 1), cam, uv, t});
      }
    ids.push_back(i + 1);
  }
  // Outlier: a track whose pixels jump around by tens of pixels.
  for (const auto& [t, c] : truth.clones) {
    core::Vec2 uv;
    projectFeature(c.T_ItoG, truth.cam[0], Vec3(3.5, 0.2, 0.1), &uv);
    db.add(FeatureObservation{100, 0, uv + rnd(g, 8.0).head<2>(), t});
    projectFeature(c.T_ItoG, truth.cam[1], Vec3(3.5, 0.2, 0.1), &uv);
    db.add(FeatureObservation{100, 1, uv, t});
  }
  ids.push_back(100);
  State s = truth;
  s.P = Eigen::MatrixXd::Identity(s.dim(), s.dim()) * 1e-4;
  Eigen::VectorXd dx = Eigen::VectorXd::Zero(s.dim());
  for (const auto& [t, c] : s.clones) {
    // 0.01 rad, 2 cm errors with a matching prior.
    s.P.block<3, 3>(c.block.offset + 3, c.block.offset + 3) *= 4.0;
    if (t > 0) {
      dx.segment<3>(c.block.offset) = rnd(g, 0.01);
      dx.segment<3>(c.block.offset + 3) = rnd(g, 0.02);
    }
  }
  s.boxplus(dx);
  UpdaterOptions uo;
  uo.triangulator.max_reproj_px = 10.0;  // let the outlier reach the gate
  UpdaterMsckf up(uo);
  {  // The outlier alone is gated out (the state is untouched).
    State s1 = s;
    const UpdateStats st1 = up.update(s1, db, {100});
    EXPECT_EQ(st1.used, 0);
    EXPECT_EQ(st1.rejected_chi2 + st1.rejected_triangulation, 1);
    EXPECT_EQ((s1.P - s.P).norm(), 0.0);
  }
  std::vector<uint64_t> attempted;
  const UpdateStats st = up.update(s, db, ids, &attempted);
  EXPECT_EQ(st.candidates, 31);
  EXPECT_EQ(attempted.size(), 31u);
  // Consistent features fail a 95 % gate 5 % of the time (1.5 of 30 expected).
  EXPECT_GE(st.used, 26);
  EXPECT_EQ(st.used + st.rejected_chi2 + st.rejected_triangulation, 31);
  // Window-only measurements do not fix the global pose (gauge): compare after rigid alignment.
  std::vector<Vec3> est, gt, before;
  for (const auto& [t, c] : s.clones) {
    est.push_back(c.T_ItoG.p);
    gt.push_back(truth.clones.at(t).T_ItoG.p);
    before.push_back(gt.back() + dx.segment<3>(c.block.offset + 3));
  }
  const double err_before = test::ateRmse(before, gt), err_after = test::ateRmse(est, gt);
  EXPECT_LT(err_after, 0.2 * err_before) << err_before << " -> " << err_after;
  EXPECT_LT((s.P - s.P.transpose()).norm(), 1e-15 * s.P.norm());
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(s.P).eigenvalues().minCoeff(), 0.0);
}

TEST(UpdaterMsckf, InformationCompressionEqualsQr) {
  // The default update accumulates the normal equations per feature; it must equal the explicit
  // nullspace + stacked-QR update (same gate decisions, same state, same covariance) with and
  // without calibration blocks, including a feature seen by one camera only in some clones.
  for (const bool calib : {false, true}) {
    std::mt19937 g(11);
    Scene sc = makeScene(8, 0.15, Vec3(3.0, 0.5, 0.2), calib);
    FeatureDatabase db;
    std::vector<uint64_t> ids;
    for (int i = 0; i < 25; ++i) {
      const Vec3 pf(2.0 + (i % 7) * 0.3, -1.0 + 0.09 * i, 0.6 * std::cos(i));
      for (const auto& [t, c] : sc.s.clones)
        for (int cam = 0; cam < 2; ++cam) {
          if (i % 5 == 0 && cam == 1 && t > 0.3) continue;  // right camera lost
          core::Vec2 uv;
          if (projectFeature(c.T_ItoG, sc.s.cam[cam], pf, &uv))
            db.add(FeatureObservation{static_cast<uint64_t>(i + 1), cam, uv + rnd(g, 1.0).head<2>(),
                                      t});
        }
      ids.push_back(i + 1);
    }
    // A well-conditioned, correlated prior over the whole state.
    Eigen::MatrixXd A = Eigen::MatrixXd::Random(sc.s.dim(), sc.s.dim()) * 1e-3;
    sc.s.P = A * A.transpose() + Eigen::MatrixXd::Identity(sc.s.dim(), sc.s.dim()) * 1e-4;
    UpdaterOptions qo;
    qo.compression = Compression::kQr;
    State s_info = sc.s, s_qr = sc.s;
    const UpdateStats a = UpdaterMsckf().update(s_info, db, ids);
    const UpdateStats b = UpdaterMsckf(qo).update(s_qr, db, ids);
    ASSERT_GE(a.used, 20) << calib;
    EXPECT_EQ(a.used, b.used);
    EXPECT_EQ(a.rejected_chi2, b.rejected_chi2);
    EXPECT_EQ(a.rows, b.rows);
    EXPECT_LT((s_info.P - s_qr.P).norm(), 1e-9 * sc.s.P.norm()) << calib;
    for (const auto& [t, c] : s_info.clones) {
      const Pose& q = s_qr.clones.at(t).T_ItoG;
      EXPECT_LT((c.T_ItoG.p - q.p).norm(), 1e-10) << calib;
      EXPECT_LT(core::logSO3(c.T_ItoG.R().transpose() * q.R()).norm(), 1e-10) << calib;
    }
    EXPECT_LT((s_info.cam[0].T_CtoI.p - s_qr.cam[0].T_CtoI.p).norm(), 1e-10);
    EXPECT_LT((s_info.cam[1].model.intrinsics() - s_qr.cam[1].model.intrinsics()).norm(), 1e-8);
    // Two threads for the per-feature work: bit-identical to one.
    UpdaterOptions to;
    to.threads = 2;
    State s_mt = sc.s;
    const UpdateStats c2 = UpdaterMsckf(to).update(s_mt, db, ids);
    EXPECT_EQ(c2.used, a.used);
    EXPECT_EQ((s_mt.P - s_info.P).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ((s_mt.clones.rbegin()->second.T_ItoG.p - s_info.clones.rbegin()->second.T_ItoG.p)
                  .cwiseAbs()
                  .maxCoeff(),
              0.0);
  }
}

TEST(UpdaterMsckf, BlockGateEqualsDenseGateAndProjectedDefinition) {
  // The block-structured gate statistic (split prior, 3-row reduction of stereo pairs without
  // calibration) must equal the dense reference and the definition r_n^T (N^T S N)^-1 r_n with
  // N from the Householder nullspace projection, on random correlated priors, with and without
  // calibration blocks, FEJ, and clones where only one camera sees the feature.
  std::mt19937 g(21);
  std::normal_distribution<double> N(0, 1);
  int checked = 0;
  for (int trial = 0; trial < 12; ++trial) {
    const bool calib = trial % 2 == 1;
    Scene sc = makeScene(5 + trial % 4, 0.12, Vec3(3.0, 0.4, 0.1), calib);
    if (trial % 3 == 2) {  // FEJ: Jacobians at a first estimate a little off the current pose
      StateOptions so;
      so.calib_extrinsics = so.calib_intrinsics = calib;
      so.fej = true;
      State s2(so, test::makeRig(), ImuState{}, Mat15::Identity() * 1e-4, kSceneCalibStds);
      s2.clones = sc.s.clones;
      s2.P = sc.s.P;
      for (auto& [t, c] : s2.clones) c.T_ItoG_fej.p += rnd(g, 0.01);
      sc.s = s2;
    }
    sc.s.P = randomSpd(g, sc.s.dim(), 1e-4);
    UpdaterOptions uo;
    uo.pixel_sigma = 0.5 + 0.25 * (trial % 3);
    UpdaterMsckf up(uo);
    for (int i = 0; i < 6; ++i) {
      const Vec3 pf(2.0 + 0.5 * i, -0.6 + 0.25 * i, 0.4 * std::sin(i + trial));
      FeatureTrack f;
      f.id = i + 1;
      int k = 0;
      for (const auto& [t, c] : sc.s.clones) {
        for (int cam = 0; cam < 2; ++cam) {
          if ((i + k) % 4 == 1 && cam == 1) continue;  // right camera lost in some clones
          if (i == 5 && k == 0) continue;              // not seen from the first clone
          core::Vec2 uv;
          if (!projectFeature(c.T_ItoG, sc.s.cam[cam], pf, &uv)) continue;
          const double nv = N(g), nu = N(g);
          f.obs[t].uv[cam] = uv + 1.5 * core::Vec2(nu, nv);
          f.obs[t].has[cam] = true;
        }
        ++k;
      }
      const Vec3 p_lin = pf + rnd(g, 0.02);
      double g_block = 0, g_dense = 0;
      int d_block = 0, d_dense = 0;
      ASSERT_TRUE(up.gateStatistic(sc.s, f, p_lin, GateMethod::kBlock, &g_block, &d_block));
      ASSERT_TRUE(up.gateStatistic(sc.s, f, p_lin, GateMethod::kDense, &g_dense, &d_dense));
      // Definition: explicit nullspace projection, S over the feature's blocks.
      FeatureSystem sys;
      ASSERT_TRUE(up.linearize(sc.s, f, p_lin, &sys));
      ASSERT_TRUE(UpdaterMsckf::nullspaceProject(&sys));
      std::vector<int> cols;
      for (const Block& b : sys.blocks)
        for (int j = 0; j < b.dim; ++j) cols.push_back(b.offset + j);
      Eigen::MatrixXd S = sys.H_x * sc.s.P(cols, cols) * sys.H_x.transpose();
      S.diagonal().array() += uo.pixel_sigma * uo.pixel_sigma;
      const double g_def = sys.r.dot(S.ldlt().solve(sys.r));
      EXPECT_EQ(d_block, d_dense);
      EXPECT_EQ(d_block, static_cast<int>(sys.r.size()));
      EXPECT_GT(g_def, 1.0);  // noisy pixels: the statistic is far from round-off level
      EXPECT_NEAR(g_block, g_dense, 1e-9 * g_dense) << "trial " << trial << " feature " << i;
      EXPECT_NEAR(g_block, g_def, 1e-9 * g_def) << "trial " << trial << " feature " << i;
      ++checked;
    }
  }
  EXPECT_EQ(checked, 72);
}

TEST(KeyframePolicy, ParallaxThreshold) {
  KeyframePolicy kp;
  std::map<uint64_t, core::Vec2> a, b, c;
  for (uint64_t i = 0; i < 20; ++i) {
    a[i] = core::Vec2(10.0 * i, 5.0);
    b[i] = a[i] + core::Vec2(12.0, 9.0);   // 15 px
    c[i] = a[i] + core::Vec2(20.0, 15.0);  // 25 px
  }
  EXPECT_TRUE(kp.isKeyframe(a));  // no keyframe yet
  kp.setKeyframe(a);
  int shared = 0;
  EXPECT_NEAR(kp.parallax(b, &shared), 15.0, 1e-12);
  EXPECT_EQ(shared, 20);
  EXPECT_FALSE(kp.isKeyframe(b));
  EXPECT_TRUE(kp.isKeyframe(c));
  std::map<uint64_t, core::Vec2> few{{1, a[1]}, {2, a[2]}};
  EXPECT_TRUE(kp.isKeyframe(few));  // too few shared features to judge
  EXPECT_TRUE(kp.isKeyframe({}));
}

TEST(StaticInitializer, GravityAndGyroBiasFromRest) {
  std::mt19937 g(8);
  std::normal_distribution<double> N(0, 1);
  const core::ImuNoise noise;
  const double rate = 200.0;
  const Quat q_true = core::expQuat(Vec3(0.2, -0.3, 1.0));
  const Vec3 bg(0.003, -0.002, 0.004);
  std::deque<ImuSample> buf;
  for (int k = 0; k < 400; ++k) {
    ImuSample m;
    m.t = k / rate;
    const double az = N(g), ay = N(g), ax = N(g);
    m.a = q_true.conjugate() * Vec3(0, 0, 9.81) +
          noise.accelerometer_noise_density * std::sqrt(rate) * Vec3(ax, ay, az);
    const double wz = N(g), wy = N(g), wx = N(g);
    m.w = bg + noise.gyroscope_noise_density * std::sqrt(rate) * Vec3(wx, wy, wz);
    buf.push_back(m);
  }
  StaticInitializer init;
  ImuState x;
  Mat15 P0;
  std::string why;
  ASSERT_TRUE(init.initialize(buf, 1.9, 9.81, &x, &P0, &why)) << why;
  // Gravity direction (roll/pitch) recovered; yaw is free.
  const Vec3 up_true = q_true.conjugate() * Vec3::UnitZ();
  const Vec3 up_est = x.q_ItoG.conjugate() * Vec3::UnitZ();
  EXPECT_LT(std::acos(std::min(1.0, up_true.dot(up_est))), 1e-3);
  EXPECT_LT((x.bg - bg).norm(), 1e-3);
  EXPECT_EQ(x.t, 1.9);
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Mat15>(P0).eigenvalues().minCoeff(), 0.0);
  // Moving: a 1 m/s^2 oscillation is detected.
  for (auto& m : buf) m.a.x() += std::sin(10 * m.t);
  EXPECT_FALSE(init.initialize(buf, 1.9, 9.81, &x, &P0, &why));
  EXPECT_EQ(why, "accelerometer not at rest");
  EXPECT_FALSE(init.initialize(buf, 0.5, 9.81, &x, &P0, &why));  // window not filled
}

// Prior stds are named fields (issue 17: they were positional doubles defaulting to 0).
TEST(PriorStds, ValidateNamesTheFieldAndThePriorsUseEveryStd) {
  PriorStds p;
  EXPECT_EQ(p.validate(), "");
  p.sigma_bg = 0.0;
  EXPECT_EQ(p.validate(), "sigma_bg: must be > 0");
  p.sigma_bg = 0.005;
  p.sigma_tilt = NAN;
  EXPECT_EQ(p.validate(), "sigma_tilt: must be > 0");
  p = PriorStds{.sigma_tilt = 0.1,
                .sigma_yaw = 0.2,
                .sigma_position = 0.3,
                .sigma_velocity = 0.4,
                .sigma_bg = 0.5,
                .sigma_ba = 0.6};
  const Mat15 P0 = gravityAlignedPrior(Mat3::Identity(), p);
  const double expect[15] = {0.01, 0.01, 0.04, 0.09, 0.09, 0.09, 0.16, 0.16,
                             0.16, 0.25, 0.25, 0.25, 0.36, 0.36, 0.36};
  for (int i = 0; i < 15; ++i) EXPECT_DOUBLE_EQ(P0(i, i), expect[i]) << i;
  EXPECT_EQ((P0 - Mat15(P0.diagonal().asDiagonal())).norm(), 0.0);

  CalibrationPriorStds c;
  EXPECT_EQ(c.validate(), "");
  c.sigma_time_offset = -1.0;
  EXPECT_EQ(c.validate(), "sigma_time_offset: must be > 0");
  c = CalibrationPriorStds{.sigma_ext_rot = 0.1,
                           .sigma_ext_pos = 0.2,
                           .sigma_focal_center = 3.0,
                           .sigma_distortion = 0.4,
                           .sigma_time_offset = 0.5};
  StateOptions so;
  so.calib_extrinsics = so.calib_intrinsics = so.calib_time_offset = true;
  const State s(so, test::makeRig(), ImuState{}, Mat15::Identity(), c);
  for (int i = 0; i < 2; ++i) {
    const int e = s.cam[i].extrinsics.offset, k = s.cam[i].intrinsics.offset;
    EXPECT_DOUBLE_EQ(s.P(e, e), 0.01);
    EXPECT_DOUBLE_EQ(s.P(e + 5, e + 5), 0.04);
    EXPECT_DOUBLE_EQ(s.P(k, k), 9.0);
    EXPECT_DOUBLE_EQ(s.P(k + 7, k + 7), 0.16);
  }
  EXPECT_DOUBLE_EQ(s.P(s.time_offset.offset, s.time_offset.offset), 0.25);
  // The default calibration prior is not zero (the old positional defaults were).
  const State d(so, test::makeRig(), ImuState{}, Mat15::Identity());
  EXPECT_DOUBLE_EQ(d.P(d.time_offset.offset, d.time_offset.offset), 1e-4);
}
