// Se3Spline: analytic derivatives, continuity, construction, rigid placement and fitting.
#include "simulator/motion/se3_spline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "simulator/motion/portable_rng.h"
#include "tests/sim_motion/motion_test_util.h"
#include "tests/test_util.h"

namespace esvio::sim {
namespace {

using core::Mat3;
using core::Pose;
using core::Vec3;

// Random, fairly aggressive control polygon: 0.3 rad and ~0.2 m between control points at
// dt = 0.1 s (up to ~3 rad/s, ~2 m/s).
Se3Spline randomSpline(std::uint64_t seed, std::size_t n = 24, double t_start = 1.5,
                       double dt = 0.1) {
  PortableRng rng(seed);
  std::vector<Pose> poses;
  Mat3 R = core::expSO3(Vec3(rng.normal(), rng.normal(), rng.normal()));
  Vec3 p(rng.normal(), rng.normal(), rng.normal());
  for (std::size_t k = 0; k < n; ++k) {
    poses.emplace_back(R, p);
    const double a = rng.normal(), b = rng.normal(), c = rng.normal();
    R = R * core::expSO3(0.3 / std::sqrt(3.0) * Vec3(a, b, c));
    const double x = rng.normal(), y = rng.normal(), z = rng.normal();
    p += 0.12 * Vec3(x, y, z);
  }
  return Se3Spline::fromControlPoses(t_start, dt, poses);
}

double rotErr(const Pose& a, const Pose& b) { return core::logSO3(a.R().transpose() * b.R()).norm(); }

TEST(Se3Spline, RangeAndArgumentChecks) {
  const Se3Spline s = randomSpline(1, 10, 2.0, 0.25);
  EXPECT_DOUBLE_EQ(s.t0(), 2.0);
  EXPECT_DOUBLE_EQ(s.t1(), 2.0 + 7 * 0.25);
  EXPECT_EQ(s.numControlPoints(), 10u);
  EXPECT_NO_THROW(s.pose(s.t0()));
  EXPECT_NO_THROW(s.pose(s.t1()));
  EXPECT_THROW(s.pose(s.t0() - 1e-3), std::out_of_range);
  EXPECT_THROW(s.pose(s.t1() + 1e-3), std::out_of_range);
  EXPECT_THROW(Se3Spline().pose(0.0), std::logic_error);
  std::vector<Pose> three(3);
  EXPECT_THROW(Se3Spline::fromControlPoses(0.0, 0.1, three), std::invalid_argument);
  std::vector<Pose> four(4);
  EXPECT_THROW(Se3Spline::fromControlPoses(0.0, 0.0, four), std::invalid_argument);
  four[2].p.x() = std::nan("");
  try {
    Se3Spline::fromControlPoses(0.0, 0.1, four);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("poses[2]"), std::string::npos) << e.what();
  }
}

// Fourth-order central differences (exact for the cubic position polynomial of a segment), with
// t kept inside a segment so that no stencil straddles a knot (the third derivative jumps there).
template <typename F>
Vec3 d1(const F& f, double t, double h) {
  const Vec3 a = f(t + 2 * h), b = f(t + h), c = f(t - h), d = f(t - 2 * h);
  return (-a + 8.0 * b - 8.0 * c + d) / (12.0 * h);
}
template <typename F>
Vec3 d2(const F& f, double t, double h) {
  const Vec3 a = f(t + 2 * h), b = f(t + h), m = f(t), c = f(t - h), d = f(t - 2 * h);
  return (-a + 16.0 * b - 30.0 * m + 16.0 * c - d) / (12.0 * h * h);
}

TEST(Se3Spline, DerivativesMatchCentralDifferences) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const Se3Spline s = randomSpline(seed);
    PortableRng rng(100 + seed);
    double max_ev = 0, max_ea = 0, max_ew = 0, max_eal = 0, max_eal2 = 0;
    for (int n = 0; n < 200; ++n) {
      const double seg = std::floor(rng.uniform(0.0, s.numControlPoints() - 3.0));
      const double t = s.t0() + (seg + rng.uniform(0.05, 0.95)) * s.dtKnot();
      const Kinematics k = s.evaluate(t);
      const double h = 1e-3, h1 = 2.5e-4;  // d2 needs the larger step (roundoff / h^2)
      auto pos = [&](double tt) { return Vec3(s.pose(tt).p); };
      // Body rotation relative to R(t): phi(tau) = Log(R(t)^T R(t + tau)), phi(0) = 0;
      // w(t) = phi'(0) and, since d/dtau Jr(phi) phi' = phi'' - 1/2 phi' x phi' at 0,
      // alpha(t) = phi''(0).
      const Mat3 Rt = s.pose(t).R();
      auto phi = [&](double tt) { return Vec3(core::logSO3(Rt.transpose() * s.pose(tt).R())); };
      auto w = [&](double tt) { return Vec3(s.angularVelocity(tt)); };
      const Vec3 v_fd = d1(pos, t, h1), a_fd = d2(pos, t, h);
      const Vec3 w_fd = d1(phi, t, h1), alpha_fd = d2(phi, t, h), alpha_fd2 = d1(w, t, h1);
      max_ev = std::max(max_ev, (k.v_IinG - v_fd).norm());
      max_ea = std::max(max_ea, (k.a_IinG - a_fd).norm());
      max_ew = std::max(max_ew, (k.w_IinI - w_fd).norm());
      max_eal = std::max(max_eal, (k.alpha_IinI - alpha_fd).norm());
      max_eal2 = std::max(max_eal2, (k.alpha_IinI - alpha_fd2).norm());
      // the separate accessors agree with evaluate()
      EXPECT_EQ(s.velocity(t), k.v_IinG);
      EXPECT_EQ(s.acceleration(t), k.a_IinG);
      EXPECT_EQ(s.angularVelocity(t), k.w_IinI);
      EXPECT_EQ(s.angularAcceleration(t), k.alpha_IinI);
      EXPECT_EQ(s.position(t), k.T_ItoG.p);
    }
    std::printf("seed %d: max |dv| %.1e  |da| %.1e  |dw| %.1e  |dalpha| %.1e (from pose) "
                "%.1e (from w)\n",
                static_cast<int>(seed), max_ev, max_ea, max_ew, max_eal, max_eal2);
    // Rates here are up to ~3 rad/s, ~2 m/s, ~30 rad/s^2.
    EXPECT_LT(max_ev, 1e-10);
    EXPECT_LT(max_ea, 1e-7);
    EXPECT_LT(max_ew, 1e-9);
    EXPECT_LT(max_eal, 1e-6);
    EXPECT_LT(max_eal2, 1e-8);
  }
}

TEST(Se3Spline, C2ContinuousAcrossKnots) {
  const Se3Spline s = randomSpline(7);
  const double eps = 1e-10;
  double max_jump_jerk = 0.0;
  for (std::size_t k = 1; k + 3 < s.numControlPoints(); ++k) {
    const double tk = s.t0() + static_cast<double>(k) * s.dtKnot();
    const Kinematics a = s.evaluate(tk - eps), b = s.evaluate(tk + eps);
    EXPECT_LT((a.T_ItoG.p - b.T_ItoG.p).norm(), 1e-8);
    EXPECT_LT(rotErr(a.T_ItoG, b.T_ItoG), 1e-8);
    EXPECT_LT((a.v_IinG - b.v_IinG).norm(), 1e-7);
    EXPECT_LT((a.a_IinG - b.a_IinG).norm(), 1e-6);
    EXPECT_LT((a.w_IinI - b.w_IinI).norm(), 1e-7);
    EXPECT_LT((a.alpha_IinI - b.alpha_IinI).norm(), 1e-6);
    // ... while the third derivative does jump (the test would notice a wrong segment choice).
    const double h = 1e-4;
    const Vec3 jerk_l = (s.acceleration(tk - eps) - s.acceleration(tk - h)) / h;
    const Vec3 jerk_r = (s.acceleration(tk + h) - s.acceleration(tk + eps)) / h;
    max_jump_jerk = std::max(max_jump_jerk, (jerk_l - jerk_r).norm());
  }
  EXPECT_GT(max_jump_jerk, 1.0);
}

TEST(Se3Spline, FromControlPosesInterpolationSanity) {
  const double dt = 0.2;
  // Constant control poses: constant pose, zero rates.
  const Pose T(core::expQuat(Vec3(0.3, -0.2, 1.0)), Vec3(1, 2, 3));
  const Se3Spline c = Se3Spline::fromControlPoses(0.0, dt, std::vector<Pose>(6, T));
  for (double t : {0.0, 0.13, 0.4, 0.6}) {
    const Kinematics k = c.evaluate(t);
    EXPECT_LT((k.T_ItoG.p - T.p).norm(), 1e-14);
    EXPECT_LT(rotErr(k.T_ItoG, T), 1e-14);
    EXPECT_LT(k.v_IinG.norm() + k.a_IinG.norm() + k.w_IinI.norm() + k.alpha_IinI.norm(), 1e-12);
  }
  // Equally spaced positions and a constant rotation increment: constant velocity and constant
  // body angular velocity, reproduced exactly; the spline passes through the control points
  // at their centre times t0 + (k-1) dt.
  const Vec3 v(1.0, -0.5, 0.25), phi(0.1, 0.2, -0.15);
  const Mat3 R0 = core::expSO3(Vec3(0.5, 0.1, -0.3));
  std::vector<Pose> poses;
  for (int k = 0; k < 8; ++k)
    poses.emplace_back(Mat3(R0 * core::expSO3(k * phi)), Vec3(Vec3(0.1, 0.2, 0.3) + k * dt * v));
  const Se3Spline s = Se3Spline::fromControlPoses(10.0, dt, poses);
  for (int k = 1; k <= 6; ++k) {
    const double tk = 10.0 + (k - 1) * dt;
    const Kinematics kin = s.evaluate(tk);
    EXPECT_LT((kin.T_ItoG.p - poses[k].p).norm(), 1e-12) << k;
    EXPECT_LT(rotErr(kin.T_ItoG, poses[k]), 1e-12) << k;
    EXPECT_LT((kin.v_IinG - v).norm(), 1e-12);
    EXPECT_LT(kin.a_IinG.norm(), 1e-10);
    EXPECT_LT((kin.w_IinI - phi / dt).norm(), 1e-12);
    EXPECT_LT(kin.alpha_IinI.norm(), 1e-10);
  }
  // General control points: at a knot the position is (c_i + 4 c_{i+1} + c_{i+2}) / 6.
  const Se3Spline r = randomSpline(3, 8, 0.0, 0.1);
  const auto cp = r.controlPoses();
  const Vec3 expect = (cp[2].p + 4.0 * cp[3].p + cp[4].p) / 6.0;
  EXPECT_LT((r.position(0.2) - expect).norm(), 1e-12);
}

TEST(Se3Spline, TransformedIsExactRigidPlacement) {
  const Se3Spline s = randomSpline(11);
  const Pose T_GtoW(core::expQuat(Vec3(0.4, -1.2, 2.0)), Vec3(10.0, -3.0, 0.5));
  const double shift = 100.25;
  const Se3Spline w = s.transformed(T_GtoW, shift);
  EXPECT_DOUBLE_EQ(w.t0(), s.t0() + shift);
  EXPECT_NEAR(w.t1(), s.t1() + shift, 1e-12);
  for (double f : {0.0, 0.17, 0.5, 0.93, 1.0}) {
    const double t = s.t0() + f * (s.t1() - s.t0());
    const Kinematics a = s.evaluate(t), b = w.evaluate(t + shift);
    const Pose expect = T_GtoW * a.T_ItoG;
    EXPECT_LT((b.T_ItoG.p - expect.p).norm(), 1e-9);
    EXPECT_LT(rotErr(b.T_ItoG, expect), 1e-9);
    EXPECT_LT((b.v_IinG - T_GtoW.q * a.v_IinG).norm(), 1e-9);
    EXPECT_LT((b.a_IinG - T_GtoW.q * a.a_IinG).norm(), 1e-8);
    EXPECT_LT((b.w_IinI - a.w_IinI).norm(), 1e-9);
    EXPECT_LT((b.alpha_IinI - a.alpha_IinI).norm(), 1e-8);
  }
}

TEST(Se3Spline, SampleCoversRange) {
  const Se3Spline s = randomSpline(5, 13, 0.0, 0.1);  // [0, 1.0]
  const core::Trajectory tr = s.sample(200.0);
  ASSERT_EQ(tr.size(), 201u);
  EXPECT_DOUBLE_EQ(tr.front().t, 0.0);
  EXPECT_NEAR(tr.back().t, 1.0, 1e-12);
}

// Max pose error of `fit` against `truth` on a dense grid over the common range.
void compare(const Se3Spline& truth, const Se3Spline& fit, double* max_p, double* max_r,
             double* rms_p = nullptr) {
  *max_p = *max_r = 0.0;
  double sum = 0.0;
  const double a = std::max(truth.t0(), fit.t0()), b = std::min(truth.t1(), fit.t1());
  for (int n = 0; n <= 1000; ++n) {
    const double t = a + (b - a) * n / 1000.0;
    const Pose p = truth.pose(t), q = fit.pose(t);
    *max_p = std::max(*max_p, (p.p - q.p).norm());
    *max_r = std::max(*max_r, rotErr(p, q));
    sum += (p.p - q.p).squaredNorm();
  }
  if (rms_p) *rms_p = std::sqrt(sum / 1001.0);
}

TEST(Se3Spline, FitRecoversKnownSpline) {
  const Se3Spline truth = randomSpline(21, 30, 5.0, 0.1);
  const core::Trajectory samples = truth.sample(200.0);
  SplineFitReport rep;
  const Se3Spline fit = Se3Spline::fit(samples, 0.1, 0.0, &rep);
  EXPECT_EQ(fit.numControlPoints(), truth.numControlPoints());
  EXPECT_NEAR(fit.dtKnot(), 0.1, 1e-12);
  EXPECT_TRUE(rep.rotation_converged);
  double max_p, max_r;
  compare(truth, fit, &max_p, &max_r);
  std::printf("known spline: max pose error %.2e m, %.2e rad; %d LM iterations\n", max_p, max_r,
              rep.rotation_iterations);
  EXPECT_LT(max_p, 1e-6);
  EXPECT_LT(max_r, 1e-6);
  EXPECT_LT(rep.rms_position, 1e-7);
}

TEST(Se3Spline, FitIrregularNoisySamples) {
  // Irregular times (2..8 ms apart), 1 mm / 1 mrad white noise: the fit must average the noise.
  const Se3Spline truth = randomSpline(22, 40, 0.0, 0.1);
  PortableRng rng(5);
  core::Trajectory samples;
  for (double t = truth.t0(); t <= truth.t1(); t += rng.uniform(0.002, 0.008)) {
    Pose T = truth.pose(t);
    const double a = rng.normal(), b = rng.normal(), c = rng.normal();
    const double x = rng.normal(), y = rng.normal(), z = rng.normal();
    T = Pose(Mat3(T.R() * core::expSO3(1e-3 * Vec3(a, b, c))), Vec3(T.p + 1e-3 * Vec3(x, y, z)));
    samples.push_back({t, T});
  }
  SplineFitReport rep;
  const Se3Spline fit = Se3Spline::fit(samples, 0.1, 0.0, &rep);
  double max_p, max_r, rms_p;
  compare(truth, fit, &max_p, &max_r, &rms_p);
  std::printf("noisy irregular: residual rms %.2e m %.2e rad; truth error rms %.2e max %.2e m, "
              "max %.2e rad\n", rep.rms_position, rep.rms_rotation, rms_p, max_p, max_r);
  // Residual ~ noise (sqrt(3) mm); error to the truth well below the noise.
  EXPECT_NEAR(rep.rms_position, std::sqrt(3.0) * 1e-3, 0.2e-3);
  EXPECT_LT(rms_p, 0.6e-3);
  EXPECT_LT(max_p, 2.5e-3);  // worst at the ends, where only one side constrains the spline
  EXPECT_LT(max_r, 2.5e-3);
}

TEST(Se3Spline, FitRejectsBadInput) {
  core::Trajectory tr(5);
  for (int k = 0; k < 5; ++k) tr[k].t = 0.1 * k;
  tr[3].t = tr[2].t;
  try {
    Se3Spline::fit(tr, 0.1, 0.0);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("samples[3].t"), std::string::npos) << e.what();
  }
  tr[3].t = 0.3;
  EXPECT_THROW(Se3Spline::fit(tr, -1.0, 0.0), std::invalid_argument);
  EXPECT_THROW(Se3Spline::fit(tr, 0.1, -1.0), std::invalid_argument);
  EXPECT_THROW(Se3Spline::fit(core::Trajectory(1), 0.1, 0.0), std::invalid_argument);
  // Knot intervals without samples and no smoothing: under-determined, reported, no crash.
  core::Trajectory sparse = {tr.front(), tr.back()};
  EXPECT_THROW(Se3Spline::fit(sparse, 0.01, 0.0), std::invalid_argument);
  EXPECT_NO_THROW(Se3Spline::fit(sparse, 0.01, 1.0));
}

// Real recordings: fit residual RMS bounds (the values are printed for the report).
struct RealCase {
  const char* file;
  double dt_knot, smoothing, max_rms_p, max_rms_r;
};

TEST(Se3Spline, FitRealTrajectories) {
  if (!test::haveSharedData()) GTEST_SKIP() << "no ../shared/data";
  const RealCase cases[] = {
      {"rpg_stereo_bin.tum", 0.05, 1e-3, 3e-3, 5e-3},
      {"rpg_stereo_boxes.tum", 0.05, 1e-3, 3e-3, 5e-3},
      {"rpg_stereo_desk.tum", 0.05, 1e-3, 3e-3, 5e-3},
      {"rpg_stereo_monitor.tum", 0.05, 1e-3, 3e-3, 5e-3},
      // poster_6dof has fast shaking (several rad/s): finer knots
      {"ijrr_poster_6dof.csv", 0.02, 1e-3, 2e-3, 1e-2},
      {"dsec_zurich_city_04.tum", 0.5, 1e-3, 0.2, 0.02},
  };
  int fitted = 0;
  for (const auto& c : cases) {
    const auto path = test::sharedData() / "trajectories" / c.file;
    if (!std::filesystem::exists(path)) continue;
    const core::Trajectory tr = test::readTrajectorySimple(path.string());
    ASSERT_GT(tr.size(), 100u) << c.file;
    SplineFitReport rep;
    const Se3Spline s = Se3Spline::fit(tr, c.dt_knot, c.smoothing, &rep);
    std::printf("%-26s %5zu samples, %4zu ctrl, dt %.3f s: pos rms %.2e max %.2e m, "
                "rot rms %.2e max %.2e rad, %d it%s\n",
                c.file, rep.num_samples, rep.num_control_points, rep.dt_knot, rep.rms_position,
                rep.max_position, rep.rms_rotation, rep.max_rotation, rep.rotation_iterations,
                rep.rotation_converged ? "" : " (not converged)");
    EXPECT_LT(rep.rms_position, c.max_rms_p) << c.file;
    EXPECT_LT(rep.rms_rotation, c.max_rms_r) << c.file;
    EXPECT_TRUE(rep.rotation_converged) << c.file;
    EXPECT_DOUBLE_EQ(s.t0(), tr.front().t);
    EXPECT_NEAR(s.t1(), tr.back().t, 1e-6);
    ++fitted;
  }
  if (fitted == 0) GTEST_SKIP() << "no trajectory files";
}

}  // namespace
}  // namespace esvio::sim
