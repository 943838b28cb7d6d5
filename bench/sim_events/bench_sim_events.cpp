// Event synthesis throughput and the simulator's real-time factor.
//  BM_EventGeneratorStep : one VGA log-intensity update + crossings (pixel updates/s, events/s),
//                          on a drifting grating (a dense, realistic event load).
//  BM_NoiseInjector      : noise of the "default"/"noisy" presets for a 1 ms interval at VGA.
//  BM_StepWarped         : one motion-compensated interval at VGA (EventGenerator::stepWarped
//                          with half-pixel images), a smooth random texture moving 6.7 px, with
//                          and without the exact sample bounds (samples/s, events/s).
//  BM_SimulateBaseline / BM_SimulateLinear2Threads / BM_SimulateWarp /
//  BM_SimulateWarpBeforeHalfPixels / BM_SimulateWarpSrgbTextures /
//  BM_SimulateWarpEverySample / BM_SimulateWarpSceneOrder / BM_SimulateWarpSparseSamples /
//  BM_SimulateWarpFloor100Hz / BM_SimulateWarpCurved8px / BM_SimulateWarpStraightPaths /
//  BM_SimulateWarp16px :
//                          the whole stream (stereo
//                          render + events + noise + IMU), office / vector (VGA) and desk / rpg
//                          (240 x 180), today's path, its two-thread form, the motion-compensated
//                          path, that path before half-pixel images, with sRGB8 textures and
//                          evaluating every warped sample;
//                          counter "rtf" = simulated seconds per wall second.
// The generator step on a static image is the baseline of the first family (same binary).
#include <benchmark/benchmark.h>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <memory>

#include "simulator/events/event_generator.h"
#include "simulator/events/noise_model.h"
#include "simulator/sim/rig_presets.h"
#include "simulator/sim/simulation.h"
#include "simulator/sim/trajectory_source.h"
#include "tools/common/cli.h"

using namespace esvio;

namespace {
// The allocator settings every tool makes before it runs (tools/common/cli.h): esvio_sim's
// image-sized buffers then stay in the heap instead of being mapped and page-faulted in afresh.
// Before 2026-12-25 (night) this bench ran without them.
[[maybe_unused]] const bool kToolHeap = (tools::keepLargeBuffersInTheHeap(), true);
}  // namespace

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

namespace {
// A smooth random texture (Gaussian-filtered uniform noise, sigma 2.5 px at output resolution),
// intensity in [0.3, 0.7], evaluated on a grid of spacing `step` output px offset by (ox, oy):
// step 1 gives an output image, step 0.5 a half-pixel image (2 h - 1) x (2 w - 1).
struct SmoothTexture {
  cv::Mat fine;  // at 1/4 px, with a margin of 64 px
  static constexpr int kSub = 4, kMargin = 64;
  SmoothTexture(int w, int h) {
    cv::Mat noise((h + 2 * kMargin) * kSub, (w + 2 * kMargin) * kSub, CV_32FC1);
    cv::RNG rng(7);
    rng.fill(noise, cv::RNG::UNIFORM, 0.0, 1.0);
    cv::GaussianBlur(noise, fine, cv::Size(0, 0), 2.5 * kSub);
    cv::normalize(fine, fine, 0.3, 0.7, cv::NORM_MINMAX);
  }
  cv::Mat sample(int cols, int rows, double step, double ox, double oy) const {
    cv::Mat out(rows, cols, CV_32FC1);
    for (int j = 0; j < rows; ++j)
      for (int i = 0; i < cols; ++i) {
        const int u = static_cast<int>(std::lround((i * step + ox + kMargin) * kSub));
        const int v = static_cast<int>(std::lround((j * step + oy + kMargin) * kSub));
        out.at<float>(j, i) = fine.at<float>(v, u);
      }
    return out;
  }
};
}  // namespace

static void BM_StepWarped(benchmark::State& state) {
  const int w = 640, h = 480;
  const float dx = 6.0f, dy = 3.0f;  // image motion per interval [px]
  const SmoothTexture tex(w, h);
  sim::EventGeneratorOptions opt;
  sim::eventGeneratorPreset("default", &opt);
  opt.warp_sample_bounds = state.range(0) != 0;
  cv::Mat I[2], Ih[2], L[2], H[2];
  for (int k = 0; k < 2; ++k) {
    I[k] = tex.sample(w, h, 1.0, -k * dx, -k * dy);  // the texture moves by (dx, dy)
    Ih[k] = tex.sample(2 * w - 1, 2 * h - 1, 0.5, -k * dx, -k * dy);
    sim::EventGenerator::logImage(I[k], opt.log_eps, &L[k]);
    sim::EventGenerator::logImage(Ih[k], opt.log_eps, &H[k]);
  }
  const cv::Mat d(h, w, CV_32FC2, cv::Scalar(dx, dy));  // d0 = d1 for a translation
  // Arg 2: the same along curved paths (c0 = c1, a bend of 0.28 px at mid-interval), as the
  // simulator's default warp passes them.
  const bool curved = state.range(0) == 2;
  const cv::Mat c(h, w, CV_32FC2, cv::Scalar(1.0f, -0.5f));
  size_t events = 0;
  uint64_t samples = 0, evaluated = 0;
  for (auto _ : state) {
    state.PauseTiming();
    sim::EventGenerator gen(w, h, opt);
    gen.reset(I[0], 0.0);
    core::EventArray out;
    state.ResumeTiming();
    gen.stepWarped(L[0], d, L[1], d, I[1], 0.25, 64, 0.01, &out, &H[0], &H[1],
                   curved ? &c : nullptr, curved ? &c : nullptr);
    events += out.size();
    samples += gen.warpStats().samples;
    evaluated += gen.warpStats().evaluated;
    benchmark::DoNotOptimize(out.t.data());
  }
  state.counters["samples/s"] = benchmark::Counter(double(samples), benchmark::Counter::kIsRate);
  state.counters["events/s"] = benchmark::Counter(double(events), benchmark::Counter::kIsRate);
  // The share of the warped samples that were looked up (the others' bounds lay in the band).
  state.counters["evaluated"] = samples > 0 ? double(evaluated) / double(samples) : 0.0;
  const char* labels[] = {"every sample (baseline)", "exact sample bounds",
                          "exact sample bounds, curved paths"};
  state.SetLabel(labels[state.range(0)]);
}
BENCHMARK(BM_StepWarped)->Arg(0)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond);

// The whole stream of one scene / rig / handheld motion with the "default" noise, today's code
// path (sim::baselineOptions: linear interpolation, renders every 0.5 px, supersampling 2) against
// the two-thread and motion-compensated variants, same process, same trajectory segment. Setup
// (scene upload, undistortion maps) is excluded: it is paid once per run, not per simulated second.
// Counter "rtf" = simulated seconds per wall second.
//   bench_sim_events --benchmark_filter=BM_Simulate --benchmark_repetitions=3
//     --benchmark_report_aggregates_only=true
namespace {
struct SimCase {
  const char* scene;
  const char* rig;
  double duration;
};
// 0, 1: short windows (every mode, the baselines included) of a 1 s trajectory; 2, 3: whole
// seconds, for the warp modes only, of trajectories made 2 s and 3 s long (the same generator and
// seed; the generator's motion depends on its length, so these are other, busier motions: 11 M
// events/s for the office's two cameras against 5.7 M in its short window). The short windows
// flatter a whole run's real-time factor; 2 and 3 are closer to what a user's run sees.
const SimCase kSimCases[] = {{"office", "vector", 0.1},
                             {"desk", "rpg", 0.3},
                             {"office", "vector", 1.0},
                             {"desk", "rpg", 2.0}};

// mode 0: today's path (linear, 0.5 px, supersampling 2, one thread); 1: the same with the
// second thread (identical events); 2: motion-compensated interpolation with its defaults (renders
// 12 px apart along curved paths, at least 50 Hz, warped samples 0.33 px apart, half-pixel
// images, fine resampling of distorted cameras),
// supersampling 2 with the renderer's separate depth pass (its default), two threads (sharing
// the cameras' row bands, with the drawing thread once its draws are done); 3: the
// motion-compensated path before half-pixel images (2026-12-23: at least 200 Hz, output images
// warped, former resampling); 4: mode 2 with sRGB8 textures (RendererOptions::textures, the
// storage before 2026-12-24 (evening)); 5: mode 2 evaluating every warped sample
// (EventGeneratorOptions::warp_sample_bounds off, the path before 2026-12-24 (night)); 6: mode 2
// drawing the parts in the scene's order (RendererOptions::DrawOrder::kAsLoaded, the order before
// 2026-12-25); 7: mode 2 with a pixel's warped samples 0.5 px apart (the spacing before
// 2026-12-25; 0.25 px now), textures filtered per supersample (the rule before 2026-12-25)
// and at least 100 renders per second: the defaults at the start of 2026-12-25; 8: mode 2 with
// at least 100 renders per second and textures filtered for half an output pixel (the defaults
// until later on 2026-12-25; then 50 Hz and 0.75 px: simulator/README.md, "A render floor of
// 50 Hz"); 9: mode 2 with renders 8 px apart (the cost of the curved paths at the straight ones'
// spacing; 12 px until 2026-12-25 (night), when that became the default); 10: mode 2 warping along
// straight paths (the chord between renders, the default until 2026-12-25 (night); modes 3, 7 and
// 8, earlier defaults, keep them too); 11: mode 2 with renders 16 px apart. Modes 2-5 and 7-10 draw
// front to back.
void simulateCase(benchmark::State& state, int mode) {
  const SimCase& c = kSimCases[state.range(0)];
  const render::Scene scene =
      render::Scene::load(std::string(ESVIO_SOURCE_DIR) + "/scenes/" + c.scene + ".yaml");
  sim::SimulationOptions opt;
  sim::rigPreset(c.rig, &opt.rig);
  sim::eventGeneratorPreset("default", &opt.events);
  sim::noisePreset("default", &opt.noise);
  opt = sim::baselineOptions(opt);
  opt.threads = mode == 0 ? 1 : 2;
  if (mode >= 2) {
    const bool current = mode != 3;
    opt.interpolation = sim::Interpolation::kMotionCompensated;
    opt.render.separate_depth_pass = true;
    opt.render.fine_resampling = current;
    opt.warp_half_pixel = current;
    opt.mc_render_pixel_motion = current ? 0.0 : 4.0;  // 0: the default (12 px, curved paths)
    opt.mc_min_rate_hz = current ? 0.0 : 200.0;
  }
  if (mode == 7) opt.mc_sample_pixel_motion = 0.5;  // and baselineOptions' texture rule
  if (mode == 7 || mode == 8) opt.mc_min_rate_hz = 100.0;
  if (mode == 9) opt.mc_render_pixel_motion = 8.0;
  if (mode == 11) opt.mc_render_pixel_motion = 16.0;
  if (mode == 3 || mode == 7 || mode == 8 || mode == 10) opt.warp_curved_paths = false;
  if (mode == 2 || mode >= 5)
    opt.render.textures = render::RendererOptions{}.textures;  // baselineOptions: sRGB8
  if (mode == 5) opt.events.warp_sample_bounds = false;
  if (mode >= 2 && mode != 6) opt.render.draw_order = render::RendererOptions{}.draw_order;
  // baselineOptions filters textures per supersample, the rule of the paths before 2026-12-25
  // (modes 3 and 7 keep it).
  if (mode >= 2 && mode != 3 && mode != 7)
    opt.render.texture_footprint_px =
        mode == 8 ? 0.5 : render::RendererOptions{}.texture_footprint_px;
  opt.duration = c.duration;
  const sim::Se3Spline traj = sim::makeTrajectory("handheld", sim::motionRegionOf(scene), opt.rig,
                                                  c.duration <= 0.5 ? 1.0 : 1.0 + c.duration, 3);
  opt.t_start = traj.t0() + 0.5;
  size_t events = 0, renders = 0;
  {
    // Warm-up, untimed: llvmpipe compiles shader variants at the first draws. Without this a
    // 0.1 s run charged that to whichever case ran first (measured: the sRGB8 and luminance
    // cases swapped places with the order they ran in; with it they do not).
    sim::SimulationOptions warm = opt;
    warm.duration = 0.02;
    sim::Simulation simulation(warm, scene, traj);
    sim::SimPacket p;
    while (simulation.next(&p)) {
    }
  }
  for (auto _ : state) {
    state.PauseTiming();
    auto simulation = std::make_unique<sim::Simulation>(opt, scene, traj);
    state.ResumeTiming();
    sim::SimPacket p;
    while (simulation->next(&p)) {
      events += p.events[0].size() + p.events[1].size();
      ++renders;
    }
    state.PauseTiming();
    simulation.reset();
    state.ResumeTiming();
  }
  const double sim_seconds = opt.duration * state.iterations();
  state.counters["rtf"] = benchmark::Counter(sim_seconds, benchmark::Counter::kIsRate);
  state.counters["renders/sim_s"] = double(renders) / sim_seconds;
  state.counters["Mev/sim_s"] = double(events) / sim_seconds / 1e6;
  const char* names[] = {" baseline (linear, 1 thread)",
                         " linear, 2 threads",
                         " warp, 2 threads",
                         " warp before half pixels, 2 threads",
                         " warp with sRGB8 textures, 2 threads",
                         " warp sampling every sample, 2 threads",
                         " warp drawing in the scene's order, 2 threads",
                         " warp, 0.5 px samples, 100 Hz floor (start of 2026-12-25), 2 threads",
                         " warp, 100 Hz floor, 0.5 px texture footprint (before), 2 threads",
                         " warp, renders 8 px apart (curved paths), 2 threads",
                         " warp along straight paths (before), 2 threads",
                         " warp, renders 16 px apart, 2 threads"};
  state.SetLabel(std::string(c.scene) + " " + c.rig + names[mode]);
}
}  // namespace

static void BM_SimulateBaseline(benchmark::State& state) { simulateCase(state, 0); }
static void BM_SimulateLinear2Threads(benchmark::State& state) { simulateCase(state, 1); }
static void BM_SimulateWarp(benchmark::State& state) { simulateCase(state, 2); }
static void BM_SimulateWarpBeforeHalfPixels(benchmark::State& state) { simulateCase(state, 3); }
static void BM_SimulateWarpSrgbTextures(benchmark::State& state) { simulateCase(state, 4); }
static void BM_SimulateWarpEverySample(benchmark::State& state) { simulateCase(state, 5); }
static void BM_SimulateWarpSceneOrder(benchmark::State& state) { simulateCase(state, 6); }
static void BM_SimulateWarpSparseSamples(benchmark::State& state) { simulateCase(state, 7); }
static void BM_SimulateWarpFloor100Hz(benchmark::State& state) { simulateCase(state, 8); }
static void BM_SimulateWarpCurved8px(benchmark::State& state) { simulateCase(state, 9); }
static void BM_SimulateWarpStraightPaths(benchmark::State& state) { simulateCase(state, 10); }
static void BM_SimulateWarp16px(benchmark::State& state) { simulateCase(state, 11); }
BENCHMARK(BM_SimulateBaseline)
    ->DenseRange(0, 1)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK(BM_SimulateLinear2Threads)
    ->DenseRange(0, 1)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK(BM_SimulateWarp)
    ->DenseRange(0, 3)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK(BM_SimulateWarpBeforeHalfPixels)
    ->DenseRange(0, 1)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK(BM_SimulateWarpSrgbTextures)
    ->DenseRange(0, 1)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK(BM_SimulateWarpEverySample)
    ->DenseRange(0, 3)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK(BM_SimulateWarpSceneOrder)
    ->DenseRange(0, 3)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK(BM_SimulateWarpSparseSamples)
    ->DenseRange(0, 3)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK(BM_SimulateWarpFloor100Hz)
    ->DenseRange(0, 3)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK(BM_SimulateWarpCurved8px)
    ->DenseRange(0, 3)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK(BM_SimulateWarpStraightPaths)
    ->DenseRange(0, 3)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
BENCHMARK(BM_SimulateWarp16px)
    ->DenseRange(0, 3)
    ->Unit(benchmark::kSecond)
    ->Iterations(1)
    ->UseRealTime();
