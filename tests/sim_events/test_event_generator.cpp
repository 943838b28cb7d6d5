#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <opencv2/imgproc.hpp>
#include <tuple>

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

// Whether two streams hold the same events bit for bit (the first difference is reported).
::testing::AssertionResult sameEvents(const core::EventArray& a, const core::EventArray& b) {
  if (a.size() != b.size())
    return ::testing::AssertionFailure() << a.size() << " against " << b.size() << " events";
  for (size_t i = 0; i < a.size(); ++i)
    if (a.t[i] != b.t[i] || a.x[i] != b.x[i] || a.y[i] != b.y[i] || a.p[i] != b.p[i])
      return ::testing::AssertionFailure() << "event " << i << " differs";
  return ::testing::AssertionSuccess();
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

// A fine texture (a sinusoid of 4 px period, twice the Nyquist period) moving 3.7 px between
// renders. Every image is the exact pixel-footprint (box) average of the texture. The output
// pixels are box averages already, so a cubic through them, clamped to the two nearest, loses the
// crests between them: warping the output images fires measurably fewer events than renders every
// 0.05 px (measured 11 % fewer, median timestamp error 1.2 ms). Warping the half-pixel images (box
// averages centred at every half pixel, RenderResult::intensity_half) keeps them: within 3 % of
// the dense count and a median error under 0.2 ms (issue 12's bounds; measured 2.4 %, 0.01 ms).
// Samples every 0.05 px as the dense run, so that only the lookups differ.
TEST(EventGenerator, HalfPixelImagesKeepFineTextureBetweenSparseRenders) {
  const int w = 60;
  const double a = 0.15, b = 0.7, lambda = 4.0, v = 500.0, dt = 7.4e-3;  // 3.7 px per render
  const double k = 2 * M_PI / lambda, sinc = std::sin(k / 2) / (k / 2);
  // Box average over [u - 0.5, u + 0.5] of a + b (1 + sin(k (u' - v t))) / 2.
  auto box = [&](double u, double t) {
    return a + 0.5 * b * (1.0 + sinc * std::sin(k * (u - v * t)));
  };
  auto image = [&](double t, int n, double spacing) {
    cv::Mat I(1, n, CV_32FC1);
    for (int i = 0; i < n; ++i) I.at<float>(0, i) = static_cast<float>(box(i * spacing, t));
    return I;
  };
  EventGeneratorOptions opt;
  opt.log_eps = 1e-3;
  const cv::Mat d(1, w, CV_32FC2, cv::Scalar(v * dt, 0.0));
  const int renders = 10;     // 80 ms, 40 px
  auto run = [&](int mode) {  // 0 dense step(), 1 warp of the output images, 2 warp with halves
    EventGenerator gen(w, 1, opt);
    gen.reset(image(0.0, w, 1.0), 0.0);
    core::EventArray all;
    if (mode == 0) {
      const int sub = 80;  // 0.05 px
      for (int j = 1; j <= renders * sub; ++j)
        gen.step(image(j * dt / sub, w, 1.0), j * dt / sub, &all);
      return all;
    }
    cv::Mat L0, H0;
    EventGenerator::logImage(image(0.0, w, 1.0), opt.log_eps, &L0);
    EventGenerator::logImage(image(0.0, 2 * w - 1, 0.5), opt.log_eps, &H0);
    for (int r = 1; r <= renders; ++r) {
      const cv::Mat I = image(r * dt, w, 1.0);
      cv::Mat L1, H1;
      EventGenerator::logImage(I, opt.log_eps, &L1);
      EventGenerator::logImage(image(r * dt, 2 * w - 1, 0.5), opt.log_eps, &H1);
      if (mode == 2)
        gen.stepWarped(L0, d, L1, d, I, 0.05, 128, r * dt, &all, &H0, &H1);
      else
        gen.stepWarped(L0, d, L1, d, I, 0.05, 128, r * dt, &all);
      L0 = L1;
      H0 = H1;
    }
    return all;
  };
  const core::EventArray dense = run(0), plain = run(1), halves = run(2);
  // Timestamp error of matched events: the n-th event of a pixel and polarity in both runs.
  auto medianDt = [&](const core::EventArray& e) {
    std::vector<std::vector<double>> ta(2 * w), tb(2 * w);
    for (size_t i = 0; i < e.size(); ++i) ta[2 * e.x[i] + (e.p[i] > 0)].push_back(e.t[i]);
    for (size_t i = 0; i < dense.size(); ++i)
      tb[2 * dense.x[i] + (dense.p[i] > 0)].push_back(dense.t[i]);
    std::vector<double> dts;
    for (int c = 0; c < 2 * w; ++c)
      for (size_t n = 0; n < std::min(ta[c].size(), tb[c].size()); ++n)
        dts.push_back(std::abs(ta[c][n] - tb[c][n]));
    std::nth_element(dts.begin(), dts.begin() + dts.size() / 2, dts.end());
    return dts[dts.size() / 2];
  };
  const double n_dense = static_cast<double>(dense.size());
  const double miss_plain = 1.0 - plain.size() / n_dense, miss_half = 1.0 - halves.size() / n_dense;
  const double dt_plain = medianDt(plain), dt_half = medianDt(halves);
  RecordProperty("dense_events", static_cast<int>(dense.size()));
  std::printf(
      "dense %zu events; output images: %.1f %% missing, median dt %.3f ms; half pixels: "
      "%.1f %% missing, median dt %.3f ms\n",
      dense.size(), 100 * miss_plain, 1e3 * dt_plain, 100 * miss_half, 1e3 * dt_half);
  EXPECT_GT(dense.size(), 2000u);
  EXPECT_LT(std::abs(miss_half), 0.03);
  EXPECT_GT(miss_plain, 0.05);  // the scenario needs the half pixels
  EXPECT_LT(dt_half, 2e-4);
  EXPECT_LT(dt_half, 0.5 * dt_plain);
}

// warp_sample_bounds evaluates a warped sample only where a bound from its lookups' pixel ranges
// says it may leave the threshold band. It must change nothing: the same events bit for bit, the
// same pixel state and the same random draws (threshold noise) as sampling every one, with and
// without half-pixel images, with straight and curved paths, on textured images with per-pixel
// displacements of up to ~6 px and curvatures of up to ~2 px.
TEST(EventGenerator, WarpSampleBoundsGiveTheSameEventsAsEverySample) {
  const int w = 96, h = 72, renders = 6;
  cv::RNG rng(7);
  auto texture = [&](int tw, int th, double t) {
    cv::Mat I(th, tw, CV_32FC1);
    for (int y = 0; y < th; ++y)
      for (int x = 0; x < tw; ++x) {
        const double u = x * double(w) / tw, v = y * double(h) / th;
        const double g = 0.5 + 0.2 * std::sin(0.35 * u - 10.0 * t) * std::cos(0.3 * v + 6.0 * t);
        const double edge =
            ((static_cast<int>(u + 300.0 * t) / 9 + static_cast<int>(v) / 11) % 2) ? 0.25 : 0.0;
        I.at<float>(y, x) = static_cast<float>(g + edge - 0.1);
      }
    return I;
  };
  std::vector<cv::Mat> d(renders + 1);
  for (int r = 0; r <= renders; ++r) {
    d[r].create(h, w, CV_32FC2);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        // Smooth, with a band of still pixels and a little per-pixel jitter.
        const float s = x < 8 ? 0.0f
                              : static_cast<float>(0.75 + 0.2 * std::sin(x / 15.0 + r) +
                                                   rng.uniform(-0.05, 0.05));
        d[r].at<cv::Vec2f>(y, x) = cv::Vec2f(s * 5.0f * (y - h / 2) / h, -s * 6.0f * x / w);
      }
  }
  std::vector<cv::Mat> c(renders + 1);
  for (int r = 0; r <= renders; ++r) {
    c[r].create(h, w, CV_32FC2);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        c[r].at<cv::Vec2f>(y, x) =
            cv::Vec2f(static_cast<float>(1.5 * std::sin(x / 10.0 + r)),
                      static_cast<float>(-1.2 * std::cos(y / 9.0 - r) + rng.uniform(-0.1, 0.1)));
  }
  const double dt = 4e-3;
  for (const int mode : {0, 1, 2, 3}) {
    const bool half = mode % 2 == 1, curved = mode >= 2;
    auto run = [&](bool bounds, EventGenerator::WarpStats* stats, cv::Mat* ref_out,
                   cv::Mat* log_out) {
      EventGeneratorOptions opt;
      opt.threshold_mismatch = 0.03;
      opt.threshold_noise = 0.02;
      opt.refractory_period = 2e-4;
      opt.C_pos = opt.C_neg = 0.2;
      opt.warp_sample_bounds = bounds;
      EventGenerator gen(w, h, opt);
      gen.reset(texture(w, h, 0.0), 0.0);
      cv::Mat L0, H0;
      EventGenerator::logImage(texture(w, h, 0.0), opt.log_eps, &L0);
      EventGenerator::logImage(texture(2 * w - 1, 2 * h - 1, 0.0), opt.log_eps, &H0);
      core::EventArray all;
      for (int r = 1; r <= renders; ++r) {
        const cv::Mat I = texture(w, h, r * dt);
        cv::Mat L1, H1;
        EventGenerator::logImage(I, opt.log_eps, &L1);
        EventGenerator::logImage(texture(2 * w - 1, 2 * h - 1, r * dt), opt.log_eps, &H1);
        // c0 belongs to the path from render r - 1, c1 to the one back from render r.
        gen.stepWarped(L0, d[r - 1], L1, d[r], I, 0.5, 64, r * dt, &all, half ? &H0 : nullptr,
                       half ? &H1 : nullptr, curved ? &c[r - 1] : nullptr,
                       curved ? &c[r] : nullptr);
        L0 = L1;
        H0 = H1;
      }
      *stats = gen.warpStats();
      *ref_out = gen.reference().clone();
      *log_out = gen.logIntensity().clone();
      return all;
    };
    EventGenerator::WarpStats every{}, bounded{}, bounded_sse{};
    cv::Mat ref_every, ref_bounded, log_every, log_bounded, ref_sse, log_sse;
    const core::EventArray a = run(false, &every, &ref_every, &log_every);
    const core::EventArray b = run(true, &bounded, &ref_bounded, &log_bounded);
    // The bounds' AVX2 path (where the CPU has it) against the SSE2 one: the same bounds, so the
    // same samples evaluated, not only the same events. Without AVX2 both runs take SSE2.
    const bool avx2 = sim::detail::warpAvx2();
    ASSERT_TRUE(sim::detail::setWarpAvx2(false));
    const core::EventArray b_sse = run(true, &bounded_sse, &ref_sse, &log_sse);
    ASSERT_EQ(sim::detail::setWarpAvx2(avx2), true);
    ASSERT_TRUE(sameEvents(b, b_sse));
    EXPECT_EQ(bounded.evaluated, bounded_sse.evaluated);
    EXPECT_EQ(bounded.samples, bounded_sse.samples);
    SCOPED_TRACE(std::string(half ? "half-pixel images" : "output images") +
                 (curved ? ", curved paths" : ", straight paths"));
    ASSERT_GT(a.size(), 5000u);
    ASSERT_TRUE(sameEvents(a, b));
    EXPECT_EQ(cv::norm(ref_every, ref_bounded, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(log_every, log_bounded, cv::NORM_INF), 0.0);
    // The bound must do its job: every sample is counted, far fewer are evaluated.
    EXPECT_EQ(every.samples, bounded.samples);
    EXPECT_EQ(every.evaluated, every.samples);
    EXPECT_GT(bounded.samples, 100000u);
    EXPECT_LT(bounded.evaluated, bounded.samples / 2);
    std::printf("%s, %s: %zu events, %llu samples, %llu evaluated with bounds (%s)\n",
                half ? "half pixels" : "output images", curved ? "curved" : "straight", a.size(),
                static_cast<unsigned long long>(bounded.samples),
                static_cast<unsigned long long>(bounded.evaluated),
                avx2 ? "AVX2 against SSE2" : "SSE2 only");
  }
}

// A pixel whose lookups' ranges over the window its own reach allows lie inside its band takes
// L1 unsampled (per-pixel window radii: 2, 4, 8, ... and the largest). Exact: the same events and
// pixel state as sampling it, here with reaches from 0 to ~20 px across the image (every level),
// with and without half-pixel images.
TEST(EventGenerator, WarpWindowSkipChangesNoEvent) {
  const int w = 120, h = 50;
  auto texture = [&](int tw, int th, double t) {
    cv::Mat I(th, tw, CV_32FC1);
    for (int y = 0; y < th; ++y)
      for (int x = 0; x < tw; ++x) {
        const double u = x * double(w) / tw, v = y * double(h) / th;
        const double shift = u * u / 600.0 * t / 5e-3;  // matches d below
        const double s = u - shift;
        // Smooth and faint (log changes below a threshold) but for a bright bar every 40 px.
        const double edge = static_cast<int>(s + 200) % 40 < 4 ? 0.3 : 0.0;
        I.at<float>(y, x) = static_cast<float>(0.4 + 0.02 * std::sin(0.2 * s + 0.25 * v) + edge);
      }
    return I;
  };
  const double dt = 5e-3;
  cv::Mat d(h, w, CV_32FC2);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) d.at<cv::Vec2f>(y, x) = cv::Vec2f(x * x / 600.0f, 0.0f);
  EventGeneratorOptions opt;
  sim::eventGeneratorPreset("default", &opt);
  for (const bool half : {false, true}) {
    auto run = [&](bool skip, EventGenerator::WarpStats* stats, cv::Mat* ref, cv::Mat* log) {
      sim::detail::setWarpWindowSkip(skip);
      EventGenerator gen(w, h, opt);
      gen.reset(texture(w, h, 0.0), 0.0);
      core::EventArray all;
      for (int r = 1; r <= 3; ++r) {
        cv::Mat L0, L1, H0, H1;
        EventGenerator::logImage(texture(w, h, (r - 1) * dt), opt.log_eps, &L0);
        EventGenerator::logImage(texture(w, h, r * dt), opt.log_eps, &L1);
        EventGenerator::logImage(texture(2 * w - 1, 2 * h - 1, (r - 1) * dt), opt.log_eps, &H0);
        EventGenerator::logImage(texture(2 * w - 1, 2 * h - 1, r * dt), opt.log_eps, &H1);
        gen.stepWarped(L0, d, L1, d, texture(w, h, r * dt), 0.33, 128, r * dt, &all,
                       half ? &H0 : nullptr, half ? &H1 : nullptr);
      }
      sim::detail::setWarpWindowSkip(true);
      *stats = gen.warpStats();
      *ref = gen.reference().clone();
      *log = gen.logIntensity().clone();
      return all;
    };
    EventGenerator::WarpStats s_skip{}, s_all{};
    cv::Mat ref_skip, ref_all, log_skip, log_all;
    const core::EventArray with = run(true, &s_skip, &ref_skip, &log_skip);
    const core::EventArray without = run(false, &s_all, &ref_all, &log_all);
    SCOPED_TRACE(half ? "half-pixel images" : "output images");
    ASSERT_GT(with.size(), 1000u);
    ASSERT_TRUE(sameEvents(with, without));
    EXPECT_EQ(cv::norm(ref_skip, ref_all, cv::NORM_INF), 0.0);
    EXPECT_EQ(cv::norm(log_skip, log_all, cv::NORM_INF), 0.0);
    // The skip must act: skipped pixels take no intermediate samples.
    EXPECT_LT(s_skip.samples, s_all.samples * 9 / 10);
    std::printf("%s: %zu events; samples %llu with the skip, %llu without\n",
                half ? "half pixels" : "output images", with.size(),
                static_cast<unsigned long long>(s_skip.samples),
                static_cast<unsigned long long>(s_all.samples));
  }
}

// beginWarped / warpBand / endWarped are stepWarped split so that threads can share a step's
// rows: the bands, run in any order, must give stepWarped's events, pixel state and statistics
// bit for bit; with per-event threshold noise (draws in pixel order) there is one band.
TEST(EventGenerator, WarpBandsInAnyOrderGiveStepWarpedsEvents) {
  const int w = 80, h = 61, steps = 4;
  auto texture = [&](int tw, int th, double t) {
    cv::Mat I(th, tw, CV_32FC1);
    for (int y = 0; y < th; ++y)
      for (int x = 0; x < tw; ++x) {
        const double u = x * double(w) / tw - 400.0 * t, v = y * double(h) / th;
        const double edge = ((static_cast<int>(u + 100) / 7 + static_cast<int>(v) / 9) % 2) * 0.3;
        I.at<float>(y, x) = static_cast<float>(0.3 + 0.15 * std::sin(0.4 * u + 0.3 * v) + edge);
      }
    return I;
  };
  const double dt = 5e-3;
  const cv::Mat d(h, w, CV_32FC2, cv::Scalar(-2.0f, 0.5f));  // 400 px/s along x, 100 along y
  const cv::Mat c(h, w, CV_32FC2, cv::Scalar(0.6f, -0.3f));
  EventGeneratorOptions opt;
  sim::eventGeneratorPreset("default", &opt);
  auto run = [&](int bands, bool reverse, EventGenerator::WarpStats* stats, cv::Mat* ref) {
    EventGenerator gen(w, h, opt);
    gen.reset(texture(w, h, 0.0), 0.0);
    core::EventArray all;
    // With bands, L0 / H0 are the last step's L1 / H1 themselves, and beginWarped is told so:
    // it takes over their ranges (l0_is_last_l1) instead of making them again.
    cv::Mat L0, L1, H0, H1;
    EventGenerator::logImage(texture(w, h, 0.0), opt.log_eps, &L1);
    EventGenerator::logImage(texture(2 * w - 1, 2 * h - 1, 0.0), opt.log_eps, &H1);
    for (int r = 1; r <= steps; ++r) {
      std::swap(L0, L1);
      std::swap(H0, H1);
      if (bands == 0) {  // fresh images
        L0 = L0.clone();
        H0 = H0.clone();
      }
      EventGenerator::logImage(texture(w, h, r * dt), opt.log_eps, &L1);
      EventGenerator::logImage(texture(2 * w - 1, 2 * h - 1, r * dt), opt.log_eps, &H1);
      const cv::Mat I = texture(w, h, r * dt);
      if (bands == 0) {
        gen.stepWarped(L0, d, L1, d, I, 0.33, 64, r * dt, &all, &H0, &H1, &c, &c);
        continue;
      }
      gen.beginWarped(L0, d, L1, d, I, 0.33, 64, r * dt, bands, &H0, &H1, &c, &c,
                      /*l0_is_last_l1=*/true);
      EXPECT_EQ(gen.warpBands(), gen.rowsIndependent() ? bands : 1);
      const int n = gen.warpBands();
      for (int b = 0; b < n; ++b) gen.warpBand(reverse ? n - 1 - b : b);
      EXPECT_THROW(gen.warpBand(0), std::logic_error);  // each band once
      gen.endWarped(&all);
      EXPECT_EQ(gen.warpBands(), 0);
    }
    *stats = gen.warpStats();
    *ref = gen.reference().clone();
    return all;
  };
  for (const double threshold_noise : {0.0, 0.02}) {
    opt.threshold_noise = threshold_noise;
    EventGenerator::WarpStats s_one{}, s_bands{};
    cv::Mat ref_one, ref_bands;
    const core::EventArray one = run(0, false, &s_one, &ref_one);
    for (const int bands : {1, 7, 61}) {
      const core::EventArray banded = run(bands, bands == 7, &s_bands, &ref_bands);
      SCOPED_TRACE("threshold noise " + std::to_string(threshold_noise) + ", " +
                   std::to_string(bands) + " bands");
      ASSERT_GT(one.size(), 2000u);
      ASSERT_TRUE(sameEvents(one, banded));
      EXPECT_EQ(cv::norm(ref_one, ref_bands, cv::NORM_INF), 0.0);
      EXPECT_EQ(s_one.samples, s_bands.samples);
      EXPECT_EQ(s_one.evaluated, s_bands.evaluated);
    }
  }
  // Out of turn: no step begun, or a band left out.
  EventGenerator gen(w, h, opt);
  gen.reset(texture(w, h, 0.0), 0.0);
  EXPECT_THROW(gen.warpBand(0), std::logic_error);
  core::EventArray out;
  EXPECT_THROW(gen.endWarped(&out), std::logic_error);
  opt.threshold_noise = 0.0;
  EventGenerator gen2(w, h, opt);
  gen2.reset(texture(w, h, 0.0), 0.0);
  cv::Mat L0, L1;
  EventGenerator::logImage(texture(w, h, 0.0), opt.log_eps, &L0);
  EventGenerator::logImage(texture(w, h, dt), opt.log_eps, &L1);
  gen2.beginWarped(L0, d, L1, d, texture(w, h, dt), 0.33, 64, dt, 3);
  gen2.warpBand(0);
  gen2.warpBand(2);
  EXPECT_THROW(gen2.endWarped(&out), std::logic_error);
  gen2.warpBand(1);
  EXPECT_NO_THROW(gen2.endWarped(&out));
}

// Curvature fields of zero are the straight paths bit for bit (the sign of a zero aside, the
// positions are the same floats), and a real curvature moves the events: a texture whose image
// path is a parabola (a turn within the interval) is followed by the curved warp, not the chord.
TEST(EventGenerator, CurvedWarpPathsFollowAParabolaAndZeroCurvatureIsTheChord) {
  const int w = 64, h = 40, renders = 4, sub = 400;
  // A vertical sinusoid moving right by 6 px per render interval and bowing down by up to
  // 1.5 px in the middle of each interval: y(s) = 6 s (1 - s) ... as image motion of a pattern
  // that varies in x and y.
  const double dt = 5e-3, vx = 6.0, bow = 1.5;
  auto shift = [&](double t) {
    const double k = std::floor(t / dt), s = t / dt - k;
    return cv::Vec2d(vx * (k + s), bow * 4.0 * s * (1.0 - s));
  };
  auto image = [&](double t, int cols, int rows, double step) {
    const cv::Vec2d o = shift(t);
    cv::Mat I(rows, cols, CV_32FC1);
    for (int y = 0; y < rows; ++y)
      for (int x = 0; x < cols; ++x) {
        const double u = x * step - o[0], v = y * step - o[1];
        I.at<float>(y, x) = static_cast<float>(0.45 + 0.3 * std::sin(2 * M_PI * u / 13.0) *
                                                          std::cos(2 * M_PI * v / 7.0));
      }
    return I;
  };
  EventGeneratorOptions opt;
  opt.C_pos = opt.C_neg = 0.15;
  // Every surface point at pixel x: d0 = d1 = (vx, 0). As Simulation computes them: c0 =
  // 4 (m - d / 2) with m = (vx / 2, bow) the mid-interval displacement from the earlier render;
  // from the later one D = (-vx, 0) and m = (-vx / 2, bow), and d1, c1 are that path's d and c
  // negated: c1 = (0, -4 bow).
  const cv::Mat d(h, w, CV_32FC2, cv::Scalar(vx, 0.0));
  const cv::Mat c0(h, w, CV_32FC2, cv::Scalar(0.0, 4.0 * bow));
  const cv::Mat c1(h, w, CV_32FC2, cv::Scalar(0.0, -4.0 * bow));
  const cv::Mat zero(h, w, CV_32FC2, cv::Scalar(0.0, 0.0));
  auto run = [&](int mode) {  // 0 dense, 1 straight, 2 zero curvature, 3 curved
    EventGenerator gen(w, h, opt);
    gen.reset(image(0.0, w, h, 1.0), 0.0);
    core::EventArray all;
    if (mode == 0) {
      for (int j = 1; j <= renders * sub; ++j)
        gen.step(image(j * dt / sub, w, h, 1.0), j * dt / sub, &all);
      return all;
    }
    cv::Mat L0, H0;
    EventGenerator::logImage(image(0.0, w, h, 1.0), opt.log_eps, &L0);
    EventGenerator::logImage(image(0.0, 2 * w - 1, 2 * h - 1, 0.5), opt.log_eps, &H0);
    for (int r = 1; r <= renders; ++r) {
      const cv::Mat I = image(r * dt, w, h, 1.0);
      cv::Mat L1, H1;
      EventGenerator::logImage(I, opt.log_eps, &L1);
      EventGenerator::logImage(image(r * dt, 2 * w - 1, 2 * h - 1, 0.5), opt.log_eps, &H1);
      const cv::Mat* k0 = mode == 3 ? &c0 : mode == 2 ? &zero : nullptr;
      const cv::Mat* k1 = mode == 3 ? &c1 : mode == 2 ? &zero : nullptr;
      gen.stepWarped(L0, d, L1, d, I, 0.1, 128, r * dt, &all, &H0, &H1, k0, k1);
      L0 = L1;
      H0 = H1;
    }
    return all;
  };
  const core::EventArray dense = run(0), straight = run(1), zeros = run(2), curved = run(3);
  ASSERT_TRUE(sameEvents(straight, zeros));
  // Timestamp error of matched events (the n-th event of a pixel and polarity in both runs).
  auto medianDt = [&](const core::EventArray& e) {
    std::map<std::tuple<int, int, int>, std::vector<double>> ta, tb;
    for (size_t i = 0; i < e.size(); ++i) ta[{e.x[i], e.y[i], e.p[i]}].push_back(e.t[i]);
    for (size_t i = 0; i < dense.size(); ++i)
      tb[{dense.x[i], dense.y[i], dense.p[i]}].push_back(dense.t[i]);
    std::vector<double> dts;
    for (const auto& [key, t] : ta) {
      const auto it = tb.find(key);
      if (it == tb.end()) continue;
      for (size_t n = 0; n < std::min(t.size(), it->second.size()); ++n)
        dts.push_back(std::abs(t[n] - it->second[n]));
    }
    std::nth_element(dts.begin(), dts.begin() + dts.size() / 2, dts.end());
    return dts[dts.size() / 2];
  };
  const double dt_straight = medianDt(straight), dt_curved = medianDt(curved);
  std::printf("dense %zu, straight %zu (median dt %.4f ms), curved %zu (median dt %.4f ms)\n",
              dense.size(), straight.size(), 1e3 * dt_straight, curved.size(), 1e3 * dt_curved);
  EXPECT_GT(dense.size(), 5000u);
  EXPECT_NEAR(static_cast<double>(curved.size()) / dense.size(), 1.0, 0.03);
  EXPECT_LT(static_cast<double>(straight.size()) / dense.size(), 0.9);  // the chord misses
  EXPECT_LT(dt_curved, 5e-5);
  EXPECT_LT(dt_curved, 0.1 * dt_straight);
}

// A displacement or curvature that is not finite on one side only (std::max would drop the NaN)
// must not reach a lookup: such a pixel takes the linear path to L1, as a still pixel does.
TEST(EventGenerator, NonFiniteWarpFieldsGiveTheLinearPath) {
  const int w = 40, h = 30;
  EventGeneratorOptions opt;
  const cv::Mat I0 = gratings(w, h, 0.0), I1 = gratings(w, h, 0.15);
  cv::Mat L0, L1, H0, H1;
  EventGenerator::logImage(I0, opt.log_eps, &L0);
  EventGenerator::logImage(I1, opt.log_eps, &L1);
  cv::resize(L0, H0, cv::Size(2 * w - 1, 2 * h - 1), 0, 0, cv::INTER_LINEAR);
  cv::resize(L1, H1, cv::Size(2 * w - 1, 2 * h - 1), 0, 0, cv::INTER_LINEAR);
  cv::Mat d(h, w, CV_32FC2, cv::Scalar(3.0, -2.0)), c(h, w, CV_32FC2, cv::Scalar(0.5, 0.5));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  auto run = [&](const cv::Mat& d0, const cv::Mat& d1, const cv::Mat& c0, const cv::Mat& c1) {
    EventGenerator gen(w, h, opt);
    gen.reset(I0, 0.0);
    core::EventArray out;
    gen.stepWarped(L0, d0, L1, d1, I1, 0.25, 64, 0.01, &out, &H0, &H1, &c0, &c1);
    return out;
  };
  // Two pixels that fire on the linear path (everything at rest), far apart.
  const cv::Mat zero(h, w, CV_32FC2, cv::Scalar(0.0, 0.0));
  const core::EventArray linear = run(zero, zero, zero, zero);
  ASSERT_GT(linear.size(), 100u);
  const cv::Point a(linear.x[0], linear.y[0]);
  cv::Point b = a;
  for (size_t i = 0; i < linear.size() && std::abs(b.x - a.x) + std::abs(b.y - a.y) < 10; ++i)
    b = cv::Point(linear.x[i], linear.y[i]);
  ASSERT_GE(std::abs(b.x - a.x) + std::abs(b.y - a.y), 10);
  cv::Mat d_bad = d.clone(), c_bad = c.clone();
  d_bad.at<cv::Vec2f>(a) = cv::Vec2f(nan, 1.0f);  // d1 only
  c_bad.at<cv::Vec2f>(b) = cv::Vec2f(0.0f, nan);  // c1 only
  // The reference: those two pixels at rest on both sides (one sample each, the linear path).
  cv::Mat d_still = d.clone(), c_still = c.clone();
  for (const cv::Point p : {a, b}) {
    d_still.at<cv::Vec2f>(p) = cv::Vec2f(0.0f, 0.0f);
    c_still.at<cv::Vec2f>(p) = cv::Vec2f(0.0f, 0.0f);
  }
  const core::EventArray bad = run(d, d_bad, c, c_bad);
  const core::EventArray still = run(d_still, d_still, c_still, c_still);
  EXPECT_TRUE(sameEvents(bad, still));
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
  // Half-pixel images: both or neither, (2h - 1) x (2w - 1), float.
  const cv::Mat L = cv::Mat::zeros(10, 10, CV_32FC1), d = cv::Mat::zeros(10, 10, CV_32FC2);
  const cv::Mat I = cv::Mat::ones(10, 10, CV_32FC1), H = cv::Mat::zeros(19, 19, CV_32FC1);
  const cv::Mat H_wrong = cv::Mat::zeros(20, 20, CV_32FC1);
  EXPECT_THROW(gen.stepWarped(L, d, L, d, I, 0.5, 8, 2.0, &ev, &H, nullptr), std::invalid_argument);
  EXPECT_THROW(gen.stepWarped(L, d, L, d, I, 0.5, 8, 2.0, &ev, &H, &H_wrong),
               std::invalid_argument);
  EXPECT_NO_THROW(gen.stepWarped(L, d, L, d, I, 0.5, 8, 2.0, &ev, &H, &H));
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
