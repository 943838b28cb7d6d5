#include "estimator/pipeline/dataset_runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "estimator/io/calibration_io.h"
#include "estimator/io/dsec_h5.h"
#include "estimator/io/imu_csv.h"
#include "estimator/io/input_error.h"
#include "estimator/io/trajectory_io.h"
#include "estimator/pipeline/gt_features_csv.h"

namespace esvio::pipeline {

namespace fs = std::filesystem;

std::string gtFeaturesPath(const std::string& dir) { return (fs::path(dir) / "gt_features.csv").string(); }

namespace {

void requireDir(const std::string& dir) {
  if (!fs::is_directory(dir)) throw io::InputError(dir, "", "no such dataset directory");
}

void requireFile(const std::string& path) {
  if (!fs::is_regular_file(path)) throw io::InputError(path, "", "missing file");
}

}  // namespace

core::RigCalibration readDatasetRig(const std::string& dir) {
  requireDir(dir);
  const io::DatasetPaths p = io::DatasetPaths::fromDirectory(dir);
  requireFile(p.calib);
  return io::readRigCalibration(p.calib);
}

struct DatasetRunner::Streams {
  std::optional<io::ImuCsvReader> imu;
  std::optional<io::DsecEventReader> events[2];
  std::optional<GtFeatureCsvReader> features;
};

DatasetRunner::DatasetRunner(const std::string& dir, const core::RigCalibration& rig,
                             const PipelineOptions& options, const RunnerOptions& runner)
    : paths_(io::DatasetPaths::fromDirectory(dir)),
      rig_(rig),
      opt_(options),
      ropt_(runner),
      s_(std::make_unique<Streams>()) {
  if (const std::string e = opt_.validate(); !e.empty())
    throw std::invalid_argument("PipelineOptions." + e);
  if (const std::string e = ropt_.validate(); !e.empty())
    throw std::invalid_argument("RunnerOptions." + e);
  requireDir(dir);
  // Existence first, for every needed file, so the first missing one is named before any parsing.
  requireFile(paths_.imu);
  const bool events = opt_.features == FeatureSource::kEvents;
  const std::string feat = gtFeaturesPath(dir);
  if (events) {
    requireFile(paths_.events_left);
    requireFile(paths_.events_right);
  } else {
    requireFile(feat);
  }
  const bool need_gt = opt_.init == InitMode::kGroundTruth;
  if (need_gt) requireFile(paths_.groundtruth);

  s_->imu.emplace(paths_.imu);
  if (events) {
    for (int i = 0; i < 2; ++i)
      s_->events[i].emplace(i == 0 ? paths_.events_left : paths_.events_right,
                            rig_.cam[i].model.width(), rig_.cam[i].model.height());
  } else {
    s_->features.emplace(feat);
  }
  if (need_gt) {
    gt_ = io::readTrajectory(paths_.groundtruth, io::TrajectoryFormat::kTum);
    if (gt_.empty()) throw io::InputError(paths_.groundtruth, "", "no poses");
    const std::string bias = (fs::path(dir) / "imu_bias.csv").string();
    std::vector<BiasSample> biases;
    if (fs::is_regular_file(bias)) biases = readImuBiasCsv(bias);
    gt_init_ = std::make_shared<GroundTruthInitializer>(gt_, std::move(biases), opt_.groundtruth_init);
  } else if (fs::is_regular_file(paths_.groundtruth)) {
    // Only a hint for progress(): a file we do not need must not fail the run.
    try {
      gt_ = io::readTrajectory(paths_.groundtruth, io::TrajectoryFormat::kTum);
    } catch (const io::InputError&) {
      gt_.clear();
    }
  }
}

DatasetRunner::~DatasetRunner() = default;

void DatasetRunner::run(Odometry& odo, const Progress& progress) {
  if (gt_init_) odo.setGroundTruthInitializer(gt_init_);
  const double td = rig_.timeshift_cam_imu;  // t_imu = t_cam + td
  const double inf = std::numeric_limits<double>::infinity();
  const bool events = opt_.features == FeatureSource::kEvents;

  // Start and (expected) end of the data, camera clock.
  double t_begin = inf, t_data_end = -inf;
  double t;
  if (s_->imu->peekTime(&t)) t_begin = std::min(t_begin, t - td);
  if (events) {
    for (auto& r : s_->events)
      if (r->size() > 0) {
        t_begin = std::min(t_begin, r->tFirst());
        t_data_end = std::max(t_data_end, r->tLast());
      }
  } else if (s_->features->peekTime(&t)) {
    t_begin = std::min(t_begin, t - td);
  }
  if (!std::isfinite(t_begin)) {  // no data at all
    odo.finish();
    return;
  }
  if (!events && !gt_.empty()) t_data_end = gt_.back().t - td;
  double t_stop = inf;
  if (ropt_.max_duration > 0.0) {
    t_stop = t_begin + ropt_.max_duration;
    t_data_end = std::isfinite(t_data_end) ? std::min(t_data_end, t_stop) : t_stop;
  }
  const double total = std::isfinite(t_data_end) ? t_data_end - t_begin
                                                 : std::numeric_limits<double>::quiet_NaN();

  using Clock = std::chrono::steady_clock;
  auto since = [](Clock::time_point c0) {
    return std::chrono::duration<double>(Clock::now() - c0).count();
  };
  bool imu_done = false, events_done = !events, features_done = events;
  core::ImuSample m;
  GtFeatureFrame frame;
  for (long k = 0;; ++k) {
    // From the index, so the window bounds do not drift; [ta, tb) camera clock.
    const double ta = t_begin + static_cast<double>(k) * ropt_.event_window;
    const double tb = std::min(t_begin + static_cast<double>(k + 1) * ropt_.event_window, t_stop);
    if (ta >= t_stop) break;
    // IMU up to the window end (IMU clock) plus the lookahead.
    const double imu_until = std::min(tb, t_stop) + td + ropt_.imu_lookahead;
    while (!imu_done) {
      const Clock::time_point c0 = Clock::now();
      const bool more = s_->imu->peekTime(&t) && t <= imu_until && s_->imu->next(&m);
      read_s_ += since(c0);
      if (!more) {
        imu_done = !s_->imu->peekTime(&t);
        break;
      }
      odo.feedImu(m);
    }
    if (!events_done) {
      const Clock::time_point c0 = Clock::now();
      const core::EventArray left = s_->events[0]->read(ta, tb);
      const core::EventArray right = s_->events[1]->read(ta, tb);
      read_s_ += since(c0);
      // Every event with t < tb is in; file times are whole microseconds, so also every event
      // with t <= tb - 0.5 us (the front-end's promise is "t <= t_end"). Capped at the last
      // event: no frame beyond the data, so the frames do not depend on event_window.
      const double t_last = std::max(s_->events[0]->tLast(), s_->events[1]->tLast());
      odo.feedEvents(left, right, std::min(tb - 0.5e-6, t_last));
      events_done = tb > t_last;
    }
    while (!features_done) {
      const Clock::time_point c0 = Clock::now();
      const bool have = s_->features->peekTime(&t);
      const bool take = have && t - td < tb && s_->features->next(&frame);
      read_s_ += since(c0);
      if (!have) features_done = true;
      if (!take) break;
      odo.feedFeatureFrame(frame.t_imu - td, std::move(frame.obs));
    }
    if (progress) progress(tb - t_begin, total);
    if (imu_done && events_done && features_done) break;
  }
  odo.finish();
}

}  // namespace esvio::pipeline
