#include "simulator/sim/dataset_writer.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>

#include "estimator/io/calibration_io.h"
#include "estimator/io/imu_csv.h"
#include "estimator/io/trajectory_io.h"
#include "simulator/events/event_label.h"

namespace fs = std::filesystem;

namespace esvio::sim {

namespace {
std::string labelLegend() {
  std::string s;
  for (int i = 0; i < kNumEventLabels; ++i) {
    if (i) s += ", ";
    s += std::to_string(i) + " " + toString(static_cast<EventLabel>(i));
  }
  return s;
}

// Shortest text that reads back to the same double.
std::string exact(double v) {
  char buf[32];
  for (int prec = 15; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof(buf), "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}
}  // namespace

DatasetWriter::DatasetWriter(const std::string& dir, const core::RigCalibration& rig,
                             const DatasetWriterOptions& options)
    : dir_(dir), partial_(dir + ".partial"), rig_(rig), opt_(options) {
  if (fs::exists(dir_) && !opt_.overwrite)
    throw std::runtime_error(dir_ + ": already exists (pass --overwrite to replace it)");
  fs::remove_all(partial_);
  fs::create_directories(partial_);
  paths_ = io::DatasetPaths::fromDirectory(partial_);
  for (int i = 0; i < 2; ++i) {
    io::DsecEventWriter::Options eo;
    eo.width = rig.cam[i].model.width();
    eo.height = rig.cam[i].model.height();
    eo.compression = opt_.compression;
    eo.t_offset_us = 0;  // simulated clocks start near 0; keep absolute seconds in the file
    events_[i] = std::make_unique<io::DsecEventWriter>(
        i == 0 ? paths_.events_left : paths_.events_right, eo);
    io::DsecLabelWriter::Options lo;
    lo.compression = opt_.compression;
    lo.legend = labelLegend();
    labels_[i] = std::make_unique<io::DsecLabelWriter>(
        i == 0 ? paths_.labels_left : paths_.labels_right, lo);
  }
  imu_ = std::make_unique<io::ImuCsvWriter>(paths_.imu);
  // Streamed as the IMU is (a 1 kHz run adds ~0.12 MB of text per simulated second: held in
  // memory until the end it made a long run's memory grow).
  bias_path_ = (fs::path(partial_) / "imu_bias.csv").string();
  bias_out_.open(bias_path_);
  bias_out_ << "t,bgx,bgy,bgz,bax,bay,baz\n";
  if (!bias_out_) throw std::runtime_error(bias_path_ + ": cannot write");
  if (opt_.preview_interval > 0.0) fs::create_directories(fs::path(partial_) / "preview");
}

DatasetWriter::~DatasetWriter() {
  if (!finished_) {
    // Writers' destructors drop their own temporaries; then the partial folder goes.
    for (auto& w : events_) w.reset();
    for (auto& w : labels_) w.reset();
    imu_.reset();
    bias_out_.close();
    std::error_code ec;
    fs::remove_all(partial_, ec);
  }
}

void DatasetWriter::write(const SimPacket& p) {
  for (int i = 0; i < 2; ++i) {
    events_[i]->append(p.events[i]);
    labels_[i]->append(p.labels[i]);
    counts_[i] += p.events[i].size();
  }
  imu_->write(p.imu);
  imu_count_ += p.imu.size();
  std::string text;
  for (const ImuBias& b : p.imu_bias) {
    text += exact(b.t);
    for (int k = 0; k < 6; ++k) {
      text += ',';
      text += exact(k < 3 ? b.bg[k] : b.ba[k - 3]);
    }
    text += '\n';
  }
  bias_out_ << text;
  if (!bias_out_) throw std::runtime_error(bias_path_ + ": write failed");
  if (opt_.preview_interval > 0.0) writePreview(p);
}

void DatasetWriter::addFile(const std::string& name, const std::string& content) {
  const std::string path = (fs::path(partial_) / name).string();
  std::ofstream out(path);
  out << content;
  if (!out) throw std::runtime_error(path + ": write failed");
}

std::string DatasetWriter::partialPath(const std::string& name) const {
  return (fs::path(partial_) / name).string();
}

void DatasetWriter::writePreview(const SimPacket& p) {
  for (int i = 0; i < 2; ++i) preview_events_[i].append(p.events[i]);
  if (p.t_end < next_preview_) {
    // Keep only the last preview_window seconds of events.
    for (int i = 0; i < 2; ++i) {
      core::EventArray& e = preview_events_[i];
      size_t k = 0;
      while (k < e.size() && e.t[k] < p.t_end - opt_.preview_window) ++k;
      if (k > 0) {
        core::EventArray kept;
        for (size_t j = k; j < e.size(); ++j) kept.push_back(e[j]);
        e = std::move(kept);
      }
    }
    return;
  }
  next_preview_ = p.t_end + opt_.preview_interval;
  char name[64];
  for (int i = 0; i < 2; ++i) {
    const core::CameraModel& cam = rig_.cam[i].model;
    cv::Mat frame(cam.height(), cam.width(), CV_8UC3, cv::Scalar(255, 255, 255));
    const core::EventArray& e = preview_events_[i];
    for (size_t j = 0; j < e.size(); ++j)
      if (e.t[j] >= p.t_end - opt_.preview_window)
        frame.at<cv::Vec3b>(e.y[j], e.x[j]) =
            e.p[j] > 0 ? cv::Vec3b(200, 60, 0) : cv::Vec3b(0, 0, 220);  // BGR: blue ON, red OFF
    std::snprintf(name, sizeof(name), "events_%s_%04d.png", i == 0 ? "left" : "right",
                  preview_index_);
    cv::imwrite((fs::path(partial_) / "preview" / name).string(), frame);
    cv::Mat grey;
    p.render[i].intensity.convertTo(grey, CV_8UC1, 255.0);
    std::snprintf(name, sizeof(name), "intensity_%s_%04d.png", i == 0 ? "left" : "right",
                  preview_index_);
    cv::imwrite((fs::path(partial_) / "preview" / name).string(), grey);
    preview_events_[i].clear();
  }
  ++preview_index_;
}

void DatasetWriter::finish(const Se3Spline& trajectory, double t_start, double t_end,
                           const io::MetaMap& meta) {
  for (int i = 0; i < 2; ++i) {
    events_[i]->close();
    labels_[i]->close();
  }
  imu_->close();
  bias_out_.close();
  if (!bias_out_) throw std::runtime_error(bias_path_ + ": write failed");
  core::Trajectory gt;
  const double step = 1.0 / opt_.groundtruth_rate;
  for (long k = 0;; ++k) {
    const double t = t_start + k * step;
    if (t > t_end + 1e-9) break;
    gt.push_back({t, trajectory.pose(std::min(t, t_end))});
  }
  io::writeTumTrajectory(paths_.groundtruth, gt);
  io::writeRigCalibration(paths_.calib, rig_);
  io::writeMetaYaml(paths_.meta, meta);
  if (fs::exists(dir_)) fs::remove_all(dir_);  // only with overwrite (checked at construction)
  fs::rename(partial_, dir_);
  finished_ = true;
}

}  // namespace esvio::sim
