#pragma once
// Streams a dataset directory (estimator/io/dataset.h) into an Odometry in time order:
// windows of RunnerOptions::event_window seconds of camera time; per window first the IMU up to
// the window's end (IMU clock) plus imu_lookahead, then both cameras' events of the window
// (DsecEventReader::read, so only one window of events is in memory) or the gt_features.csv
// frames in it. Only the files the chosen options need are opened:
//   always                calib.yaml, imu.csv
//   features = events     events_left.h5, events_right.h5
//   features = gt         gt_features.csv (times in the IMU clock; converted to camera time)
//   init = groundtruth    groundtruth.txt (and imu_bias.csv when present)
// groundtruth.txt, when present, also gives the expected end of the data for progress().
//
// Before any work the constructor also looks at the clocks (InputFaults): imu.csv is read once
// in full (its sample interval, gaps and span), the event files give their spans, gt_features.csv
// its first and last line. Errors (io::InputError naming the files and their time ranges): times
// that cannot be seconds (epoch milliseconds to nanoseconds), an IMU sample interval outside
// 1e-5 .. 0.1 s, a camera or the gt tracks not overlapping the IMU, the two cameras not
// overlapping each other, no events in either camera (features = events), a needed ground truth
// not overlapping the data. Faults that leave something to run on are counted and worded as
// warnings instead.
#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "estimator/core/pose.h"
#include "estimator/core/rig.h"
#include "estimator/io/dataset.h"
#include "estimator/pipeline/odometry.h"
#include "estimator/pipeline/pipeline_options.h"

namespace esvio::pipeline {

/// Path of gt_features.csv inside a dataset directory.
std::string gtFeaturesPath(const std::string& dir);

/// Reads the rig of a dataset (calib.yaml); io::InputError when the directory or file is missing.
core::RigCalibration readDatasetRig(const std::string& dir);

/// What the up-front look at the inputs found that does not stop the run. Each fault present is
/// also one line in `warnings` ("file: what"), for the tool to print.
struct InputFaults {
  std::size_t imu_samples = 0;
  double imu_median_interval_s = 0.0;
  /// An IMU interval longer than imu_gap_bound_s = 10 x the median interval is a gap.
  double imu_gap_bound_s = 0.0;
  std::size_t imu_gaps = 0;
  double imu_gap_max_s = 0.0;  ///< longest interval (gap or not)
  /// Camera (or gt track) data time without IMU before the first / after the last IMU sample,
  /// counted when longer than max(imu_gap_bound_s, 0.05 s) [s].
  double imu_missing_start_s = 0.0;
  double imu_missing_end_s = 0.0;
  /// features = events: a camera whose file holds no events at all.
  std::array<bool, 2> camera_without_events{false, false};
  /// features = events: data time of the other camera this one does not cover (at the start
  /// plus at the end), counted when over 0.5 s [s].
  std::array<double, 2> camera_missing_s{0.0, 0.0};
  std::vector<std::string> warnings;
  bool any() const { return !warnings.empty(); }
};

class DatasetRunner {
 public:
  /// Checks that every file the options need exists and opens the streams (reading their
  /// headers), so missing or malformed inputs fail here, before any work: io::InputError naming
  /// the file. Throws std::invalid_argument for bad options.
  DatasetRunner(const std::string& dir, const core::RigCalibration& rig,
                const PipelineOptions& options, const RunnerOptions& runner = {});
  ~DatasetRunner();

  /// (data time done, expected total) in seconds from the start of the data; total is NaN when
  /// unknown.
  using Progress = std::function<void(double done, double total)>;

  /// Feeds everything into odo (built with this rig and options), then odo.finish(). With
  /// InitMode::kGroundTruth it first hands odo the GroundTruthInitializer. Bad data met while
  /// streaming (a malformed line, out-of-order times) is an io::InputError; odo is then
  /// half-fed and should be discarded.
  void run(Odometry& odo, const Progress& progress = {});

  const io::DatasetPaths& paths() const { return paths_; }
  /// What the constructor's look at the inputs found (see the top of this file).
  const InputFaults& inputFaults() const { return faults_; }
  /// The ground truth if it was read (init = groundtruth, or present), else empty.
  const core::Trajectory& groundTruth() const { return gt_; }
  /// Wall time run() spent reading and decoding the input files [s] (HDF5 decompression
  /// dominates for events): the part of the run time that is not the estimator's.
  double readSeconds() const { return read_s_; }

 private:
  struct Streams;
  void checkClocks();
  io::DatasetPaths paths_;
  core::RigCalibration rig_;
  PipelineOptions opt_;
  RunnerOptions ropt_;
  core::Trajectory gt_;
  std::shared_ptr<const GroundTruthInitializer> gt_init_;
  std::unique_ptr<Streams> s_;
  double read_s_ = 0.0;
  InputFaults faults_;
  double events_t_last_ = 0.0;  ///< last event of either camera (camera clock)
};

}  // namespace esvio::pipeline
