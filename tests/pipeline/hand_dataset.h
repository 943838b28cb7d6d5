#pragma once
// A hand-made dataset directory with events, for the fault tests of the tools (no simulation:
// milliseconds to write): calib.yaml (the small 160 x 120 rig), imu.csv at rest, a static
// ground truth, and random events per camera, each stream with its own time span, so clock and
// unit faults can be written on purpose.
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "estimator/core/events.h"
#include "estimator/io/calibration_io.h"
#include "estimator/io/dsec_event_writer.h"
#include "estimator/io/text_parse.h"
#include "estimator/io/trajectory_io.h"
#include "tests/io/dsec_raw_file.h"
#include "tests/simulation/sim_fixture.h"

namespace esvio::test::hand {

namespace fs = std::filesystem;

struct Span {
  double t0, t1;
};

struct HandSpec {
  Span imu{10.0, 12.0};
  double imu_rate = 200.0;
  /// imu.csv times are written as t * imu_time_scale (1e9: nanoseconds, a unit fault).
  double imu_time_scale = 1.0;
  /// IMU samples strictly inside these intervals are left out (gaps).
  std::vector<Span> imu_gaps;
  std::array<Span, 2> events{Span{10.0, 12.0}, Span{10.0, 12.0}};
  /// Events per camera; 0 writes a file without events whose /ms_to_idx is [0].
  std::array<int, 2> event_count{20000, 20000};
  Span groundtruth{10.0, 12.0};
};

inline void writeEvents(const fs::path& path, Span span, int n, uint64_t seed) {
  if (n == 0) {
    io::test_raw::RawFile f;
    f.ms_to_idx = {0};
    f.t_offset = static_cast<int64_t>(std::llround(span.t0 * 1e6));
    io::test_raw::writeRaw(path.parent_path(), f, path.filename().c_str());
    return;
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> t(span.t0, span.t1);
  std::uniform_int_distribution<int> x(0, 159), y(0, 119), p(0, 1);
  std::vector<double> ts(n);
  for (double& v : ts) v = std::round(t(rng) * 1e6) / 1e6;  // whole microseconds, as stored
  std::sort(ts.begin(), ts.end());
  core::EventArray ev;
  for (double v : ts)
    ev.push_back({v, static_cast<uint16_t>(x(rng)), static_cast<uint16_t>(y(rng)),
                  static_cast<int8_t>(p(rng) ? 1 : -1)});
  io::DsecEventWriter::Options o;
  o.width = 160;
  o.height = 120;
  o.compression = io::H5Compression::kNone;
  io::DsecEventWriter w(path.string(), o);
  w.append(ev);
  w.close();
}

/// Writes the dataset into dir/name and returns its path.
inline fs::path writeHandDataset(const fs::path& dir, const HandSpec& spec,
                                 const std::string& name = "hand") {
  const fs::path d = dir / name;
  fs::create_directories(d);
  io::writeRigCalibration((d / "calib.yaml").string(), sim::fixture::smallRig());
  std::string imu = "t,wx,wy,wz,ax,ay,az\n";
  const long n = std::lround((spec.imu.t1 - spec.imu.t0) * spec.imu_rate);
  for (long k = 0; k <= n; ++k) {
    const double t = spec.imu.t0 + static_cast<double>(k) / spec.imu_rate;
    bool skip = false;
    for (const Span& g : spec.imu_gaps) skip = skip || (t > g.t0 && t < g.t1);
    if (skip) continue;
    io::appendDouble(&imu, t * spec.imu_time_scale);
    imu += ",0,0,0,0,0,9.81\n";
  }
  std::ofstream(d / "imu.csv") << imu;
  core::Trajectory gt;
  for (double t = spec.groundtruth.t0; t <= spec.groundtruth.t1 + 1e-9; t += 0.01)
    gt.push_back({t, core::Pose()});
  io::writeTumTrajectory((d / "groundtruth.txt").string(), gt);
  writeEvents(d / "events_left.h5", spec.events[0], spec.event_count[0], 1);
  writeEvents(d / "events_right.h5", spec.events[1], spec.event_count[1], 2);
  return d;
}

}  // namespace esvio::test::hand
