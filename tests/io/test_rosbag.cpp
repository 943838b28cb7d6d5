// ROS1 bag reader (estimator/io/rosbag_reader.h, ros_messages.h): a bag written by Debian's
// python3-rosbag (tests/io/write_test_bag.py, an independent writer whose message classes genpy
// generates from the definitions), read back event by event, sample by sample and pose by pose
// against the values the script's loops define; every compression the writer offers; and
// one-line errors for a missing topic, a wrong type, a truncated bag and malformed messages.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "estimator/io/input_error.h"
#include "estimator/io/ros_messages.h"
#include "estimator/io/rosbag_reader.h"
#include "tests/test_util.h"

namespace esvio::io {
namespace {

namespace fs = std::filesystem;

constexpr int64_t kT0Ns = 1500000000LL * 1000000000LL + 123456789LL;
const char* kPython = "/usr/bin/python3";  // Debian's, which has python3-rosbag

bool haveRosbagPython() {
  return std::system((std::string(kPython) + " -c 'import rosbag, genpy' 2>/dev/null").c_str()) ==
         0;
}

std::string writeBag(const fs::path& dir, const std::string& compression) {
  const std::string bag = (dir / ("test_" + compression + ".bag")).string();
  const std::string cmd = std::string(kPython) + " " +
                          (test::sourceDir() / "tests/io/write_test_bag.py").string() + " " + bag +
                          " --compression " + compression;
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  return bag;
}

// The stamp of DVS event k of camera c as the reader must give it: whole microseconds.
double dvsTime(int64_t k, int c) {
  const int64_t ns = kT0Ns + 10000 * k + 3000 * c;
  return static_cast<double>(ns / 1000) / 1e6;
}

class RosbagReader : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    if (!haveRosbagPython()) GTEST_SKIP() << "python3-rosbag not installed (tools/install_deps.sh)";
  }
};

TEST_P(RosbagReader, EveryEventSampleAndPoseAsWritten) {
  const std::string bag = writeBag(test::scratchDir(), GetParam());
  ASSERT_TRUE(isRosbag(bag));

  const std::vector<RosbagTopic> topics = rosbagTopics(bag);
  ASSERT_EQ(topics.size(), 5u);
  EXPECT_EQ(topics[0].topic, "/davis/left/events");
  EXPECT_EQ(topics[0].datatype, "dvs_msgs/EventArray");
  EXPECT_EQ(topics[0].messages, 10u);
  EXPECT_EQ(topics[1].topic, "/davis/left/imu");
  EXPECT_EQ(topics[1].messages, 200u);

  for (int c = 0; c < 2; ++c) {
    RosbagEventReader r(bag, c == 0 ? "/davis/left/events" : "/davis/right/events");
    EXPECT_EQ(r.width(), 346);
    EXPECT_EQ(r.height(), 260);
    EXPECT_EQ(r.datatype(), "dvs_msgs/EventArray");
    core::EventArray batch;
    int64_t k = 0;
    std::size_t bad = 0;
    // 777 per call: batches that cut messages anywhere.
    while (r.next(777, &batch) > 0) {
      EXPECT_LE(batch.size(), 777u);
      for (std::size_t i = 0; i < batch.size(); ++i, ++k) {
        if (batch.t[i] != dvsTime(k, c) || batch.x[i] != (7 * k + c) % 346 ||
            batch.y[i] != (3 * k) % 260 || batch.p[i] != (k % 3 == 0 ? 1 : -1))
          ++bad;
      }
    }
    EXPECT_EQ(k, 10000);
    EXPECT_EQ(bad, 0u);
    EXPECT_EQ(r.messagesRead(), 10u);
    // Whole microseconds: llround(t * 1e6) is the stamp's microsecond (esvio_convert's contract).
    EXPECT_EQ(std::llround(dvsTime(9999, c) * 1e6), (kT0Ns + 10000 * 9999 + 3000 * c) / 1000);
  }

  RosbagEventReader pr(bag, "/prophesee/events");
  EXPECT_EQ(pr.width(), 640);
  EXPECT_EQ(pr.height(), 480);
  core::EventArray all, b;
  while (pr.next(4096, &b) > 0) all.append(b);
  ASSERT_EQ(all.size(), 1500u);
  EXPECT_EQ(all.t.back(), static_cast<double>((kT0Ns + 1000 * 1499) / 1000) / 1e6);
  EXPECT_EQ(all.x[1499], 1499 % 640);
  EXPECT_EQ(all.y[1499], (5 * 1499) % 480);
  EXPECT_EQ(all.p[1498], -1);
  EXPECT_EQ(all.p[1499], 1);

  RosbagImuReader imu(bag, "/davis/left/imu");
  std::vector<core::ImuSample> s, imu_all;
  while (imu.next(64, &s) > 0) imu_all.insert(imu_all.end(), s.begin(), s.end());
  ASSERT_EQ(imu_all.size(), 200u);
  for (int j : {0, 1, 137, 199}) {
    EXPECT_EQ(imu_all[j].t, static_cast<double>((kT0Ns + 1000000LL * j) / 1000) / 1e6);
    EXPECT_EQ(imu_all[j].w.x(), 0.001 * j);
    EXPECT_EQ(imu_all[j].w.y(), -0.002 * j);
    EXPECT_EQ(imu_all[j].w.z(), 0.5);
    EXPECT_EQ(imu_all[j].a.z(), 9.81 + 0.001 * j);
  }

  const core::Trajectory gt = readRosbagPoses(bag, "/gt/pose");
  ASSERT_EQ(gt.size(), 20u);
  EXPECT_NEAR(gt[7].t, 1500000000.123456789 + 0.07, 1e-6);
  EXPECT_NEAR(gt[7].T.p.x(), 0.7, 1e-12);
  EXPECT_NEAR(gt[7].T.q.z(), std::sin(0.07), 1e-12);
  EXPECT_NEAR(gt[7].T.q.w(), std::cos(0.07), 1e-12);
}

INSTANTIATE_TEST_SUITE_P(Compression, RosbagReader, ::testing::Values("none", "bz2", "lz4"));

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(RosbagReaderErrors, MissingTopicWrongTypeTruncatedAndNotABag) {
  if (!haveRosbagPython()) GTEST_SKIP() << "python3-rosbag not installed";
  const fs::path dir = test::scratchDir();
  const std::string bag = writeBag(dir, "none");
  EXPECT_EQ(errorOf([&] { RosbagEventReader r(bag, "/cam0/events"); }),
            bag +
                ": no topic '/cam0/events' in the bag; its topics: /davis/left/events "
                "(dvs_msgs/EventArray) /davis/left/imu (sensor_msgs/Imu) /davis/right/events "
                "(dvs_msgs/EventArray) /gt/pose (geometry_msgs/PoseStamped) /prophesee/events "
                "(prophesee_event_msgs/EventArray)");
  EXPECT_EQ(errorOf([&] { RosbagEventReader r(bag, "/davis/left/imu"); }),
            bag +
                ":topic /davis/left/imu: is sensor_msgs/Imu, not an event array "
                "(dvs_msgs/EventArray or prophesee_event_msgs/EventArray)");
  EXPECT_EQ(errorOf([&] { RosbagImuReader r(bag, "/gt/pose"); }),
            bag + ":topic /gt/pose: is geometry_msgs/PoseStamped, not sensor_msgs/Imu");
  EXPECT_EQ(errorOf([&] { readRosbagPoses(bag, "/davis/left/imu"); }),
            bag + ":topic /davis/left/imu: is sensor_msgs/Imu, not geometry_msgs/PoseStamped");

  // Cut in the middle: the index at the end is gone.
  const std::string cut = (dir / "cut.bag").string();
  {
    std::ifstream in(bag, std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream(cut, std::ios::binary)
        .write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  }
  const std::string e = errorOf([&] { RosbagEventReader r(cut, "/davis/left/events"); });
  EXPECT_EQ(e.rfind(cut + ": cannot read as a ROS bag: ", 0), 0u) << e;
  EXPECT_EQ(e.find('\n'), std::string::npos) << e;

  const std::string text = test::writeFile(dir, "not.bag", "t x y p\n");
  EXPECT_FALSE(isRosbag(text));
  EXPECT_EQ(errorOf([&] { rosbagTopics(text); }).rfind(text + ": cannot read as a ROS bag: ", 0),
            0u);
  EXPECT_FALSE(isRosbag((dir / "missing.bag").string()));
}

// The decoders alone, on hand-built messages: exact lengths, the byte a bad field is at.
std::vector<uint8_t> dvsMessage(uint32_t n, uint32_t nsec_of_event0 = 5000) {
  std::vector<uint8_t> m;
  auto put = [&](const void* p, std::size_t k) {
    const auto* b = static_cast<const uint8_t*>(p);
    m.insert(m.end(), b, b + k);
  };
  const uint32_t seq = 1, sec = 100, nsec = 0, frame_len = 3, h = 180, w = 240;
  put(&seq, 4);
  put(&sec, 4);
  put(&nsec, 4);
  put(&frame_len, 4);
  put("cam", 3);
  put(&h, 4);
  put(&w, 4);
  put(&n, 4);
  for (uint32_t k = 0; k < n; ++k) {
    const uint16_t x = static_cast<uint16_t>(k), y = 2;
    const uint32_t es = 100, ens = k == 0 ? nsec_of_event0 : 7000 + k;
    const uint8_t pol = k & 1;
    put(&x, 2);
    put(&y, 2);
    put(&es, 4);
    put(&ens, 4);
    put(&pol, 1);
  }
  return m;
}

TEST(RosMessages, DecodesDvsEventArrayAndNamesTheByteOfABadField) {
  std::vector<uint8_t> m = dvsMessage(3);
  core::EventArray out;
  const ros::EventArrayInfo info =
      ros::decodeEventArray(ros::EventArrayType::kDvs, m.data(), m.size(), &out);
  EXPECT_EQ(info.width, 240u);
  EXPECT_EQ(info.height, 180u);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out.t[0], 100.000005);
  EXPECT_EQ(out.t[2], 100.000007);  // 7002 ns truncated to 7 us
  EXPECT_EQ(out.x[2], 2);
  EXPECT_EQ(out.p[0], -1);
  EXPECT_EQ(out.p[1], 1);

  auto error = [&](const std::vector<uint8_t>& bytes) {
    core::EventArray o;
    try {
      ros::decodeEventArray(ros::EventArrayType::kDvs, bytes.data(), bytes.size(), &o);
    } catch (const ros::MessageError& e) {
      EXPECT_TRUE(o.empty());
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::vector<uint8_t> short_by_one = m;
  short_by_one.pop_back();
  EXPECT_EQ(error(short_by_one),
            "byte 27: 3 events need 39 bytes, the message has 38 after the count");
  std::vector<uint8_t> cut(m.begin(), m.begin() + 10);
  EXPECT_EQ(error(cut), "byte 8: message ends inside header.stamp (2 bytes left, 4 needed)");
  EXPECT_EQ(error(dvsMessage(2, 1000000000u)),
            "byte 39: event 0: nanoseconds 1000000000 are not below 10^9");
  // A Prophesee message is 14 bytes per event: the same bytes do not decode as one.
  core::EventArray o;
  EXPECT_THROW(ros::decodeEventArray(ros::EventArrayType::kProphesee, m.data(), m.size(), &o),
               ros::MessageError);
}

}  // namespace
}  // namespace esvio::io
