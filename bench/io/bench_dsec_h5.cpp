// DSEC events.h5 read throughput (events/s): uncompressed vs gzip vs Blosc, streaming in chunks
// and reading 50 ms windows by time. The file (2 M events, DSEC-like statistics: ties, bursts,
// gaps) is written once per compression into the system temp folder and removed at exit.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <random>
#include <string>

#include <unistd.h>

#include "estimator/io/dsec_event_reader.h"
#include "estimator/io/dsec_event_writer.h"

namespace {

using esvio::io::DsecEventReader;
using esvio::io::DsecEventWriter;
using esvio::io::H5Compression;

constexpr std::size_t kEvents = 2'000'000;
constexpr int kW = 640, kH = 480;

struct Files {
  std::map<H5Compression, std::string> paths;
  ~Files() {
    for (const auto& [c, p] : paths) std::filesystem::remove(p);
  }
};
Files g_files;

const std::string& fileFor(H5Compression c) {
  auto it = g_files.paths.find(c);
  if (it != g_files.paths.end()) return it->second;
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("esvio_bench_dsec_" + std::to_string(static_cast<int>(c)) + "_" +
                             std::to_string(::getpid()) + ".h5"))
                               .string();
  DsecEventWriter::Options opt;
  opt.compression = c;
  opt.level = c == H5Compression::kGzip ? 4 : 5;
  DsecEventWriter w(path, opt);
  std::mt19937_64 rng(1);
  std::uniform_int_distribution<int> ux(0, kW - 1), uy(0, kH - 1), up(0, 1), dt(0, 6);
  esvio::core::EventArray batch;
  int64_t t_us = 1'000'000;
  for (std::size_t i = 0; i < kEvents; ++i) {
    t_us += dt(rng) / 3;  // ~0.7 us mean spacing, many ties: 1.4 M events/s, a busy DSEC drive
    batch.push_back({static_cast<double>(t_us) / 1e6, static_cast<uint16_t>(ux(rng)),
                     static_cast<uint16_t>(uy(rng)), static_cast<int8_t>(up(rng) ? 1 : -1)});
    if (batch.size() == 100'000) {
      w.append(batch);
      batch.clear();
    }
  }
  w.append(batch);
  w.close();
  return g_files.paths[c] = path;
}

void BM_Stream(benchmark::State& state) {
  const auto c = static_cast<H5Compression>(state.range(0));
  const std::string& path = fileFor(c);
  const auto chunk = static_cast<std::size_t>(state.range(1));
  std::size_t total = 0;
  for (auto _ : state) {
    DsecEventReader r(path, kW, kH);
    esvio::core::EventArray part;
    while (r.next(part, chunk)) total += part.size();
    benchmark::DoNotOptimize(part.t.data());
  }
  state.counters["events/s"] =
      benchmark::Counter(static_cast<double>(total), benchmark::Counter::kIsRate);
  state.counters["MB"] = static_cast<double>(std::filesystem::file_size(path)) / 1e6;
}

void BM_Windows50ms(benchmark::State& state) {
  const auto c = static_cast<H5Compression>(state.range(0));
  DsecEventReader r(fileFor(c), kW, kH);
  std::size_t total = 0;
  for (auto _ : state) {
    r.rewind();
    esvio::core::EventArray part;
    while (r.nextWindow(part, 0.05)) total += part.size();
  }
  state.counters["events/s"] =
      benchmark::Counter(static_cast<double>(total), benchmark::Counter::kIsRate);
}

// Baseline in the same process: copying the file's 2 M events between EventArrays in 10 000-event
// batches (what a reader must at least do to hand them over).
void BM_BaselineCopy(benchmark::State& state) {
  DsecEventReader r(fileFor(H5Compression::kNone), kW, kH);
  const esvio::core::EventArray all = r.readIndexRange(0, r.size());
  constexpr std::size_t kBatch = 10'000;
  std::size_t total = 0;
  esvio::core::EventArray part;
  for (auto _ : state) {
    for (std::size_t b = 0; b < all.size(); b += kBatch) {
      const std::size_t e = std::min(all.size(), b + kBatch);
      part.t.assign(all.t.begin() + b, all.t.begin() + e);
      part.x.assign(all.x.begin() + b, all.x.begin() + e);
      part.y.assign(all.y.begin() + b, all.y.begin() + e);
      part.p.assign(all.p.begin() + b, all.p.begin() + e);
      total += part.size();
      benchmark::DoNotOptimize(part.t.data());
    }
  }
  state.counters["events/s"] =
      benchmark::Counter(static_cast<double>(total), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BaselineCopy)->Unit(benchmark::kMillisecond);

// A file of the user's (ESVIO_BENCH_DSEC_FILE, a DSEC-layout h5 of a 640x480 sensor, e.g. one
// of DSEC's own Blosc-ZSTD files, or tests/io/write_dsec_h5.py --events 2000000 --compression
// blosc for that codec), streamed in batches of 10 000. Without the variable: skipped.
void BM_StreamUserFile(benchmark::State& state) {
  const char* path = std::getenv("ESVIO_BENCH_DSEC_FILE");
  if (path == nullptr || *path == '\0') {
    state.SkipWithError("set ESVIO_BENCH_DSEC_FILE to a DSEC-layout h5 file");
    return;
  }
  std::size_t total = 0;
  for (auto _ : state) {
    DsecEventReader r(path, kW, kH);
    esvio::core::EventArray part;
    while (r.next(part, 10'000)) total += part.size();
    benchmark::DoNotOptimize(part.t.data());
  }
  state.counters["events/s"] =
      benchmark::Counter(static_cast<double>(total), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_StreamUserFile)->Unit(benchmark::kMillisecond);

// Arguments: compression (0 none, 1 gzip, 2 Blosc), events per next() call.
BENCHMARK(BM_Stream)
    ->ArgsProduct({{0, 1, 2}, {10'000, 200'000}})
    ->ArgNames({"compression", "chunk"})
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Windows50ms)
    ->Arg(0)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("compression")
    ->Unit(benchmark::kMillisecond);

}  // namespace
