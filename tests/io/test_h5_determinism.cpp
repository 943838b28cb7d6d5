// The same events written twice give the same bytes (a dataset can be verified by checksum):
// HDF5 stamps every object with its creation time unless told not to.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "estimator/io/dsec_event_writer.h"
#include "estimator/io/dsec_labels.h"
#include "tests/test_util.h"

namespace esvio::io {
namespace {

std::string bytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// FNV-1a, 64 bit: a checksum to print and compare.
uint64_t fnv1a(const std::string& s) {
  uint64_t h = 14695981039346656037ull;
  for (const char c : s) h = (h ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  return h;
}

void writeBoth(const std::string& events, const std::string& labels, H5Compression z) {
  core::EventArray ev;
  std::vector<uint8_t> lab;
  for (int i = 0; i < 5000; ++i) {
    ev.push_back({1.6e9 + i * 1e-5, static_cast<uint16_t>(i % 640), static_cast<uint16_t>(i % 480),
                  static_cast<int8_t>(i % 3 ? 1 : -1)});
    lab.push_back(static_cast<uint8_t>(i % 4));
  }
  DsecEventWriter::Options eo;
  eo.chunk_size = 1024;
  eo.compression = z;
  DsecEventWriter w(events, eo);
  w.append(ev);
  w.close();
  DsecLabelWriter::Options lo;
  lo.chunk_size = 1024;
  lo.compression = z;
  lo.legend = "0 signal, 1 shot, 2 leak, 3 hot pixel";
  DsecLabelWriter l(labels, lo);
  l.append(lab);
  l.close();
}

TEST(H5Determinism, SameEventsTwiceGiveTheSameBytes) {
  const auto dir = test::scratchDir();
  const std::vector<std::pair<H5Compression, std::string>> kinds = {{H5Compression::kNone, "raw"},
                                                                    {H5Compression::kGzip, "gzip"}};
  for (const char* run : {"a", "b"}) {
    for (const auto& [z, tag] : kinds)
      writeBoth((dir / (std::string(run) + "_" + tag + ".h5")).string(),
                (dir / ("l" + std::string(run) + "_" + tag + ".h5")).string(), z);
    // HDF5 object times have a resolution of one second: the second write is in another one.
    if (run[0] == 'a') std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  }
  for (const auto& [z, tag] : kinds) {
    for (const char* f : {"", "l"}) {
      const std::string a = bytes((dir / (std::string(f) + "a_" + tag + ".h5")).string());
      const std::string b = bytes((dir / (std::string(f) + "b_" + tag + ".h5")).string());
      ASSERT_GT(a.size(), 1000u);
      EXPECT_EQ(a.size(), b.size()) << f << tag;
      EXPECT_EQ(fnv1a(a), fnv1a(b)) << f << tag;
    }
  }
}

}  // namespace
}  // namespace esvio::io
