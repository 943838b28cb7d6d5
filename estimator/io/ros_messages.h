#pragma once
// Decoders of the ROS1 messages event-camera datasets ship in bags (the rpg stereo / ESVO and
// VECtor recordings): dvs_msgs/EventArray, prophesee_event_msgs/EventArray, sensor_msgs/Imu,
// geometry_msgs/PoseStamped. They read the ROS1 wire format (little-endian; a string or a
// variable-length array is a uint32 count then its elements; time = uint32 sec, uint32 nsec)
// from a message's bytes, without ROS message headers, so they need no ROS installation and can
// be fuzzed alone (rosbag_reader.h takes the bytes out of a bag).
//
// Every decoder checks the message is exactly as long as its fields say (a message of another
// definition under the same type name fails here, at the byte it stops making sense), and
// throws MessageError: "byte N: what".
//
// Time. Event stamps become whole microseconds, t = us / 1e6 with us = sec * 10^6 + nsec / 1000
// (truncated): the resolution of every other event format here and of the DSEC layout, and the
// exact-microsecond contract of esvio_convert (llround(t * 1e6) gives us back). DVS drivers
// publish microsecond stamps converted to nanoseconds, so nothing is lost for them. IMU stamps
// are made the same way; pose stamps keep their nanoseconds (sec + nsec 1e-9, to the double's
// resolution).
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "estimator/core/events.h"
#include "estimator/core/imu.h"
#include "estimator/core/pose.h"

namespace esvio::io::ros {

/// The md5 sums of the definitions decoded here, as ROS computes them (genpy,
/// tests/io/write_test_bag.py --md5); a bag's connection records the md5 of its type.
inline constexpr const char* kDvsEventArrayMd5 = "5e8beee5a6c107e504c2e78903c224b8";
inline constexpr const char* kPropheseeEventArrayMd5 = "46e9e3731ab23da248b2fe646a73b5e0";
inline constexpr const char* kImuMd5 = "6a62c6daae103f4ff57a132d6f95cec2";
inline constexpr const char* kPoseStampedMd5 = "d3812c3cbc69362b77dc0b19b345f8f5";

class MessageError : public std::runtime_error {
 public:
  MessageError(std::size_t offset, const std::string& reason)
      : std::runtime_error("byte " + std::to_string(offset) + ": " + reason),
        offset_(offset),
        reason_(reason) {}
  std::size_t offset() const { return offset_; }
  /// what() without the "byte N: " prefix.
  const std::string& reason() const { return reason_; }

 private:
  std::size_t offset_;
  std::string reason_;
};

enum class EventArrayType {
  kDvs,        ///< dvs_msgs/EventArray: Event {uint16 x, y; time ts; bool polarity}
  kProphesee,  ///< prophesee_event_msgs/EventArray: Event {uint16 x, y; time ts; int16 polarity}
};

/// The message type of a datatype name ("dvs_msgs/EventArray"...); false for any other.
bool eventArrayType(const std::string& datatype, EventArrayType* type);

struct EventArrayInfo {
  uint32_t width = 0, height = 0;  ///< as the message declares them
  std::size_t events = 0;          ///< appended by this call
};

/// Appends the message's events to *out (t: whole microseconds, see above; p: +1 / -1, a
/// Prophesee polarity > 0 is +1). Throws MessageError.
EventArrayInfo decodeEventArray(EventArrayType type, const uint8_t* data, std::size_t size,
                                core::EventArray* out);

/// sensor_msgs/Imu: header stamp (whole microseconds), angular_velocity [rad/s],
/// linear_acceleration [m/s^2]; orientation and the covariances are read and ignored.
core::ImuSample decodeImu(const uint8_t* data, std::size_t size);

/// geometry_msgs/PoseStamped: header stamp (seconds, nanoseconds kept) and the pose, position
/// and orientation quaternion (x, y, z, w; normalised here, refused when its norm is not within
/// 1e-3 of 1 or anything is not finite).
core::StampedPose decodePoseStamped(const uint8_t* data, std::size_t size);

}  // namespace esvio::io::ros
