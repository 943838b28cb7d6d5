// ROS1 bag events: decode throughput of the dvs_msgs/EventArray decoder alone (a message of
// 100 000 events built in memory), and the whole reader (librosbag + decoder) streaming one event
// topic of a bag written by python3-rosbag (tests/io/write_test_bag.py, 2000 messages x 1000
// events per camera) without and with its chunk compression. Baseline in the same process: the
// copy of the same events between two EventArrays (the cost of the output alone).
//   bench_io_rosbag --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "estimator/io/ros_messages.h"
#include "estimator/io/rosbag_reader.h"

namespace {

namespace fs = std::filesystem;
using esvio::core::EventArray;

std::vector<uint8_t> dvsMessage(uint32_t n) {
  std::vector<uint8_t> m;
  auto put = [&](const void* p, std::size_t k) {
    const auto* b = static_cast<const uint8_t*>(p);
    m.insert(m.end(), b, b + k);
  };
  const uint32_t head[4] = {0, 1500000000u, 0, 0};  // seq, stamp, empty frame_id
  put(head, sizeof(head));
  const uint32_t hw[3] = {480, 640, n};
  put(hw, sizeof(hw));
  for (uint32_t k = 0; k < n; ++k) {
    const uint16_t xy[2] = {static_cast<uint16_t>(k % 640), static_cast<uint16_t>(k % 480)};
    const uint32_t ts[2] = {1500000000u, 1000 * (k % 1000000)};
    const uint8_t p = k & 1;
    put(xy, 4);
    put(ts, 8);
    put(&p, 1);
  }
  return m;
}

void BM_RosDvsDecode(benchmark::State& state) {
  constexpr uint32_t kN = 100000;
  const std::vector<uint8_t> m = dvsMessage(kN);
  EventArray out;
  for (auto _ : state) {
    out.clear();
    esvio::io::ros::decodeEventArray(esvio::io::ros::EventArrayType::kDvs, m.data(), m.size(),
                                     &out);
    benchmark::DoNotOptimize(out.t.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * kN);
}

void BM_BaselineCopy100k(benchmark::State& state) {
  constexpr std::size_t kN = 100000;
  EventArray src, dst;
  for (std::size_t i = 0; i < kN; ++i)
    src.push_back({1e-6 * static_cast<double>(i), static_cast<uint16_t>(i % 640),
                   static_cast<uint16_t>(i % 480), static_cast<int8_t>(i % 2 ? 1 : -1)});
  for (auto _ : state) {
    dst.clear();
    dst.append(src);
    benchmark::DoNotOptimize(dst.t.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations()) * kN);
}

// The bench bag of that compression, written once into the build folder; empty on failure.
std::string benchBag(const char* c) {
  const fs::path bag = fs::path(ESVIO_BENCH_TMP_DIR) / (std::string("bench_") + c + ".bag");
  if (!fs::exists(bag)) {
    fs::create_directories(bag.parent_path());
    const std::string cmd = "/usr/bin/python3 " + std::string(ESVIO_SOURCE_DIR) +
                            "/tests/io/write_test_bag.py " + bag.string() + " --compression " + c +
                            " --messages 2000";
    if (std::system(cmd.c_str()) != 0) return "";
  }
  return bag.string();
}

// Opening a bag and decoding the topic's first message: a constant per file (librosbag reads the
// index and loads its encryptor plugin with dlopen on every open).
void BM_RosbagOpen(benchmark::State& state) {
  const std::string bag = benchBag("none");
  if (bag.empty()) {
    state.SkipWithError("python3-rosbag missing (tools/install_deps.sh)");
    return;
  }
  for (auto _ : state) {
    esvio::io::RosbagEventReader r(bag, "/davis/left/events");
    benchmark::DoNotOptimize(r.width());
  }
}

// arg 0: 0 none, 1 lz4, 2 bz2.
void BM_RosbagStream(benchmark::State& state) {
  static const char* kCompression[] = {"none", "lz4", "bz2"};
  const char* c = kCompression[state.range(0)];
  const std::string bag = benchBag(c);
  if (bag.empty()) {
    state.SkipWithError("python3-rosbag missing (tools/install_deps.sh)");
    return;
  }
  EventArray batch;
  std::size_t events = 0;
  for (auto _ : state) {
    esvio::io::RosbagEventReader r(bag, "/davis/left/events");
    while (r.next(1 << 16, &batch) > 0) events += batch.size();
    benchmark::DoNotOptimize(batch.t.data());
  }
  state.SetItemsProcessed(static_cast<int64_t>(events));
  state.SetLabel(std::string("compression ") + c);
}

}  // namespace

BENCHMARK(BM_BaselineCopy100k)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RosDvsDecode)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_RosbagOpen)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_RosbagStream)->DenseRange(0, 2)->Unit(benchmark::kMillisecond);
