#pragma once
// ROS1 bags (format 2.0, as the rpg stereo / ESVO and VECtor datasets distribute them) read
// through Debian's librosbag-storage (no ROS installation needed): the event topics
// (dvs_msgs/EventArray, prophesee_event_msgs/EventArray), an IMU topic (sensor_msgs/Imu) and a
// ground-truth topic (geometry_msgs/PoseStamped), each decoded by ros_messages.h.
//
// Streaming: a reader walks one topic's messages in the bag's time order and keeps at most one
// message's events beyond what it has handed out, so memory does not grow with the bag
// (librosbag reads one chunk, a few MB, at a time).
//
// Every problem is one InputError naming the file and the place: the topic and the message
// index (0-based within the topic) for a message that does not decode, a time that goes back or a
// sensor size that changes; the topics the bag does hold when one asked for is missing; what the
// library said for a bag it cannot open (not a bag, truncated, unindexed).
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "estimator/core/events.h"
#include "estimator/core/imu.h"
#include "estimator/core/pose.h"

namespace esvio::io {

/// A bag starts with "#ROSBAG V2.0\n" (false for a missing or unreadable file).
bool isRosbag(const std::string& path);

struct RosbagTopic {
  std::string topic, datatype, md5;
  std::size_t messages = 0;
};

/// The bag's topics, sorted by name. Throws InputError when it cannot be opened.
std::vector<RosbagTopic> rosbagTopics(const std::string& path);

class RosbagEventReader {
 public:
  /// Opens the topic (an event-array type with the md5 ros_messages.h decodes) and decodes its
  /// first message, which gives the sensor size. Throws InputError.
  RosbagEventReader(const std::string& path, const std::string& topic);
  ~RosbagEventReader();
  RosbagEventReader(const RosbagEventReader&) = delete;
  RosbagEventReader& operator=(const RosbagEventReader&) = delete;

  /// Replaces *out with the next at most max_events events (t in whole microseconds, as
  /// ros_messages.h makes them); returns their number, 0 at the end of the topic.
  std::size_t next(std::size_t max_events, core::EventArray* out);
  /// Sensor size of the messages (0 x 0 when the topic has no message).
  int width() const;
  int height() const;
  /// "dvs_msgs/EventArray" or "prophesee_event_msgs/EventArray".
  const std::string& datatype() const;
  std::size_t messagesRead() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

class RosbagImuReader {
 public:
  /// Opens a sensor_msgs/Imu topic. Throws InputError.
  RosbagImuReader(const std::string& path, const std::string& topic);
  ~RosbagImuReader();
  RosbagImuReader(const RosbagImuReader&) = delete;
  RosbagImuReader& operator=(const RosbagImuReader&) = delete;
  /// Replaces *out with the next at most max_samples samples (header stamps, whole
  /// microseconds); 0 at the end. Stamps must increase strictly.
  std::size_t next(std::size_t max_samples, std::vector<core::ImuSample>* out);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// Every pose of a geometry_msgs/PoseStamped topic (header stamps; must increase strictly), as
/// recorded: the frame is whatever the recording's mocap reports. Throws InputError.
core::Trajectory readRosbagPoses(const std::string& path, const std::string& topic);

}  // namespace esvio::io
