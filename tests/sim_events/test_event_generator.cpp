#include <gtest/gtest.h>

#include <cmath>

#include "simulator/events/adaptive_sampler.h"
#include "simulator/events/event_generator.h"

using namespace esvio;
using sim::EventGenerator;
using sim::EventGeneratorOptions;

namespace {
// A smooth moving pattern: two drifting sinusoidal gratings, intensities in [0.05, 0.95].
cv::Mat gratings(int w, int h, double t) {
  cv::Mat I(h, w, CV_32FC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double a = std::sin(0.31 * x + 0.17 * y - 9.0 * t);
      const double b = std::sin(0.11 * x - 0.23 * y + 5.0 * t + 1.0);
      I.at<float>(y, x) = static_cast<float>(0.5 + 0.225 * a + 0.225 * b);
    }
  return I;
}
}  // namespace

TEST(EventGenerator, IntegratedEventsReproduceLogIntensityWithinOneThreshold) {
  EventGeneratorOptions opt;
  opt.threshold_mismatch = 0.03;
  opt.seed = 7;
  const int w = 48, h = 32;
  EventGenerator gen(w, h, opt);
  gen.reset(gratings(w, h, 0.0), 0.0);
  cv::Mat L_start = gen.logIntensity().clone();
  cv::Mat sum = cv::Mat::zeros(h, w, CV_64FC1);
  size_t total = 0;
  double worst = 0.0;  // largest excess beyond the threshold band (must be <= 0)
  for (int k = 1; k <= 200; ++k) {
    const double t = k * 1e-3;
    core::EventArray ev;
    gen.step(gratings(w, h, t), t, &ev);
    for (size_t i = 0; i < ev.size(); ++i) {
      ASSERT_GT(ev.t[i], t - 1e-3);
      ASSERT_LE(ev.t[i], t);
      if (i > 0) {
        ASSERT_GE(ev.t[i], ev.t[i - 1]);
      }
      const double C = ev.p[i] > 0 ? gen.thresholdPos().at<double>(ev.y[i], ev.x[i])
                                   : gen.thresholdNeg().at<double>(ev.y[i], ev.x[i]);
      sum.at<double>(ev.y[i], ev.x[i]) += ev.p[i] * C;
    }
    total += ev.size();
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const double recon = L_start.at<double>(y, x) + sum.at<double>(y, x);
        const double L = gen.logIntensity().at<double>(y, x);
        const double Cp = gen.thresholdPos().at<double>(y, x);
        const double Cn = gen.thresholdNeg().at<double>(y, x);
        worst = std::max(worst, std::max(L - recon - Cp, recon - Cn - L));
      }
  }
  EXPECT_GT(total, 4000u);  // the pattern really produced events (4421 with this seed)
  EXPECT_LE(worst, 1e-9);
}

TEST(EventGenerator, MovingEdgeTimestampsMatchAnalyticCrossings) {
  // 1-row sensor, a sigmoid edge moving right at v px/s: I(x, t) = a + b s((x - x0 - v t) / wd).
  const int w = 40;
  const double a = 0.1, b = 0.8, x0 = 5.0, v = 500.0, wd = 1.5, dt = 2e-4;
  auto intensity = [&](double x, double t) {
    return a + b / (1.0 + std::exp((x - x0 - v * t) / wd));  // bright behind the edge
  };
  auto frame = [&](double t) {
    cv::Mat I(1, w, CV_32FC1);
    for (int x = 0; x < w; ++x) I.at<float>(0, x) = static_cast<float>(intensity(x, t));
    return I;
  };
  EventGeneratorOptions opt;
  opt.log_eps = 1e-3;
  EventGenerator gen(w, 1, opt);
  gen.reset(frame(0.0), 0.0);
  // Float images: the generator sees log(eps + float(I)); use the same values analytically.
  std::vector<double> L0(w);
  for (int x = 0; x < w; ++x) L0[x] = std::log(opt.log_eps + frame(0.0).at<float>(0, x));
  core::EventArray all;
  const int steps = 300;  // 60 ms: the edge moves 30 px
  for (int k = 1; k <= steps; ++k) gen.step(frame(k * dt), k * dt, &all);
  const double T = steps * dt;
  std::vector<int> seen(w, 0);
  double max_err = 0.0;
  for (size_t i = 0; i < all.size(); ++i) {
    ASSERT_EQ(all.p[i], 1);  // the edge only brightens pixels
    const int x = all.x[i];
    const int n = ++seen[x];
    // n-th crossing of level L0 + n C: invert I(x, t) = exp(level) - eps for t.
    const double I_level = std::exp(L0[x] + n * opt.C_pos) - opt.log_eps;
    const double s = (I_level - a) / b;
    const double t_true = (x - x0 - wd * std::log(1.0 / s - 1.0)) / v;
    max_err = std::max(max_err, std::abs(all.t[i] - t_true));
  }
  // Exact count: the number of whole thresholds each pixel's log intensity rose by.
  int expected_total = 0;
  for (int x = 0; x < w; ++x) {
    const double L_end = std::log(opt.log_eps + frame(T).at<float>(0, x));
    const int n = static_cast<int>(std::floor((L_end - L0[x]) / opt.C_pos + 1e-12));
    EXPECT_EQ(seen[x], n) << "pixel " << x;
    expected_total += n;
  }
  EXPECT_GT(expected_total, 100);
  EXPECT_LE(max_err, dt);  // within the sampling bound
}

// The same edge rendered only every 4 px of motion: stepWarped with the (here exact) displacement
// fields times the events as well as renders every 0.1 px do with step(), and linear
// interpolation between the same sparse renders does not (the assertion on `linear_err` shows the
// scenario really needs the warp).
TEST(EventGenerator, MotionCompensatedStepTimesEdgeFromSparseRenders) {
  const int w = 40;
  const double a = 0.1, b = 0.8, x0 = 5.0, v = 500.0, wd = 1.5, dt = 8e-3;  // 4 px per render
  auto frame = [&](double t) {
    cv::Mat I(1, w, CV_32FC1);
    for (int x = 0; x < w; ++x)
      I.at<float>(0, x) = static_cast<float>(a + b / (1.0 + std::exp((x - x0 - v * t) / wd)));
    return I;
  };
  EventGeneratorOptions opt;
  opt.log_eps = 1e-3;
  const cv::Mat d(1, w, CV_32FC2, cv::Scalar(v * dt, 0.0));  // translation: d0 = d1 = v dt
  std::vector<double> L0(w);
  for (int x = 0; x < w; ++x) L0[x] = std::log(opt.log_eps + frame(0.0).at<float>(0, x));
  auto maxError = [&](bool warped, int* total) {
    EventGenerator gen(w, 1, opt);
    gen.reset(frame(0.0), 0.0);
    core::EventArray all;
    cv::Mat Lprev;
    EventGenerator::logImage(frame(0.0), opt.log_eps, &Lprev);
    for (int k = 1; k <= 7; ++k) {  // 56 ms: 28 px
      const cv::Mat I = frame(k * dt);
      cv::Mat L;
      EventGenerator::logImage(I, opt.log_eps, &L);
      if (warped)
        gen.stepWarped(Lprev, d, L, d, I, 0.1, 64, k * dt, &all);
      else
        gen.step(I, k * dt, &all);
      Lprev = L;
    }
    std::vector<int> seen(w, 0);
    double err = 0.0;
    for (size_t i = 0; i < all.size(); ++i) {
      EXPECT_EQ(all.p[i], 1);
      const int x = all.x[i];
      const int n = ++seen[x];
      const double s = (std::exp(L0[x] + n * opt.C_pos) - opt.log_eps - a) / b;
      const double t_true = (x - x0 - wd * std::log(1.0 / s - 1.0)) / v;
      err = std::max(err, std::abs(all.t[i] - t_true));
    }
    *total = static_cast<int>(all.size());
    return err;
  };
  int n_warped = 0, n_linear = 0;
  const double warped_err = maxError(true, &n_warped);
  const double linear_err = maxError(false, &n_linear);
  EXPECT_GT(n_warped, 100);
  EXPECT_EQ(n_warped, n_linear);  // same crossings, only their times differ
  EXPECT_LE(warped_err, 2e-4);    // the bound step() reaches with renders every 0.1 px
  EXPECT_GT(linear_err, 1e-3);
}

TEST(EventGenerator, LogImageMatchesStdLog) {
  cv::Mat I(1, 100001, CV_32FC1);
  for (int i = 0; i < I.cols; ++i) I.at<float>(0, i) = static_cast<float>(i * 1e-5);
  I.at<float>(0, 0) = -0.5f;  // clamped to 0
  cv::Mat L;
  EventGenerator::logImage(I, 0.02, &L);
  double worst = 0.0;
  for (int i = 0; i < I.cols; ++i)
    worst = std::max(worst, std::abs(L.at<float>(0, i) -
                                     std::log(0.02 + std::max(0.0, double(I.at<float>(0, i))))));
  EXPECT_LT(worst, 1e-6);
}

TEST(EventGenerator, RefractoryPeriodSeparatesEventsOfAPixel) {
  EventGeneratorOptions opt;
  opt.refractory_period = 3e-3;
  opt.C_pos = opt.C_neg = 0.05;
  const int w = 16, h = 16;
  EventGenerator gen(w, h, opt);
  gen.reset(gratings(w, h, 0.0), 0.0);
  core::EventArray ev;
  for (int k = 1; k <= 100; ++k) gen.step(gratings(w, h, k * 1e-3), k * 1e-3, &ev);
  std::vector<double> last(w * h, -1.0);
  for (size_t i = 0; i < ev.size(); ++i) {
    const int px = ev.y[i] * w + ev.x[i];
    if (last[px] >= 0.0) {
      ASSERT_GE(ev.t[i] - last[px], opt.refractory_period - 1e-12);
    }
    last[px] = ev.t[i];
  }
  EXPECT_GT(ev.size(), 500u);
}

TEST(EventGenerator, ThresholdMismatchHasConfiguredSpread) {
  EventGeneratorOptions opt;
  opt.threshold_mismatch = 0.03;
  EventGenerator gen(200, 100, opt);
  cv::Scalar mean, std;
  cv::meanStdDev(gen.thresholdPos(), mean, std);
  EXPECT_NEAR(mean[0], 0.2, 0.001);
  EXPECT_NEAR(std[0], 0.03, 0.0015);
}

TEST(EventGenerator, SameSeedIsBitIdenticalAndOtherSeedDiffers) {
  auto run = [](uint64_t seed) {
    EventGeneratorOptions opt;
    opt.threshold_mismatch = 0.05;
    opt.threshold_noise = 0.02;
    opt.seed = seed;
    EventGenerator gen(32, 24, opt);
    gen.reset(gratings(32, 24, 0.0), 0.0);
    core::EventArray ev;
    for (int k = 1; k <= 50; ++k) gen.step(gratings(32, 24, k * 1e-3), k * 1e-3, &ev);
    return ev;
  };
  const core::EventArray a = run(3), b = run(3), c = run(4);
  ASSERT_EQ(a.size(), b.size());
  EXPECT_EQ(a.t, b.t);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.p, b.p);
  EXPECT_NE(a.t, c.t);
}

TEST(EventGenerator, RejectsBadInput) {
  EventGeneratorOptions bad;
  bad.C_pos = -0.1;
  EXPECT_NE(bad.validate().find("C_pos"), std::string::npos);
  EXPECT_THROW(EventGenerator(10, 10, bad), std::invalid_argument);
  EventGenerator gen(10, 10, EventGeneratorOptions{});
  EXPECT_THROW(gen.reset(cv::Mat::zeros(9, 10, CV_32FC1), 0.0), std::invalid_argument);
  EXPECT_THROW(gen.reset(cv::Mat::zeros(10, 10, CV_8UC1), 0.0), std::invalid_argument);
  gen.reset(cv::Mat::ones(10, 10, CV_32FC1), 1.0);
  core::EventArray ev;
  EXPECT_THROW(gen.step(cv::Mat::ones(10, 10, CV_32FC1), 1.0, &ev), std::invalid_argument);
}

TEST(EventGenerator, LowPassDelaysAndSmoothsAStep) {
  // A step from I = 0.2 to 0.8 through a 50 Hz (at I = 1) photoreceptor: events are spread over
  // several time constants instead of all at the step.
  EventGeneratorOptions opt;
  opt.lowpass_cutoff_hz = 50.0;
  EventGenerator gen(1, 1, opt);
  gen.reset(cv::Mat(1, 1, CV_32FC1, cv::Scalar(0.2)), 0.0);
  core::EventArray ev;
  for (int k = 1; k <= 200; ++k) gen.step(cv::Mat(1, 1, CV_32FC1, cv::Scalar(0.8)), k * 1e-3, &ev);
  ASSERT_EQ(ev.size(), 6u);  // log(0.801/0.201) = 1.38 -> 6 thresholds of 0.2
  // tau = 1 / (2 pi 50 * 0.8) = 3.98 ms: the last crossing (93% of the step) comes after ~10 ms.
  EXPECT_GT(ev.t.back(), 8e-3);
  EXPECT_LT(ev.t.front(), 3e-3);
}

TEST(AdaptiveSampler, IntervalRespectsAllBounds) {
  sim::AdaptiveSamplingOptions opt;
  sim::AdaptiveSampler s(opt);
  EXPECT_DOUBLE_EQ(s.nextInterval(0.0, 0.0), 1.0 / opt.min_rate_hz);
  EXPECT_DOUBLE_EQ(s.nextInterval(1000.0, 0.0), opt.max_log_change / 1000.0);
  EXPECT_DOUBLE_EQ(s.nextInterval(1.0, 1000.0), opt.max_pixel_motion / 1000.0);
  EXPECT_DOUBLE_EQ(s.nextInterval(1e9, 1e9), 1.0 / opt.max_rate_hz);
  cv::Mat a = cv::Mat::zeros(4, 4, CV_64FC1), b = a.clone();
  b.at<double>(2, 3) = -0.3;
  EXPECT_DOUBLE_EQ(sim::AdaptiveSampler::maxLogRate(a, b, 0.01), 30.0);
}
