#include "tests/fuzz/fuzz_targets.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <fstream>

#include "estimator/core/events.h"
#include "estimator/io/calibration_io.h"
#include "estimator/io/dataset.h"
#include "estimator/io/gt_features_csv.h"
#include "estimator/io/imu_csv.h"
#include "estimator/io/input_error.h"
#include "estimator/io/rpg_events.h"
#include "estimator/io/trajectory_io.h"

namespace esvio::fuzz {
namespace fs = std::filesystem;

std::string writeInput(const fs::path& dir, const char* name, const uint8_t* data,
                       std::size_t size) {
  const fs::path p = dir / name;
  std::ofstream(p, std::ios::binary)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return p.string();
}

namespace {

void tum(const fs::path& dir, const uint8_t* d, std::size_t n) {
  io::readTrajectory(writeInput(dir, "traj.txt", d, n), io::TrajectoryFormat::kTum);
}

void esimCsv(const fs::path& dir, const uint8_t* d, std::size_t n) {
  io::readTrajectory(writeInput(dir, "traj.csv", d, n), io::TrajectoryFormat::kEsimCsv);
}

void imuCsv(const fs::path& dir, const uint8_t* d, std::size_t n) {
  io::ImuCsvReader r(writeInput(dir, "imu.csv", d, n));
  std::vector<core::ImuSample> batch;
  core::ImuSample s;
  double t = 0.0;
  // Both ways of reading: by sample and by time batch.
  for (int k = 0; r.peekTime(&t); ++k)
    if (k % 2 ? !r.next(&s) : r.next(t + 0.01, &batch) == 0) break;
}

void rpgEvents(const fs::path& dir, const uint8_t* d, std::size_t n) {
  const std::string p = writeInput(dir, "events.txt", d, n);
  core::EventArray ev;
  for (const int side : {0, 240}) {
    io::RpgEventsOptions o;
    o.width = side;
    o.height = side * 3 / 4;
    try {
      io::RpgEventReader r(p, o);
      while (r.next(1000, &ev) > 0) {
      }
    } catch (const io::InputError&) {
      if (side > 0) throw;
    }
  }
}

io::CalibrationReadOptions quiet() {
  io::CalibrationReadOptions o;
  o.warn_on_stderr = false;
  return o;
}

// By content: Kalibr camchain, ze rig or (with its partner, here the same bytes) a ROS pair.
void calibration(const fs::path& dir, const uint8_t* d, std::size_t n) {
  writeInput(dir, "cam_right.yaml", d, n);
  io::readRigCalibration(writeInput(dir, "cam_left.yaml", d, n), quiet());
}

// A ROS camera_info pair with different files: the input split at its first NUL byte.
void rosCalibration(const fs::path& dir, const uint8_t* d, std::size_t n) {
  std::size_t cut = 0;
  while (cut < n && d[cut] != 0) ++cut;
  const std::string left = writeInput(dir, "pair_left.yaml", d, cut);
  const std::string right =
      writeInput(dir, "pair_right.yaml", d + std::min(n, cut + 1), n - std::min(n, cut + 1));
  io::readRosStereoCalibration(left, right, quiet());
}

void metaYaml(const fs::path& dir, const uint8_t* d, std::size_t n) {
  io::readMetaYaml(writeInput(dir, "meta.yaml", d, n));
}

void gtFeatures(const fs::path& dir, const uint8_t* d, std::size_t n) {
  io::GtFeatureCsvReader r(writeInput(dir, "gt_features.csv", d, n));
  io::GtFeatureFrame f;
  double t = 0.0;
  while (r.peekTime(&t) && r.next(&f)) {
  }
}

}  // namespace

const std::vector<Target>& ioTargets() {
  static const std::vector<Target> t = {{"tum", &tum},
                                        {"esim_csv", &esimCsv},
                                        {"imu_csv", &imuCsv},
                                        {"rpg_events", &rpgEvents},
                                        {"calibration", &calibration},
                                        {"ros_calibration", &rosCalibration},
                                        {"meta_yaml", &metaYaml},
                                        {"gt_features", &gtFeatures},
                                        {"dsec_h5", &dsecH5},
                                        {"prophesee_raw", &propheseeRaw},
                                        {"aedat4", &aedat4},
                                        {"ros_messages", &rosMessages}};
  return t;
}

const Target& target(const std::vector<Target>& list, const std::string& name) {
  for (const Target& t : list)
    if (name == t.name) return t;
  std::fprintf(stderr, "fuzz: unknown target '%s'\n", name.c_str());
  std::abort();
}

void runOne(const Target& t, const fs::path& dir, const uint8_t* data, std::size_t size) {
  try {
    t.run(dir, data, size);
  } catch (const io::InputError&) {
    // The contract: bad input is a one-line InputError.
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz %s: not an InputError: %s\n", t.name, e.what());
    std::abort();
  } catch (...) {
    std::fprintf(stderr, "fuzz %s: unknown exception\n", t.name);
    std::abort();
  }
}

}  // namespace esvio::fuzz
