#pragma once
// esvio_convert's work: two event files, an IMU stream, an optional ground truth and a
// calibration -> the dataset directory of estimator/io/dataset.h, which esvio_run reads.
//
//   OUT/events_left.h5, events_right.h5   DSEC layout (DsecEventWriter), /t_offset = 0: the
//                                         stored microseconds are the shifted times
//   OUT/imu.csv                           ImuCsvWriter (only with an IMU input)
//   OUT/groundtruth.txt                   TUM, T_ItoG (only with a ground-truth input)
//   OUT/calib.yaml                        the calibration rewritten as a Kalibr camchain
//   OUT/meta.yaml                         sources, formats, counts, the clock shift, each
//                                         stream's first / last stamp before and after it
//
// Clock: one origin is subtracted from every stream (events, IMU, ground truth), so the dataset
// starts near 0 s whatever the sensor's clock (Prophesee: the sensor's counter; AEDAT: Unix
// microseconds, 1.6e9 s, where a double keeps only ~0.2 us). The origin is a whole microsecond;
// an event or AEDAT IMU stamp becomes (us - origin_us) / 1e6, the same double the DSEC reader
// makes of the stored integer; imu.csv and ground-truth seconds become t - origin_us / 1e6. The
// streams are assumed to share one clock (the calibration's timeshift_cam_imu is kept in
// calib.yaml and not applied to the stamps).
//
// Streaming: events are read and written batch_events at a time, IMU samples 65 536 at a time;
// memory is a few batches plus the HDF5 chunk buffers, whatever the input's length. (The ground
// truth, one pose per sample, is read whole.)
//
// Atomic: everything is written into OUT.partial (a sibling of OUT) and renamed to OUT at the
// end; on any error the partial folder is removed and an existing OUT is untouched.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "estimator/io/dsec_event_writer.h"

namespace esvio::tools::convert {

struct ConvertOptions {
  std::string left, right;  ///< event files (estimator/io/event_source.h formats)
  std::string imu;          ///< imu.csv or AEDAT 4.0; empty: no imu.csv (esvio_run needs one)
  std::string groundtruth;  ///< TUM or ESIM CSV (trajectory_io.h) or a bag; may be empty
  std::string calib;        ///< any format calibration_io.h reads
  /// Topics of the inputs that are ROS bags (rosbag_reader.h): events (dvs_msgs/EventArray or
  /// prophesee_event_msgs/EventArray), sensor_msgs/Imu, geometry_msgs/PoseStamped. Ignored for
  /// other files; required for a bag.
  std::string left_topic, right_topic, imu_topic, groundtruth_topic;
  std::string out;         ///< dataset directory to create
  bool overwrite = false;  ///< replace an existing out
  /// Time origin in seconds (rounded to the microsecond); unset: the earliest first stamp of
  /// the event and IMU streams, floored to the microsecond.
  std::optional<double> time_origin;
  std::size_t batch_events = std::size_t{1} << 16;
  /// Convert only the first this many events of each camera (0: all).
  std::size_t max_events = 0;
  io::H5Compression compression = io::H5Compression::kBlosc;  ///< as esvio_sim
  /// Empty when valid, else "field: reason".
  std::string validate() const;
};

/// One converted stream, for meta.yaml and the tool's summary.
struct StreamSummary {
  std::string file, format;
  std::size_t count = 0;
  double source_first = 0.0, source_last = 0.0;  ///< stamps as the file's reader gives them [s]
  double first = 0.0, last = 0.0;                ///< after the shift [s]
  int file_width = 0, file_height = 0;           ///< sensor size the file declares (events)
  bool truncated = false;                        ///< max_events stopped it
};

struct ConvertResult {
  StreamSummary cam[2], imu, groundtruth;
  bool have_imu = false, have_groundtruth = false;
  int64_t origin_us = 0;
  std::string calib_format;
};

/// Called after every batch with the stage ("left", "right", "imu", "groundtruth") and the
/// events (or samples) of that stage so far.
using ConvertProgress = std::function<void(const std::string& stage, std::size_t done)>;

/// Does the conversion. Bad input: io::InputError naming the file and the place (event index,
/// byte offset, line); bad options: std::invalid_argument; I/O: std::runtime_error.
ConvertResult convertRecording(const ConvertOptions& options, const ConvertProgress& progress = {});

/// Refuses an out that exists (unless overwrite) or whose parent folder does not: called before
/// any work.
void checkOutput(const ConvertOptions& options);

}  // namespace esvio::tools::convert
