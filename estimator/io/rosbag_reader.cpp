#include "estimator/io/rosbag_reader.h"

#include <rosbag/bag.h>
#include <rosbag/view.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <map>

#include "estimator/io/input_error.h"
#include "estimator/io/ros_messages.h"

namespace esvio::io {

namespace {

// One topic of an open bag, message by message, as raw bytes.
class TopicCursor {
 public:
  TopicCursor(const std::string& path, const std::string& topic) : path_(path), topic_(topic) {
    try {
      bag_.open(path, rosbag::bagmode::Read);
      view_ = std::make_unique<rosbag::View>(bag_, rosbag::TopicQuery(topic));
      const std::vector<const rosbag::ConnectionInfo*> conns = view_->getConnections();
      if (conns.empty())
        throw InputError(path, "", "no topic '" + topic + "' in the bag; " + listTopics());
      datatype_ = conns.front()->datatype;
      md5_ = conns.front()->md5sum;
      for (const rosbag::ConnectionInfo* c : conns)
        if (c->datatype != datatype_)
          throw InputError(path, "topic " + topic,
                           "has connections of two types, " + datatype_ + " and " + c->datatype);
      it_ = view_->begin();
    } catch (const rosbag::BagException& e) {
      throw InputError(path, "", std::string("cannot read as a ROS bag: ") + e.what());
    }
  }

  const std::string& datatype() const { return datatype_; }
  const std::string& md5() const { return md5_; }
  std::string where() const { return "topic " + topic_ + " message " + std::to_string(index_ - 1); }
  void requireMd5(const char* expected) const {
    if (md5_ != expected)
      throw InputError(path_, "topic " + topic_,
                       datatype_ + " with md5 " + md5_ +
                           " is not the definition this reader decodes (md5 " + expected + ")");
  }

  // The next message's bytes; false at the end.
  bool next(std::vector<uint8_t>* bytes) {
    try {
      if (it_ == view_->end()) return false;
      const rosbag::MessageInstance& m = *it_;
      bytes->resize(m.size());
      ::ros::serialization::OStream s(bytes->data(), static_cast<uint32_t>(bytes->size()));
      m.write(s);
      ++it_;
      ++index_;
      return true;
    } catch (const rosbag::BagException& e) {
      throw InputError(path_, "topic " + topic_ + " message " + std::to_string(index_),
                       std::string("cannot read: ") + e.what());
    } catch (const ::ros::Exception& e) {
      throw InputError(path_, "topic " + topic_ + " message " + std::to_string(index_),
                       std::string("cannot read: ") + e.what());
    }
  }

  std::string listTopics() const {
    std::string s = "its topics:";
    const std::vector<RosbagTopic> topics = rosbagTopics(path_);
    if (topics.empty()) s += " none";
    for (const RosbagTopic& t : topics) s += " " + t.topic + " (" + t.datatype + ")";
    return s;
  }

  const std::string& path() const { return path_; }

 private:
  std::string path_, topic_, datatype_, md5_;
  rosbag::Bag bag_;
  std::unique_ptr<rosbag::View> view_;
  rosbag::View::iterator it_;
  std::size_t index_ = 0;
};

InputError malformed(const TopicCursor& c, const ros::MessageError& e) {
  return InputError(c.path(), c.where() + ", byte " + std::to_string(e.offset()),
                    "malformed " + c.datatype() + ": " + e.reason());
}

}  // namespace

bool isRosbag(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return false;
  char magic[13] = {};
  const std::size_t n = std::fread(magic, 1, sizeof(magic), f);
  std::fclose(f);
  return n == sizeof(magic) && std::memcmp(magic, "#ROSBAG V2.0\n", sizeof(magic)) == 0;
}

std::vector<RosbagTopic> rosbagTopics(const std::string& path) {
  try {
    rosbag::Bag bag(path, rosbag::bagmode::Read);
    rosbag::View all(bag);
    std::map<std::string, RosbagTopic> topics;
    for (const rosbag::ConnectionInfo* c : all.getConnections()) {
      RosbagTopic& t = topics[c->topic];
      t.topic = c->topic;
      t.datatype = c->datatype;
      t.md5 = c->md5sum;
    }
    for (auto& [name, t] : topics) t.messages = rosbag::View(bag, rosbag::TopicQuery(name)).size();
    std::vector<RosbagTopic> out;
    for (auto& [name, t] : topics) out.push_back(t);
    return out;
  } catch (const rosbag::BagException& e) {
    throw InputError(path, "", std::string("cannot read as a ROS bag: ") + e.what());
  }
}

// ---- events ----

struct RosbagEventReader::Impl {
  Impl(const std::string& path, const std::string& topic) : cursor(path, topic) {}
  TopicCursor cursor;
  ros::EventArrayType type = ros::EventArrayType::kDvs;
  std::vector<uint8_t> bytes;
  core::EventArray pending;  ///< the last decoded message's events not handed out yet
  std::size_t pos = 0;
  int width = 0, height = 0;
  std::size_t messages = 0;
  double last_t = -1.0;
  bool have_size = false;

  // Decodes the next message into pending; false at the end of the topic.
  bool fill() {
    if (!cursor.next(&bytes)) return false;
    pending.clear();
    pos = 0;
    ros::EventArrayInfo info;
    try {
      info = ros::decodeEventArray(type, bytes.data(), bytes.size(), &pending);
    } catch (const ros::MessageError& e) {
      throw malformed(cursor, e);
    }
    ++messages;
    const int w = static_cast<int>(std::min<uint32_t>(info.width, 1 << 20));
    const int h = static_cast<int>(std::min<uint32_t>(info.height, 1 << 20));
    if (!have_size) {
      width = w;
      height = h;
      have_size = true;
    } else if (w != width || h != height) {
      throw InputError(cursor.path(), cursor.where(),
                       "sensor size " + std::to_string(w) + "x" + std::to_string(h) +
                           " differs from the first message's " + std::to_string(width) + "x" +
                           std::to_string(height));
    }
    for (std::size_t k = 0; k < pending.size(); ++k) {
      if (pending.t[k] < last_t)
        throw InputError(cursor.path(), cursor.where() + " event " + std::to_string(k),
                         "time goes back from " + std::to_string(last_t) + " to " +
                             std::to_string(pending.t[k]) + " s");
      last_t = pending.t[k];
      if ((width > 0 && pending.x[k] >= width) || (height > 0 && pending.y[k] >= height))
        throw InputError(cursor.path(), cursor.where() + " event " + std::to_string(k),
                         "pixel (" + std::to_string(pending.x[k]) + ", " +
                             std::to_string(pending.y[k]) + ") is outside the message's " +
                             std::to_string(width) + "x" + std::to_string(height) + " sensor");
    }
    return true;
  }
};

RosbagEventReader::RosbagEventReader(const std::string& path, const std::string& topic)
    : impl_(std::make_unique<Impl>(path, topic)) {
  Impl& m = *impl_;
  if (!ros::eventArrayType(m.cursor.datatype(), &m.type))
    throw InputError(
        path, "topic " + topic,
        "is " + m.cursor.datatype() +
            ", not an event array (dvs_msgs/EventArray or prophesee_event_msgs/EventArray)");
  m.cursor.requireMd5(m.type == ros::EventArrayType::kDvs ? ros::kDvsEventArrayMd5
                                                          : ros::kPropheseeEventArrayMd5);
  // The first message with events gives the size; empty messages before it are skipped.
  while (m.pos >= m.pending.size() && m.fill()) {
  }
}

RosbagEventReader::~RosbagEventReader() = default;

std::size_t RosbagEventReader::next(std::size_t max_events, core::EventArray* out) {
  Impl& m = *impl_;
  out->clear();
  while (out->size() < max_events) {
    if (m.pos >= m.pending.size() && !m.fill()) break;
    const std::size_t take = std::min(max_events - out->size(), m.pending.size() - m.pos);
    const auto b = static_cast<std::ptrdiff_t>(m.pos),
               e = static_cast<std::ptrdiff_t>(m.pos + take);
    out->t.insert(out->t.end(), m.pending.t.begin() + b, m.pending.t.begin() + e);
    out->x.insert(out->x.end(), m.pending.x.begin() + b, m.pending.x.begin() + e);
    out->y.insert(out->y.end(), m.pending.y.begin() + b, m.pending.y.begin() + e);
    out->p.insert(out->p.end(), m.pending.p.begin() + b, m.pending.p.begin() + e);
    m.pos += take;
  }
  return out->size();
}

int RosbagEventReader::width() const { return impl_->width; }
int RosbagEventReader::height() const { return impl_->height; }
const std::string& RosbagEventReader::datatype() const { return impl_->cursor.datatype(); }
std::size_t RosbagEventReader::messagesRead() const { return impl_->messages; }

// ---- IMU ----

struct RosbagImuReader::Impl {
  Impl(const std::string& path, const std::string& topic) : cursor(path, topic) {}
  TopicCursor cursor;
  std::vector<uint8_t> bytes;
  double last_t = -1.0;
};

RosbagImuReader::RosbagImuReader(const std::string& path, const std::string& topic)
    : impl_(std::make_unique<Impl>(path, topic)) {
  if (impl_->cursor.datatype() != "sensor_msgs/Imu")
    throw InputError(path, "topic " + topic,
                     "is " + impl_->cursor.datatype() + ", not sensor_msgs/Imu");
  impl_->cursor.requireMd5(ros::kImuMd5);
}

RosbagImuReader::~RosbagImuReader() = default;

std::size_t RosbagImuReader::next(std::size_t max_samples, std::vector<core::ImuSample>* out) {
  Impl& m = *impl_;
  out->clear();
  while (out->size() < max_samples && m.cursor.next(&m.bytes)) {
    core::ImuSample s;
    try {
      s = ros::decodeImu(m.bytes.data(), m.bytes.size());
    } catch (const ros::MessageError& e) {
      throw malformed(m.cursor, e);
    }
    if (!(s.t > m.last_t))
      throw InputError(m.cursor.path(), m.cursor.where(),
                       "stamp " + std::to_string(s.t) + " s does not increase (previous " +
                           std::to_string(m.last_t) + " s)");
    m.last_t = s.t;
    out->push_back(s);
  }
  return out->size();
}

// ---- ground truth ----

core::Trajectory readRosbagPoses(const std::string& path, const std::string& topic) {
  TopicCursor cursor(path, topic);
  if (cursor.datatype() != "geometry_msgs/PoseStamped")
    throw InputError(path, "topic " + topic,
                     "is " + cursor.datatype() + ", not geometry_msgs/PoseStamped");
  cursor.requireMd5(ros::kPoseStampedMd5);
  core::Trajectory traj;
  std::vector<uint8_t> bytes;
  while (cursor.next(&bytes)) {
    core::StampedPose p;
    try {
      p = ros::decodePoseStamped(bytes.data(), bytes.size());
    } catch (const ros::MessageError& e) {
      throw malformed(cursor, e);
    }
    if (!traj.empty() && !(p.t > traj.back().t))
      throw InputError(path, cursor.where(),
                       "stamp " + std::to_string(p.t) + " s does not increase (previous " +
                           std::to_string(traj.back().t) + " s)");
    traj.push_back(p);
  }
  return traj;
}

}  // namespace esvio::io
