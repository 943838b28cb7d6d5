// Render cost per frame on llvmpipe: one VGA (640 x 480) pinhole render per bundled scene and a
// VGA stereo pair, without and with supersampling, plus the DAVIS240 radtan path.
//   bench_render --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <ctime>
#include <map>
#include <memory>

#include "simulator/render/clutter_scene.h"
#include "simulator/render/renderer.h"

namespace {

using esvio::core::CameraModel;
using esvio::core::DistortionModel;
using esvio::core::Pose;
using esvio::core::Vec4;
using namespace esvio::render;

const char* kScenes[] = {"office", "street", "desk"};

std::shared_ptr<GlContext> context() {
  static auto ctx = std::make_shared<GlContext>();
  return ctx;
}

const Scene& scene(int i) {
  static std::map<int, Scene> scenes;
  auto it = scenes.find(i);
  if (it == scenes.end())
    it = scenes
             .emplace(
                 i, Scene::load(std::string(ESVIO_SOURCE_DIR) + "/scenes/" + kScenes[i] + ".yaml"))
             .first;
  return it->second;
}

Renderer& renderer(int scene_index, int supersampling) {
  static std::map<std::pair<int, int>, std::unique_ptr<Renderer>> renderers;
  auto& r = renderers[{scene_index, supersampling}];
  if (!r) {
    RendererOptions opt;
    opt.supersampling = supersampling;
    r = std::make_unique<Renderer>(context(), scene(scene_index), opt);
  }
  return *r;
}

const CameraModel kVga(640, 480, Vec4(320, 320, 319.5, 239.5), DistortionModel::kRadTan,
                       Vec4::Zero());
const CameraModel kDavis(240, 180, Vec4(196.639, 196.733, 105.064, 72.4717),
                         DistortionModel::kRadTan,
                         Vec4(-0.336733, 0.111789, -0.00140053, -0.000459594));

void BM_RenderVga(benchmark::State& state) {
  const int si = static_cast<int>(state.range(0));
  Renderer& r = renderer(si, static_cast<int>(state.range(1)));
  const Pose T = scene(si).views.front().T_CtoW;
  r.render(T, kVga);  // warm-up: shader JIT, framebuffer allocation
  for (auto _ : state) benchmark::DoNotOptimize(r.render(T, kVga));
  state.SetLabel(std::string(kScenes[si]) + " ss" + std::to_string(state.range(1)));
}
BENCHMARK(BM_RenderVga)
    ->ArgsProduct({{0, 1, 2}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5);

void BM_RenderVgaStereoPair(benchmark::State& state) {
  Renderer& r = renderer(0, static_cast<int>(state.range(0)));
  const Pose T_C0toW = scene(0).views.front().T_CtoW;
  // Right camera 12 cm to the right of the left one (x_C0 axis).
  const Pose T_C1toW = T_C0toW * Pose(esvio::core::Quat::Identity(), esvio::core::Vec3(0.12, 0, 0));
  r.render(T_C0toW, kVga);
  for (auto _ : state) {
    benchmark::DoNotOptimize(r.render(T_C0toW, kVga));
    benchmark::DoNotOptimize(r.render(T_C1toW, kVga));
  }
  state.SetLabel("office stereo ss" + std::to_string(state.range(0)));
}
BENCHMARK(BM_RenderVgaStereoPair)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->MinTime(0.5);

void BM_RenderDavis240RadTan(benchmark::State& state) {
  const int si = static_cast<int>(state.range(0));
  Renderer& r = renderer(si, 2);
  const Pose T = scene(si).views.front().T_CtoW;
  r.render(T, kDavis);  // builds the undistortion map once
  for (auto _ : state) benchmark::DoNotOptimize(r.render(T, kDavis));
  state.SetLabel(std::string(kScenes[si]) + " davis240 radtan ss2");
}
BENCHMARK(BM_RenderDavis240RadTan)->DenseRange(0, 2)->Unit(benchmark::kMillisecond)->MinTime(0.5);

}  // namespace

namespace {

double processCpuSeconds() {
  timespec c{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c);
  return c.tv_sec + 1e-9 * c.tv_nsec;
}

// Renders (T, cam) in the benchmark loop after one untimed render (undistortion map, uploads);
// counter process_cpu_ms = CPU of all threads (llvmpipe's workers too) per render.
void timeRenders(benchmark::State& state, Renderer& r, const Pose& T, const CameraModel& cam) {
  r.render(T, cam);
  const double c0 = processCpuSeconds();
  for (auto _ : state) benchmark::DoNotOptimize(r.render(T, cam));
  state.counters["process_cpu_ms"] =
      1e3 * (processCpuSeconds() - c0) / static_cast<double>(state.iterations());
}

}  // namespace

// Depth from a second pass at output resolution (arg 1 = 1, the default) against the single
// supersampled pass that writes intensity, depth and plane at every sample (arg 1 = 0, the path
// before 2026-12-23: the baseline). Supersampling 2; arg 0: office VGA pinhole, desk DAVIS240
// radtan, clutter room DAVIS240 radtan. process_cpu_ms counts llvmpipe's worker threads too.
void BM_RenderDepthPass(benchmark::State& state) {
  static const Scene clutter = makeClutterScene(ClutterOptions{});
  const int c = static_cast<int>(state.range(0));
  const Scene& sc = c == 0 ? scene(0) : c == 1 ? scene(2) : clutter;
  RendererOptions opt;
  opt.separate_depth_pass = state.range(1) != 0;
  Renderer r(context(), sc, opt);
  const Pose T = sc.views.front().T_CtoW;
  const CameraModel& cam = c == 0 ? kVga : kDavis;
  timeRenders(state, r, T, cam);
  static const char* kCases[] = {"office VGA", "desk DAVIS240", "clutter DAVIS240"};
  state.SetLabel(std::string(kCases[c]) +
                 (opt.separate_depth_pass ? " ss2, depth pass" : " ss2, single pass (baseline)"));
}
BENCHMARK(BM_RenderDepthPass)
    ->ArgsProduct({{0, 1, 2}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5)
    ->UseRealTime();

// Lens-distortion resampling (desk, DAVIS240 radtan, supersampling 2): arg 0 the former
// resampling from the virtual image's pixel grid (fine_resampling off: the baseline), 1 from its
// half-pixel grid (the default since 2026-12-24), 2 the same plus the half-pixel image the warp
// reads (half_pixel_intensity).
void BM_RenderResampling(benchmark::State& state) {
  const int mode = static_cast<int>(state.range(0));
  RendererOptions opt;
  opt.fine_resampling = mode >= 1;
  opt.half_pixel_intensity = mode == 2;
  Renderer r(context(), scene(2), opt);
  timeRenders(state, r, scene(2).views.front().T_CtoW, kDavis);
  static const char* kModes[] = {"former resampling (baseline)", "half-pixel grid",
                                 "half-pixel grid + half-pixel image"};
  state.SetLabel(std::string("desk DAVIS240 ss2, ") + kModes[mode]);
}
BENCHMARK(BM_RenderResampling)
    ->DenseRange(0, 2)
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5)
    ->UseRealTime();

// Texture storage (RendererOptions::textures), supersampling 2 with the half-pixel image (what
// the warp path renders): arg 0 the case (office VGA pinhole, desk DAVIS240 radtan), arg 1 the
// storage: 0 sRGB8 (the baseline, the only storage before 2026-12-24 (evening)), 1 luminance
// (default).
void BM_RenderTextureStorage(benchmark::State& state) {
  const int c = static_cast<int>(state.range(0));
  RendererOptions opt;
  opt.half_pixel_intensity = true;
  opt.textures = state.range(1) == 0 ? RendererOptions::TextureStorage::kSrgb8
                                     : RendererOptions::TextureStorage::kLuminance;
  const Scene& sc = c == 0 ? scene(0) : scene(2);
  Renderer r(context(), sc, opt);
  timeRenders(state, r, sc.views.front().T_CtoW, c == 0 ? kVga : kDavis);
  state.SetLabel(std::string(c == 0 ? "office VGA" : "desk DAVIS240") + " ss2, " +
                 (state.range(1) == 0 ? "sRGB8 textures (baseline)" : "luminance textures"));
}
BENCHMARK(BM_RenderTextureStorage)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5)
    ->UseRealTime();

// Draw order (RendererOptions::draw_order), supersampling 2 with the half-pixel image, first
// view: arg 0 the scene (office, street, desk), arg 1 the order: 0 the scene's (the baseline, the
// only order before 2026-12-25), 1 front to back (default); arg 2 the camera: 0 VGA pinhole, 1
// DAVIS240 radtan.
void BM_RenderDrawOrder(benchmark::State& state) {
  const int si = static_cast<int>(state.range(0));
  RendererOptions opt;
  opt.half_pixel_intensity = true;
  opt.draw_order = state.range(1) == 0 ? RendererOptions::DrawOrder::kAsLoaded
                                       : RendererOptions::DrawOrder::kFrontToBack;
  Renderer r(context(), scene(si), opt);
  timeRenders(state, r, scene(si).views.front().T_CtoW, state.range(2) == 0 ? kVga : kDavis);
  state.SetLabel(std::string(kScenes[si]) + (state.range(2) == 0 ? " VGA" : " DAVIS240") +
                 " ss2, " + (state.range(1) == 0 ? "scene order (baseline)" : "front to back"));
}
BENCHMARK(BM_RenderDrawOrder)
    ->ArgsProduct({{0, 1, 2}, {0, 1}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5)
    ->UseRealTime();

// Renderer::finish alone (box averages, lens resampling, depth: the CPU half of a render, which
// the simulator runs on the GL thread at VGA), supersampling 2 with the half-pixel image, office
// first view: arg 0 the camera (0 the VECtor left camera, VGA radtan; 1 DAVIS240 radtan). The
// view is drawn untimed before each finish.
void BM_RenderFinish(benchmark::State& state) {
  static const CameraModel kVector(640, 480, Vec4(327.32749, 327.46184, 304.97749, 235.37621),
                                   DistortionModel::kRadTan,
                                   Vec4(-0.031982, 0.041966, -0.000507, -0.001031));
  RendererOptions opt;
  opt.half_pixel_intensity = true;
  Renderer r(context(), scene(0), opt);
  const CameraModel& cam = state.range(0) == 0 ? kVector : kDavis;
  const Pose T = scene(0).views.front().T_CtoW;
  r.render(T, cam);
  for (auto _ : state) {
    state.PauseTiming();
    Renderer::Drawn d = r.draw(T, cam);
    state.ResumeTiming();
    benchmark::DoNotOptimize(r.finish(std::move(d)));
  }
  state.SetLabel(state.range(0) == 0 ? "office VECtor VGA radtan ss2" : "office DAVIS240 ss2");
}
BENCHMARK(BM_RenderFinish)->DenseRange(0, 1)->Unit(benchmark::kMillisecond)->MinTime(1.0);

// A room cluttered with 300 spheres of 256 triangles (77 k triangles in 301 parts: the shape of a
// furnished room built from many small meshes), one render at supersampling 2 from the room's
// centre, VGA pinhole (arg 0 = 0) or the DAVIS240 radtan camera (arg 0 = 1), with frustum culling
// (arg 1 = 1) and without (arg 1 = 0, the baseline).
void BM_RenderClutter(benchmark::State& state) {
  static const Scene clutter = makeClutterScene(ClutterOptions{});
  RendererOptions opt;
  opt.frustum_culling = state.range(1) != 0;
  Renderer r(context(), clutter, opt);
  const Pose T = clutter.views.front().T_CtoW;
  const CameraModel& cam = state.range(0) == 0 ? kVga : kDavis;
  r.render(T, cam);
  // CPU time of the whole process per render: llvmpipe rasterises on worker threads, which the
  // main thread's CPU time misses and a loaded machine's wall time blurs.
  timespec c0{}, c1{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c0);
  for (auto _ : state) benchmark::DoNotOptimize(r.render(T, cam));
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &c1);
  state.counters["process_cpu_ms"] = 1e3 *
                                     ((c1.tv_sec - c0.tv_sec) + 1e-9 * (c1.tv_nsec - c0.tv_nsec)) /
                                     static_cast<double>(state.iterations());
  state.counters["parts_drawn"] = r.lastStats().parts_drawn;
  state.counters["triangles_drawn"] = static_cast<double>(r.lastStats().triangles_drawn);
  state.SetLabel(
      std::string(state.range(0) == 0 ? "VGA" : "DAVIS240") +
      (opt.frustum_culling ? " clutter 77k tris, culling" : " clutter 77k tris, no culling"));
}
BENCHMARK(BM_RenderClutter)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(0.5)
    ->UseRealTime();
