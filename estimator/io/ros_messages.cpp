#include "estimator/io/ros_messages.h"

#include <cmath>
#include <cstring>

namespace esvio::io::ros {

namespace {

// The ROS1 wire format, little-endian, read front to back with a bound check per field.
class Wire {
 public:
  Wire(const uint8_t* d, std::size_t n) : d_(d), n_(n) {}
  std::size_t offset() const { return i_; }
  std::size_t left() const { return n_ - i_; }
  void need(std::size_t bytes, const char* what) const {
    if (bytes > left())
      throw MessageError(i_, std::string("message ends inside ") + what + " (" +
                                 std::to_string(left()) + " bytes left, " + std::to_string(bytes) +
                                 " needed)");
  }
  template <typename T>
  T get(const char* what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, d_ + i_, sizeof(T));  // x86-64 and aarch64 are little-endian, as ROS1 is
    i_ += sizeof(T);
    return v;
  }
  void skip(std::size_t bytes, const char* what) {
    need(bytes, what);
    i_ += bytes;
  }
  const uint8_t* at() const { return d_ + i_; }
  // time: uint32 sec, uint32 nsec (< 10^9).
  void time(const char* what, uint32_t* sec, uint32_t* nsec) {
    const std::size_t at = i_;
    *sec = get<uint32_t>(what);
    *nsec = get<uint32_t>(what);
    if (*nsec >= 1000000000u)
      throw MessageError(
          at, std::string(what) + ": nanoseconds " + std::to_string(*nsec) + " are not below 10^9");
  }
  // std_msgs/Header: uint32 seq, time stamp, string frame_id.
  void header(uint32_t* sec, uint32_t* nsec) {
    get<uint32_t>("header.seq");
    time("header.stamp", sec, nsec);
    const uint32_t len = get<uint32_t>("header.frame_id length");
    skip(len, "header.frame_id");
  }
  void end(const char* type) const {
    if (left() != 0)
      throw MessageError(i_, std::to_string(left()) + " bytes after the end of the " + type +
                                 " (another definition under this type name?)");
  }

 private:
  const uint8_t* d_;
  std::size_t n_, i_ = 0;
};

double wholeMicroseconds(uint32_t sec, uint32_t nsec) {
  return static_cast<double>(int64_t{sec} * 1000000 + nsec / 1000) / 1e6;
}

}  // namespace

bool eventArrayType(const std::string& datatype, EventArrayType* type) {
  if (datatype == "dvs_msgs/EventArray") {
    *type = EventArrayType::kDvs;
    return true;
  }
  if (datatype == "prophesee_event_msgs/EventArray") {
    *type = EventArrayType::kProphesee;
    return true;
  }
  return false;
}

EventArrayInfo decodeEventArray(EventArrayType type, const uint8_t* data, std::size_t size,
                                core::EventArray* out) {
  Wire w(data, size);
  uint32_t sec = 0, nsec = 0;
  w.header(&sec, &nsec);
  EventArrayInfo info;
  info.height = w.get<uint32_t>("height");
  info.width = w.get<uint32_t>("width");
  const std::size_t count_at = w.offset();
  const uint32_t n = w.get<uint32_t>("events length");
  // x, y (uint16), ts (2 x uint32), polarity (bool: 1 byte; int16: 2).
  const std::size_t bytes_per = type == EventArrayType::kDvs ? 13 : 14;
  if (static_cast<uint64_t>(n) * bytes_per != w.left())
    throw MessageError(count_at, std::to_string(n) + " events need " +
                                     std::to_string(static_cast<uint64_t>(n) * bytes_per) +
                                     " bytes, the message has " + std::to_string(w.left()) +
                                     " after the count");
  const std::size_t first = out->size();
  out->t.resize(first + n);
  out->x.resize(first + n);
  out->y.resize(first + n);
  out->p.resize(first + n);
  const uint8_t* e = w.at();
  for (uint32_t k = 0; k < n; ++k, e += bytes_per) {
    uint16_t x, y;
    uint32_t s, ns;
    std::memcpy(&x, e, 2);
    std::memcpy(&y, e + 2, 2);
    std::memcpy(&s, e + 4, 4);
    std::memcpy(&ns, e + 8, 4);
    if (ns >= 1000000000u) {
      out->t.resize(first);
      out->x.resize(first);
      out->y.resize(first);
      out->p.resize(first);
      throw MessageError(count_at + 4 + k * bytes_per + 8,
                         "event " + std::to_string(k) + ": nanoseconds " + std::to_string(ns) +
                             " are not below 10^9");
    }
    int polarity;
    if (type == EventArrayType::kDvs) {
      polarity = e[12] != 0 ? 1 : -1;
    } else {
      int16_t p16;
      std::memcpy(&p16, e + 12, 2);
      polarity = p16 > 0 ? 1 : -1;
    }
    const std::size_t i = first + k;
    out->t[i] = wholeMicroseconds(s, ns);
    out->x[i] = x;
    out->y[i] = y;
    out->p[i] = static_cast<int8_t>(polarity);
  }
  info.events = n;
  return info;
}

core::ImuSample decodeImu(const uint8_t* data, std::size_t size) {
  Wire w(data, size);
  uint32_t sec = 0, nsec = 0;
  w.header(&sec, &nsec);
  w.skip(4 * 8 + 9 * 8, "orientation and its covariance");
  core::ImuSample s;
  s.t = wholeMicroseconds(sec, nsec);
  for (int i = 0; i < 3; ++i) s.w[i] = w.get<double>("angular_velocity");
  w.skip(9 * 8, "angular_velocity_covariance");
  for (int i = 0; i < 3; ++i) s.a[i] = w.get<double>("linear_acceleration");
  w.skip(9 * 8, "linear_acceleration_covariance");
  w.end("sensor_msgs/Imu");
  if (!s.w.allFinite() || !s.a.allFinite())
    throw MessageError(0, "angular_velocity or linear_acceleration is not finite");
  return s;
}

core::StampedPose decodePoseStamped(const uint8_t* data, std::size_t size) {
  Wire w(data, size);
  uint32_t sec = 0, nsec = 0;
  w.header(&sec, &nsec);
  const std::size_t pose_at = w.offset();
  core::Vec3 p;
  for (int i = 0; i < 3; ++i) p[i] = w.get<double>("pose.position");
  double q[4];
  for (double& c : q) c = w.get<double>("pose.orientation");
  w.end("geometry_msgs/PoseStamped");
  const core::Quat quat(q[3], q[0], q[1], q[2]);  // Eigen: (w, x, y, z); ROS: x, y, z, w
  if (!p.allFinite() || !quat.coeffs().allFinite())
    throw MessageError(pose_at, "pose is not finite");
  if (std::abs(quat.norm() - 1.0) > 1e-3)
    throw MessageError(pose_at + 24,
                       "pose.orientation has norm " + std::to_string(quat.norm()) + ", not 1");
  core::StampedPose sp;
  sp.t = static_cast<double>(sec) + 1e-9 * static_cast<double>(nsec);
  sp.T = core::Pose(quat, p);
  return sp;
}

}  // namespace esvio::io::ros
