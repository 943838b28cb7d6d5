// ImuSynthesizer: noise-free data integrates back to the spline; noise and bias-walk statistics;
// determinism.
#include "simulator/motion/imu_synthesizer.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "simulator/motion/trajectory_generators.h"
#include "tests/sim_motion/motion_test_util.h"

namespace esvio::sim {
namespace {

using core::Vec3;

ImuSynthOptions noiseFree() {
  ImuSynthOptions o;
  o.enable_noise = false;
  o.enable_bias_walk = false;
  return o;
}

// Integrates noise-free 1 kHz samples over 10 s from the true initial state and returns the
// max position / rotation error against the spline.
void integrationError(const Se3Spline& s, double* max_p, double* max_r, double* final_p) {
  const ImuSynthesizer synth(noiseFree());
  const ImuSynthResult r = synth.synthesize(s, s.t0(), s.t0() + 10.0);
  ASSERT_EQ(r.samples.size(), 10001u);
  const Kinematics k0 = s.evaluate(s.t0());
  test::NavState x0;
  x0.q = k0.T_ItoG.q;
  x0.v = k0.v_IinG;
  x0.p = k0.T_ItoG.p;
  const auto states = test::integrateRk4(r.samples, x0, synth.options().gravity_G);
  ASSERT_EQ(states.size(), 5001u);
  *max_p = *max_r = 0.0;
  for (std::size_t m = 0; m < states.size(); ++m) {
    const core::Pose T = s.pose(r.samples[2 * m].t);
    *max_p = std::max(*max_p, (states[m].p - T.p).norm());
    *max_r = std::max(*max_r, core::logSO3(T.R().transpose() * states[m].q.toRotationMatrix()).norm());
  }
  *final_p = (states.back().p - s.pose(r.samples.back().t).p).norm();
}

TEST(ImuSynthesizer, NoiseFreeIntegratesBackToHandheldSpline) {
  HandheldOptions o;
  o.duration = 10.0;
  for (std::uint64_t seed : {1, 2}) {
    double max_p, max_r, final_p;
    integrationError(handheldTrajectory(o, seed), &max_p, &max_r, &final_p);
    std::printf("handheld seed %d: RK4 over 10 s @1 kHz: max pos err %.2e m (final %.2e), "
                "max rot err %.2e rad\n", static_cast<int>(seed), max_p, final_p, max_r);
    EXPECT_LT(max_p, 1e-6);  // brief: < 1 mm; RK4 steps align with the knots, so ~1e-10
    EXPECT_LT(max_r, 1e-6);
  }
}

TEST(ImuSynthesizer, NoiseFreeIntegratesBackToDrivingSpline) {
  DrivingOptions o;
  o.duration = 10.0;
  for (std::uint64_t seed : {1, 2}) {
    double max_p, max_r, final_p;
    integrationError(drivingTrajectory(o, seed), &max_p, &max_r, &final_p);
    std::printf("driving seed %d: RK4 over 10 s @1 kHz: max pos err %.2e m (final %.2e), "
                "max rot err %.2e rad\n", static_cast<int>(seed), max_p, final_p, max_r);
    EXPECT_LT(max_p, 1e-6);  // brief: < 1 mm; RK4 steps align with the knots, so ~1e-10
    EXPECT_LT(max_r, 1e-6);
  }
}

TEST(ImuSynthesizer, StaticReadsGravityUp) {
  const core::Pose T(core::expQuat(Vec3(0.3, -0.2, 0.7)), Vec3(1, 2, 3));
  const Se3Spline s = Se3Spline::fromControlPoses(0.0, 0.1, std::vector<core::Pose>(6, T));
  const ImuSynthesizer synth(noiseFree());
  const core::ImuSample m = synth.ideal(s, 0.2);
  EXPECT_LT((m.a - T.q.conjugate() * Vec3(0, 0, 9.81)).norm(), 1e-12);
  EXPECT_LT(m.w.norm(), 1e-12);
  const ImuSynthResult r = synth.synthesize(s);
  EXPECT_EQ(r.samples.size(), 301u);  // [0, 0.3] at 1 kHz
  EXPECT_DOUBLE_EQ(r.samples.front().t, 0.0);
  EXPECT_NEAR(r.samples.back().t, 0.3, 1e-12);
}

// Sample standard deviation of the columns of a list of 3-vectors, pooled over the axes, and
// the per-axis maximum relative deviation from `expected`.
double maxRelStdError(const std::vector<Vec3>& x, double expected) {
  double worst = 0.0;
  for (int a = 0; a < 3; ++a) {
    double mean = 0.0;
    for (const auto& v : x) mean += v[a];
    mean /= static_cast<double>(x.size());
    double var = 0.0;
    for (const auto& v : x) var += (v[a] - mean) * (v[a] - mean);
    const double sd = std::sqrt(var / static_cast<double>(x.size() - 1));
    worst = std::max(worst, std::abs(sd / expected - 1.0));
  }
  return worst;
}

TEST(ImuSynthesizer, WhiteNoiseMatchesDensity) {
  HandheldOptions h;
  h.duration = 10.0;
  const Se3Spline s = handheldTrajectory(h, 3);
  ImuSynthOptions o;
  o.enable_bias_walk = false;
  o.initial_bg = Vec3(0.01, -0.02, 0.03);
  o.initial_ba = Vec3(-0.1, 0.2, 0.05);
  o.seed = 77;
  const ImuSynthResult noisy = ImuSynthesizer(o).synthesize(s);
  const ImuSynthResult clean = ImuSynthesizer(noiseFree()).synthesize(s);
  ASSERT_EQ(noisy.samples.size(), clean.samples.size());
  std::vector<Vec3> eg, ea;
  for (std::size_t k = 0; k < noisy.samples.size(); ++k) {
    EXPECT_EQ(noisy.biases[k].bg, o.initial_bg);
    eg.push_back(noisy.samples[k].w - clean.samples[k].w - noisy.biases[k].bg);
    ea.push_back(noisy.samples[k].a - clean.samples[k].a - noisy.biases[k].ba);
  }
  const double sg = o.noise.gyroscope_noise_density * std::sqrt(o.rate);
  const double sa = o.noise.accelerometer_noise_density * std::sqrt(o.rate);
  const double rg = maxRelStdError(eg, sg), ra = maxRelStdError(ea, sa);
  std::printf("white noise (%zu samples): gyro std rel err %.3f, accel std rel err %.3f\n",
              eg.size(), rg, ra);
  EXPECT_LT(rg, 0.03);
  EXPECT_LT(ra, 0.03);
}

TEST(ImuSynthesizer, BiasRandomWalkMatchesKalibrStep) {
  HandheldOptions h;
  h.duration = 10.0;
  const Se3Spline s = handheldTrajectory(h, 4);
  ImuSynthOptions o;
  o.enable_noise = false;
  o.seed = 78;
  const ImuSynthResult r = ImuSynthesizer(o).synthesize(s);
  const ImuSynthResult clean = ImuSynthesizer(noiseFree()).synthesize(s);
  std::vector<Vec3> dg, da;
  for (std::size_t k = 0; k + 1 < r.biases.size(); ++k) {
    dg.push_back(r.biases[k + 1].bg - r.biases[k].bg);
    da.push_back(r.biases[k + 1].ba - r.biases[k].ba);
  }
  for (std::size_t k = 0; k < r.samples.size(); ++k) {  // the bias is what is added
    EXPECT_LT((r.samples[k].w - clean.samples[k].w - r.biases[k].bg).norm(), 1e-12);
    EXPECT_LT((r.samples[k].a - clean.samples[k].a - r.biases[k].ba).norm(), 1e-12);
  }
  const double dt = 1.0 / o.rate;
  const double rg = maxRelStdError(dg, o.noise.gyroscope_random_walk * std::sqrt(dt));
  const double ra = maxRelStdError(da, o.noise.accelerometer_random_walk * std::sqrt(dt));
  std::printf("bias walk (%zu steps): gyro step std rel err %.3f, accel %.3f\n", dg.size(), rg, ra);
  EXPECT_LT(rg, 0.03);
  EXPECT_LT(ra, 0.03);
  EXPECT_EQ(r.biases.front().bg, o.initial_bg);
}

TEST(ImuSynthesizer, SameSeedBitIdenticalAndStreamsIndependent) {
  const Se3Spline s = drivingTrajectory({}, 5);
  ImuSynthOptions o;
  o.seed = 123;
  const ImuSynthResult a = ImuSynthesizer(o).synthesize(s, 1.0, 3.0);
  const ImuSynthResult b = ImuSynthesizer(o).synthesize(s, 1.0, 3.0);
  ASSERT_EQ(a.samples.size(), 2001u);
  ASSERT_EQ(a.samples.size(), b.samples.size());
  for (std::size_t k = 0; k < a.samples.size(); ++k) {
    ASSERT_EQ(std::memcmp(&a.samples[k].t, &b.samples[k].t, sizeof(double)), 0);
    ASSERT_EQ(std::memcmp(a.samples[k].w.data(), b.samples[k].w.data(), 3 * sizeof(double)), 0);
    ASSERT_EQ(std::memcmp(a.samples[k].a.data(), b.samples[k].a.data(), 3 * sizeof(double)), 0);
    ASSERT_EQ(std::memcmp(a.biases[k].ba.data(), b.biases[k].ba.data(), 3 * sizeof(double)), 0);
  }
  o.seed = 124;
  const ImuSynthResult c = ImuSynthesizer(o).synthesize(s, 1.0, 3.0);
  EXPECT_NE(a.samples[10].a, c.samples[10].a);
  // Switching the white noise off leaves the bias realisation unchanged.
  o.seed = 123;
  o.enable_noise = false;
  const ImuSynthResult d = ImuSynthesizer(o).synthesize(s, 1.0, 3.0);
  EXPECT_EQ(d.biases.back().bg, a.biases.back().bg);
  EXPECT_EQ(d.biases.back().ba, a.biases.back().ba);
}

TEST(ImuSynthesizer, ValidateNamesTheBadField) {
  ImuSynthOptions o;
  EXPECT_EQ(o.validate(), "");
  o.rate = 0.0;
  EXPECT_EQ(o.validate().rfind("rate:", 0), 0u) << o.validate();
  try {
    ImuSynthesizer synth(o);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("ImuSynthOptions.rate:", 0), 0u) << e.what();
  }
  o = ImuSynthOptions{};
  o.noise.accelerometer_noise_density = -1.0;
  EXPECT_EQ(o.validate().rfind("noise.accelerometer_noise_density:", 0), 0u) << o.validate();
  o = ImuSynthOptions{};
  o.initial_ba.x() = std::nan("");
  EXPECT_EQ(o.validate().rfind("initial_ba:", 0), 0u) << o.validate();
  const Se3Spline s = drivingTrajectory({}, 1);
  EXPECT_THROW(ImuSynthesizer(ImuSynthOptions{}).synthesize(s, -1.0, 1.0), std::invalid_argument);
}

}  // namespace
}  // namespace esvio::sim
