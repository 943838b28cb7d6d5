// imu.csv: exact round trip, streaming batches, and one test per kind of bad input.
#include "estimator/io/imu_csv.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "estimator/io/input_error.h"
#include "tests/io/io_test_util.h"
#include "tests/test_util.h"

namespace esvio::io {
namespace {

namespace fs = std::filesystem;
using test::scratchDir;
using test::writeFile;


std::vector<core::ImuSample> makeSamples(int n) {
  std::vector<core::ImuSample> v;
  for (int i = 0; i < n; ++i) {
    core::ImuSample s;
    s.t = 1518195889.2 + i / 1000.0;  // 1 kHz with epoch times: needs all 17 digits
    s.w = core::Vec3(std::sin(0.01 * i), 1.0 / 3.0, -1e-5 * i);
    s.a = core::Vec3(0.1 * i, -9.81 + std::cos(i), 2.0 / 7.0);
    v.push_back(s);
  }
  return v;
}

std::vector<core::ImuSample> readAll(const std::string& path) {
  ImuCsvReader r(path);
  std::vector<core::ImuSample> out;
  core::ImuSample s;
  while (r.next(&s)) out.push_back(s);
  return out;
}

TEST(ImuCsv, RoundTripIsBitExact) {
  const auto dir = scratchDir();
  const std::string path = (dir / "imu.csv").string();
  const auto in = makeSamples(1000);
  writeImuCsv(path, in);
  const auto out = readAll(path);
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    EXPECT_EQ(out[i].t, in[i].t);
    EXPECT_EQ(out[i].w, in[i].w);
    EXPECT_EQ(out[i].a, in[i].a);
  }
  std::ifstream f(path);
  std::string header;
  std::getline(f, header);
  EXPECT_EQ(header, "t,wx,wy,wz,ax,ay,az");
}

TEST(ImuCsv, BatchesUpToTimeInclusive) {
  const std::string path =
      writeFile(scratchDir(), "imu.csv",
                "t,wx,wy,wz,ax,ay,az\n0.0,0,0,0,0,0,9.81\n0.5,0,0,0,0,0,9.81\n"
                "1.0,0,0,0,0,0,9.81\n1.5,1,2,3,4,5,6\n");
  ImuCsvReader r(path);
  std::vector<core::ImuSample> batch;
  EXPECT_EQ(r.next(-1.0, &batch), 0u);
  EXPECT_EQ(r.next(1.0, &batch), 3u);  // 0, 0.5, 1.0 (t <= 1.0)
  EXPECT_EQ(batch.back().t, 1.0);
  double t = 0;
  ASSERT_TRUE(r.peekTime(&t));
  EXPECT_EQ(t, 1.5);
  EXPECT_EQ(r.next(1.2, &batch), 0u);  // 1.5 stays queued
  core::ImuSample s;
  ASSERT_TRUE(r.next(&s));
  EXPECT_EQ(s.t, 1.5);
  EXPECT_EQ(s.w, core::Vec3(1, 2, 3));
  EXPECT_EQ(s.a, core::Vec3(4, 5, 6));
  EXPECT_FALSE(r.next(&s));
  EXPECT_EQ(r.next(1e9, &batch), 0u);
}

TEST(ImuCsv, HeaderWithUnitsAndSpacesIsAccepted) {
  const std::string path =
      writeFile(scratchDir(), "imu.csv",
                "# t [s], wx [rad/s], wy [rad/s], wz [rad/s], ax [m/s^2], ay [m/s^2], az [m/s^2]\n"
                "0.25, 0.1, 0.2, 0.3, 1, 2, 3\n");
  const auto v = readAll(path);
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].t, 0.25);
  EXPECT_EQ(v[0].w, core::Vec3(0.1, 0.2, 0.3));
}

TEST(ImuCsv, WriterIsAtomic) {
  const auto dir = scratchDir();
  const std::string path = (dir / "imu.csv").string();
  {
    ImuCsvWriter w(path);
    w.write(makeSamples(10));
    EXPECT_FALSE(fs::exists(path));  // only the temporary exists until close()
    w.close();
  }
  EXPECT_EQ(readAll(path).size(), 10u);
  // An exception half-way leaves the previous file and no temporary behind.
  try {
    ImuCsvWriter w(path);
    w.write(makeSamples(3));
    core::ImuSample bad = makeSamples(4).back();
    bad.a.x() = std::nan("");
    w.write(bad);
    ADD_FAILURE() << "NaN sample accepted";
  } catch (const std::invalid_argument&) {
  }
  EXPECT_EQ(readAll(path).size(), 10u);
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir)) {
    (void)e;
    ++files;
  }
  EXPECT_EQ(files, 1);
}

TEST(ImuCsv, WriterRejectsNonIncreasingTime) {
  ImuCsvWriter w((scratchDir() / "imu.csv").string());
  auto s = makeSamples(2);
  w.write(s[0]);
  EXPECT_THROW(w.write(s[0]), std::invalid_argument);
}

// ---- bad input ---------------------------------------------------------------------------------

const std::string kHeader = "t,wx,wy,wz,ax,ay,az\n";
const std::string kRow = "0.1,0,0,0,0,0,9.81\n";

std::string readBad(const std::string& text, std::string* path) {
  *path = writeFile(scratchDir(), "imu.csv", text);
  return *path;
}

TEST(ImuCsvErrors, MissingFile) {
  const std::string p = (scratchDir() / "imu.csv").string();
  expectInputError([&] { ImuCsvReader r(p); }, p, 0, "cannot open");
}

TEST(ImuCsvErrors, MissingHeader) {
  std::string p;
  readBad(kRow, &p);
  expectInputError([&] { ImuCsvReader r(p); }, p, 1, "missing header line");
}

TEST(ImuCsvErrors, WrongHeaderColumn) {
  std::string p;
  readBad("t,wx,wz,wy,ax,ay,az\n" + kRow, &p);
  expectInputError([&] { ImuCsvReader r(p); }, p, 1, "header column 3 is 'wz', expected 'wy'");
}

TEST(ImuCsvErrors, MissingColumn) {
  std::string p;
  readBad(kHeader + kRow + "0.2,0,0,0,0,0\n", &p);
  expectInputError([&] { readAll(p); }, p, 3, "column 7 (az) missing");
}

TEST(ImuCsvErrors, NotANumber) {
  std::string p;
  readBad(kHeader + kRow + "0.2,0,abc,0,0,0,9.81\n", &p);
  expectInputError([&] { readAll(p); }, p, 3, "column 3 (wy) is not a number: 'abc'");
}

TEST(ImuCsvErrors, TrailingGarbage) {
  std::string p;
  readBad(kHeader + kRow + "0.2,0,0,0,0,0,9.81,7\n", &p);
  expectInputError([&] { readAll(p); }, p, 3, "trailing garbage after column 7 (az): '7'");
}

TEST(ImuCsvErrors, NaN) {
  std::string p;
  readBad(kHeader + "0.2,0,0,0,NaN,0,9.81\n", &p);
  expectInputError([&] { readAll(p); }, p, 2, "column 5 (ax) is not finite");
}

TEST(ImuCsvErrors, Inf) {
  std::string p;
  readBad(kHeader + "inf,0,0,0,0,0,9.81\n", &p);
  expectInputError([&] { readAll(p); }, p, 2, "column 1 (t) is not finite");
}

TEST(ImuCsvErrors, NonIncreasingTime) {
  std::string p;
  readBad(kHeader + kRow + kRow, &p);
  expectInputError([&] { readAll(p); }, p, 3, "is not after the previous sample");
}

TEST(ImuCsvErrors, LastLineWithoutNewlineIsReadButACutOneIsNot) {
  std::string p;
  readBad(kHeader + kRow + "0.2,0,0,0,0,0,9.8", &p);
  const auto v = readAll(p);
  ASSERT_EQ(v.size(), 2u);
  EXPECT_EQ(v[1].t, 0.2);
  EXPECT_EQ(v[1].a.z(), 9.8);
  readBad(kHeader + kRow + "0.2,0,0,0,0", &p);
  expectInputError([&] { readAll(p); }, p, 3, "column 6 (ay) missing");
}

TEST(ImuCsvErrors, ErrorSurfacesThroughBatchRead) {
  std::string p;
  readBad(kHeader + kRow + "0.2,0,0,0,0,x,9.81\n", &p);
  ImuCsvReader r(p);
  std::vector<core::ImuSample> batch;
  expectInputError([&] { r.next(10.0, &batch); }, p, 3, "column 6 (ay) is not a number");
}

}  // namespace
}  // namespace esvio::io
