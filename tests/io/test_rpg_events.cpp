// rpg text events: header handling, batching by count and by time, and one test per bad input.
#include "estimator/io/rpg_events.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <string>

#include "estimator/io/input_error.h"
#include "tests/io/io_test_util.h"
#include "tests/test_util.h"

namespace esvio::io {
namespace {

using test::scratchDir;
using test::writeFile;


core::EventArray readAll(const std::string& path, const RpgEventsOptions& o = {}) {
  RpgEventReader r(path, o);
  core::EventArray all, batch;
  while (r.next(7, &batch) > 0) all.append(batch);
  return all;
}

// 240x180 header + 100 events; pixel i%240, row i%180, alternating polarity, some equal times.
std::string makeFile(bool header) {
  std::string s = header ? "240 180\n" : "";
  char buf[128];
  for (int i = 0; i < 100; ++i) {
    std::snprintf(buf, sizeof(buf), "%.9f %d %d %d\n", 0.001 * (i / 2), (7 * i) % 240,
                  (3 * i) % 180, i % 2);
    s += buf;
  }
  return s;
}

TEST(RpgEvents, ReadsHeaderAndAllEvents) {
  const std::string p = writeFile(scratchDir(), "events.txt", makeFile(true));
  RpgEventReader r(p);
  EXPECT_EQ(r.width(), 240);
  EXPECT_EQ(r.height(), 180);
  const auto ev = readAll(p);
  ASSERT_EQ(ev.size(), 100u);
  for (int i = 0; i < 100; ++i) {
    EXPECT_DOUBLE_EQ(ev.t[i], 0.001 * (i / 2));
    EXPECT_EQ(ev.x[i], (7 * i) % 240);
    EXPECT_EQ(ev.y[i], (3 * i) % 180);
    EXPECT_EQ(ev.p[i], i % 2 ? 1 : -1);  // 0 -> -1 (darker), 1 -> +1
  }
}

TEST(RpgEvents, BatchesByCountAndByTime) {
  const std::string p = writeFile(scratchDir(), "events.txt", makeFile(true));
  RpgEventReader r(p);
  core::EventArray b;
  EXPECT_EQ(r.next(10, &b), 10u);
  EXPECT_EQ(b.t.back(), 0.004);
  EXPECT_EQ(r.nextUntil(0.0095, &b), 10u);  // events 10..19 (t = 0.005 .. 0.009)
  EXPECT_EQ(b.t.front(), 0.005);
  EXPECT_EQ(r.nextUntil(0.010, &b), 2u);  // t <= t_end is inclusive: both events at 0.010
  EXPECT_EQ(r.nextUntil(1e9, &b), 78u);
  EXPECT_EQ(r.next(10, &b), 0u);
  EXPECT_TRUE(b.empty());
}

TEST(RpgEvents, NoHeaderNeedsSensorSize) {
  const std::string p = writeFile(scratchDir(), "events.txt", makeFile(false));
  RpgEventsOptions o;
  o.width = 240;
  o.height = 180;
  EXPECT_EQ(readAll(p, o).size(), 100u);
  expectInputError([&] { RpgEventReader r(p); }, p, 1, "no 'width height' first line");
}

TEST(RpgEvents, HeaderMustAgreeWithOptions) {
  const std::string p = writeFile(scratchDir(), "events.txt", makeFile(true));
  RpgEventsOptions o;
  o.width = 346;
  o.height = 260;
  expectInputError([&] { RpgEventReader r(p, o); }, p, 1, "differs from the given 346x260");
  o.height = 0;
  EXPECT_THROW(RpgEventReader(p, o), std::invalid_argument);  // bad options, not bad input
}

TEST(RpgEvents, EqualTimestampsAreLegal) {
  const std::string p =
      writeFile(scratchDir(), "events.txt", "240 180\n0.5 1 1 1\n0.5 2 2 0\n0.5 3 3 1\n");
  EXPECT_EQ(readAll(p).size(), 3u);
}

// ---- bad input ---------------------------------------------------------------------------------

const std::string kHead = "240 180\n0.1 10 20 1\n";

TEST(RpgEventsErrors, MissingFile) {
  const std::string p = (scratchDir() / "events.txt").string();
  expectInputError([&] { RpgEventReader r(p); }, p, 0, "cannot open");
}

TEST(RpgEventsErrors, MissingColumn) {
  const std::string p = writeFile(scratchDir(), "e.txt", kHead + "0.2 10 20\n");
  expectInputError([&] { readAll(p); }, p, 3, "column 4 (p) missing");
}

TEST(RpgEventsErrors, NotANumber) {
  const std::string p = writeFile(scratchDir(), "e.txt", kHead + "0.2 ten 20 1\n");
  expectInputError([&] { readAll(p); }, p, 3, "column 2 (x) is not an integer: 'ten'");
}

TEST(RpgEventsErrors, FractionalPixel) {
  const std::string p = writeFile(scratchDir(), "e.txt", kHead + "0.2 10.5 20 1\n");
  expectInputError([&] { readAll(p); }, p, 3, "column 2 (x) is not an integer: '10.5'");
}

TEST(RpgEventsErrors, TrailingGarbage) {
  const std::string p = writeFile(scratchDir(), "e.txt", kHead + "0.2 10 20 1 x\n");
  expectInputError([&] { readAll(p); }, p, 3, "trailing garbage after column 4 (p): 'x'");
}

TEST(RpgEventsErrors, NaNTime) {
  const std::string p = writeFile(scratchDir(), "e.txt", kHead + "nan 10 20 1\n");
  expectInputError([&] { readAll(p); }, p, 3, "column 1 (t) is not finite");
}

TEST(RpgEventsErrors, InfTime) {
  const std::string p = writeFile(scratchDir(), "e.txt", kHead + "inf 10 20 1\n");
  expectInputError([&] { readAll(p); }, p, 3, "column 1 (t) is not finite");
}

TEST(RpgEventsErrors, DecreasingTime) {
  const std::string p = writeFile(scratchDir(), "e.txt", kHead + "0.05 10 20 1\n");
  expectInputError([&] { readAll(p); }, p, 3, "is before the previous event");
}

TEST(RpgEventsErrors, PixelOutsideSensorX) {
  const std::string p = writeFile(scratchDir(), "e.txt", kHead + "0.2 240 20 1\n");
  expectInputError([&] { readAll(p); }, p, 3, "pixel (240, 20) outside the 240x180 sensor");
}

TEST(RpgEventsErrors, PixelOutsideSensorNegativeY) {
  const std::string p = writeFile(scratchDir(), "e.txt", kHead + "0.2 10 -1 1\n");
  expectInputError([&] { readAll(p); }, p, 3, "pixel (10, -1) outside the 240x180 sensor");
}

TEST(RpgEventsErrors, PixelOutsideSensorOnFirstEventWithoutHeader) {
  const std::string p = writeFile(scratchDir(), "e.txt", "0.2 10 180 1\n");
  RpgEventsOptions o;
  o.width = 240;
  o.height = 180;
  expectInputError([&] { RpgEventReader r(p, o); }, p, 1, "pixel (10, 180) outside");
}

TEST(RpgEventsErrors, BadPolarity) {
  const std::string p = writeFile(scratchDir(), "e.txt", kHead + "0.2 10 20 -1\n");
  expectInputError([&] { readAll(p); }, p, 3, "column 4 (p) must be 0 or 1, got '-1'");
}

TEST(RpgEventsErrors, BadHeader) {
  const std::string p = writeFile(scratchDir(), "e.txt", "240 0\n0.1 1 1 1\n");
  expectInputError([&] { RpgEventReader r(p); }, p, 1, "sensor size 240x0 out of range");
}

TEST(RpgEventsErrors, LastLineWithoutNewlineIsReadButACutOneIsNot) {
  const auto dir = scratchDir();
  const std::string ok = writeFile(dir, "e.txt", kHead + "0.2 10 2 0");
  const core::EventArray ev = readAll(ok);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev.y[1], 2);
  EXPECT_EQ(ev.p[1], -1);
  const std::string cut = writeFile(dir, "cut.txt", kHead + "0.2 10 2");
  expectInputError([&] { readAll(cut); }, cut, 3, "column 4 (p) missing");
}

}  // namespace
}  // namespace esvio::io
