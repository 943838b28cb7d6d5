// esvio_noise's cost (sim::PostNoise): noise after the fact on a VGA stereo dataset.
//  BM_CopyEvents (baseline) : read every event and label of both cameras and write them again,
//                             same compression: the I/O floor of any rewrite of the dataset.
//  BM_PostNoise             : the whole PostNoise::run (read, inject the "default" preset's
//                             background part, write, copy the other files, meta.yaml).
// Arguments: signal events per second and camera in the input (0 = a clean static scene: the
// noise alone; 1 M; 5 M ~ the office scene hand-held, 3.6-6.7 M), output compression (0 none,
// 1 gzip, 2 Blosc), threads. Counters: "rtf" = seconds of recording per wall second,
// "events/s" = input events per wall second.
//
// The input is synthetic (written once per rate into the system temp folder, removed at exit):
// the vector rig (640 x 480 stereo), 10 / 2 / 0.4 s (durationFor), signal events on 40 vertical
// edges sweeping at 200 px/s (x within +-1 px of an edge, y uniform, times uniform, integer
// microseconds), gzip, as esvio_sim writes them; IMU at 1 kHz, ground truth at 200 Hz, meta.yaml
// with the duration. ESVIO_BENCH_POST_NOISE_INPUT=<dataset dir> runs BM_PostNoise on a real dataset
// instead.
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>
#include <string>

#include "estimator/io/calibration_io.h"
#include "estimator/io/dataset.h"
#include "estimator/io/dsec_event_reader.h"
#include "estimator/io/dsec_event_writer.h"
#include "estimator/io/dsec_labels.h"
#include "estimator/io/imu_csv.h"
#include "estimator/io/trajectory_io.h"
#include "simulator/sim/post_noise.h"
#include "simulator/sim/rig_presets.h"

using namespace esvio;
namespace fs = std::filesystem;

namespace {

constexpr double kT0 = 1.0;
// Long enough that the fixed costs (opening, creating and renaming files, meta.yaml) are a small
// part: 10 s of noise alone, 2 s at 1 M events/s, 0.4 s at 5 M (4 M events in all).
double durationFor(long rate) { return rate == 0 ? 10.0 : rate <= 1'000'000 ? 2.0 : 0.4; }

struct Datasets {
  fs::path root =
      fs::temp_directory_path() / ("esvio_bench_post_noise_" + std::to_string(::getpid()));
  std::map<long, fs::path> by_rate;
  ~Datasets() {
    std::error_code ec;
    fs::remove_all(root, ec);
  }
};
Datasets g_data;

fs::path dataset(long rate) {
  if (const char* env = std::getenv("ESVIO_BENCH_POST_NOISE_INPUT")) return env;
  if (auto it = g_data.by_rate.find(rate); it != g_data.by_rate.end()) return it->second;
  const fs::path d = g_data.root / ("rate_" + std::to_string(rate));
  fs::create_directories(d);
  core::RigCalibration rig;
  sim::rigPreset("vector", &rig);
  io::writeRigCalibration((d / "calib.yaml").string(), rig);
  const io::DatasetPaths p = io::DatasetPaths::fromDirectory(d.string());
  std::mt19937_64 rng(7);
  for (int i = 0; i < 2; ++i) {
    const int w = rig.cam[i].model.width(), h = rig.cam[i].model.height();
    io::DsecEventWriter::Options eo;
    eo.width = w;
    eo.height = h;
    eo.t_offset_us = 0;
    io::DsecEventWriter ev(i == 0 ? p.events_left : p.events_right, eo);
    io::DsecLabelWriter::Options lo;
    io::DsecLabelWriter lb(i == 0 ? p.labels_left : p.labels_right, lo);
    std::uniform_int_distribution<int> edge(0, 39), dx(-1, 1), uy(0, h - 1), up(0, 1);
    const long n_us = std::lround(durationFor(rate) * 1e6);
    // Poisson arrivals at `rate`: exponential gaps, rounded to the microsecond.
    std::exponential_distribution<double> gap(static_cast<double>(rate) / 1e6);
    core::EventArray batch;
    std::vector<uint8_t> labels;
    double t_us = 0.0;
    while (rate > 0) {
      t_us += gap(rng);
      const bool last = t_us > static_cast<double>(n_us);
      if (!last) {
        const double t = kT0 + std::round(t_us) / 1e6;
        const double x0 = 16.0 * edge(rng) + 200.0 * (t - kT0);
        const int x = (static_cast<int>(x0) + dx(rng) + 10 * w) % w;
        batch.push_back({t, static_cast<uint16_t>(x), static_cast<uint16_t>(uy(rng)),
                         static_cast<int8_t>(up(rng) ? 1 : -1)});
      }
      if (batch.size() >= 100000 || last) {
        labels.assign(batch.size(), 0);
        ev.append(batch);
        lb.append(labels);
        batch.clear();
      }
      if (last) break;
    }
    ev.close();
    lb.close();
  }
  std::vector<core::ImuSample> imu;
  core::Trajectory gt;
  for (long k = 0; k <= std::lround(durationFor(rate) * 1000); ++k) {
    core::ImuSample s;
    s.t = kT0 + k * 1e-3;
    s.a = core::Vec3(0, 0, 9.81);
    imu.push_back(s);
    if (k % 5 == 0) gt.push_back({s.t, core::Pose()});
  }
  io::writeImuCsv(p.imu, imu);
  io::writeTumTrajectory(p.groundtruth, gt);
  io::writeMetaYaml(p.meta, {{"generator", std::string("bench")}, {"duration", durationFor(rate)}});
  return g_data.by_rate[rate] = d;
}

io::H5Compression compression(long c) {
  return c == 0   ? io::H5Compression::kNone
         : c == 1 ? io::H5Compression::kGzip
                  : io::H5Compression::kBlosc;
}

void BM_CopyEvents(benchmark::State& state) {
  const fs::path in = dataset(state.range(0));
  core::RigCalibration rig = io::readRigCalibration((in / "calib.yaml").string());
  const fs::path out = g_data.root / "copy";
  fs::create_directories(out);
  std::size_t total = 0;
  for (auto _ : state) {
    for (int i = 0; i < 2; ++i) {
      const std::string name = i == 0 ? "left" : "right";
      io::DsecEventReader r((in / ("events_" + name + ".h5")).string(), rig.cam[i].model.width(),
                            rig.cam[i].model.height());
      io::DsecLabelReader lr((in / ("labels_" + name + ".h5")).string());
      io::DsecEventWriter::Options eo;
      eo.width = rig.cam[i].model.width();
      eo.height = rig.cam[i].model.height();
      eo.compression = compression(state.range(1));
      eo.t_offset_us = r.tOffsetUs();
      io::DsecEventWriter w((out / ("events_" + name + ".h5")).string(), eo);
      io::DsecLabelWriter::Options lo;
      lo.compression = eo.compression;
      io::DsecLabelWriter lw((out / ("labels_" + name + ".h5")).string(), lo);
      core::EventArray part;
      std::size_t begin = 0;
      while (r.next(part, 1u << 20)) {
        w.append(part);
        lw.append(lr.read(begin, begin + part.size()));
        begin += part.size();
      }
      w.close();
      lw.close();
      total += begin;
    }
  }
  state.counters["events/s"] =
      benchmark::Counter(static_cast<double>(total), benchmark::Counter::kIsRate);
  state.counters["rtf"] =
      benchmark::Counter(durationFor(state.range(0)) * static_cast<double>(state.iterations()),
                         benchmark::Counter::kIsRate);
}

void BM_PostNoise(benchmark::State& state) {
  const fs::path in = dataset(state.range(0));
  sim::PostNoiseOptions opt;
  const sim::PostNoiseSpec spec = sim::loadPostNoiseSpec("default");
  opt.noise = spec.applied;
  opt.noise_name = spec.name;
  opt.compression = compression(state.range(1));
  opt.threads = static_cast<int>(state.range(2));
  opt.overwrite = true;
  const std::string out = (g_data.root / "post").string();
  std::size_t total = 0;
  double span = 0.0;
  for (auto _ : state) {
    sim::PostNoise post(in.string(), opt);
    post.run(out);
    total += post.inputEvents();
    span += post.spanDuration();
  }
  state.counters["events/s"] =
      benchmark::Counter(static_cast<double>(total), benchmark::Counter::kIsRate);
  state.counters["rtf"] = benchmark::Counter(span, benchmark::Counter::kIsRate);
}

}  // namespace

BENCHMARK(BM_CopyEvents)
    ->ArgsProduct({{0, 1'000'000, 5'000'000}, {0, 1, 2}})
    ->ArgNames({"rate", "compression"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK(BM_PostNoise)
    ->ArgsProduct({{0, 1'000'000, 5'000'000}, {0, 1, 2}, {1, 2}})
    ->ArgNames({"rate", "compression", "threads"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
