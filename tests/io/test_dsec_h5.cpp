// DSEC events.h5 writer/reader: exact round trips (uncompressed, gzip, Blosc), time windows against
// brute force, streaming, the ms_to_idx definition, the atomic .partial rule, and one test per kind
// of bad input file (each error must name the file and the dataset).
#include <gtest/gtest.h>

#include <hdf5.h>
#include <limits>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "estimator/io/dsec_event_reader.h"
#include "estimator/io/dsec_event_writer.h"
#include "estimator/io/dsec_h5.h"
#include "estimator/io/dsec_labels.h"
#include "estimator/io/input_error.h"
#include "tests/io/dsec_raw_file.h"
#include "tests/test_util.h"

namespace esvio::io {
namespace {

namespace fs = std::filesystem;
using core::EventArray;
using test_raw::RawFile;
using test_raw::writeRaw;

constexpr int kW = 640;
constexpr int kH = 480;
// A DSEC-like absolute start (unix time in us): t must survive the round trip to the microsecond.
constexpr int64_t kStartUs = 1'650'000'000'123'456;

/// Events with absolute microsecond stamps: bursts (many events per ms, ties), gaps of several
/// empty milliseconds, and single sparse events, so windows hit every case.
struct Stream {
  std::vector<int64_t> t_us;  ///< absolute
  EventArray ev;
};

Stream makeStream(std::size_t n, uint64_t seed, int64_t start_us = kStartUs) {
  std::mt19937_64 rng(seed);
  Stream s;
  s.t_us.reserve(n);
  s.ev.reserve(n);
  int64_t t = start_us;
  std::uniform_int_distribution<int> ux(0, kW - 1), uy(0, kH - 1), up(0, 1), mode(0, 99);
  for (std::size_t i = 0; i < n; ++i) {
    const int m = mode(rng);
    if (m < 40) {
      // same timestamp as the previous event (DSEC has many ties)
    } else if (m < 97) {
      t += std::uniform_int_distribution<int>(1, 5)(rng);
    } else if (m < 99) {
      t += std::uniform_int_distribution<int>(100, 900)(rng);
    } else {
      t += std::uniform_int_distribution<int>(2000, 7000)(rng);  // empty milliseconds
    }
    s.t_us.push_back(t);
    s.ev.push_back(core::Event{static_cast<double>(t) / 1e6, static_cast<uint16_t>(ux(rng)),
                               static_cast<uint16_t>(uy(rng)),
                               static_cast<int8_t>(up(rng) ? 1 : -1)});
  }
  return s;
}

EventArray slice(const EventArray& a, std::size_t b, std::size_t e) {
  EventArray out;
  out.t.assign(a.t.begin() + b, a.t.begin() + e);
  out.x.assign(a.x.begin() + b, a.x.begin() + e);
  out.y.assign(a.y.begin() + b, a.y.begin() + e);
  out.p.assign(a.p.begin() + b, a.p.begin() + e);
  return out;
}

/// Writes the stream in batches of random size (1 .. max_batch).
void writeStream(const std::string& path, const EventArray& ev, DsecEventWriter::Options opt,
                 std::size_t max_batch, uint64_t seed = 7) {
  DsecEventWriter w(path, opt);
  std::mt19937_64 rng(seed);
  std::size_t i = 0;
  while (i < ev.size()) {
    const std::size_t k =
        std::min(ev.size() - i, std::uniform_int_distribution<std::size_t>(1, max_batch)(rng));
    w.append(slice(ev, i, i + k));
    i += k;
  }
  EXPECT_EQ(w.size(), ev.size());
  w.close();
}

::testing::AssertionResult sameEvents(const EventArray& a, const EventArray& b) {
  if (a.size() != b.size())
    return ::testing::AssertionFailure() << "sizes " << a.size() << " vs " << b.size();
  for (std::size_t i = 0; i < a.size(); ++i)
    if (a.t[i] != b.t[i] || a.x[i] != b.x[i] || a.y[i] != b.y[i] || a.p[i] != b.p[i])
      return ::testing::AssertionFailure()
             << "event " << i << ": (" << a.t[i] << "," << a.x[i] << "," << a.y[i] << ","
             << int(a.p[i]) << ") vs (" << b.t[i] << "," << b.x[i] << "," << b.y[i] << ","
             << int(b.p[i]) << ")";
  return ::testing::AssertionSuccess();
}

/// ms_to_idx by its definition: entry ms = first index with t_rel >= 1000 ms, for
/// ms = 0 .. floor(t_last / 1000).
std::vector<int64_t> msToIdxByDefinition(const std::vector<int64_t>& t_rel) {
  std::vector<int64_t> out;
  if (t_rel.empty()) return out;
  for (int64_t ms = 0; ms <= t_rel.back() / 1000; ++ms)
    out.push_back(std::lower_bound(t_rel.begin(), t_rel.end(), ms * 1000) - t_rel.begin());
  return out;
}

EventArray readAll(DsecEventReader& r, std::size_t chunk) {
  EventArray all, part;
  r.rewind();
  while (r.next(part, chunk)) all.append(part);
  return all;
}

// ---- raw HDF5 files for the bad-input tests --------------------------------------------------

/// A valid DSEC-layout description of n events (relative t from 0).
RawFile validRaw(std::size_t n) {
  const Stream s = makeStream(n, 99, 0);
  RawFile f;
  for (std::size_t i = 0; i < n; ++i) {
    f.t.push_back(s.t_us[i]);
    f.x.push_back(s.ev.x[i]);
    f.y.push_back(s.ev.y[i]);
    f.p.push_back(s.ev.p[i] > 0 ? 1 : 0);
  }
  f.ms_to_idx = msToIdxByDefinition(f.t);
  f.t_offset = 1'600'000'000'000'000;
  return f;
}

/// Opens path and streams it; returns the InputError text ("" if none was thrown).
std::string errorOf(const std::string& path) {
  try {
    DsecEventReader r(path, kW, kH);
    readAll(r, 1000);
  } catch (const InputError& e) {
    if (std::getenv("ESVIO_PRINT_ERRORS")) std::printf("%s\n", e.what());
    return e.what();
  }
  return "";
}

#define EXPECT_ERROR_NAMES(msg, path, dataset)            \
  do {                                                    \
    const std::string m_ = (msg);                         \
    EXPECT_NE(m_.find(path), std::string::npos) << m_;    \
    EXPECT_NE(m_.find(dataset), std::string::npos) << m_; \
  } while (0)

// ---- round trips -------------------------------------------------------------------------------

TEST(DsecH5, RoundTripMillionEventsExact) {
  const auto dir = test::scratchDir();
  const std::string path = (dir / "events.h5").string();
  const Stream s = makeStream(1'000'000, 1);
  DsecEventWriter::Options opt;
  opt.compression = H5Compression::kNone;
  opt.chunk_size = 1 << 15;
  writeStream(path, s.ev, opt, 50'000);

  DsecEventReader r(path, kW, kH);
  EXPECT_EQ(r.size(), 1'000'000u);
  EXPECT_EQ(r.tOffsetUs(), s.t_us.front());  // default t_offset: the first event
  EXPECT_EQ(r.tFirst(), s.ev.t.front());
  EXPECT_EQ(r.tLast(), s.ev.t.back());
  EXPECT_DOUBLE_EQ(r.duration(), s.ev.t.back() - s.ev.t.front());
  const EventArray all = r.readIndexRange(0, r.size());
  EXPECT_TRUE(sameEvents(all, s.ev));
  // Exact to the microsecond: the absolute stamps are recovered as integers.
  for (std::size_t i = 0; i < all.size(); i += 997)
    ASSERT_EQ(std::llround(all.t[i] * 1e6), s.t_us[i]) << i;
}

TEST(DsecH5, LayoutAndDtypesAreDsec) {
  const auto dir = test::scratchDir();
  const std::string path = (dir / "events.h5").string();
  const Stream s = makeStream(20'000, 2);
  writeStream(path, s.ev, {}, 3000);
  hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  auto typeIs = [&](const char* name, hid_t expected) {
    hid_t d = H5Dopen2(file, name, H5P_DEFAULT);
    EXPECT_GE(d, 0) << name;
    hid_t t = H5Dget_type(d);
    const bool eq = H5Tequal(t, expected) > 0;
    H5Tclose(t);
    H5Dclose(d);
    return eq;
  };
  EXPECT_TRUE(typeIs("/events/p", H5T_STD_U8LE));
  EXPECT_TRUE(typeIs("/events/t", H5T_STD_U32LE));
  EXPECT_TRUE(typeIs("/events/x", H5T_STD_U16LE));
  EXPECT_TRUE(typeIs("/events/y", H5T_STD_U16LE));
  EXPECT_TRUE(typeIs("/ms_to_idx", H5T_STD_U64LE));
  EXPECT_TRUE(typeIs("/t_offset", H5T_STD_I64LE));
  hid_t d = H5Dopen2(file, "/t_offset", H5P_DEFAULT);
  hid_t sp = H5Dget_space(d);
  EXPECT_EQ(H5Sget_simple_extent_ndims(sp), 0);  // scalar, read as h5f['t_offset'][()]
  int64_t off = 0;
  H5Dread(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, &off);
  EXPECT_EQ(off, s.t_us.front());
  H5Sclose(sp);
  H5Dclose(d);
  // Stored t is relative to t_offset, in microseconds.
  d = H5Dopen2(file, "/events/t", H5P_DEFAULT);
  std::vector<int64_t> t(s.ev.size());
  H5Dread(d, H5T_NATIVE_INT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, t.data());
  H5Dclose(d);
  for (std::size_t i = 0; i < t.size(); ++i) ASSERT_EQ(t[i], s.t_us[i] - off) << i;
  int32_t w = 0;
  hid_t a = H5Aopen(file, "width", H5P_DEFAULT);
  H5Aread(a, H5T_NATIVE_INT32, &w);
  H5Aclose(a);
  EXPECT_EQ(w, kW);
  H5Fclose(file);
}

TEST(DsecH5, MsToIdxMatchesDefinition) {
  const auto dir = test::scratchDir();
  const std::string path = (dir / "events.h5").string();
  const Stream s = makeStream(200'000, 3);
  DsecEventWriter::Options opt;
  opt.chunk_size = 4096;
  writeStream(path, s.ev, opt, 777);
  std::vector<int64_t> rel;
  for (int64_t t : s.t_us) rel.push_back(t - s.t_us.front());
  const std::vector<int64_t> expected = msToIdxByDefinition(rel);
  DsecEventReader r(path, kW, kH);
  const auto& got = r.msToIdx();
  ASSERT_EQ(got.size(), expected.size());
  ASSERT_EQ(got.size(), static_cast<std::size_t>(rel.back() / 1000 + 1));
  for (std::size_t ms = 0; ms < got.size(); ++ms)
    ASSERT_EQ(static_cast<int64_t>(got[ms]), expected[ms]) << ms;
  // The README's two properties, literally.
  for (std::size_t ms = 0; ms < got.size(); ++ms) {
    const auto k = got[ms];
    if (k < rel.size()) {
      ASSERT_GE(rel[k], static_cast<int64_t>(ms) * 1000);
    }
    if (k > 0) {
      ASSERT_LT(rel[k - 1], static_cast<int64_t>(ms) * 1000);
    }
  }
}

TEST(DsecH5, GzipRoundTripExact) {
  const auto dir = test::scratchDir();
  const std::string path = (dir / "events.h5").string();
  const Stream s = makeStream(150'000, 4);
  DsecEventWriter::Options opt;
  opt.compression = H5Compression::kGzip;
  opt.level = 6;
  opt.chunk_size = 10'000;
  writeStream(path, s.ev, opt, 20'000);
  DsecEventReader r(path, kW, kH);
  EXPECT_TRUE(sameEvents(readAll(r, 33'333), s.ev));
  EXPECT_LT(fs::file_size(path), 150'000u * 9u);  // 9 bytes/event raw: compression happened
}

TEST(DsecH5, BloscRoundTripExact) {
  ASSERT_TRUE(bloscAvailable()) << "install hdf5-filter-plugin-blosc-serial";
  const auto dir = test::scratchDir();
  const std::string path = (dir / "events.h5").string();
  const Stream s = makeStream(150'000, 5);
  DsecEventWriter::Options opt;
  opt.compression = H5Compression::kBlosc;
  opt.level = 5;
  opt.chunk_size = 10'000;
  writeStream(path, s.ev, opt, 20'000);
  // The file really uses filter 32001 on the event datasets.
  hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t d = H5Dopen2(file, "/events/t", H5P_DEFAULT);
  hid_t dcpl = H5Dget_create_plist(d);
  ASSERT_EQ(H5Pget_nfilters(dcpl), 1);
  unsigned flags = 0, config = 0;
  std::size_t nelem = 0;
  EXPECT_EQ(H5Pget_filter2(dcpl, 0, &flags, &nelem, nullptr, 0, nullptr, &config), kBloscFilterId);
  H5Pclose(dcpl);
  H5Dclose(d);
  H5Fclose(file);
  DsecEventReader r(path, kW, kH);
  EXPECT_TRUE(sameEvents(readAll(r, 12'345), s.ev));
  EXPECT_TRUE(sameEvents(r.read(r.tFirst(), r.tLast() + 1.0), s.ev));
  EXPECT_LT(fs::file_size(path), 150'000u * 9u);
}

TEST(DsecH5, BloscFoundDespiteForeignPluginPath) {
  // HDF5_PLUGIN_PATH replaces HDF5's default plugin folder (where Debian installs Blosc); the
  // library must put that folder back. HDF5 reads the variable once, at start-up, so the check
  // runs in a child process: this same test, re-run with the variable set.
  constexpr const char* kForeign = "/nonexistent-esvio-plugins";
  const char* env = std::getenv("HDF5_PLUGIN_PATH");
  if (env == nullptr || std::string(env) != kForeign) {
    const std::string self = fs::read_symlink("/proc/self/exe").string();
    const std::string cmd = std::string("HDF5_PLUGIN_PATH=") + kForeign + " '" + self +
                            "' --gtest_filter=DsecH5.BloscFoundDespiteForeignPluginPath";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    return;
  }
  ASSERT_TRUE(bloscAvailable());
  const auto dir = test::scratchDir();
  const std::string path = (dir / "events.h5").string();
  const Stream s = makeStream(20'000, 13);
  DsecEventWriter::Options opt;
  opt.compression = H5Compression::kBlosc;
  writeStream(path, s.ev, opt, 5000);
  DsecEventReader r(path, kW, kH);
  EXPECT_TRUE(sameEvents(readAll(r, 3000), s.ev));
}

// Files from another writer: h5py (tests/io/write_dsec_h5.py, whose docstring defines every
// event). Three variants: DSEC as distributed (Blosc ZSTD, uint32 t, scalar /t_offset); VECtor's
// <seq>.synced.*_event.hdf5 as the scripts that read them index it (gzip, int64 t, /t_offset a
// 1-element array); and uncompressed.
TEST(DsecH5, FilesWrittenByH5pyReadExactly) {
  if (std::system("/usr/bin/python3 -c 'import h5py' 2>/dev/null") != 0)
    GTEST_SKIP() << "python3-h5py not installed (tools/install_deps.sh)";
  ASSERT_TRUE(bloscAvailable()) << "install hdf5-filter-plugin-blosc-serial";
  const auto dir = test::scratchDir();
  struct Variant {
    const char* name;
    const char* args;
    int camera;
  };
  const Variant variants[] = {
      {"dsec", "--compression blosc --t-dtype uint32 --offset-shape scalar", 0},
      {"vector", "--compression gzip --t-dtype int64 --offset-shape array", 1},
      {"plain", "--compression none --t-dtype uint32 --offset-shape array", 0}};
  constexpr int kN = 20000;
  constexpr int64_t kT0 = 1500000000123456;
  for (const Variant& v : variants) {
    SCOPED_TRACE(v.name);
    const std::string path = (dir / (std::string(v.name) + ".h5")).string();
    const std::string cmd = "/usr/bin/python3 " +
                            (test::sourceDir() / "tests/io/write_dsec_h5.py").string() + " " +
                            path + " --camera " + std::to_string(v.camera) + " " + v.args;
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    DsecEventReader r(path, 640, 480);
    const int c = v.camera;
    ASSERT_EQ(r.size(), static_cast<std::size_t>(kN));
    EXPECT_EQ(r.tOffsetUs(), kT0 + c - 1000);
    EXPECT_EQ(r.tFirst(), static_cast<double>(kT0 + 3 * c) / 1e6);
    EXPECT_EQ(r.tLast(), static_cast<double>(kT0 + 10 * (kN - 1) + 3 * c) / 1e6);
    const EventArray all = readAll(r, 7777);
    ASSERT_EQ(all.size(), static_cast<std::size_t>(kN));
    int on = 0;
    for (int k = 0; k < kN; ++k) {
      ASSERT_EQ(all.t[k], static_cast<double>(kT0 + 10 * k + 3 * c) / 1e6) << k;
      ASSERT_EQ(all.x[k], (7 * k + c) % 640) << k;
      ASSERT_EQ(all.y[k], (3 * k) % 480) << k;
      ASSERT_EQ(all.p[k], k % 3 == 0 ? 1 : -1) << k;
      on += all.p[k] > 0;
    }
    EXPECT_EQ(on, (kN + 2) / 3);
    // A window through the file's own /ms_to_idx: [T0 + 50 ms, T0 + 60 ms) holds events
    // 5000 .. 5999 of camera 0 (camera 1's times are 3 us later, the same 1000 events).
    const EventArray w =
        r.read(static_cast<double>(kT0 + 50000) / 1e6, static_cast<double>(kT0 + 60000) / 1e6);
    ASSERT_EQ(w.size(), 1000u);
    EXPECT_EQ(w.x[0], (7 * 5000 + c) % 640);
  }
}

TEST(DsecH5, EmptyStream) {
  const auto dir = test::scratchDir();
  const std::string path = (dir / "events.h5").string();
  DsecEventWriter::Options opt;
  opt.t_offset_us = 42;
  DsecEventWriter w(path, opt);
  w.append(EventArray{});
  w.close();
  DsecEventReader r(path, kW, kH);
  EXPECT_EQ(r.size(), 0u);
  EXPECT_EQ(r.tOffsetUs(), 42);
  EXPECT_TRUE(r.msToIdx().empty());
  EventArray out;
  EXPECT_FALSE(r.next(out, 10));
  EXPECT_TRUE(r.read(0.0, 1e9).empty());
}

// A file without events whose /ms_to_idx still has entries (all 0: [0] from writers that emit
// millisecond 0, or a zero-filled table): valid and empty. The spot check used to index entry
// L - 1 with L = 0 and crashed.
TEST(DsecH5, ZeroEventsWithZeroMsToIdxEntriesReadAsEmpty) {
  const auto dir = test::scratchDir();
  for (const std::vector<int64_t>& ms : {std::vector<int64_t>{0}, std::vector<int64_t>(500, 0)}) {
    RawFile f;
    f.ms_to_idx = ms;
    f.t_offset = 1'600'000'000'000'000;
    const std::string path = writeRaw(dir, f);
    DsecEventReader r(path, kW, kH);
    EXPECT_EQ(r.size(), 0u);
    EXPECT_EQ(r.msToIdx().size(), ms.size());
    EXPECT_TRUE(r.read(1.6e9, 1.6e9 + 1.0).empty());
    EventArray out;
    EXPECT_FALSE(r.nextWindow(out, 0.01));
    EXPECT_FALSE(r.next(out, 10));
  }
  // A zero-event file with a non-zero entry is still refused.
  RawFile bad;
  bad.ms_to_idx = {0, 1};
  const std::string path = writeRaw(dir, bad, "bad.h5");
  EXPECT_NE(errorOf(path).find("/ms_to_idx: entry 1 = 1 is outside [0, 0]"), std::string::npos)
      << errorOf(path);
}

// /t_offset and t that are not microseconds of any clock (fuzzing found t_offset = INT64_MAX with
// t = 16: the int64 sum overflowed, undefined behaviour) are refused at open, naming the
// dataset; a t near INT64_MAX in the middle of a file is converted without overflow and then
// refused as out of order.
TEST(DsecH5, ImplausibleOffsetsAndTimesAreRefusedWithoutOverflow) {
  const auto dir = test::scratchDir();
  RawFile f = validRaw(100);
  f.t_offset = std::numeric_limits<int64_t>::max();
  const std::string path = writeRaw(dir, f, "offset.h5");
  const std::string e = errorOf(path);
  EXPECT_EQ(e, path +
                   ":/t_offset: value 9223372036854775807 us is not a time of any clock "
                   "(beyond 1e11 s; the layout stores microseconds)");
  RawFile g = validRaw(100);
  g.t_type = H5T_STD_I64LE;
  g.t.back() = std::numeric_limits<int64_t>::max() - 1;
  g.ms_to_idx = msToIdxByDefinition(std::vector<int64_t>(g.t.begin(), g.t.end() - 1));
  const std::string path_t = writeRaw(dir, g, "t.h5");
  const std::string et = errorOf(path_t);
  EXPECT_EQ(et, path_t +
                    ":/events/t: last event's t 9223372036854775806 us is not a time of any "
                    "clock (beyond 1e11 s; the layout stores microseconds)");
  RawFile h = validRaw(100);
  h.t_type = H5T_STD_I64LE;
  h.t[50] = std::numeric_limits<int64_t>::max() - 1;
  const std::string path_mid = writeRaw(dir, h, "mid.h5");
  EXPECT_NE(errorOf(path_mid), "");
}

// ---- time windows and streaming ----------------------------------------------------------------

class DsecH5Windows : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::scratchDir();
    path_ = (dir_ / "events.h5").string();
    s_ = makeStream(300'000, 6);
    DsecEventWriter::Options opt;
    opt.chunk_size = 8192;
    writeStream(path_, s_.ev, opt, 5000);
  }
  /// Brute force: indices of the events with t0 <= t < t1.
  std::pair<std::size_t, std::size_t> brute(double t0, double t1) const {
    std::size_t b = 0, e = 0;
    bool found = false;
    for (std::size_t i = 0; i < s_.ev.size(); ++i) {
      const bool in = s_.ev.t[i] >= t0 && s_.ev.t[i] < t1;
      if (in && !found) {
        b = i;
        found = true;
      }
      if (in) e = i + 1;
    }
    return found ? std::make_pair(b, e) : std::make_pair(std::size_t{0}, std::size_t{0});
  }
  void check(DsecEventReader& r, double t0, double t1) const {
    const auto [b, e] = brute(t0, t1);
    const EventArray got = r.read(t0, t1);
    ASSERT_EQ(got.size(), e - b) << "window [" << t0 << ", " << t1 << ")";
    ASSERT_TRUE(sameEvents(got, slice(s_.ev, b, e)));
  }
  fs::path dir_;
  std::string path_;
  Stream s_;
};

TEST_F(DsecH5Windows, ReadByTimeEqualsBruteForce) {
  DsecEventReader r(path_, kW, kH);
  const int64_t off = r.tOffsetUs();
  const int64_t last_rel = s_.t_us.back() - off;
  auto sec = [&](int64_t rel_us) { return static_cast<double>(off + rel_us) / 1e6; };
  std::mt19937_64 rng(11);
  std::uniform_int_distribution<int64_t> any(-3000, last_rel + 3000);
  int nonempty = 0, empty = 0, multi_ms = 0;
  for (int k = 0; k < 150; ++k) {
    int64_t a = any(rng), len = 0;
    switch (k % 5) {
      case 0:
        len = std::uniform_int_distribution<int64_t>(1, 999)(rng);
        break;  // < 1 ms
      case 1:
        len = std::uniform_int_distribution<int64_t>(1000, 20000)(rng);
        break;  // spans ms
      case 2:
        a = a / 1000 * 1000;
        len = 1000 * (1 + k % 4);
        break;  // exact ms boundaries
      case 3:
        len = 1;
        break;  // one microsecond
      default:
        a = a / 1000 * 1000 + 999;
        len = 2;
        break;  // straddles a boundary
    }
    const auto [b, e] = brute(sec(a), sec(a + len));
    ++(e > b ? nonempty : empty);
    if (len > 1000) ++multi_ms;
    check(r, sec(a), sec(a + len));
  }
  EXPECT_GT(nonempty, 50);
  EXPECT_GT(empty, 5);
  EXPECT_GT(multi_ms, 30);
  // Windows inside every gap of >= 2 ms (no events), before the start and after the end.
  int gaps = 0;
  for (std::size_t i = 1; i < s_.t_us.size() && gaps < 40; ++i)
    if (s_.t_us[i] - s_.t_us[i - 1] >= 2000) {
      const double t0 = static_cast<double>(s_.t_us[i - 1] + 1) / 1e6;
      const double t1 = static_cast<double>(s_.t_us[i]) / 1e6;
      EXPECT_TRUE(r.read(t0, t1).empty());
      check(r, t0, t1 + 1e-6);  // includes exactly the events at t_us[i]
      ++gaps;
    }
  EXPECT_GT(gaps, 10);
  EXPECT_TRUE(r.read(sec(-5000), sec(0)).empty());
  EXPECT_TRUE(r.read(sec(last_rel + 1), sec(last_rel + 100000)).empty());
  EXPECT_TRUE(r.read(sec(1000), sec(1000)).empty());  // t1 == t0
  EXPECT_TRUE(r.read(sec(2000), sec(1000)).empty());  // t1 < t0
  check(r, sec(-1), sec(last_rel + 1));               // everything
  check(r, sec(last_rel), sec(last_rel + 1));         // the last microsecond
}

TEST_F(DsecH5Windows, StreamingReproducesTheFile) {
  DsecEventReader r(path_, kW, kH);
  EventArray part, all;
  std::size_t calls = 0;
  while (r.next(part, 777)) {
    EXPECT_LE(part.size(), 777u);
    all.append(part);
    ++calls;
    EXPECT_EQ(r.position(), all.size());
  }
  EXPECT_EQ(calls, (s_.ev.size() + 776) / 777);
  EXPECT_TRUE(sameEvents(all, s_.ev));

  // By time: consecutive windows partition the stream exactly.
  r.rewind();
  all.clear();
  const double dt = 0.0037;
  std::size_t k = 0;
  while (r.nextWindow(part, dt)) {
    const double t0 = r.tFirst() + static_cast<double>(k) * dt;
    for (double t : part.t) {
      ASSERT_GE(t, t0);
      ASSERT_LT(t, t0 + dt);
    }
    all.append(part);
    ++k;
  }
  std::size_t expected_windows = 0;
  while (r.tFirst() + static_cast<double>(expected_windows) * dt <= r.tLast()) ++expected_windows;
  EXPECT_EQ(k, expected_windows);
  EXPECT_TRUE(sameEvents(all, s_.ev));
}

TEST_F(DsecH5Windows, IndexRangeSelectsLabels) {
  // Labels written beside the events, read back by the index range of a time window.
  const std::string lpath = (dir_ / "labels.h5").string();
  std::vector<uint8_t> labels(s_.ev.size());
  for (std::size_t i = 0; i < labels.size(); ++i) labels[i] = static_cast<uint8_t>((i * 7) % 4);
  DsecLabelWriter::Options lo;
  lo.legend = "0 signal, 1 shot, 2 leak, 3 hot pixel";
  lo.chunk_size = 5000;
  {
    DsecLabelWriter w(lpath, lo);
    for (std::size_t i = 0; i < labels.size(); i += 12'345)
      w.append(std::vector<uint8_t>(labels.begin() + i,
                                    labels.begin() + std::min(labels.size(), i + 12'345)));
    EXPECT_FALSE(fs::exists(lpath));
    EXPECT_TRUE(fs::exists(lpath + ".partial"));
    w.close();
  }
  EXPECT_TRUE(fs::exists(lpath));
  EXPECT_FALSE(fs::exists(lpath + ".partial"));
  DsecEventReader r(path_, kW, kH);
  DsecLabelReader lr(lpath);
  EXPECT_EQ(lr.size(), r.size());
  EXPECT_EQ(lr.legend(), lo.legend);
  const double t0 = r.tFirst() + 0.0123, t1 = t0 + 0.05;
  const auto [b, e] = r.indexRange(t0, t1);
  EXPECT_EQ(std::make_pair(b, e), brute(t0, t1));
  const auto got = lr.read(b, e);
  EXPECT_EQ(got, std::vector<uint8_t>(labels.begin() + b, labels.begin() + e));
  EXPECT_EQ(lr.read(0, lr.size()), labels);
  EXPECT_THROW(lr.read(0, lr.size() + 1), InputError);
}

// ---- writer rules ------------------------------------------------------------------------------

TEST(DsecH5Writer, PartialFileUntilClose) {
  const auto dir = test::scratchDir();
  const std::string path = (dir / "events.h5").string();
  const Stream s = makeStream(50'000, 8);
  {
    DsecEventWriter w(path, {});
    w.append(s.ev);
    EXPECT_FALSE(fs::exists(path));
    EXPECT_TRUE(fs::exists(path + ".partial"));
    EXPECT_THROW(DsecEventReader(path, kW, kH), InputError);  // "no such file"
    // Destroyed without close(): an interrupted run.
  }
  EXPECT_FALSE(fs::exists(path));
  EXPECT_TRUE(fs::exists(path + ".partial"));
  {
    DsecEventWriter w(path, {});  // a new run overwrites the stale .partial
    w.append(s.ev);
    w.close();
    w.close();  // idempotent
    EXPECT_THROW(w.append(s.ev), std::logic_error);
  }
  EXPECT_TRUE(fs::exists(path));
  EXPECT_FALSE(fs::exists(path + ".partial"));
  DsecEventReader r(path, kW, kH);
  EXPECT_EQ(r.size(), s.ev.size());
}

TEST(DsecH5Writer, RejectsBadEventsAndWritesNothingOfTheBatch) {
  const auto dir = test::scratchDir();
  const std::string path = (dir / "events.h5").string();
  DsecEventWriter w(path, {});
  const Stream s = makeStream(100, 9);
  w.append(slice(s.ev, 0, 50));
  auto expectReject = [&](EventArray bad, const std::string& what) {
    try {
      w.append(bad);
      ADD_FAILURE() << "accepted: " << what;
    } catch (const std::invalid_argument& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find(path), std::string::npos) << m;
      EXPECT_NE(m.find(what), std::string::npos) << m;
    }
    EXPECT_EQ(w.size(), 50u);
  };
  EventArray b = slice(s.ev, 50, 100);
  b.t[10] = b.t[9] - 1e-6;
  expectReject(b, "event 60");
  b = slice(s.ev, 50, 100);
  b.t[0] = s.ev.t[49] - 1e-3;  // earlier than the previous batch
  expectReject(b, "before the previous event");
  b = slice(s.ev, 50, 100);
  b.x[3] = kW;
  expectReject(b, "x = 640 is outside the sensor width 640");
  b = slice(s.ev, 50, 100);
  b.y[3] = kH + 5;
  expectReject(b, "y = 485 is outside the sensor height 480");
  b = slice(s.ev, 50, 100);
  b.p[3] = 0;
  expectReject(b, "polarity 0");
  b = slice(s.ev, 50, 100);
  b.t[49] = s.ev.t[0] + 4295.0;  // > 2^32 us after t_offset
  expectReject(b, "uint32");
  w.append(slice(s.ev, 50, 100));
  w.close();
  DsecEventReader r(path, kW, kH);
  EXPECT_TRUE(sameEvents(r.readIndexRange(0, r.size()), s.ev));
}

TEST(DsecH5Writer, OptionsValidateNamesTheField) {
  DsecEventWriter::Options o;
  EXPECT_EQ(o.validate(), "");
  o.width = 0;
  EXPECT_EQ(o.validate(), "width: must be in 1..65536, got 0");
  o = {};
  o.chunk_size = 0;
  EXPECT_EQ(o.validate(), "chunk_size: must be > 0");
  o = {};
  o.level = 12;
  EXPECT_EQ(o.validate(), "level: must be in 0..9, got 12");
  // The writers refuse them before creating anything, naming the struct.
  const auto dir = test::scratchDir();
  const std::string path = (dir / "e.h5").string();
  try {
    DsecEventWriter w(path, o);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "DsecEventWriter::Options.level: must be in 0..9, got 12");
  }
  DsecLabelWriter::Options lo;
  lo.chunk_size = std::size_t{1} << 27;
  EXPECT_EQ(lo.validate(), "chunk_size: must be <= 2^26 events");
  EXPECT_THROW(DsecLabelWriter(path, lo), std::invalid_argument);
  EXPECT_FALSE(fs::exists(path + ".partial"));
}

// ---- bad input files ---------------------------------------------------------------------------

TEST(DsecH5BadInput, ValidRawFileReads) {
  // The hand-made layout used below is itself accepted (so each case fails for its one defect).
  const auto dir = test::scratchDir();
  const RawFile f = validRaw(5000);
  const std::string path = writeRaw(dir, f);
  EXPECT_EQ(errorOf(path), "");
  DsecEventReader r(path, kW, kH);
  EXPECT_EQ(r.size(), 5000u);
  EXPECT_EQ(r.tOffsetUs(), f.t_offset);
}

// The reader converts times two at a time where t_offset + t lies in [0, 2^52) us and by the
// formula (t_offset + t) / 1e6 in double elsewhere; both must give that formula's double, bit
// for bit, and a block that crosses 2^52 must not take the fast way.
TEST(DsecH5BadInput, TimesOutsideTheFastRangeGiveTheFormulasDouble) {
  const auto dir = test::scratchDir();
  const int64_t two52 = int64_t{1} << 52;
  for (const int64_t offset : {int64_t{1'600'000'000'000'000}, int64_t{-5'000'000},
                               two52 - 1500, two52 + 12'345, int64_t{9'000'000'000'000'000}}) {
    SCOPED_TRACE(offset);
    RawFile f = validRaw(3000);
    f.t_offset = offset;
    f.t_type = H5T_STD_I64LE;
    const std::string path = writeRaw(dir, f, "offset.h5");
    DsecEventReader r(path, kW, kH);
    const EventArray all = readAll(r, 1000);
    ASSERT_EQ(all.size(), f.t.size());
    for (std::size_t i = 0; i < f.t.size(); ++i)
      ASSERT_EQ(all.t[i], (static_cast<double>(offset) + static_cast<double>(f.t[i])) / 1e6) << i;
  }
}

TEST(DsecH5BadInput, MissingFile) {
  const auto dir = test::scratchDir();
  const std::string path = (dir / "nope.h5").string();
  const std::string m = errorOf(path);
  EXPECT_NE(m.find(path), std::string::npos) << m;
  EXPECT_NE(m.find("no such file"), std::string::npos) << m;
}

TEST(DsecH5BadInput, NotHdf5) {
  const auto dir = test::scratchDir();
  const std::string path = test::writeFile(dir, "events.h5", "this is text\n");
  const std::string m = errorOf(path);
  EXPECT_NE(m.find(path), std::string::npos) << m;
  EXPECT_NE(m.find("not an HDF5 file"), std::string::npos) << m;
}

TEST(DsecH5BadInput, MissingDataset) {
  const auto dir = test::scratchDir();
  struct Case {
    const char* dataset;
    bool RawFile::*flag;
  };
  for (const Case c :
       {Case{"/events/p", &RawFile::with_p}, Case{"/events/t", &RawFile::with_t},
        Case{"/events/x", &RawFile::with_x}, Case{"/events/y", &RawFile::with_y},
        Case{"/ms_to_idx", &RawFile::with_ms}, Case{"/t_offset", &RawFile::with_offset}}) {
    RawFile f = validRaw(1000);
    f.*c.flag = false;
    const std::string path = writeRaw(dir, f);
    const std::string m = errorOf(path);
    EXPECT_ERROR_NAMES(m, path, std::string(c.dataset) + ": missing dataset");
  }
}

TEST(DsecH5BadInput, UnequalLengths) {
  const auto dir = test::scratchDir();
  RawFile f = validRaw(1000);
  f.x.pop_back();
  const std::string path = writeRaw(dir, f);
  EXPECT_ERROR_NAMES(errorOf(path), path, "/events/x: has 999 events but /events/t has 1000");
}

// DSEC's own dtypes (t uint32, x / y uint16, p uint8) are read as stored, without HDF5's type
// conversion; any other integer dtypes through wide memory types. Both give the same events,
// bit for bit, streamed in blocks and read by time.
TEST(DsecH5, StoredDsecDtypesAndWideDtypesReadTheSameEvents) {
  const auto dir = test::scratchDir();
  RawFile f = validRaw(150'000);  // more than one 65 536-event block of the reader
  const std::string narrow = writeRaw(dir, f, "narrow.h5");
  f.t_type = H5T_STD_I64LE;
  const std::string wide = writeRaw(dir, f, "wide.h5");
  DsecEventReader a(narrow, kW, kH), b(wide, kW, kH);
  const EventArray ea = readAll(a, 70'000), eb = readAll(b, 70'000);
  ASSERT_EQ(ea.size(), 150'000u);
  ASSERT_EQ(eb.size(), ea.size());
  EXPECT_EQ(ea.t, eb.t);
  EXPECT_EQ(ea.x, eb.x);
  EXPECT_EQ(ea.y, eb.y);
  EXPECT_EQ(ea.p, eb.p);
  const double t_mid = ea.t[ea.size() / 2];
  const EventArray wa = a.read(t_mid - 0.01, t_mid + 0.01), wb = b.read(t_mid - 0.01, t_mid + 0.01);
  EXPECT_GT(wa.size(), 100u);
  EXPECT_EQ(wa.t, wb.t);
  EXPECT_EQ(wa.x, wb.x);
}

TEST(DsecH5BadInput, NonIntegerDtype) {
  const auto dir = test::scratchDir();
  RawFile f = validRaw(1000);
  f.t_type = H5T_IEEE_F64LE;
  const std::string path = writeRaw(dir, f);
  EXPECT_ERROR_NAMES(errorOf(path), path, "/events/t: dtype must be an integer");
}

TEST(DsecH5BadInput, DecreasingTime) {
  const auto dir = test::scratchDir();
  RawFile f = validRaw(5000);
  // Event 3001 goes back in time, within its millisecond so that ms_to_idx stays plausible.
  std::size_t i = 3001;
  while (f.t[i] == f.t[i - 1] || f.t[i] / 1000 != f.t[i - 1] / 1000) ++i;
  std::swap(f.t[i], f.t[i - 1]);  // now t[i] < t[i-1], both in the same ms
  const std::string path = writeRaw(dir, f);
  const std::string m = errorOf(path);
  EXPECT_ERROR_NAMES(m, path, "/events/t: event " + std::to_string(i));
  EXPECT_NE(m.find("before the previous event"), std::string::npos) << m;
  // Reading by time over the defect reports it too.
  DsecEventReader r(path, kW, kH);
  const double ts = static_cast<double>(f.t_offset + f.t[i]) / 1e6;
  try {
    r.read(ts - 0.002, ts + 0.002);
    ADD_FAILURE() << "decreasing t accepted";
  } catch (const InputError& e) {
    EXPECT_ERROR_NAMES(e.what(), path, "/events/t");
  }
}

TEST(DsecH5BadInput, XOutsideSensor) {
  const auto dir = test::scratchDir();
  RawFile f = validRaw(5000);
  f.x[4321] = kW;
  const std::string path = writeRaw(dir, f);
  EXPECT_ERROR_NAMES(errorOf(path), path,
                     "/events/x: event 4321: x = 640 is outside the sensor width 640");
}

TEST(DsecH5BadInput, YOutsideSensor) {
  const auto dir = test::scratchDir();
  RawFile f = validRaw(5000);
  f.y[17] = 60000;
  const std::string path = writeRaw(dir, f);
  EXPECT_ERROR_NAMES(errorOf(path), path,
                     "/events/y: event 17: y = 60000 is outside the sensor height 480");
}

TEST(DsecH5BadInput, BadPolarity) {
  const auto dir = test::scratchDir();
  RawFile f = validRaw(5000);
  f.p[2500] = 2;
  const std::string path = writeRaw(dir, f);
  EXPECT_ERROR_NAMES(errorOf(path), path, "/events/p: event 2500: polarity 2 is not 0 or 1");
}

TEST(DsecH5BadInput, InconsistentMsToIdx) {
  const auto dir = test::scratchDir();
  RawFile f = validRaw(20'000);
  // Entry 7 off by one: in range and monotone, only the comparison with t can notice.
  ASSERT_LT(f.ms_to_idx[7], f.ms_to_idx[8]);
  f.ms_to_idx[7] += 1;
  const std::string path = writeRaw(dir, f);
  EXPECT_ERROR_NAMES(errorOf(path), path, "/ms_to_idx: entry 7");
  // Empty although there are events; too long; out of range.
  f = validRaw(20'000);
  f.ms_to_idx.clear();
  EXPECT_ERROR_NAMES(errorOf(writeRaw(dir, f)), path, "/ms_to_idx: is empty");
  f = validRaw(20'000);
  f.ms_to_idx.resize(f.ms_to_idx.size() + 1001, 20'000);
  EXPECT_ERROR_NAMES(errorOf(writeRaw(dir, f)), path, "/ms_to_idx: has ");
  f = validRaw(20'000);
  f.ms_to_idx.push_back(19'999);  // after the last event, must be N
  EXPECT_ERROR_NAMES(errorOf(writeRaw(dir, f)), path, "must be 20000");
  f = validRaw(20'000);
  f.ms_to_idx[5] = f.ms_to_idx[4] + 100000;
  EXPECT_ERROR_NAMES(errorOf(writeRaw(dir, f)), path, "/ms_to_idx: entry 5");
}

TEST(DsecH5BadInput, ShortOrPaddedMsToIdxStillReadsExactly) {
  // Other writers may count the last millisecond differently: a table shorter than the events,
  // or padded with N, must still give exact windows (checked against brute force).
  const auto dir = test::scratchDir();
  const RawFile valid = validRaw(200'000);
  const int full = static_cast<int>(valid.ms_to_idx.size());
  // -(full - 1): one entry left, so seeking falls back to bisection over all 200000 events.
  for (const int delta : {-(full - 1), -300, -1, +1, +5}) {
    RawFile f = valid;
    f.ms_to_idx.resize(static_cast<std::size_t>(full + delta), 200'000);
    const std::string path = writeRaw(dir, f);
    EXPECT_EQ(errorOf(path), "") << delta;
    DsecEventReader r(path, kW, kH);
    std::vector<double> ts;
    for (int64_t t : f.t) ts.push_back(static_cast<double>(f.t_offset + t) / 1e6);
    const int64_t last = f.t.back();
    for (int64_t a : {int64_t{-5}, int64_t{777}, last / 3, last / 2 + 1, last - 400'000,
                      last - 1500, last - 999, last - 1, last, last + 3}) {
      const double t0 = static_cast<double>(f.t_offset + a) / 1e6;
      const double t1 = static_cast<double>(f.t_offset + a + 1200) / 1e6;
      const auto b = std::lower_bound(ts.begin(), ts.end(), t0) - ts.begin();
      const auto e = std::lower_bound(ts.begin(), ts.end(), t1) - ts.begin();
      const auto got = r.indexRange(t0, t1);
      EXPECT_EQ(got.first, static_cast<std::size_t>(b)) << delta << " " << a;
      EXPECT_EQ(got.second, static_cast<std::size_t>(e)) << delta << " " << a;
    }
  }
}

TEST(DsecH5BadInput, SensorSizeAttributeMismatch) {
  const auto dir = test::scratchDir();
  const std::string path = (dir / "events.h5").string();
  DsecEventWriter::Options opt;
  opt.width = 346;
  opt.height = 260;
  writeStream(path, EventArray{}, opt, 1);
  EXPECT_ERROR_NAMES(errorOf(path), path, "width: file says 346, expected 640");
}

TEST(DsecH5BadInput, TruncatedFile) {
  const auto dir = test::scratchDir();
  const std::string path = (dir / "events.h5").string();
  const Stream s = makeStream(100'000, 10);
  writeStream(path, s.ev, {}, 10'000);
  const std::string intact = path + ".intact";
  fs::copy_file(path, intact);
  const auto full = fs::file_size(path);
  for (const double keep : {0.5, 0.9, 0.999}) {
    fs::copy_file(intact, path, fs::copy_options::overwrite_existing);
    fs::resize_file(path, static_cast<std::uintmax_t>(static_cast<double>(full) * keep));
    const std::string m = errorOf(path);
    EXPECT_NE(m.find(path), std::string::npos) << m;
    EXPECT_NE(m.find("truncated"), std::string::npos) << m;
  }
}

TEST(DsecH5BadInput, CorruptedChunkNamesTheDataset) {
  // A file cut short is refused at open (HDF5 checks the end-of-file address); a damaged chunk
  // inside an intact file must be reported when it is read, naming dataset and event range.
  const auto dir = test::scratchDir();
  const std::string path = (dir / "events.h5").string();
  const Stream s = makeStream(100'000, 12);
  DsecEventWriter::Options opt;
  opt.compression = H5Compression::kGzip;
  opt.chunk_size = 10'000;
  writeStream(path, s.ev, opt, 10'000);
  haddr_t addr = 0;
  hsize_t chunk_bytes = 0;
  {
    hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t d = H5Dopen2(file, "/events/x", H5P_DEFAULT);
    hid_t space = H5Dget_space(d);
    hsize_t offset[1];
    unsigned mask = 0;
    ASSERT_GE(H5Dget_chunk_info(d, space, 3, offset, &mask, &addr, &chunk_bytes), 0);
    H5Sclose(space);
    EXPECT_EQ(offset[0], 30'000u);
    H5Dclose(d);
    H5Fclose(file);
  }
  {
    std::fstream io(path, std::ios::in | std::ios::out | std::ios::binary);
    io.seekp(static_cast<std::streamoff>(addr));
    const std::string junk(static_cast<std::size_t>(chunk_bytes), '\x5a');
    io.write(junk.data(), static_cast<std::streamsize>(junk.size()));
  }
  const std::string m = errorOf(path);
  EXPECT_ERROR_NAMES(m, path, "/events/x: cannot read elements [");
  // The events before the damaged chunk still read.
  DsecEventReader r(path, kW, kH);
  EXPECT_TRUE(sameEvents(r.readIndexRange(0, 30'000), slice(s.ev, 0, 30'000)));
}

TEST(DsecH5BadInput, LabelFileErrors) {
  const auto dir = test::scratchDir();
  try {
    DsecLabelReader r((dir / "none.h5").string());
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("none.h5: no such file"), std::string::npos) << e.what();
  }
  const std::string path = writeRaw(dir, validRaw(100));  // an events file has no /labels
  try {
    DsecLabelReader r(path);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_ERROR_NAMES(e.what(), path, "/labels: missing dataset");
  }
}

}  // namespace
}  // namespace esvio::io
