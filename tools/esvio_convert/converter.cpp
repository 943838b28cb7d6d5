#include "tools/esvio_convert/converter.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <vector>

#include "estimator/io/calibration_io.h"
#include "estimator/io/dataset.h"
#include "estimator/io/event_source.h"
#include "estimator/io/imu_csv.h"
#include "estimator/io/input_error.h"
#include "estimator/io/rosbag_reader.h"
#include "estimator/io/trajectory_io.h"

namespace esvio::tools::convert {

namespace fs = std::filesystem;

namespace {

constexpr std::size_t kImuBatch = std::size_t{1} << 16;

// The whole microsecond of a reader's stamp: every binary reader makes t = us / 1e6, and
// llround(t * 1e6) gives us back exactly (relative error of t and of the product ~1e-16, so the
// product is within 0.5 of us for |us| < 2^51; Unix time is 2^50.5 us).
int64_t toMicroseconds(double t) { return std::llround(t * 1e6); }
double shiftedSeconds(double t, int64_t origin_us) {
  return static_cast<double>(toMicroseconds(t) - origin_us) / 1e6;
}

// out without a trailing slash, so that its ".partial" sibling is next to it, not inside.
fs::path outPath(const std::string& out) {
  fs::path p = fs::path(out).lexically_normal();
  if (!p.has_filename()) p = p.parent_path();
  return p;
}

// Removes the partial folder unless released (every error path).
struct PartialDir {
  fs::path path;
  bool keep = false;
  ~PartialDir() {
    if (keep) return;
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

// An event source with its first batch already read (the time origin needs every stream's first
// stamp before anything is written).
struct Camera {
  std::unique_ptr<io::EventSource> src;
  core::EventArray batch;
  bool pending = false;
};

// trajectory_io's kAuto rule, made explicit so that meta.yaml names the format that was read:
// ".csv", or a comma in the first line that is neither blank nor a '#' comment -> ESIM CSV.
io::TrajectoryFormat groundTruthFormat(const std::string& path) {
  if (fs::path(path).extension() == ".csv") return io::TrajectoryFormat::kEsimCsv;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t k = line.find_first_not_of(" \t\r");
    if (k == std::string::npos || line[k] == '#') continue;
    return line.find(',') != std::string::npos ? io::TrajectoryFormat::kEsimCsv
                                               : io::TrajectoryFormat::kTum;
  }
  return io::TrajectoryFormat::kTum;
}

}  // namespace

std::string ConvertOptions::validate() const {
  if (left.empty()) return "left: required (an event file, or --bag)";
  if (right.empty()) return "right: required (an event file, or --bag)";
  if (calib.empty()) return "calib: required";
  if (out.empty()) return "out: required";
  if (batch_events == 0) return "batch_events: must be positive";
  if (time_origin && !(std::isfinite(*time_origin) && *time_origin >= 0.0 &&
                       *time_origin < io::kMaxPlausibleSeconds))
    return "time_origin: must be finite seconds in [0, 1e11)";
  return "";
}

void checkOutput(const ConvertOptions& o) {
  const fs::path p = outPath(o.out);
  const fs::path parent = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(parent))
    throw std::invalid_argument("--out: folder '" + parent.string() + "' does not exist");
  if (fs::exists(p)) {
    if (!o.overwrite)
      throw std::invalid_argument("--out: '" + o.out +
                                  "' already exists (pass --overwrite to replace it)");
    if (!fs::is_directory(p))
      throw std::invalid_argument("--out: '" + o.out + "' exists and is not a folder");
  }
}

ConvertResult convertRecording(const ConvertOptions& opt, const ConvertProgress& progress) {
  if (const std::string e = opt.validate(); !e.empty()) throw std::invalid_argument(e);
  checkOutput(opt);
  ConvertResult res;

  // Calibration first: it gives the sensor size every event is checked against.
  io::CalibrationReport report;
  io::CalibrationReadOptions copt;
  const core::RigCalibration rig = io::readRigCalibration(opt.calib, copt, &report);
  res.calib_format = io::toString(report.format);

  // Open every input (headers read, formats detected) before writing anything.
  Camera cams[2];
  const std::string* files[2] = {&opt.left, &opt.right};
  for (int i = 0; i < 2; ++i) {
    const int w = rig.cam[i].model.width(), h = rig.cam[i].model.height();
    cams[i].src = io::EventSource::open(*files[i], w, h, i == 0 ? opt.left_topic : opt.right_topic,
                                        i == 0 ? "--left-topic" : "--right-topic");
    StreamSummary& s = res.cam[i];
    s.file = *files[i];
    s.format = cams[i].src->formatDetail();
    s.file_width = cams[i].src->width();
    s.file_height = cams[i].src->height();
    const std::size_t first_n =
        opt.max_events > 0 ? std::min(opt.batch_events, opt.max_events) : opt.batch_events;
    if (cams[i].src->next(first_n, &cams[i].batch) == 0)
      throw io::InputError(*files[i], "", "holds no events");
    cams[i].pending = true;
    s.source_first = cams[i].batch.t.front();
  }
  std::unique_ptr<io::ImuSource> imu;
  std::vector<core::ImuSample> imu_batch;
  if (!opt.imu.empty()) {
    imu = io::ImuSource::open(opt.imu, opt.imu_topic);
    if (imu->next(kImuBatch, &imu_batch) == 0)
      throw io::InputError(opt.imu, "", "holds no IMU samples");
    res.have_imu = true;
    res.imu.file = opt.imu;
    res.imu.format = io::toString(imu->format());
    res.imu.source_first = imu_batch.front().t;
  }
  core::Trajectory gt;
  if (!opt.groundtruth.empty()) {
    if (io::isRosbag(opt.groundtruth)) {
      if (opt.groundtruth_topic.empty()) {
        std::string list;
        for (const io::RosbagTopic& t : io::rosbagTopics(opt.groundtruth))
          if (t.datatype == "geometry_msgs/PoseStamped")
            list += (list.empty() ? "" : ", ") + t.topic;
        throw io::InputError(opt.groundtruth, "",
                             "a ROS bag: name its geometry_msgs/PoseStamped topic with "
                             "--groundtruth-topic (" +
                                 (list.empty() ? "it has none" : "it has " + list) + ")");
      }
      gt = io::readRosbagPoses(opt.groundtruth, opt.groundtruth_topic);
      res.groundtruth.format = "rosbag geometry_msgs/PoseStamped " + opt.groundtruth_topic;
    } else {
      const io::TrajectoryFormat gt_format = groundTruthFormat(opt.groundtruth);
      gt = io::readTrajectory(opt.groundtruth, gt_format);  // its errors name a missing file
      res.groundtruth.format = gt_format == io::TrajectoryFormat::kEsimCsv ? "esim_csv" : "tum";
    }
    if (gt.empty()) throw io::InputError(opt.groundtruth, "", "no poses");
    res.have_groundtruth = true;
    res.groundtruth.file = opt.groundtruth;
    res.groundtruth.source_first = gt.front().t;
    res.groundtruth.source_last = gt.back().t;
  }

  // The time origin: a whole microsecond at or before every event and IMU stamp.
  if (opt.time_origin) {
    res.origin_us = std::llround(*opt.time_origin * 1e6);
  } else {
    double t0 = std::min(res.cam[0].source_first, res.cam[1].source_first);
    if (res.have_imu) t0 = std::min(t0, res.imu.source_first);
    res.origin_us = static_cast<int64_t>(std::floor(t0 * 1e6 + 1e-3));
    // floor() of a product that may land a hair below the integer: fix up exactly.
    while (static_cast<double>(res.origin_us) / 1e6 > t0) --res.origin_us;
    while (static_cast<double>(res.origin_us + 1) / 1e6 <= t0) ++res.origin_us;
  }
  const double origin_s = static_cast<double>(res.origin_us) / 1e6;

  const fs::path out = outPath(opt.out);
  PartialDir partial{fs::path(out.string() + ".partial")};
  fs::remove_all(partial.path);
  fs::create_directories(partial.path);
  const io::DatasetPaths paths = io::DatasetPaths::fromDirectory(partial.path.string());

  // Events, one camera after the other.
  for (int i = 0; i < 2; ++i) {
    Camera& c = cams[i];
    StreamSummary& s = res.cam[i];
    const int w = rig.cam[i].model.width(), h = rig.cam[i].model.height();
    io::DsecEventWriter::Options wo;
    wo.width = w;
    wo.height = h;
    wo.chunk_size = std::max<std::size_t>(opt.batch_events, 1024);
    wo.compression = opt.compression;
    wo.t_offset_us = 0;  // the stored microseconds are the shifted times themselves
    io::DsecEventWriter writer(i == 0 ? paths.events_left : paths.events_right, wo);
    core::EventArray shifted;
    while (true) {
      if (!c.pending) {
        std::size_t n = opt.batch_events;
        if (opt.max_events > 0) {
          if (s.count >= opt.max_events) {
            core::EventArray probe;  // one more event tells whether the prefix cut something
            s.truncated = c.src->next(1, &probe) > 0;
            break;
          }
          n = std::min(n, opt.max_events - s.count);
        }
        if (c.src->next(n, &c.batch) == 0) break;
      }
      c.pending = false;
      const core::EventArray& b = c.batch;
      shifted.t.resize(b.size());
      for (std::size_t k = 0; k < b.size(); ++k) {
        if (b.x[k] >= w || b.y[k] >= h)
          throw io::InputError(*files[i], "event " + std::to_string(s.count + k),
                               "pixel (" + std::to_string(b.x[k]) + ", " + std::to_string(b.y[k]) +
                                   ") is outside the calibration's " + std::to_string(w) + "x" +
                                   std::to_string(h) + " sensor (" + opt.calib + ", cam" +
                                   std::to_string(i) + ")");
        const int64_t us = toMicroseconds(b.t[k]) - res.origin_us;
        if (us < 0)
          throw io::InputError(*files[i], "event " + std::to_string(s.count + k),
                               "time " + io::timeText(b.t[k]) + " s is before the time origin " +
                                   io::timeText(origin_s) + " s");
        if (us > int64_t{0xFFFFFFFF})
          throw io::InputError(
              *files[i], "event " + std::to_string(s.count + k),
              "time " + io::timeText(b.t[k]) + " s is more than 4294.967 s after the time origin " +
                  io::timeText(origin_s) + " s (the DSEC layout stores uint32 microseconds)");
        shifted.t[k] = static_cast<double>(us) / 1e6;
      }
      shifted.x = b.x;
      shifted.y = b.y;
      shifted.p = b.p;
      writer.append(shifted);
      if (s.count == 0) s.first = shifted.t.front();
      s.count += b.size();
      s.source_last = b.t.back();
      s.last = shifted.t.back();
      if (progress) progress(i == 0 ? "left" : "right", s.count);
    }
    writer.close();
  }

  // IMU.
  if (imu) {
    io::ImuCsvWriter writer(paths.imu);
    StreamSummary& s = res.imu;
    bool have = true;  // the first batch is pending
    while (have) {
      for (core::ImuSample& m : imu_batch) {
        const double t = m.t;
        m.t = imu->microsecondStamps() ? shiftedSeconds(t, res.origin_us) : t - origin_s;
        if (m.t < 0.0)
          throw io::InputError(opt.imu, "sample " + std::to_string(s.count),
                               "time " + io::timeText(t) + " s is before the time origin " +
                                   io::timeText(origin_s) + " s");
        if (s.count > 0 && !(m.t > s.last))
          throw io::InputError(opt.imu, "sample " + std::to_string(s.count),
                               "time " + io::timeText(t) +
                                   " s does not increase (imu.csv needs strictly increasing "
                                   "times)");
        if (s.count == 0) s.first = m.t;
        s.source_last = t;
        s.last = m.t;
        ++s.count;
      }
      writer.write(imu_batch);
      if (progress) progress("imu", s.count);
      have = imu->next(kImuBatch, &imu_batch) > 0;
    }
    writer.close();
  }

  // Ground truth.
  if (res.have_groundtruth) {
    for (core::StampedPose& p : gt) p.t -= origin_s;
    res.groundtruth.count = gt.size();
    res.groundtruth.first = gt.front().t;
    res.groundtruth.last = gt.back().t;
    io::writeTumTrajectory(paths.groundtruth, gt);
    if (progress) progress("groundtruth", gt.size());
  }

  io::writeRigCalibration(paths.calib, rig);

  io::MetaMap meta;
  meta["tool"] = std::string("esvio_convert");
  meta["clock.origin_us"] = res.origin_us;
  meta["clock.origin_s"] = origin_s;
  meta["clock.origin_from"] =
      std::string(opt.time_origin ? "--time-origin"
                                  : "earliest first stamp of the event and IMU streams, floored "
                                    "to the microsecond");
  meta["clock.rule"] = std::string(
      "stored time = source time - origin_s; events and AEDAT / ROS bag IMU stamps in whole "
      "microseconds (a bag's nanoseconds truncated): (us - origin_us) / 1e6");
  meta["clock.timeshift_cam_imu_s"] = rig.timeshift_cam_imu;
  meta["clock.timeshift_note"] =
      std::string("calib.yaml's timeshift_cam_imu is kept there, not applied to the stamps");
  auto put = [&](const std::string& key, const StreamSummary& s, const char* count_key) {
    meta[key + ".file"] = s.file;
    meta[key + ".format"] = s.format;
    meta[key + "." + count_key] = static_cast<int64_t>(s.count);
    meta[key + ".source_first_s"] = s.source_first;
    meta[key + ".source_last_s"] = s.source_last;
    meta[key + ".first_s"] = s.first;
    meta[key + ".last_s"] = s.last;
  };
  for (int i = 0; i < 2; ++i) {
    const std::string key = i == 0 ? "events_left" : "events_right";
    put(key, res.cam[i], "events");
    if (cams[i].src->format() == io::EventFormat::kRosbag)
      meta[key + ".topic"] = i == 0 ? opt.left_topic : opt.right_topic;
    meta[key + ".file_sensor_size"] = std::vector<double>{
        static_cast<double>(res.cam[i].file_width), static_cast<double>(res.cam[i].file_height)};
    meta[key + ".calib_sensor_size"] =
        std::vector<double>{static_cast<double>(rig.cam[i].model.width()),
                            static_cast<double>(rig.cam[i].model.height())};
    meta[key + ".truncated_by_max_events"] = res.cam[i].truncated;
  }
  if (res.have_imu) {
    put("imu", res.imu, "samples");
    if (imu->format() == io::ImuFormat::kRosbag) meta["imu.topic"] = opt.imu_topic;
    meta["imu.units"] = std::string(
        imu->format() == io::ImuFormat::kAedat4
            ? "AEDAT 4.0: g -> m/s^2 (x 9.81), deg/s -> rad/s, the IMU chip's axes as recorded"
        : imu->format() == io::ImuFormat::kRosbag
            ? "sensor_msgs/Imu angular_velocity [rad/s] and linear_acceleration [m/s^2] as given"
            : "imu.csv as given (rad/s, m/s^2)");
  } else {
    meta["imu.file"] = std::string("");
    meta["imu.note"] = std::string("no IMU input: no imu.csv (esvio_run needs one)");
  }
  if (res.have_groundtruth) put("groundtruth", res.groundtruth, "poses");
  meta["calibration.file"] = opt.calib;
  meta["calibration.format"] = res.calib_format;
  meta["calibration.imu_extrinsics_from_file"] = report.imu_extrinsics_from_file;
  meta["calibration.imu_noise_from_file"] = report.imu_noise_from_file;
  std::string warnings;
  for (const std::string& w : report.warnings) warnings += (warnings.empty() ? "" : "; ") + w;
  meta["calibration.warnings"] = warnings;
  io::writeMetaYaml(paths.meta, meta);

  if (fs::exists(out)) fs::remove_all(out);  // only with overwrite (checkOutput)
  fs::rename(partial.path, out);
  partial.keep = true;
  return res;
}

}  // namespace esvio::tools::convert
