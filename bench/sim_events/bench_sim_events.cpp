// Event synthesis throughput and the simulator's real-time factor.
//  BM_EventGeneratorStep : one VGA log-intensity update + crossings (pixel updates/s, events/s),
//                          on a drifting grating (a dense, realistic event load).
//  BM_NoiseInjector      : noise of the "default"/"noisy" presets for a 1 ms interval at VGA.
//  BM_SimulateOffice     : the whole stream (stereo render + events + noise + IMU) for VGA stereo in
//                          the office scene; counter "rtf" = simulated seconds per wall second.
// The generator step on a static image is the baseline of the first family (same binary).
#include <benchmark/benchmark.h>

#include <cmath>

#include "simulator/events/event_generator.h"
#include "simulator/events/noise_model.h"
#include "simulator/sim/rig_presets.h"
#include "simulator/sim/simulation.h"
#include "simulator/sim/trajectory_source.h"

using namespace esvio;

namespace {
cv::Mat grating(int w, int h, double t) {
  cv::Mat I(h, w, CV_32FC1);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      I.at<float>(y, x) = static_cast<float>(0.5 + 0.4 * std::sin(0.2 * x + 0.1 * y - 40.0 * t));
  return I;
}
}  // namespace

static void BM_EventGeneratorStep(benchmark::State& state) {
  const bool moving = state.range(0) != 0;
  const int w = 640, h = 480;
  sim::EventGeneratorOptions opt;
  sim::eventGeneratorPreset("default", &opt);
  sim::EventGenerator gen(w, h, opt);
  std::vector<cv::Mat> frames;
  for (int k = 0; k < 16; ++k) frames.push_back(grating(w, h, moving ? k * 1e-3 : 0.0));
  gen.reset(frames[0], 0.0);
  double t = 0.0;
  size_t events = 0;
  int k = 1;
  for (auto _ : state) {
    core::EventArray out;
    t += 1e-3;
    gen.step(frames[k], t, &out);
    k = k % 15 + 1;
    events += out.size();
    benchmark::DoNotOptimize(out.t.data());
  }
  state.counters["pixel_updates/s"] =
      benchmark::Counter(double(w) * h * state.iterations(), benchmark::Counter::kIsRate);
  state.counters["events/s"] = benchmark::Counter(double(events), benchmark::Counter::kIsRate);
  state.SetLabel(moving ? "moving grating" : "static (baseline)");
}
BENCHMARK(BM_EventGeneratorStep)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

static void BM_NoiseInjector(benchmark::State& state) {
  sim::NoiseOptions opt;
  sim::noisePreset(state.range(0) == 0 ? "default" : "noisy", &opt);
  sim::NoiseInjector inj(640, 480, opt);
  const cv::Mat I(480, 640, CV_32FC1, cv::Scalar(0.5f));
  double t = 0.0;
  for (auto _ : state) {
    core::EventArray ev;
    std::vector<uint8_t> labels;
    inj.apply(t, t + 1e-3, I, &ev, &labels);
    t += 1e-3;
    benchmark::DoNotOptimize(labels.data());
  }
  state.SetLabel(state.range(0) == 0 ? "default" : "noisy");
}
BENCHMARK(BM_NoiseInjector)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);

static void BM_SimulateOffice(benchmark::State& state) {
  const render::Scene scene = render::Scene::load(std::string(ESVIO_SOURCE_DIR) + "/scenes/office.yaml");
  sim::SimulationOptions opt;
  sim::rigPreset("vector", &opt.rig);
  sim::eventGeneratorPreset("default", &opt.events);
  sim::noisePreset("default", &opt.noise);
  opt.render.supersampling = static_cast<int>(state.range(0));
  opt.duration = 0.02;
  const sim::Se3Spline traj =
      sim::makeTrajectory("handheld", sim::motionRegionOf(scene), opt.rig, 1.0, 3);
  opt.t_start = traj.t0() + 0.5;
  size_t events = 0, renders = 0;
  for (auto _ : state) {
    sim::Simulation simulation(opt, scene, traj);
    sim::SimPacket p;
    while (simulation.next(&p)) {
      events += p.events[0].size() + p.events[1].size();
      ++renders;
    }
  }
  const double sim_seconds = opt.duration * state.iterations();
  state.counters["rtf"] = benchmark::Counter(sim_seconds, benchmark::Counter::kIsRate);
  state.counters["renders/s"] = benchmark::Counter(double(renders), benchmark::Counter::kIsRate);
  state.counters["events/s"] = benchmark::Counter(double(events), benchmark::Counter::kIsRate);
  state.SetLabel("office VGA stereo, supersampling " + std::to_string(state.range(0)));
}
BENCHMARK(BM_SimulateOffice)->Arg(1)->Arg(2)->Unit(benchmark::kSecond)->Iterations(1)
    ->UseRealTime();
