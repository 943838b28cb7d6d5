// gt_features.csv (estimator/io/gt_features_csv.h): the reader's frames and one-line errors, and
// the writer: bit-exact write -> read, refusals before anything is written, atomic replacement.
#include "estimator/io/gt_features_csv.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <sstream>

#include "estimator/io/input_error.h"
#include "tests/io/io_test_util.h"
#include "tests/test_util.h"

namespace esvio::io {
namespace {

namespace fs = std::filesystem;
using test::scratchDir;
using test::writeFile;

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

std::string fileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<GtFeatureFrame> readAll(const std::string& path) {
  std::vector<GtFeatureFrame> frames;
  GtFeatureCsvReader r(path);
  for (GtFeatureFrame f; r.next(&f);) frames.push_back(f);
  return frames;
}

// Frames as the simulator makes them (t0 + k / rate on a Unix-epoch clock, so no time has a
// short decimal form), with pixels that %.6f would round: random doubles in the image, some
// tracks seen by one camera only, one frame without observations.
std::vector<GtFeatureFrame> makeFrames() {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> px(0.0, 640.0), noise(-0.5, 0.5);
  std::vector<GtFeatureFrame> frames;
  const double t0 = 1518195889.2044801, rate = 30.0;
  for (int k = 0; k < 40; ++k) {
    GtFeatureFrame f;
    f.t_imu = t0 + k / rate;
    if (k != 7) {
      for (uint64_t id = static_cast<uint64_t>(k); id < static_cast<uint64_t>(k) + 12; ++id) {
        for (int cam = 0; cam < 2; ++cam) {
          if (cam == 1 && id % 3 == 0) continue;
          GtFeatureObservation o;
          o.id = id;
          o.cam = cam;
          o.uv_true = core::Vec2(px(rng), px(rng) * 0.75);
          o.uv = o.uv_true + core::Vec2(noise(rng), noise(rng));
          f.obs.push_back(o);
        }
      }
    }
    frames.push_back(f);
  }
  frames.back().obs.push_back({uint64_t{std::numeric_limits<int64_t>::max()}, 1,
                               core::Vec2(1e-300, 0.1), core::Vec2(-0.0, 1.0 / 3.0)});
  return frames;
}

}  // namespace

TEST(GtFeaturesCsv, ReaderGroupsFramesAndNamesBadLines) {
  const auto dir = scratchDir();
  const std::string head = "t,id,cam,u,v,u_true,v_true\n";
  const std::string good = head +
                           "1.0,3,0,10.5,20,10,20\n1.0,3,1,5,20,5,20\n1.0,4,0,1,2,1,2\n"
                           "1.05,3,0,11,20,11,20\n";
  {
    GtFeatureCsvReader r(writeFile(dir, "a.csv", good));
    GtFeatureFrame f;
    double t;
    ASSERT_TRUE(r.peekTime(&t));
    EXPECT_EQ(t, 1.0);
    ASSERT_TRUE(r.next(&f));
    EXPECT_EQ(f.t_imu, 1.0);
    ASSERT_EQ(f.obs.size(), 3u);
    EXPECT_EQ(f.obs[1].cam, 1);
    EXPECT_EQ(f.obs[0].uv, core::Vec2(10.5, 20));
    EXPECT_EQ(f.obs[0].uv_true, core::Vec2(10, 20));
    ASSERT_TRUE(r.next(&f));
    EXPECT_EQ(f.t_imu, 1.05);
    EXPECT_EQ(f.obs.size(), 1u);
    EXPECT_FALSE(r.next(&f));
  }
  auto err = [&](const std::string& name, const std::string& text) {
    const std::string path = writeFile(dir, name, text);
    return errorOf([&] {
      GtFeatureCsvReader r(path);
      GtFeatureFrame f;
      while (r.next(&f)) {
      }
    });
  };
  const std::string p = (dir / "").string();
  EXPECT_EQ(err("h.csv", "t,id,cam,u,v\n"),
            p + "h.csv:1: expected the header 't,id,cam,u,v,u_true,v_true'");
  EXPECT_EQ(err("n.csv", head + "1.0,3,0,10,20,10,20\n1.0,4,0,abc,20,10,20\n"),
            p + "n.csv:3: column 4 (u) is not a number: 'abc'");
  EXPECT_EQ(err("c.csv", head + "1.0,3,2,10,20,10,20\n"),
            p + "c.csv:2: column 3 (cam) must be 0 or 1, got 2");
  EXPECT_EQ(err("o.csv", head + "1.1,3,0,10,20,10,20\n1.0,3,0,10,20,10,20\n"),
            p + "o.csv:3: t 1 is before the previous line's 1.1 (lines must be in time order)");
  EXPECT_EQ(err("d.csv", head + "1.0,3,0,10,20,10,20\n1.0,3,0,11,20,10,20\n"),
            p + "d.csv:3: id 3 cam 0 appears twice at t 1");
  EXPECT_NE(err("m.csv", head + "1.0,3,0,10,20,10\n").find("m.csv:2: column 7 (v_true) missing"),
            std::string::npos);
  // No end of line after the last line is fine; a line cut short is not.
  EXPECT_EQ(err("t.csv", head + "1.0,3,0,10,20,10,20"), "");
  EXPECT_EQ(err("u.csv", head + "1.0,3,0,10,20"),
            p + "u.csv:2: column 6 (u_true) missing: expected 7 columns, found 5");
}

TEST(GtFeaturesCsv, WriteThenReadGivesTheSameFramesBitForBit) {
  const auto dir = scratchDir();
  const std::string path = (dir / "gt_features.csv").string();
  const std::vector<GtFeatureFrame> frames = makeFrames();
  writeGtFeaturesCsv(path, frames);
  const std::vector<GtFeatureFrame> back = readAll(path);
  // Frame 7 has no observation: it leaves no line, so it does not come back.
  ASSERT_EQ(back.size(), frames.size() - 1);
  std::size_t n_obs = 0;
  for (std::size_t k = 0, j = 0; k < frames.size(); ++k) {
    if (frames[k].obs.empty()) continue;
    const GtFeatureFrame& a = frames[k];
    const GtFeatureFrame& b = back[j++];
    EXPECT_EQ(std::bit_cast<uint64_t>(a.t_imu), std::bit_cast<uint64_t>(b.t_imu)) << k;
    ASSERT_EQ(a.obs.size(), b.obs.size()) << k;
    for (std::size_t i = 0; i < a.obs.size(); ++i) {
      EXPECT_EQ(a.obs[i].id, b.obs[i].id);
      EXPECT_EQ(a.obs[i].cam, b.obs[i].cam);
      for (int c = 0; c < 2; ++c) {
        EXPECT_EQ(std::bit_cast<uint64_t>(a.obs[i].uv[c]), std::bit_cast<uint64_t>(b.obs[i].uv[c]))
            << k << " " << i;
        EXPECT_EQ(std::bit_cast<uint64_t>(a.obs[i].uv_true[c]),
                  std::bit_cast<uint64_t>(b.obs[i].uv_true[c]))
            << k << " " << i;
      }
      ++n_obs;
    }
  }
  EXPECT_EQ(n_obs, 39u * 20u + 1u);  // 12 tracks x (left + right of 2 in 3) per frame, + 1
  // The same frames give the same bytes (determinism), and "-0" keeps its sign bit.
  const std::string bytes = fileBytes(path);
  writeGtFeaturesCsv(path, frames);
  EXPECT_EQ(fileBytes(path), bytes);
  EXPECT_NE(bytes.find(",-0,"), std::string::npos);
  EXPECT_EQ(bytes.rfind("t,id,cam,u,v,u_true,v_true\n", 0), 0u);
}

TEST(GtFeaturesCsv, WriterRefusesWhatTheReaderWouldNotGiveBackAndKeepsTheOldFile) {
  const auto dir = scratchDir();
  const std::string path = (dir / "gt_features.csv").string();
  const std::vector<GtFeatureFrame> good = makeFrames();
  writeGtFeaturesCsv(path, good);
  const std::string before = fileBytes(path);
  auto refused = [&](std::vector<GtFeatureFrame> frames) {
    std::string m;
    try {
      writeGtFeaturesCsv(path, frames);
    } catch (const std::invalid_argument& e) {
      m = e.what();
    }
    EXPECT_EQ(fileBytes(path), before) << m;  // nothing written over the good file
    return m;
  };
  const std::string t3 = " (t " + formatDouble(good[3].t_imu) + "): ";
  {
    auto f = good;
    f[3].t_imu = f[2].t_imu;  // would read back as one frame
    EXPECT_EQ(refused(f), path + ": frame 3 (t " + formatDouble(f[2].t_imu) +
                              "): time not after the previous frame's");
  }
  {
    auto f = good;
    f[3].t_imu = std::numeric_limits<double>::quiet_NaN();
    EXPECT_EQ(refused(f), path + ": frame 3 (t nan): time is not finite");
  }
  {
    auto f = good;
    f[3].obs[1].cam = 2;  // frame 3: id 3 left only (3 % 3 == 0), then id 4 left and right
    EXPECT_EQ(refused(f), path + ": frame 3" + t3 + "id 4 cam 2: cam must be 0 or 1");
  }
  {
    auto f = good;
    f[3].obs[0].uv_true.y() = std::numeric_limits<double>::infinity();
    EXPECT_EQ(refused(f), path + ": frame 3" + t3 + "id 3 cam 0: pixel is not finite");
  }
  {
    auto f = good;
    f[3].obs.push_back(f[3].obs[2]);
    EXPECT_EQ(refused(f), path + ": frame 3" + t3 + "id " + std::to_string(f[3].obs[2].id) +
                              " cam " + std::to_string(f[3].obs[2].cam) + ": appears twice");
  }
  {
    auto f = good;
    f[3].obs[0].id = uint64_t{1} << 63;
    EXPECT_EQ(refused(f),
              path + ": frame 3" + t3 +
                  "id 9223372036854775808 cam 0: id above 2^63 - 1 (the reader's integer)");
  }
  // No temporary file is left behind by the refusals or the writes.
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1u);
}

}  // namespace esvio::io
