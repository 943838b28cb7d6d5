#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>

#include "estimator/frontend/event_frontend.h"
#include "estimator/frontend/image_geometry.h"
#include "estimator/frontend/stereo_tracker.h"
#include "estimator/frontend/time_surface.h"

using namespace esvio;
using namespace esvio::frontend;

namespace {

core::EventArray eventsOf(std::initializer_list<core::Event> list) {
  core::EventArray a;
  for (const auto& e : list) a.push_back(e);
  return a;
}

/// Pinhole stereo rig (no distortion), right camera `baseline` m along +x of the left one.
core::RigCalibration pinholeRig(int w, int h, double f, double baseline) {
  core::RigCalibration rig;
  for (int i = 0; i < 2; ++i)
    rig.cam[i].model = core::CameraModel(w, h, core::Vec4(f, f, (w - 1) / 2.0, (h - 1) / 2.0),
                                         core::DistortionModel::kRadTan, core::Vec4::Zero());
  rig.cam[1].T_CtoI = core::Pose(core::Quat::Identity(), core::Vec3(baseline, 0, 0));
  return rig;
}

/// A synthetic time-surface image: the outlines of random rectangles sweep 1 px/ms to the right
/// for 10 ms, each outline pixel firing when the outline passes, rendered with eta = 5 ms; then
/// blurred (sigma 1.2 px, so that resampling is close to an exact shift) and shifted by
/// (dx, dy) with bilinear interpolation (cv::warpAffine resolves 1/32 px: use multiples).
cv::Mat tsTexture(int w, int h, double dx, double dy, uint32_t seed = 7) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> ux(0, w - 1), uy(0, h - 1), us(8, 30);
  std::vector<cv::Rect> rects;
  for (int k = 0; k < 50; ++k) {
    // Draws in named locals, last argument first: the order gcc evaluated the former
    // emplace_back(ux(rng), uy(rng), us(rng), us(rng)) in (argument order is unspecified: clang
    // goes left to right), so the data stay gcc's on every compiler.
    const int rh = us(rng), rw = us(rng), ry = uy(rng), rx = ux(rng);
    rects.emplace_back(rx, ry, rw, rh);
  }
  TimeSurface ts(w, h, TimeSurfaceOptions{0.005, false});
  for (int j = 0; j < 10; ++j) {
    cv::Mat outline(h, w, CV_8UC1, cv::Scalar(0));
    for (const cv::Rect& r : rects) cv::rectangle(outline, r + cv::Point(j, 0), cv::Scalar(255), 1);
    core::EventArray ev;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (outline.at<uint8_t>(y, x))
          ev.push_back({0.001 * j, static_cast<uint16_t>(x), static_cast<uint16_t>(y), 1});
    ts.addEvents(ev);
  }
  cv::Mat img = ts.render(0.009), out;
  cv::GaussianBlur(img, img, cv::Size(0, 0), 1.2);
  cv::Mat M = (cv::Mat_<double>(2, 3) << 1, 0, dx, 0, 1, dy);
  cv::warpAffine(img, out, M, img.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  return out;
}

}  // namespace

// ---------------------------------------------------------------- time surface

TEST(TimeSurface, ExactValuesForKnownEventTimes) {
  TimeSurface ts(4, 3, TimeSurfaceOptions{0.025, false});
  ts.addEvents(eventsOf({{0.100, 1, 1, 1}, {0.125, 2, 0, -1}, {0.150, 3, 2, 1}, {0.2, 9, 0, 1}}));
  EXPECT_EQ(ts.eventsSkipped(), 1u);  // x = 9 is off the sensor
  const cv::Mat T = ts.render(0.150);
  EXPECT_EQ(T.at<uint8_t>(1, 1), 35);   // 255 e^-2 = 34.51
  EXPECT_EQ(T.at<uint8_t>(0, 2), 94);   // 255 e^-1 = 93.81
  EXPECT_EQ(T.at<uint8_t>(2, 3), 255);  // age 0
  EXPECT_EQ(T.at<uint8_t>(0, 0), 0);    // never fired
  EXPECT_EQ(cv::countNonZero(T), 3);
  // An event after the frame time counts as age 0; an older event does not overwrite.
  ts.addEvents(eventsOf({{0.160, 0, 0, 1}, {0.05, 1, 1, 1}}));
  EXPECT_EQ(ts.render(0.150).at<uint8_t>(0, 0), 255);
  EXPECT_DOUBLE_EQ(ts.lastTime(1, 1), 0.100);
}

TEST(TimeSurface, DecaysMonotonicallyToZero) {
  TimeSurface ts(1, 1, TimeSurfaceOptions{0.01, false});
  ts.addEvents(eventsOf({{1.0, 0, 0, 1}}));
  int last = 256;
  for (int k = 0; k <= 70; ++k) {
    const int v = ts.render(1.0 + k * 0.001).at<uint8_t>(0, 0);
    EXPECT_LE(v, last) << "age " << k << " ms";
    EXPECT_NEAR(v, 255.0 * std::exp(-k * 0.1), 1.0) << "age " << k << " ms";
    last = v;
  }
  EXPECT_EQ(ts.render(1.062).at<uint8_t>(0, 0), 1);  // 255 e^-6.2 = 0.52
  EXPECT_EQ(ts.render(1.065).at<uint8_t>(0, 0), 0);  // beyond ln(510) eta
  EXPECT_EQ(ts.render(5.0).at<uint8_t>(0, 0), 0);
}

TEST(TimeSurface, PolarityVariant) {
  TimeSurface ts(3, 1, TimeSurfaceOptions{0.025, true});
  ts.addEvents(eventsOf({{0.0, 0, 0, 1}, {0.025, 1, 0, -1}, {0.025, 0, 0, 1}}));
  const cv::Mat T = ts.render(0.025);
  EXPECT_EQ(T.at<uint8_t>(0, 0), 255);  // 128 + 127
  EXPECT_EQ(T.at<uint8_t>(0, 1), 1);    // 128 - 127
  EXPECT_EQ(T.at<uint8_t>(0, 2), 128);  // no event
  const cv::Mat T2 = ts.render(0.05);   // age eta: 128 +- 127 / e = 128 +- 46.72
  EXPECT_EQ(T2.at<uint8_t>(0, 0), 175);
  EXPECT_EQ(T2.at<uint8_t>(0, 1), 81);
}

TEST(TimeSurface, LookupMatchesExpWithinOneLevel) {
  for (bool polarity : {false, true}) {
    TimeSurface ts(640, 480, TimeSurfaceOptions{0.025, polarity});
    std::mt19937_64 rng(3);
    std::uniform_int_distribution<int> ux(0, 639), uy(0, 479), up(0, 1);
    std::uniform_real_distribution<double> ut(0.0, 0.2);
    core::EventArray ev;
    for (int k = 0; k < 300000; ++k)
      ev.push_back({ut(rng), static_cast<uint16_t>(ux(rng)), static_cast<uint16_t>(uy(rng)),
                    static_cast<int8_t>(up(rng) ? 1 : -1)});
    ts.addEvents(ev);
    const cv::Mat a = ts.render(0.2), b = ts.renderExact(0.2);
    cv::Mat d;
    cv::absdiff(a, b, d);
    double dmax = 0;
    cv::minMaxLoc(d, nullptr, &dmax);
    EXPECT_LE(dmax, 1.0) << "polarity " << polarity;
  }
}

TEST(TimeSurface, RenderEqualsItsTableDefinitionOnEveryPixel) {
  // The table's definition (time_surface.h): age a = (t - t_last) / eta * 1024 entries, value
  // round(255 exp(-(floor(a) + 0.5) / 1024)) for 0 <= a < n = ceil(1024 ln 510) + 1, 0 beyond;
  // a future event counts as age 0. On a 37-wide image (the 4-wide loop's remainder too), with
  // pixels that never fired, future events and ages on both sides of every table boundary.
  const int W = 37, H = 9;
  const double eta = 0.025, t = 2.0;
  TimeSurfaceOptions o;
  o.eta = eta;
  TimeSurface ts(W, H, o);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> age(-0.01, 7.0 * eta);
  core::EventArray ev;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x)
      if ((x + y) % 5 != 0) ev.push_back(core::Event{t - age(rng), static_cast<uint16_t>(x),
                                                     static_cast<uint16_t>(y), 1});
  ts.addEvents(ev);
  const cv::Mat img = ts.render(t);
  const int n = static_cast<int>(std::ceil(std::log(510.0) * 1024)) + 1;
  int lit = 0, dark = 0;
  for (int y = 0; y < H; ++y)
    for (int x = 0; x < W; ++x) {
      const double tl = ts.lastTime(x, y);
      const double a = std::max(0.0, (t - tl) * (1024 / eta));
      const int want =
          a < n ? static_cast<int>(std::lround(255.0 * std::exp(-(std::floor(a) + 0.5) / 1024)))
                : 0;
      ASSERT_EQ(img.at<uint8_t>(y, x), want) << x << "," << y;
      (want > 0 ? lit : dark) += 1;
    }
  EXPECT_GT(lit, 200);
  EXPECT_GT(dark, 60);  // never fired (1 in 5) and older than the table
}

TEST(TimeSurface, PrefetchChangesNoRecordedTime) {
  // Unsorted times, repeated pixels and events outside the sensor (also among the prefetched
  // ones): every distance records the same times and skips the same events as none.
  std::mt19937 rng(9);
  std::uniform_int_distribution<int> X(0, 70), Y(0, 50), P(0, 1);
  std::uniform_real_distribution<double> T(0.0, 1.0);
  core::EventArray ev;
  for (int k = 0; k < 20000; ++k)
    ev.push_back(core::Event{T(rng), static_cast<uint16_t>(X(rng)), static_cast<uint16_t>(Y(rng)),
                             static_cast<int8_t>(P(rng) ? 1 : -1)});
  TimeSurface ref(64, 48);
  ref.setPrefetchDistance(0);
  ref.addEvents(ev);
  for (int d : {1, 7, 128, 4096}) {
    TimeSurface ts(64, 48);
    ts.setPrefetchDistance(d);
    ts.addEvents(ev, 0, 12345);
    ts.addEvents(ev, 12345, ev.size());
    EXPECT_EQ(ts.eventsSkipped(), ref.eventsSkipped());
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 64; ++x) ASSERT_EQ(ts.lastTime(x, y), ref.lastTime(x, y)) << d;
  }
  EXPECT_GT(ref.eventsSkipped(), 1000u);
  TimeSurface ts(64, 48);
  EXPECT_THROW(ts.setPrefetchDistance(-1), std::invalid_argument);
  EXPECT_THROW(ts.setPrefetchDistance(5000), std::invalid_argument);
}

TEST(TimeSurface, BadOptionsNameTheField) {
  try {
    TimeSurface ts(10, 10, TimeSurfaceOptions{-1.0, false});
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("eta"), std::string::npos) << e.what();
  }
  EXPECT_THROW(TimeSurface(0, 10), std::invalid_argument);
}

// ---------------------------------------------------------------- image geometry

TEST(ImageGeometry, UndistortedModeRoundTripsToRawPixels) {
  const core::CameraModel cam(160, 120, core::Vec4(140, 140, 80, 60),
                              core::DistortionModel::kRadTan, core::Vec4(-0.3, 0.1, 1e-3, -1e-3));
  const ImageGeometry raw(cam), und(cam, cam.intrinsics());
  for (const core::Vec2& uv : {core::Vec2(5, 7), core::Vec2(80, 60), core::Vec2(150, 110)}) {
    EXPECT_EQ(raw.toRaw(uv), uv);
    core::Vec2 xn;
    ASSERT_TRUE(und.toNormalised(uv, &xn));
    EXPECT_LT((und.toRaw(uv) - cam.distort(xn)).norm(), 1e-12);
    EXPECT_LT((und.fromNormalised(xn) - uv).norm(), 1e-12);
  }
  // The remap samples the raw image at toRaw(): a raw image whose value encodes the column.
  cv::Mat img(120, 160, CV_8UC1);
  for (int v = 0; v < 120; ++v)
    for (int u = 0; u < 160; ++u) img.at<uint8_t>(v, u) = static_cast<uint8_t>(u);
  cv::Mat work;
  und.toWorking(img, &work);
  const core::Vec2 src = und.toRaw(core::Vec2(100, 30));
  EXPECT_NEAR(work.at<uint8_t>(30, 100), src.x(), 1.0);
}

// ---------------------------------------------------------------- tracker

TEST(StereoTracker, OptionsValidateNamesTheField) {
  StereoTrackerOptions o;
  EXPECT_EQ(o.validate(), "");
  o.klt_window = 4;
  EXPECT_EQ(o.validate().rfind("klt_window", 0), 0u);
  o = StereoTrackerOptions{};
  o.klt_error_ratio = 0.5;  // below 1 would drop half the tracks by construction
  EXPECT_EQ(o.validate().rfind("klt_error_ratio", 0), 0u);
  o.klt_error_ratio = 0.0;  // off
  EXPECT_EQ(o.validate(), "");
  o.stereo_error_ratio = -1.0;
  EXPECT_EQ(o.validate().rfind("stereo_error_ratio", 0), 0u);
  o = StereoTrackerOptions{};
  o.stereo_depth_change = -0.1;
  EXPECT_EQ(o.validate().rfind("stereo_depth_change", 0), 0u);
  o = StereoTrackerOptions{};
  o.stereo_max_depth = 0.05;
  EXPECT_EQ(o.validate().rfind("stereo_max_depth", 0), 0u);
  try {
    StereoTracker t(pinholeRig(64, 48, 50, 0.1), o);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("StereoTrackerOptions.stereo_max_depth"),
              std::string::npos);
  }
}

TEST(StereoTracker, KltRecoversKnownShift) {
  const core::RigCalibration rig = pinholeRig(320, 240, 250, 0.1);
  StereoTrackerOptions o;
  o.smoothing_kernel = 0;
  o.stereo = false;
  StereoTracker tracker(rig, o);
  const cv::Mat I0 = tsTexture(320, 240, 0, 0), I1 = tsTexture(320, 240, 2.25, -1.75);
  const TrackedFrame f0 = tracker.track(0.0, I0, I0);
  ASSERT_GT(f0.features.size(), 60u);
  const TrackedFrame f1 = tracker.track(0.033, I1, I1);
  std::map<uint64_t, core::Vec2> first;
  for (const auto& f : f0.features) first[f.id] = f.uv[0];
  std::vector<double> err;
  for (const auto& f : f1.features) {
    if (f.age != 2) continue;
    err.push_back((f.uv[0] - first.at(f.id) - core::Vec2(2.25, -1.75)).norm());
  }
  ASSERT_GT(err.size(), f0.features.size() * 8 / 10);
  std::sort(err.begin(), err.end());
  EXPECT_LT(err[err.size() / 2], 0.05);
  EXPECT_LT(err[err.size() * 9 / 10], 0.1);
  EXPECT_EQ(tracker.stats().tracked, static_cast<int>(err.size()));
}

TEST(StereoTracker, EpipolarDistanceOfRightAndWrongMatch) {
  const core::RigCalibration rig = pinholeRig(320, 240, 250, 0.1);
  StereoTracker tracker(rig);
  // A point at 2 m: right image shifted by f b / Z = 12.5 px along -x (x_C1 = x_C0 - b).
  const core::Vec3 p(0.3, -0.2, 2.0);
  const core::Vec2 x0 = p.head<2>() / p.z();
  const core::Vec2 x1 = (p.head<2>() - core::Vec2(0.1, 0)) / p.z();
  EXPECT_LT(tracker.epipolarDistance(x0, x1), 1e-9);
  double d0 = 0, d1 = 0;
  ASSERT_TRUE(tracker.stereoDepth(x0, x1, &d0, &d1));
  EXPECT_NEAR(d0, 2.0, 1e-9);
  // A wrong match 5 px off the epipolar line (vertical) is 5 px from it.
  EXPECT_NEAR(tracker.epipolarDistance(x0, x1 + core::Vec2(0, 5.0 / 250)), 5.0, 1e-6);
  // A match on the wrong side (negative disparity) is on the line but behind the cameras.
  ASSERT_TRUE(tracker.stereoDepth(x0, x0 + core::Vec2(0.05, 0), &d0, &d1));
  EXPECT_LT(d0, 0.0);
}

TEST(StereoTracker, StereoRejectsMatchesOffTheEpipolarLine) {
  const core::RigCalibration rig = pinholeRig(320, 240, 250, 0.1);
  StereoTrackerOptions o;
  o.smoothing_kernel = 0;
  o.stereo_init_depth = 2.5;  // guess disparity 10 px
  const cv::Mat left = tsTexture(320, 240, 0, 0);
  {
    // Right = left shifted by 10 px along -x: a fronto-parallel plane at 2.5 m. All good.
    StereoTracker tracker(rig, o);
    const TrackedFrame f = tracker.track(0.0, left, tsTexture(320, 240, -10, 0));
    int good = 0;
    for (const auto& feat : f.features)
      if (feat.has_right) good += std::abs(feat.uv[1].x() - feat.uv[0].x() + 10) < 0.2;
    EXPECT_GT(good, static_cast<int>(f.features.size()) * 8 / 10);
    EXPECT_EQ(tracker.stats().stereo_lost_epipolar, 0);
  }
  {
    // Right = left shifted by (-10, 6) px: KLT finds the matches, the epipolar check (1.5 px)
    // rejects every one.
    StereoTracker tracker(rig, o);
    const TrackedFrame f = tracker.track(0.0, left, tsTexture(320, 240, -10, 6));
    for (const auto& feat : f.features) EXPECT_FALSE(feat.has_right);
    EXPECT_GT(tracker.stats().stereo_lost_epipolar, static_cast<int>(f.features.size()) * 8 / 10);
  }
}

// ---------------------------------------------------------------- frame trigger

// Issue #16: a burst in event-count mode does not fire a frame every few microseconds. 3000
// events in 3 ms, then one per ms; 300 events per frame at most 100 frames/s. Frame 1 completes
// at event 299 (t = 299 us); the next count completes at 599 us, before 299 us + 10 ms, so that
// frame waits for the first left event at or after 10.299 ms, the sparse event at 11 ms (number
// 3008), and absorbs every event until then: 2700 + 9 - 300 = 2409 beyond its count. Then a
// frame every 300 sparse events: 311, 611, 911 ms. Without the limit the burst alone gives 10
// frames. The same frames when the stream comes in two batches cut inside the deferral.
TEST(EventFrontend, EventCountFramesAreRateLimitedInABurst) {
  const core::RigCalibration rig = pinholeRig(64, 48, 50, 0.1);
  core::EventArray ev;
  for (int k = 0; k < 3000; ++k)
    ev.push_back({1e-6 * k, static_cast<uint16_t>(k % 64), static_cast<uint16_t>(k % 48), 1});
  for (int k = 0; k < 1000; ++k)
    ev.push_back(
        {3e-3 + 1e-3 * k, static_cast<uint16_t>(k % 64), static_cast<uint16_t>(k % 48), 1});
  const std::vector<double> expected = {ev.t[299], ev.t[3008], ev.t[3308], ev.t[3608], ev.t[3908]};
  for (const size_t cut : {ev.size(), size_t{1500}, size_t{3004}}) {
    EventFrontendOptions o;
    o.mode = FrameMode::kEventCount;
    o.events_per_frame = 300;
    o.max_frame_rate = 100.0;
    EventFrontend fe(rig, o);
    core::EventArray a, b;
    for (size_t k = 0; k < ev.size(); ++k) (k < cut ? a : b).push_back(ev[k]);
    std::vector<double> times;
    for (const auto& f : fe.process(a, a, a.t.back())) times.push_back(f.t);
    if (!b.empty())
      for (const auto& f : fe.process(b, b, b.t.back())) times.push_back(f.t);
    ASSERT_EQ(times.size(), expected.size()) << "cut " << cut;
    // Frames are stamped latency before the render (EventFrontendOptions::latency).
    for (size_t i = 0; i < times.size(); ++i)
      EXPECT_DOUBLE_EQ(times[i], expected[i] - o.latency) << i;
    EXPECT_EQ(fe.framesDeferred(), 1) << "cut " << cut;
    EXPECT_EQ(fe.eventsAbsorbedByDeferral(), 2409) << "cut " << cut;
  }
  EventFrontendOptions o;
  o.mode = FrameMode::kEventCount;
  o.events_per_frame = 300;
  o.max_frame_rate = 0.0;  // no limit
  EventFrontend fe(rig, o);
  EXPECT_EQ(fe.process(ev, ev, ev.t.back()).size(), 13u);  // 10 in the burst, 3 after
  EXPECT_EQ(fe.framesDeferred(), 0);
  o.max_frame_rate = -1.0;
  EXPECT_NE(o.validate().find("max_frame_rate"), std::string::npos);
}

// The one fixed-rate clock (frame_clock.h): the earliest event of either camera starts it, frame k
// is t_first + k * period to the bit (no accumulation), and process() makes its frames at exactly
// the times frameClock() announces (pipeline::Odometry cuts its batches there).
TEST(EventFrontend, FrameClockIsTheFrontEndsFrameTimes) {
  FrameClock c(30.0);
  core::EventArray none, left, right;
  c.start(none, none);
  EXPECT_FALSE(c.started());
  left.push_back({0.25, 1, 1, 1});
  right.push_back({0.125, 1, 1, 1});
  c.start(left, right);
  ASSERT_TRUE(c.started());
  c.start(none, left);  // started: no restart
  for (int k = 1; k <= 1000; ++k) {
    ASSERT_EQ(c.next(), 0.125 + static_cast<double>(k) * (1.0 / 30.0)) << k;
    c.advance();
  }

  const core::RigCalibration rig = pinholeRig(64, 48, 50, 0.1);
  EventFrontendOptions o;
  o.frame_rate = 100.0;
  EventFrontend fe(rig, o);
  core::EventArray ev;
  for (int k = 0; k < 300; ++k)
    ev.push_back(
        {0.0005 + 0.001 * k, static_cast<uint16_t>(k % 64), static_cast<uint16_t>(k % 48), 1});
  fe.startFrameClock(ev, none);  // the whole batch first, as Odometry does
  EXPECT_EQ(fe.frameClock().next(), 0.0005 + 0.01);
  std::vector<double> times;
  for (const auto& f : fe.process(ev, none, 0.2995)) times.push_back(f.t);
  ASSERT_EQ(times.size(), 29u);  // 0.0105 .. 0.2905
  FrameClock ref(100.0);
  ref.start(ev, none);
  // Rendered at the clock's times, stamped latency before them.
  ASSERT_GT(o.latency, 0.0);
  for (double t : times) {
    EXPECT_EQ(t, ref.next() - o.latency);
    ref.advance();
  }
  EXPECT_EQ(fe.frameClock().next(), ref.next());
}

TEST(EventFrontend, FixedRateAndEventCountFrameTimes) {
  const core::RigCalibration rig = pinholeRig(64, 48, 50, 0.1);
  core::EventArray ev;
  for (int k = 0; k < 1000; ++k)
    ev.push_back({0.001 * k, static_cast<uint16_t>(k % 64), static_cast<uint16_t>(k % 48), 1});
  {
    EventFrontendOptions o;
    o.frame_rate = 100.0;
    o.time_surface.eta = 0.025;  // the value below
    EventFrontend fe(rig, o);
    std::vector<double> times;
    // Two batches: [0, 0.5] and (0.5, 0.999].
    core::EventArray a, b;
    for (size_t k = 0; k < ev.size(); ++k) (ev.t[k] <= 0.5 ? a : b).push_back(ev[k]);
    for (const auto& f : fe.process(a, a, 0.5)) times.push_back(f.t);
    for (const auto& f : fe.process(b, b, 0.999)) times.push_back(f.t);
    ASSERT_EQ(times.size(), 99u);  // 0.01 .. 0.99
    EXPECT_NEAR(times.front(), 0.01 - o.latency, 1e-12);
    EXPECT_NEAR(times.back(), 0.99 - o.latency, 1e-9);
    // The surface of the last frame (0.99): pixel (20, 20) last fired at 0.98 (event 980),
    // 255 e^-0.4 = 170.7.
    EXPECT_NEAR(fe.image(0).at<uint8_t>(20, 20), 171, 1);
  }
  {
    EventFrontendOptions o;
    o.mode = FrameMode::kEventCount;
    o.events_per_frame = 300;
    EventFrontend fe(rig, o);
    std::vector<double> times;
    core::EventArray a, b;
    for (size_t k = 0; k < ev.size(); ++k) (k < 450 ? a : b).push_back(ev[k]);
    for (const auto& f : fe.process(a, a, a.t.back())) times.push_back(f.t);
    for (const auto& f : fe.process(b, b, b.t.back())) times.push_back(f.t);
    ASSERT_EQ(times.size(), 3u);  // events 300, 600, 900
    EXPECT_DOUBLE_EQ(times[0], ev.t[299] - o.latency);
    EXPECT_DOUBLE_EQ(times[1], ev.t[599] - o.latency);
    EXPECT_DOUBLE_EQ(times[2], ev.t[899] - o.latency);
  }
  {
    // latency 0: the render times themselves.
    EventFrontendOptions o;
    o.frame_rate = 100.0;
    o.latency = 0.0;
    EventFrontend fe(rig, o);
    const auto frames = fe.process(ev, ev, 0.999);
    ASSERT_EQ(frames.size(), 99u);
    EXPECT_NEAR(frames.front().t, 0.01, 1e-12);
  }
  EventFrontendOptions bad;
  bad.tracker.klt_levels = -1;
  EXPECT_EQ(bad.validate().rfind("tracker.klt_levels", 0), 0u);
  bad = EventFrontendOptions{};
  bad.latency = -0.001;
  EXPECT_EQ(bad.validate().rfind("latency", 0), 0u);
}

// ---------------------------------------------------------------- gyro prediction

TEST(GyroIntegrator, ExactForARateLinearInTimeAboutAFixedAxis) {
  // w(t) = (a + b t) n: rotations about one axis commute, so R_I1toI0 = Exp(n * int w dt) and the
  // midpoint rule on a linear rate is exact (between samples too: the rate is interpolated).
  const core::Vec3 n = core::Vec3(1, -2, 0.5).normalized();
  const double a = 0.7, b = -1.3;
  GyroIntegrator g;
  for (int k = 0; k <= 40; ++k) {
    const double t = 10.0 + 0.005 * k;
    EXPECT_TRUE(g.add(t, (a + b * (t - 10.0)) * n));
  }
  const double t0 = 10.0123, t1 = 10.1789;
  auto angle = [&](double t) { return a * (t - 10.0) + 0.5 * b * (t - 10.0) * (t - 10.0); };
  core::Mat3 R;
  ASSERT_TRUE(g.rotation(t0, t1, &R));
  EXPECT_LT((R - core::expSO3(n * (angle(t1) - angle(t0)))).norm(), 1e-12);
  // The bias is subtracted from every sample.
  g.setBias(0.1 * n);
  ASSERT_TRUE(g.rotation(t0, t1, &R));
  EXPECT_LT((R - core::expSO3(n * (angle(t1) - angle(t0) - 0.1 * (t1 - t0)))).norm(), 1e-12);
  // Zero-length interval.
  ASSERT_TRUE(g.rotation(t0, t0, &R));
  EXPECT_LT((R - core::Mat3::Identity()).norm(), 1e-15);
}

TEST(GyroIntegrator, OrderOfNonCommutingRotations) {
  // 0.1 s about x, then 0.1 s about y (piecewise constant, samples at the switch): the body
  // rotation is Exp(wx 0.1) Exp(wy 0.1), in that order (x_I0 = R_I1toI0 x_I1).
  GyroIntegrator g;
  const core::Vec3 wx(2, 0, 0), wy(0, 3, 0);
  for (int k = 0; k <= 10; ++k) g.add(0.01 * k, wx);
  for (int k = 0; k <= 10; ++k) g.add(0.1 + 1e-9 + 0.01 * k, wy);
  core::Mat3 R;
  ASSERT_TRUE(g.rotation(0.0, 0.2 + 1e-9, &R));
  // The 1 ns blend between the two rates contributes ~1e-9 rad.
  EXPECT_LT((R - core::expSO3(wx * 0.1) * core::expSO3(wy * 0.1)).norm(), 1e-8);
  EXPECT_GT((R - core::expSO3(wy * 0.1) * core::expSO3(wx * 0.1)).norm(), 1e-2);
}

TEST(GyroIntegrator, RefusesWhatItDoesNotCover) {
  GyroIntegrator g;
  core::Mat3 R;
  EXPECT_FALSE(g.rotation(0.0, 0.0, &R));  // no samples
  for (int k = 0; k <= 10; ++k) g.add(0.005 * k, core::Vec3(0, 0, 1));
  EXPECT_FALSE(g.add(0.02, core::Vec3::Zero()));              // not after the last
  EXPECT_FALSE(g.add(0.06, core::Vec3(std::nan(""), 0, 0)));  // non-finite
  EXPECT_EQ(g.size(), 11u);
  EXPECT_FALSE(g.rotation(-0.001, 0.01, &R));  // before the first sample
  EXPECT_FALSE(g.rotation(0.01, 0.051, &R));   // after the last
  EXPECT_FALSE(g.rotation(0.03, 0.02, &R));    // reversed
  EXPECT_TRUE(g.rotation(0.01, 0.049, &R));
  // A dropout longer than max_gap is not bridged.
  g.add(0.2, core::Vec3(0, 0, 1));
  EXPECT_FALSE(g.rotation(0.04, 0.1, &R));
  EXPECT_TRUE(g.rotation(0.04, 0.049, &R));
  // discardBefore keeps the sample a query from t needs.
  g.discardBefore(0.0325);
  EXPECT_TRUE(g.rotation(0.0325, 0.049, &R));
  EXPECT_FALSE(g.rotation(0.029, 0.049, &R));
}

TEST(StereoTracker, RotationPriorKeepsTracksThroughAFastPan) {
  // A pan of 0.3 rad about the camera's y axis between two frames: under a pure rotation the
  // image maps by the infinite homography H = K R K^-1 (x_C1 = R x_C0), here about 77 px at
  // the centre: beyond the reach of a 2-level KLT, trivial from the prediction.
  const core::RigCalibration rig = pinholeRig(320, 240, 250, 0.1);
  StereoTrackerOptions o;
  o.smoothing_kernel = 0;
  o.stereo = false;
  o.klt_levels = 2;
  o.temporal_ransac = false;  // a pure rotation makes every epipolar geometry degenerate
  const core::Mat3 R = core::expSO3(core::Vec3(0, 0.3, 0));
  core::Mat3 K;
  K << 250, 0, 159.5, 0, 250, 119.5, 0, 0, 1;
  const core::Mat3 H = K * R * K.inverse();
  const cv::Mat I0 = tsTexture(320, 240, 0, 0);
  cv::Mat Hcv(3, 3, CV_64F), I1;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) Hcv.at<double>(r, c) = H(r, c);
  cv::warpPerspective(I0, I1, Hcv, I0.size(), cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar(0));
  auto run = [&](bool prior, std::vector<double>* err) {
    StereoTracker tracker(rig, o);
    const TrackedFrame f0 = tracker.track(0.0, I0, I0);
    std::map<uint64_t, core::Vec2> first;
    for (const auto& f : f0.features) first[f.id] = f.uv[0];
    if (prior) tracker.setRotationPrior(R);
    const TrackedFrame f1 = tracker.track(0.033, I1, I1);
    EXPECT_EQ(tracker.stats().rotation_prior, prior);
    size_t expected = 0;  // features whose true position stays well inside the image
    for (const auto& [id, uv] : first) {
      const core::Vec3 h = H * core::Vec3(uv.x(), uv.y(), 1.0);
      const core::Vec2 p = h.head<2>() / h.z();
      if (p.x() > 15 && p.y() > 15 && p.x() < 305 && p.y() < 225) ++expected;
    }
    for (const auto& f : f1.features) {
      if (f.age != 2) continue;
      const core::Vec3 h = H * core::Vec3(first.at(f.id).x(), first.at(f.id).y(), 1.0);
      err->push_back((f.uv[0] - h.head<2>() / h.z()).norm());
    }
    return expected;
  };
  std::vector<double> with, without;
  const size_t expected = run(true, &with);
  run(false, &without);
  ASSERT_GT(expected, 20u);
  ASSERT_GE(with.size(), expected * 8 / 10);
  std::sort(with.begin(), with.end());
  // The warp is not a pure shift: across the image H's local Jacobian shears and scales the
  // patch by up to ~10 %, which a translation-only KLT absorbs as a fraction of a pixel.
  EXPECT_LT(with[with.size() / 2], 0.3);
  EXPECT_LT(with[with.size() * 9 / 10], 1.0);
  // Without the prior the KLT cannot reach (most of) them: the prediction is what keeps them.
  size_t good_without = 0;
  for (double e : without) good_without += e < 1.0;
  std::printf(
      "pan 0.3 rad: %zu features in view, tracked with prior %zu (median %.3f px), "
      "without %zu (%zu within 1 px)\n",
      expected, with.size(), with[with.size() / 2], without.size(), good_without);
  EXPECT_LT(good_without, with.size() / 2);
}
