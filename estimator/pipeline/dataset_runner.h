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
#include <functional>
#include <memory>
#include <optional>
#include <string>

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
  /// The ground truth if it was read (init = groundtruth, or present), else empty.
  const core::Trajectory& groundTruth() const { return gt_; }
  /// Wall time run() spent reading and decoding the input files [s] (HDF5 decompression
  /// dominates for events): the part of the run time that is not the estimator's.
  double readSeconds() const { return read_s_; }

 private:
  struct Streams;
  io::DatasetPaths paths_;
  core::RigCalibration rig_;
  PipelineOptions opt_;
  RunnerOptions ropt_;
  core::Trajectory gt_;
  std::shared_ptr<const GroundTruthInitializer> gt_init_;
  std::unique_ptr<Streams> s_;
  double read_s_ = 0.0;
};

}  // namespace esvio::pipeline
