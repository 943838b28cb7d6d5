#include "estimator/pipeline/dataset_runner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "estimator/core/order_statistics.h"
#include "estimator/io/calibration_io.h"
#include "estimator/io/dsec_event_reader.h"
#include "estimator/io/gt_features_csv.h"
#include "estimator/io/imu_csv.h"
#include "estimator/io/input_error.h"
#include "estimator/io/text_parse.h"
#include "estimator/io/trajectory_io.h"

namespace esvio::pipeline {

namespace fs = std::filesystem;

std::string gtFeaturesPath(const std::string& dir) {
  return (fs::path(dir) / "gt_features.csv").string();
}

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
  std::optional<io::GtFeatureCsvReader> features;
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
    gt_init_ =
        std::make_shared<GroundTruthInitializer>(gt_, std::move(biases), opt_.groundtruth_init);
  } else if (fs::is_regular_file(paths_.groundtruth)) {
    // Only a hint for progress(): a file we do not need must not fail the run.
    try {
      gt_ = io::readTrajectory(paths_.groundtruth, io::TrajectoryFormat::kTum);
    } catch (const io::InputError&) {
      gt_.clear();
    }
  }
  checkClocks();
}

namespace {

std::string seconds(double s) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3g", s);
  return buf;
}

}  // namespace

void DatasetRunner::checkClocks() {
  const double td = rig_.timeshift_cam_imu;  // t_imu = t_cam + td
  const bool events = opt_.features == FeatureSource::kEvents;
  InputFaults& f = faults_;

  // The IMU, read once in full: it is small (~40 bytes a sample) and gaps need every sample.
  io::ImuCsvReader imu(paths_.imu);
  std::vector<double> t_imu;
  for (core::ImuSample m; imu.next(&m);) t_imu.push_back(m.t);
  if (t_imu.empty()) throw io::InputError(paths_.imu, "", "no IMU samples (only the header)");
  io::requirePlausibleSeconds(paths_.imu, "", t_imu.front());
  io::requirePlausibleSeconds(paths_.imu, "", t_imu.back());
  f.imu_samples = t_imu.size();
  if (t_imu.size() >= 2) {
    std::vector<double> dt(t_imu.size() - 1);
    for (std::size_t i = 0; i + 1 < t_imu.size(); ++i) dt[i] = t_imu[i + 1] - t_imu[i];
    f.imu_median_interval_s = core::quantileUpper(dt, 0.5);  // upper median: a sample interval
    // 10 Hz .. 100 kHz: slower is no IMU for odometry, and times in milliseconds or
    // nanoseconds counted from 0 land outside by factors of 1000.
    if (f.imu_median_interval_s < 1e-5 || f.imu_median_interval_s > 0.1)
      throw io::InputError(paths_.imu, "",
                           "median sample interval " + seconds(f.imu_median_interval_s) +
                               " s is implausible for an IMU (expected 1e-05 to 0.1 s, 10 Hz to "
                               "100 kHz): are the times in seconds?");
    f.imu_gap_bound_s = 10.0 * f.imu_median_interval_s;
    std::size_t longest = 0;
    for (std::size_t i = 0; i < dt.size(); ++i) {
      if (dt[i] > f.imu_gap_bound_s) ++f.imu_gaps;
      if (dt[i] > dt[longest]) longest = i;
    }
    f.imu_gap_max_s = dt[longest];
    if (f.imu_gaps > 0)
      f.warnings.push_back(paths_.imu + ": " + std::to_string(f.imu_gaps) + " gap(s) longer than " +
                           seconds(f.imu_gap_bound_s) +
                           " s (10x the median interval), the longest " + seconds(f.imu_gap_max_s) +
                           " s after t = " + io::timeText(t_imu[longest]) + " s: no IMU there");
  }
  // All spans in the camera clock.
  const io::TimeSpan imu_span{paths_.imu, t_imu.front() - td, t_imu.back() - td};
  const std::string clock = "camera clock, imu.csv times minus timeshift_cam_imu";

  std::vector<io::TimeSpan> data;  // what the frames come from
  if (events) {
    const char* name[2] = {"left", "right"};
    std::array<std::optional<io::TimeSpan>, 2> cam;
    for (int i = 0; i < 2; ++i) {
      const io::DsecEventReader& r = *s_->events[i];
      if (r.size() == 0) {
        f.camera_without_events[i] = true;
        f.warnings.push_back(r.path() + ": no events at all: the " + name[i] +
                             " camera is blind for the whole run");
        continue;
      }
      io::requirePlausibleSeconds(r.path(), "/t_offset", r.tFirst());
      cam[i] = io::TimeSpan{r.path(), r.tFirst(), r.tLast()};
      data.push_back(*cam[i]);
      events_t_last_ = data.size() == 1 ? r.tLast() : std::max(events_t_last_, r.tLast());
    }
    if (!cam[0] && !cam[1])
      throw io::InputError(paths_.events_left, "",
                           "no events, and none in events_right.h5 either: nothing to track "
                           "(for a dataset without events use --features gt)");
    if (cam[0] && cam[1]) {
      io::requireOverlap(*cam[0], *cam[1], "camera clock");
      for (int i = 0; i < 2; ++i) {
        const io::TimeSpan& me = *cam[i];
        const io::TimeSpan& other = *cam[1 - i];
        const double missing =
            std::max(0.0, me.first - other.first) + std::max(0.0, other.last - me.last);
        if (missing > 0.5) {
          f.camera_missing_s[i] = missing;
          f.warnings.push_back(me.file + ": events over [" + io::timeText(me.first) + ", " +
                               io::timeText(me.last) + "] s only, the " + name[1 - i] +
                               " camera over [" + io::timeText(other.first) + ", " +
                               io::timeText(other.last) + "] s: the " + name[i] +
                               " camera is blind for " + seconds(missing) + " s of it");
        }
      }
    }
  } else {
    double t0 = 0.0;
    if (s_->features->peekTime(&t0)) {
      io::requirePlausibleSeconds(s_->features->path(), "", t0);
      double t1 = t0;
      const std::string last = io::lastDataLine(s_->features->path());
      const std::size_t comma = last.find(',');
      double v = 0.0;
      // A malformed last line is its reader's to report, when the run gets there.
      if (io::parseDouble(io::trim(std::string_view(last).substr(0, comma)), &v) && v >= t0) t1 = v;
      data.push_back({s_->features->path(), t0 - td, t1 - td});
    }
  }
  if (data.empty()) return;
  for (const io::TimeSpan& d : data) io::requireOverlap(imu_span, d, clock);

  double first = data[0].first, last = data[0].last;
  for (const io::TimeSpan& d : data) {
    first = std::min(first, d.first);
    last = std::max(last, d.last);
  }
  const double bound = std::max(f.imu_gap_bound_s, 0.05);
  const double before = imu_span.first - first, after = last - imu_span.last;
  if (before > bound) {
    f.imu_missing_start_s = before;
    f.warnings.push_back(paths_.imu + ": starts " + seconds(before) + " s after the " +
                         (events ? "events" : "feature tracks") + " (first IMU sample at " +
                         io::timeText(t_imu.front()) + " s): no IMU for the frames before");
  }
  if (after > bound) {
    f.imu_missing_end_s = after;
    f.warnings.push_back(paths_.imu + ": ends " + seconds(after) + " s before the " +
                         (events ? "events" : "feature tracks") + " (last IMU sample at " +
                         io::timeText(t_imu.back()) + " s): no IMU for the frames after");
  }
  if (gt_.empty()) return;
  const io::TimeSpan gt{paths_.groundtruth, gt_.front().t - td, gt_.back().t - td};
  if (opt_.init == InitMode::kGroundTruth) {
    io::requireOverlap({data[0].file, first, last}, gt, clock);
  } else if (gt.last < first || gt.first > last) {
    gt_.clear();  // only the progress hint, and a wrong one
    f.warnings.push_back(paths_.groundtruth + ": does not overlap the data in time; ignored");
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
  const double total =
      std::isfinite(t_data_end) ? t_data_end - t_begin : std::numeric_limits<double>::quiet_NaN();

  using Clock = std::chrono::steady_clock;
  auto since = [](Clock::time_point c0) {
    return std::chrono::duration<double>(Clock::now() - c0).count();
  };
  bool imu_done = false, events_done = !events, features_done = events;
  core::ImuSample m;
  io::GtFeatureFrame frame;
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
      // (An empty file's tLast() is its t_offset, no event time: events_t_last_ skips it.)
      const double t_last = events_t_last_;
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
      odo.feedFeatureFrame(frame.t_imu - td, toObservations(frame, frame.t_imu - td));
    }
    if (progress) progress(tb - t_begin, total);
    if (imu_done && events_done && features_done) break;
  }
  odo.finish();
}

}  // namespace esvio::pipeline
