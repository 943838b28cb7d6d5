#include "estimator/io/event_source.h"

#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>

#include "estimator/io/aedat4.h"
#include "estimator/io/dsec_event_reader.h"
#include "estimator/io/imu_csv.h"
#include "estimator/io/input_error.h"
#include "estimator/io/prophesee_raw.h"
#include "estimator/io/ros_messages.h"
#include "estimator/io/rosbag_reader.h"
#include "estimator/io/rpg_events.h"

namespace esvio::io {

namespace fs = std::filesystem;

namespace {

constexpr char kAedatMagic[] = "#!AER-DAT4.0";
constexpr unsigned char kHdf5Magic[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};

// The first bytes of the file (fewer if it is shorter). InputError if it cannot be read.
std::string head(const std::string& path, std::size_t n) {
  std::error_code ec;
  if (!fs::exists(path, ec)) throw InputError(path, "", "no such file");
  if (!fs::is_regular_file(path, ec)) throw InputError(path, "", "not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "cannot open for reading");
  std::string s(n, '\0');
  in.read(s.data(), static_cast<std::streamsize>(n));
  s.resize(static_cast<std::size_t>(in.gcount()));
  return s;
}

bool isAedat4(const std::string& h) { return h.rfind(kAedatMagic, 0) == 0; }
bool isBag(const std::string& h) { return h.rfind("#ROSBAG V2.0\n", 0) == 0; }

// "a ROS bag needs ...; its topics of type ...: a, b" for a bag given without a topic.
[[noreturn]] void needTopic(const std::string& path, const std::string& flag,
                            const std::string& what, bool (*wanted)(const std::string&)) {
  std::string list;
  for (const RosbagTopic& t : rosbagTopics(path))
    if (wanted(t.datatype)) list += (list.empty() ? "" : ", ") + t.topic + " (" + t.datatype + ")";
  throw InputError(path, "",
                   "a ROS bag: name its " + what + " topic with " + flag + " (" +
                       (list.empty() ? "it has none" : "it has " + list) + ")");
}
bool isEventArray(const std::string& datatype) {
  ros::EventArrayType t;
  return ros::eventArrayType(datatype, &t);
}
bool isImu(const std::string& datatype) { return datatype == "sensor_msgs/Imu"; }
bool isHdf5(const std::string& h) {
  return h.size() >= 8 && std::memcmp(h.data(), kHdf5Magic, 8) == 0;
}

class RawSource : public EventSource {
 public:
  explicit RawSource(const std::string& path) : r_(path) {
    format_ = EventFormat::kPropheseeRaw;
    detail_ = toString(r_.format());
    width_ = r_.width();
    height_ = r_.height();
    path_ = path;
  }
  std::size_t next(std::size_t n, core::EventArray* out) override { return r_.next(n, out); }

 private:
  PropheseeRawReader r_;
};

class AedatSource : public EventSource {
 public:
  explicit AedatSource(const std::string& path) : r_(path) {
    format_ = EventFormat::kAedat4;
    detail_ = std::string("AEDAT 4.0 (") + toString(r_.file().compression()) + ")";
    width_ = r_.width();
    height_ = r_.height();
    path_ = path;
  }
  std::size_t next(std::size_t n, core::EventArray* out) override { return r_.next(n, out); }

 private:
  Aedat4EventReader r_;
};

class DsecSource : public EventSource {
 public:
  DsecSource(const std::string& path, int w, int h) : r_(path, w, h) {
    format_ = EventFormat::kDsecH5;
    detail_ = "DSEC h5";
    width_ = w;  // the reader checked the file's attributes, when present, against these
    height_ = h;
    path_ = path;
  }
  std::size_t next(std::size_t n, core::EventArray* out) override {
    if (!r_.next(*out, n)) out->clear();
    return out->size();
  }

 private:
  DsecEventReader r_;
};

class RpgSource : public EventSource {
 public:
  RpgSource(const std::string& path, const RpgEventsOptions& o) : r_(path, o) {
    format_ = EventFormat::kRpgText;
    detail_ = "rpg text";
    width_ = r_.width();
    height_ = r_.height();
    path_ = path;
  }
  std::size_t next(std::size_t n, core::EventArray* out) override { return r_.next(n, out); }

 private:
  RpgEventReader r_;
};

class BagSource : public EventSource {
 public:
  BagSource(const std::string& path, const std::string& topic) : r_(path, topic) {
    format_ = EventFormat::kRosbag;
    detail_ = "ROS bag " + r_.datatype();
    width_ = r_.width();
    height_ = r_.height();
    path_ = path;
  }
  std::size_t next(std::size_t n, core::EventArray* out) override { return r_.next(n, out); }

 private:
  RosbagEventReader r_;
};

class BagImuSource : public ImuSource {
 public:
  BagImuSource(const std::string& path, const std::string& topic) : r_(path, topic) {
    format_ = ImuFormat::kRosbag;
    path_ = path;
  }
  std::size_t next(std::size_t n, std::vector<core::ImuSample>* out) override {
    return r_.next(n, out);
  }

 private:
  RosbagImuReader r_;
};

class ImuCsvSource : public ImuSource {
 public:
  explicit ImuCsvSource(const std::string& path) : r_(path) {
    format_ = ImuFormat::kImuCsv;
    path_ = path;
  }
  std::size_t next(std::size_t n, std::vector<core::ImuSample>* out) override {
    out->clear();
    core::ImuSample s;
    while (out->size() < n && r_.next(&s)) out->push_back(s);
    return out->size();
  }

 private:
  ImuCsvReader r_;
};

class AedatImuSource : public ImuSource {
 public:
  explicit AedatImuSource(const std::string& path) : r_(path) {
    format_ = ImuFormat::kAedat4;
    path_ = path;
  }
  std::size_t next(std::size_t n, std::vector<core::ImuSample>* out) override {
    return r_.next(n, out);
  }

 private:
  Aedat4ImuReader r_;
};

}  // namespace

std::string toString(EventFormat f) {
  switch (f) {
    case EventFormat::kPropheseeRaw:
      return "prophesee_raw";
    case EventFormat::kAedat4:
      return "aedat4";
    case EventFormat::kDsecH5:
      return "dsec_h5";
    case EventFormat::kRpgText:
      return "rpg_text";
    case EventFormat::kRosbag:
      return "rosbag";
  }
  return "?";
}

std::string toString(ImuFormat f) {
  switch (f) {
    case ImuFormat::kAedat4:
      return "aedat4";
    case ImuFormat::kRosbag:
      return "rosbag";
    case ImuFormat::kImuCsv:
      return "imu_csv";
  }
  return "?";
}

EventFormat detectEventFormat(const std::string& path) {
  const std::string h = head(path, 16);
  if (isAedat4(h)) return EventFormat::kAedat4;
  if (isHdf5(h)) return EventFormat::kDsecH5;
  if (isBag(h)) return EventFormat::kRosbag;
  if (!h.empty() && h[0] == '%') return EventFormat::kPropheseeRaw;
  if (fs::path(path).extension() == ".txt") return EventFormat::kRpgText;
  throw InputError(path, "byte 0",
                   "unknown event file format (expected a Prophesee RAW '%' header, the "
                   "AEDAT 4.0 magic '#!AER-DAT4.0', an HDF5 file in the DSEC layout, a ROS bag "
                   "'#ROSBAG V2.0', or rpg text events 't x y p' in a .txt file)");
}

std::unique_ptr<EventSource> EventSource::open(const std::string& path, int calib_width,
                                               int calib_height, const std::string& topic,
                                               const std::string& topic_flag) {
  switch (detectEventFormat(path)) {
    case EventFormat::kRosbag:
      if (topic.empty()) needTopic(path, topic_flag, "event", isEventArray);
      return std::make_unique<BagSource>(path, topic);
    case EventFormat::kPropheseeRaw:
      return std::make_unique<RawSource>(path);
    case EventFormat::kAedat4:
      return std::make_unique<AedatSource>(path);
    case EventFormat::kDsecH5:
      return std::make_unique<DsecSource>(path, calib_width, calib_height);
    case EventFormat::kRpgText: {
      // Without a size line the file takes the calibration's; with one, they must agree.
      RpgEventsOptions o;
      o.width = calib_width;
      o.height = calib_height;
      return std::make_unique<RpgSource>(path, o);
    }
  }
  throw std::logic_error("EventSource::open: unhandled format");
}

std::unique_ptr<ImuSource> ImuSource::open(const std::string& path, const std::string& topic) {
  const std::string h = head(path, 16);
  if (isAedat4(h)) return std::make_unique<AedatImuSource>(path);
  if (isBag(h)) {
    if (topic.empty()) needTopic(path, "--imu-topic", "IMU", isImu);
    return std::make_unique<BagImuSource>(path, topic);
  }
  if (isHdf5(h) || (!h.empty() && h[0] == '%'))
    throw InputError(path, "byte 0",
                     "not an IMU file (an event file?): expected imu.csv (header "
                     "t,wx,wy,wz,ax,ay,az) or an AEDAT 4.0 file with an IMU stream");
  return std::make_unique<ImuCsvSource>(path);
}

}  // namespace esvio::io
