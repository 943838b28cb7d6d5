#pragma once
// Helpers of the esvio_noise tests: read a dataset's events and labels back, and write a small
// hand-made dataset (no rendering) whose events sit where chunk boundaries are tricky.
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "estimator/core/events.h"
#include "estimator/io/calibration_io.h"
#include "estimator/io/dataset.h"
#include "estimator/io/dsec_event_reader.h"
#include "estimator/io/dsec_event_writer.h"
#include "estimator/io/dsec_labels.h"
#include "estimator/io/imu_csv.h"
#include "estimator/io/trajectory_io.h"
#include "simulator/sim/rig_presets.h"

namespace esvio::test::post_noise {

namespace fs = std::filesystem;

struct CameraData {
  core::EventArray ev;
  std::vector<uint8_t> labels;  ///< empty when the dataset has no labels file
};

inline CameraData readCamera(const fs::path& dir, int i) {
  const io::DatasetPaths p = io::DatasetPaths::fromDirectory(dir.string());
  const core::RigCalibration rig = io::readRigCalibration(p.calib);
  io::DsecEventReader r(i == 0 ? p.events_left : p.events_right, rig.cam[i].model.width(),
                        rig.cam[i].model.height());
  CameraData c;
  c.ev = r.readIndexRange(0, r.size());
  const std::string lp = i == 0 ? p.labels_left : p.labels_right;
  if (fs::exists(lp)) {
    io::DsecLabelReader lr(lp);
    c.labels = lr.read(0, lr.size());
  }
  return c;
}

struct SyntheticSpec {
  double t0 = 5.0;             ///< first IMU / ground-truth time [s]
  double duration = 0.2;       ///< s
  std::size_t events = 20000;  ///< per camera
  int64_t t_offset_us = 0;     ///< /t_offset of the event files
  bool labels = true;          ///< write labels_*.h5 (labels 0..3, mostly signal)
  bool meta = true;            ///< write meta.yaml with the duration
  uint64_t seed = 1;
};

/// A dataset with the rpg rig's calibration (240 x 180), IMU at 1 kHz and ground truth at 200 Hz
/// over [t0, t0 + duration], gt_features.csv / gt_points.csv / imu_bias.csv stand-ins, and events
/// at integer microseconds: uniform, plus ties and events exactly on millisecond boundaries and
/// at the first and last microsecond of the span.
inline fs::path writeSyntheticDataset(const fs::path& dir, const SyntheticSpec& spec) {
  fs::create_directories(dir);
  core::RigCalibration rig;
  sim::rigPreset("rpg", &rig);
  io::writeRigCalibration((dir / "calib.yaml").string(), rig);
  const io::DatasetPaths p = io::DatasetPaths::fromDirectory(dir.string());
  std::mt19937_64 rng(spec.seed);
  const int64_t first_us = std::llround(spec.t0 * 1e6), n_us = std::llround(spec.duration * 1e6);
  for (int i = 0; i < 2; ++i) {
    const int w = rig.cam[i].model.width(), h = rig.cam[i].model.height();
    std::uniform_int_distribution<int64_t> ut(0, n_us);
    std::uniform_int_distribution<int> ux(0, w - 1), uy(0, h - 1), up(0, 1), ul(0, 99);
    std::vector<int64_t> times;
    for (std::size_t k = 0; k < spec.events; ++k) {
      const int kind = ul(rng);
      int64_t t = ut(rng);
      if (kind < 10) t = (t / 1000) * 1000;  // on a millisecond boundary
      times.push_back(t);
      if (kind >= 95) times.push_back(t);  // a tie
    }
    times.push_back(0);
    times.push_back(n_us);
    std::sort(times.begin(), times.end());
    core::EventArray ev;
    std::vector<uint8_t> labels;
    for (int64_t t : times) {
      ev.push_back({static_cast<double>(first_us + t) / 1e6, static_cast<uint16_t>(ux(rng)),
                    static_cast<uint16_t>(uy(rng)), static_cast<int8_t>(up(rng) ? 1 : -1)});
      const int l = ul(rng);
      labels.push_back(l < 70 ? 0 : l < 85 ? 1 : l < 95 ? 2 : 3);
    }
    io::DsecEventWriter::Options eo;
    eo.width = w;
    eo.height = h;
    eo.t_offset_us = spec.t_offset_us;
    io::DsecEventWriter writer(i == 0 ? p.events_left : p.events_right, eo);
    writer.append(ev);
    writer.close();
    if (spec.labels) {
      io::DsecLabelWriter lw(i == 0 ? p.labels_left : p.labels_right, {});
      lw.append(labels);
      lw.close();
    }
  }
  std::vector<core::ImuSample> imu;
  core::Trajectory gt;
  for (int64_t k = 0; k <= n_us / 1000; ++k) {
    core::ImuSample s;
    s.t = spec.t0 + static_cast<double>(k) * 1e-3;
    s.a = core::Vec3(0, 0, 9.81);
    imu.push_back(s);
    if (k % 5 == 0) gt.push_back({s.t, core::Pose()});
  }
  io::writeImuCsv(p.imu, imu);
  io::writeTumTrajectory(p.groundtruth, gt);
  if (spec.meta)
    io::writeMetaYaml(p.meta, {{"generator", std::string("test")},
                               {"duration", spec.duration},
                               {"scene", std::string("scenes/none.yaml")},
                               {"seed", int64_t{42}},
                               {"noise.name", std::string("clean")},
                               {"gt_features.rate", 20.0}});
  std::ofstream(dir / "gt_features.csv") << "t,id,cam,u,v,u_true,v_true\n5.0,1,0,1,2,1,2\n";
  std::ofstream(dir / "gt_points.csv") << "id,x,y,z\n1,0,0,1\n";
  std::ofstream(dir / "imu_bias.csv") << "t,bgx,bgy,bgz,bax,bay,baz\n5,0,0,0,0,0,0\n";
  return dir;
}

}  // namespace esvio::test::post_noise
