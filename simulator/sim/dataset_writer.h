#pragma once
// Writes a Simulation's stream as a dataset directory (estimator/io/dataset.h):
// calib.yaml, events_{left,right}.h5, labels_{left,right}.h5, imu.csv, imu_bias.csv (ground-truth
// biases), groundtruth.txt, meta.yaml and optional previews.
//
// Atomic: everything goes to "<dir>.partial/" and the folder is renamed to <dir> only by finish(),
// so an interrupted run never leaves a dataset that looks complete. An existing <dir> is refused
// unless `overwrite`, and even then it is replaced only once the new one is complete.
#include <fstream>
#include <memory>
#include <string>

#include "estimator/io/dataset.h"
#include "estimator/io/dsec_event_writer.h"
#include "estimator/io/dsec_labels.h"
#include "estimator/io/imu_csv.h"
#include "simulator/sim/simulation.h"

namespace esvio::sim {

struct DatasetWriterOptions {
  /// Blosc (LZ4), as DSEC: reading it back is 4x faster than gzip (esvio_run on the office,
  /// VECtor rig: 0.76 -> 0.28 s of reading for 1.5 s of data) for 1.6x the bytes.
  io::H5Compression compression = io::H5Compression::kBlosc;
  bool overwrite = false;
  double groundtruth_rate = 200.0;  ///< Hz, TUM poses sampled from the spline
  /// Write preview PNGs (event frame of the last interval window, rendered intensity, both
  /// cameras) every this many seconds into <dir>/preview/; 0 = none.
  double preview_interval = 0.0;
  double preview_window = 0.01;  ///< s of events accumulated into one event-frame preview
};

class DatasetWriter {
 public:
  /// Throws std::runtime_error if <dir> exists and !overwrite, or if files cannot be created.
  DatasetWriter(const std::string& dir, const core::RigCalibration& rig,
                const DatasetWriterOptions& options);
  ~DatasetWriter();  ///< without finish(): removes "<dir>.partial"

  void write(const SimPacket& packet);
  /// An extra file of the dataset (e.g. gt_features.csv), written into the partial folder.
  void addFile(const std::string& name, const std::string& content);
  /// Path of a file in the partial folder, for a format writer of estimator/io that writes it
  /// itself (it lands in <dir> with the rest at finish()).
  std::string partialPath(const std::string& name) const;
  /// Writes ground truth + meta, closes everything, renames into place.
  void finish(const Se3Spline& trajectory, double t_start, double t_end, const io::MetaMap& meta);

  size_t eventCount(int cam) const { return counts_[cam]; }
  size_t imuCount() const { return imu_count_; }
  const std::string& dir() const { return dir_; }

 private:
  void writePreview(const SimPacket& packet);

  std::string dir_, partial_;
  core::RigCalibration rig_;
  DatasetWriterOptions opt_;
  io::DatasetPaths paths_;
  std::array<std::unique_ptr<io::DsecEventWriter>, 2> events_;
  std::array<std::unique_ptr<io::DsecLabelWriter>, 2> labels_;
  std::unique_ptr<io::ImuCsvWriter> imu_;
  std::string bias_path_;
  std::ofstream bias_out_;  ///< imu_bias.csv, streamed
  std::array<size_t, 2> counts_{0, 0};
  size_t imu_count_ = 0;
  double next_preview_ = 0.0;
  int preview_index_ = 0;
  std::array<core::EventArray, 2> preview_events_;
  bool finished_ = false;
};

}  // namespace esvio::sim
