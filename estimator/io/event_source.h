#pragma once
// One event file of any format estimator/io reads, behind one streaming interface, chosen by the
// file's content (its first bytes) and, for text, its extension:
//   "%"                      Prophesee RAW (EVT 2.0 / EVT 3.0 after the '%' header lines)
//   "#!AER-DAT4.0"           AEDAT 4.0 (the first event stream)
//   "\x89HDF\r\n\x1a\n"      HDF5: DSEC layout (/events/{t,x,y,p}, /t_offset, /ms_to_idx)
//   "#ROSBAG V2.0"           a ROS1 bag: one topic of dvs_msgs/EventArray or
//                            prophesee_event_msgs/EventArray (the topic is given)
//   ".txt" extension         rpg text events "t x y p" (optional "width height" line)
// Anything else is refused with one line naming the file and what was expected.
//
// The IMU side (imu.csv, an AEDAT 4.0 file's IMU stream, a bag's sensor_msgs/Imu topic) is
// ImuSource, dispatched the same way.
// Used by esvio_convert and esvio_noise_report (any event file in, whatever its format).
#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "estimator/core/events.h"
#include "estimator/core/imu.h"

namespace esvio::io {

enum class EventFormat { kPropheseeRaw, kAedat4, kDsecH5, kRpgText, kRosbag };
std::string toString(EventFormat f);

/// The format of an event file by its first bytes (and ".txt" for rpg text). Throws
/// io::InputError for a missing or unreadable file and for an unknown format.
EventFormat detectEventFormat(const std::string& path);

class EventSource {
 public:
  virtual ~EventSource() = default;
  /// Replaces *out with the next at most max_events events (t in seconds as the file's reader
  /// gives it); 0 at the end.
  virtual std::size_t next(std::size_t max_events, core::EventArray* out) = 0;
  /// Sensor size the file declares; 0 when it declares none (DSEC h5 without attributes, rpg
  /// text without a size line).
  int width() const { return width_; }
  int height() const { return height_; }
  EventFormat format() const { return format_; }
  /// "EVT 2.0", "EVT 3.0", "AEDAT 4.0 (LZ4)", "DSEC h5", "rpg text",
  /// "ROS bag dvs_msgs/EventArray".
  const std::string& formatDetail() const { return detail_; }
  const std::string& path() const { return path_; }

  /// Opens the file in its detected format. calib_width/height: the sensor size of the
  /// calibration, used by the readers that need one (DSEC h5, rpg text without a size line).
  /// topic: the event topic of a ROS bag (ignored for other files); when a bag is given without
  /// one, the error names topic_flag and lists the bag's event topics.
  static std::unique_ptr<EventSource> open(const std::string& path, int calib_width,
                                           int calib_height, const std::string& topic = "",
                                           const std::string& topic_flag = "--left-topic");

 protected:
  std::string path_, detail_;
  EventFormat format_ = EventFormat::kRpgText;
  int width_ = 0, height_ = 0;
};

enum class ImuFormat { kImuCsv, kAedat4, kRosbag };
std::string toString(ImuFormat f);

/// imu.csv of the dataset contract (t[s], w [rad/s], a [m/s^2]; imu_csv.h) or the first IMU
/// stream of an AEDAT 4.0 file (converted to SI units by the reader, chip axes as recorded).
class ImuSource {
 public:
  virtual ~ImuSource() = default;
  /// Replaces *out with the next at most max_samples samples; 0 at the end.
  virtual std::size_t next(std::size_t max_samples, std::vector<core::ImuSample>* out) = 0;
  ImuFormat format() const { return format_; }
  const std::string& path() const { return path_; }
  /// AEDAT 4.0 files and bags give whole-microsecond stamps (converted exactly like events);
  /// imu.csv gives seconds at the file's own resolution.
  bool microsecondStamps() const { return format_ != ImuFormat::kImuCsv; }

  /// AEDAT 4.0 or a ROS bag (topic: its sensor_msgs/Imu topic) by the magic, else imu.csv
  /// (whose reader checks the header line). Throws io::InputError for a missing file, one that
  /// is neither, or a bag without the topic.
  static std::unique_ptr<ImuSource> open(const std::string& path, const std::string& topic = "");

 protected:
  std::string path_;
  ImuFormat format_ = ImuFormat::kImuCsv;
};

}  // namespace esvio::io
