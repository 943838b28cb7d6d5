// Spline evaluation and IMU synthesis cost per sample.
#include <benchmark/benchmark.h>

#include "simulator/motion/imu_synthesizer.h"
#include "simulator/motion/trajectory_generators.h"

namespace {

using esvio::sim::Se3Spline;

const Se3Spline& handheld() {
  static const Se3Spline s = esvio::sim::handheldTrajectory({}, 1);
  return s;
}

void BM_SplinePose(benchmark::State& state) {
  const Se3Spline& s = handheld();
  double t = s.t0();
  const double step = (s.t1() - s.t0()) / 10007.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(s.pose(t));
    t += step;
    if (t > s.t1()) t = s.t0();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SplinePose);

void BM_SplineEvaluateKinematics(benchmark::State& state) {
  const Se3Spline& s = handheld();
  double t = s.t0();
  const double step = (s.t1() - s.t0()) / 10007.0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(s.evaluate(t));
    t += step;
    if (t > s.t1()) t = s.t0();
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SplineEvaluateKinematics);

void BM_ImuSynthesizeOneSecond(benchmark::State& state) {
  const Se3Spline& s = handheld();
  esvio::sim::ImuSynthOptions o;
  const esvio::sim::ImuSynthesizer synth(o);
  std::size_t n = 0;
  for (auto _ : state) {
    const auto r = synth.synthesize(s, 1.0, 2.0);
    n += r.samples.size();
    benchmark::DoNotOptimize(r.samples.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(n));  // items = IMU samples
}
BENCHMARK(BM_ImuSynthesizeOneSecond)->Unit(benchmark::kMillisecond);

void BM_FitHandheldSamples(benchmark::State& state) {
  const auto samples = handheld().sample(200.0);
  for (auto _ : state) benchmark::DoNotOptimize(Se3Spline::fit(samples, 0.05, 1e-3));
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(samples.size()));
}
BENCHMARK(BM_FitHandheldSamples)->Unit(benchmark::kMillisecond);

}  // namespace
