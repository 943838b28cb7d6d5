// Front-end cost per stereo frame on a real dataset window (issue 13: "at the bundled scenes'
// own event rates, measured on their datasets, not extrapolated"), beside bench_frontend's
// synthetic stream.
//
// Input: the dataset directory in ESVIO_BENCH_DATASET (esvio_sim output), e.g. the office:
//   build/release/bin/esvio_sim --scene scenes/office.yaml --rig vector --trajectory handheld
//       --duration 3 --seed 2 --out /tmp/office_s2
//   ESVIO_BENCH_DATASET=/tmp/office_s2 build/release/bench/frontend/bench_frontend_replay
// Of it, the first ESVIO_BENCH_SECONDS (default 1.5) are loaded once, events and gyro.
// Without the variable each benchmark stops with an error saying so.
//
// Stages per frame, with esvio_run's front-end options for the rig (30 Hz, features and KLT
// window scaled to the image width, gyro prediction on):
//   ReplayAddEvents   recording one frame's events of both cameras in their time surfaces
//   ReplayAddEventsCacheCold/D  the same with the caches flushed before each frame (as the
//                     tracker and filter do in esvio_run), prefetch distance D (0: baseline)
//   ReplayRender      rendering both 8-bit time-surface images
//   ReplayFullFrame/1 EventFrontend::process for one frame (all of it: (a) + (b) of Table III),
//                     frontend.threads = 1
//   ReplayFullFrame/2 the same, frontend.threads = 2 (the right time surface on a second thread)
// Wall time (UseRealTime) for the whole frame. OpenCV's thread pool is off, as in
// bench_frontend. Medians of 5 repetitions; the
// counters give the window's event rate per camera.
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>

#include <algorithm>
#include <array>
#include <cstdlib>
#include <string>
#include <vector>

#include "estimator/frontend/event_frontend.h"
#include "estimator/io/dataset.h"
#include "estimator/io/dsec_event_reader.h"
#include "estimator/io/imu_csv.h"
#include "estimator/pipeline/dataset_runner.h"

using namespace esvio;
using namespace esvio::frontend;

namespace {

const bool kSequential = (cv::setNumThreads(0), true);

struct Window {
  std::string error;  ///< why there is no window ("" if loaded)
  core::RigCalibration rig;
  EventFrontendOptions options;  ///< esvio_run's (PipelineOptions::defaultsFor the rig)
  std::array<core::EventArray, 2> events;
  std::vector<core::ImuSample> imu;
  std::vector<double> frame_t;                   ///< frame times, 30 Hz from the first event
  std::vector<std::array<size_t, 2>> frame_end;  ///< index past each frame's last event
  double rate_per_camera = 0.0;
};

const Window& window() {
  static const Window w = [] {
    Window win;
    const char* dir = std::getenv("ESVIO_BENCH_DATASET");
    if (dir == nullptr || *dir == '\0') {
      win.error = "set ESVIO_BENCH_DATASET to a dataset directory (see the file's header)";
      return win;
    }
    const char* sec = std::getenv("ESVIO_BENCH_SECONDS");
    const double seconds = sec ? std::atof(sec) : 1.5;
    try {
      const io::DatasetPaths p = io::DatasetPaths::fromDirectory(dir);
      win.rig = pipeline::readDatasetRig(dir);
      win.options = pipeline::PipelineOptions::defaultsFor(win.rig).frontend;
      double t0 = 0.0;
      for (int c = 0; c < 2; ++c) {
        io::DsecEventReader r(c == 0 ? p.events_left : p.events_right, win.rig.cam[c].model.width(),
                              win.rig.cam[c].model.height());
        if (c == 0) t0 = r.tFirst();
        win.events[c] = r.read(t0, t0 + seconds);
      }
      io::ImuCsvReader imu(p.imu);
      for (core::ImuSample m; imu.next(&m) && m.t <= t0 + seconds + 0.1;) win.imu.push_back(m);
      const EventFrontendOptions& fo = win.options;
      for (double tf = t0 + 1.0 / fo.frame_rate; tf <= t0 + seconds; tf += 1.0 / fo.frame_rate) {
        std::array<size_t, 2> end;
        for (int c = 0; c < 2; ++c)
          end[c] = std::upper_bound(win.events[c].t.begin(), win.events[c].t.end(), tf) -
                   win.events[c].t.begin();
        win.frame_t.push_back(tf);
        win.frame_end.push_back(end);
      }
      win.rate_per_camera = 0.5 * (win.events[0].size() + win.events[1].size()) / seconds;
      if (win.frame_t.size() < 2) win.error = "the window holds fewer than 2 frames";
    } catch (const std::exception& e) {
      win.error = e.what();
    }
    return win;
  }();
  return w;
}

bool ready(benchmark::State& state) {
  benchmark::DoNotOptimize(kSequential);
  if (!window().error.empty()) {
    state.SkipWithError(window().error.c_str());
    return false;
  }
  return true;
}

void counters(benchmark::State& state) {
  state.counters["events_per_s_per_cam"] = window().rate_per_camera;
}

/// Time-surface work frame after frame. kRecord: recording; kRender: rendering only (the
/// recording untimed); kRecordCacheCold: recording as in esvio_run, where the tracker and the
/// filter run between two frames and push the time surfaces out of cache: before each frame
/// (untimed) a 64 MB buffer is written (an 8 MB one, 8x this machine's per-core L2, left the
/// surfaces in the shared L3: no miss to hide), with the benchmark's argument as
/// TimeSurface::setPrefetchDistance (0 = no prefetch, the baseline in the same binary).
enum class SurfaceStage { kRecord, kRender, kRecordCacheCold };
void timeSurfaceBench(benchmark::State& state, SurfaceStage stage) {
  if (!ready(state)) return;
  const Window& w = window();
  std::array<TimeSurface, 2> ts{
      TimeSurface(w.rig.cam[0].model.width(), w.rig.cam[0].model.height(), w.options.time_surface),
      TimeSurface(w.rig.cam[1].model.width(), w.rig.cam[1].model.height(), w.options.time_surface)};
  const bool cold = stage == SurfaceStage::kRecordCacheCold;
  if (cold)
    for (TimeSurface& s : ts) s.setPrefetchDistance(static_cast<int>(state.range(0)));
  std::vector<uint64_t> evict(cold ? 8 << 20 : 0);
  std::array<cv::Mat, 2> img;
  size_t f = 0;
  for (auto _ : state) {
    if (stage != SurfaceStage::kRecord) state.PauseTiming();
    if (cold) {
      for (size_t k = 0; k < evict.size(); k += 8) evict[k] += k;
      benchmark::DoNotOptimize(evict.data());
      state.ResumeTiming();
    }
    for (int c = 0; c < 2; ++c)
      ts[c].addEvents(w.events[c], f == 0 ? 0 : w.frame_end[f - 1][c], w.frame_end[f][c]);
    if (stage == SurfaceStage::kRender) {
      state.ResumeTiming();
      for (int c = 0; c < 2; ++c) ts[c].render(w.frame_t[f], &img[c]);
      benchmark::DoNotOptimize(img[0].data);
    }
    benchmark::DoNotOptimize(ts[0].lastTime(0, 0));
    if (++f == w.frame_t.size()) {
      state.PauseTiming();
      f = 0;
      ts[0].reset();
      ts[1].reset();
      state.ResumeTiming();
    }
  }
  counters(state);
}

void BM_ReplayAddEvents(benchmark::State& state) {
  timeSurfaceBench(state, SurfaceStage::kRecord);
}
void BM_ReplayAddEventsCacheCold(benchmark::State& state) {
  timeSurfaceBench(state, SurfaceStage::kRecordCacheCold);
}
void BM_ReplayRender(benchmark::State& state) { timeSurfaceBench(state, SurfaceStage::kRender); }

/// Argument: frontend.threads (1: all on one core; 2: the right time surface on a second thread).
void BM_ReplayFullFrame(benchmark::State& state) {
  if (!ready(state)) return;
  const Window& w = window();
  EventFrontendOptions options = w.options;
  options.threads = static_cast<int>(state.range(0));
  EventFrontend fe(w.rig, options);
  size_t f = 0, next_imu = 0;
  std::array<core::EventArray, 2> batch;
  for (auto _ : state) {
    state.PauseTiming();
    if (f == 0) {
      fe = EventFrontend(w.rig, options);
      next_imu = 0;
    }
    for (; next_imu < w.imu.size() && w.imu[next_imu].t <= w.frame_t[f] + 0.005; ++next_imu)
      fe.feedGyro(w.imu[next_imu].t, w.imu[next_imu].w);
    for (int c = 0; c < 2; ++c) {
      const size_t begin = f == 0 ? 0 : w.frame_end[f - 1][c];
      batch[c].clear();
      for (size_t k = begin; k < w.frame_end[f][c]; ++k) batch[c].push_back(w.events[c][k]);
    }
    state.ResumeTiming();
    auto frames = fe.process(batch[0], batch[1], w.frame_t[f]);
    benchmark::DoNotOptimize(frames.data());
    if (++f == w.frame_t.size()) f = 0;
  }
  counters(state);
}

}  // namespace

// Iterations: a multiple of the 45 frames of the default window.
BENCHMARK(BM_ReplayAddEvents)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(90)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_ReplayAddEventsCacheCold)
    ->Arg(0)
    ->Arg(32)
    ->Arg(64)
    ->Arg(128)
    ->Arg(256)
    ->Arg(512)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(90)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_ReplayRender)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(90)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
BENCHMARK(BM_ReplayFullFrame)
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(90)
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);
