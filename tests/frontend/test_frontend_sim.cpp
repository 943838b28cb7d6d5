// End-to-end: the front-end on a short simulated stereo sequence, scored against ground truth.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "estimator/frontend/event_frontend.h"
#include "estimator/frontend_eval/track_truth.h"
#include "simulator/render/renderer.h"
#include "tests/simulation/sim_fixture.h"
#include "tests/test_util.h"

using namespace esvio;
namespace test = esvio::test;
namespace fs = std::filesystem;

namespace {

/// Front-end settings for the 160 x 120 test rig (a quarter of the VGA defaults' scales).
frontend::EventFrontendOptions smallRigOptions() {
  frontend::EventFrontendOptions o;
  o.frame_rate = 30.0;
  o.tracker.max_features = 60;
  o.tracker.min_distance = 6.0;
  o.tracker.klt_window = 15;
  o.tracker.klt_levels = 2;
  return o;
}

struct SeqResult {
  frontend::truth::TrackQuality q;
  size_t events = 0;
};

SeqResult runSequence(const fs::path& dir, const std::string& preset, double duration,
                      uint64_t seed, double max_rate_hz = 2000.0) {
  const render::Scene scene = render::Scene::load(sim::fixture::writeRoomScene(dir));
  sim::SimulationOptions opt = sim::fixture::shortRunOptions(duration, seed);
  EXPECT_TRUE(sim::noisePreset(preset, &opt.noise));
  EXPECT_TRUE(sim::eventGeneratorPreset(preset, &opt.events));
  const sim::Se3Spline traj =
      sim::makeTrajectory("handheld", sim::motionRegionOf(scene), opt.rig, duration + 0.5, seed);
  opt.t_start = traj.t0();
  // The textured room at 160 x 120 drives the adaptive sampler to ~12 kHz renders (hard texture
  // edges change log intensity fast); 2 kHz (<= 0.5 px motion at 1000 px/s) keeps a run to a
  // few seconds at the cost of coarser event timing, which only makes the test harder.
  opt.sampling.max_rate_hz = max_rate_hz;
  const double td = opt.rig.timeshift_cam_imu;

  SeqResult run;
  std::vector<frontend::TrackedFrame> frames;
  const auto wall0 = std::chrono::steady_clock::now();
  size_t packets = 0;
  {
    sim::Simulation simulation(opt, scene, traj);
    frontend::EventFrontend fe(opt.rig, smallRigOptions());
    sim::SimPacket p;
    while (simulation.next(&p)) {
      run.events += p.events[0].size();
      ++packets;
      for (auto& f : fe.process(p.events[0], p.events[1], p.t_end - td))
        frames.push_back(std::move(f));
    }
  }
  const auto wall1 = std::chrono::steady_clock::now();
  // Depth at the exact frame times from a renderer of our own (the simulation's renders are at
  // its adaptive times).
  render::Renderer renderer(std::make_shared<render::GlContext>(), scene, opt.render);
  frontend::truth::TrackEvaluator eval(opt.rig);
  for (const auto& f : frames) {
    const double tau = f.t + td;  // camera clock -> true (IMU) time
    std::array<core::Pose, 2> T_CtoW;
    for (int i = 0; i < 2; ++i) T_CtoW[i] = traj.pose(tau) * opt.rig.cam[i].T_CtoI;
    eval.addFrame(f, T_CtoW, renderer.render(T_CtoW[0], opt.rig.cam[0].model).depth);
  }
  run.q = eval.summary();
  const auto wall2 = std::chrono::steady_clock::now();
  std::printf("[%s] %zu render intervals, simulation + front-end %.1f s, ground truth %.1f s\n",
              preset.c_str(), packets, std::chrono::duration<double>(wall1 - wall0).count(),
              std::chrono::duration<double>(wall2 - wall1).count());
  std::printf(
      "[%s] frames %zu, features/frame %.1f, temporal err mean %.3f median %.3f p90 %.3f "
      "px (n %zu), stereo precision %.3f (n %zu, median %.3f px), stereo ratio %.2f, "
      "track length median %.0f p90 %.0f, no truth %zu, left events %zu\n",
      preset.c_str(), run.q.frames, run.q.features_per_frame, run.q.temporal_error.mean,
      run.q.temporal_error.p50, run.q.temporal_error.p90, run.q.temporal_error.n,
      run.q.stereo_precision, run.q.stereo_error.n, run.q.stereo_error.p50, run.q.stereo_ratio,
      run.q.track_length.p50, run.q.track_length.p90, run.q.no_truth, run.events);
  return run;
}

}  // namespace

TEST(FrontendSimulation, DefaultPresetMeetsErrorBounds) {
  const SeqResult r = runSequence(test::scratchDir(), "default", 0.4, 3);
  ASSERT_GE(r.q.frames, 10u);
  EXPECT_GT(r.q.features_per_frame, 30.0);
  ASSERT_GT(r.q.temporal_error.n, 200u);
  EXPECT_LT(r.q.temporal_error.mean, 1.0);
  ASSERT_GT(r.q.stereo_error.n, 200u);
  EXPECT_GT(r.q.stereo_precision, 0.95);
  EXPECT_GE(r.q.track_length.p50, 4.0);
}

// The "extreme" preset (5 Hz/px background, hot pixels, 1 ms jitter, 5 % drops, slow pixels):
// tracking degrades but stays usable (measured: 0.93 px mean, 100 % stereo precision).
TEST(FrontendSimulation, ExtremePresetDegradesGracefully) {
  const SeqResult r = runSequence(test::scratchDir(), "extreme", 0.4, 3);
  ASSERT_GE(r.q.frames, 10u);
  EXPECT_GT(r.q.features_per_frame, 30.0);
  ASSERT_GT(r.q.temporal_error.n, 200u);
  EXPECT_LT(r.q.temporal_error.mean, 2.0);
  ASSERT_GT(r.q.stereo_error.n, 200u);
  EXPECT_GT(r.q.stereo_precision, 0.9);
}

// frontend.threads = 2 records and renders the right camera's surface on a second thread: the
// frames must be the same, bit for bit, as with one thread, on a real simulated stream (default
// noise) fed in the simulator's packets. 320x240: smaller sensors stay on one thread.
TEST(FrontendSimulation, OneOrTwoThreadsGiveTheSameFrames) {
  const fs::path dir = test::scratchDir();
  const render::Scene scene = render::Scene::load(sim::fixture::writeRoomScene(dir));
  const double duration = 0.4;
  sim::SimulationOptions opt = sim::fixture::shortRunOptions(duration, 7);
  sim::rigPreset("vector", &opt.rig);
  for (auto& c : opt.rig.cam) {
    const core::Vec4 F = c.model.intrinsics();
    c.model = core::CameraModel(
        320, 240, core::Vec4(F[0] / 2, F[1] / 2, (F[2] + 0.5) / 2 - 0.5, (F[3] + 0.5) / 2 - 0.5),
        c.model.model(), c.model.distortion());
  }
  const sim::Se3Spline traj =
      sim::makeTrajectory("handheld", sim::motionRegionOf(scene), opt.rig, duration + 0.5, 7);
  opt.t_start = traj.t0();
  opt.sampling.max_rate_hz = 2000.0;
  frontend::EventFrontendOptions o1, o2;
  o1.tracker = o2.tracker = frontend::StereoTrackerOptions::forImageWidth(320);
  o1.threads = 1;
  o2.threads = 2;
  frontend::EventFrontend fe1(opt.rig, o1), fe2(opt.rig, o2);
  std::vector<frontend::TrackedFrame> f1, f2;
  sim::Simulation simulation(opt, scene, traj);
  sim::SimPacket p;
  while (simulation.next(&p)) {
    for (auto& f : fe1.process(p.events[0], p.events[1], p.t_end)) f1.push_back(std::move(f));
    for (auto& f : fe2.process(p.events[0], p.events[1], p.t_end)) f2.push_back(std::move(f));
  }
  ASSERT_GE(f1.size(), 10u);  // 30 Hz over 0.4 s
  ASSERT_EQ(f1.size(), f2.size());
  std::size_t features = 0;
  for (std::size_t k = 0; k < f1.size(); ++k) {
    ASSERT_EQ(f1[k].t, f2[k].t) << k;
    ASSERT_EQ(f1[k].features.size(), f2[k].features.size()) << k;
    for (std::size_t j = 0; j < f1[k].features.size(); ++j) {
      const auto &a = f1[k].features[j], &b = f2[k].features[j];
      ASSERT_EQ(a.id, b.id);
      ASSERT_EQ(a.has_right, b.has_right);
      ASSERT_EQ(a.age, b.age);
      for (int c = 0; c < 2; ++c) {
        ASSERT_EQ(a.uv[c], b.uv[c]) << k << " " << j;
        ASSERT_EQ(a.xn[c], b.xn[c]) << k << " " << j;
      }
    }
    features += f1[k].features.size();
  }
  EXPECT_GT(features, 10u * f1.size());  // frames with features, not empty ones
  for (int c = 0; c < 2; ++c) {
    EXPECT_EQ(cv::norm(fe1.image(c), fe2.image(c), cv::NORM_INF), 0.0);
    EXPECT_EQ(fe1.timeSurface(c).eventsSkipped(), fe2.timeSurface(c).eventsSkipped());
  }
}
