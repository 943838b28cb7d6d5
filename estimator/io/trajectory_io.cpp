#include "estimator/io/trajectory_io.h"

#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <vector>

#include "estimator/io/input_error.h"
#include "estimator/io/text_parse.h"

namespace esvio::io {
namespace {

const std::vector<const char*> kTumNames = {"t", "tx", "ty", "tz", "qx", "qy", "qz", "qw"};
const std::vector<const char*> kEsimNames = {"timestamp", "x",  "y",  "z",
                                             "qx",        "qy", "qz", "qw"};

// Quaternions in files are unit to the printed digits; anything below this is no rotation at all
// (a zeroed or corrupt line), not something to normalise.
constexpr double kMinQuatNorm = 1e-6;

core::Trajectory readImpl(const std::string& path, bool esim) {
  LineReader r(path);
  core::Trajectory traj;
  std::vector<std::string_view> f;
  std::string_view line;
  const auto& names = esim ? kEsimNames : kTumNames;
  while (r.next(&line)) {
    if (isBlankOrComment(line)) continue;
    splitFields(line, esim ? ',' : ' ', &f);
    expectFieldCount(r, f, names);
    core::StampedPose sp;
    if (esim) {
      const int64_t ns = fieldInt(r, f, 0, names[0]);
      sp.t = static_cast<double>(ns) / 1e9;  // correctly rounded
    } else {
      sp.t = fieldDouble(r, f, 0, names[0]);
    }
    double v[7];
    for (int i = 0; i < 7; ++i) v[i] = fieldDouble(r, f, i + 1, names[i + 1]);
    const core::Quat q(v[6], v[3], v[4], v[5]);  // Eigen's constructor order is (w, x, y, z)
    const double n = q.norm();
    if (n < kMinQuatNorm) r.fail("quaternion has zero norm (" + formatDouble(n) + ")");
    if (!traj.empty() && !(sp.t > traj.back().t)) {
      r.fail("timestamp " + std::string(f[0]) + " is not after the previous one (" +
             formatDouble(traj.back().t) + " s)");
    }
    sp.T.p = core::Vec3(v[0], v[1], v[2]);
    // Keep a quaternion that is already unit to rounding bit-for-bit (exact write -> read round
    // trip); normalising it again could flip its last bits.
    sp.T.q = std::abs(n - 1.0) <= 1e-15 ? q : q.normalized();
    traj.push_back(sp);
  }
  return traj;
}

bool looksLikeCsv(const std::string& path) {
  if (std::filesystem::path(path).extension() == ".csv") return true;
  LineReader r(path);
  std::string_view line;
  while (r.next(&line)) {
    if (isBlankOrComment(line)) continue;
    return line.find(',') != std::string_view::npos;
  }
  return false;
}

void checkWritable(const core::Trajectory& traj) {
  for (std::size_t i = 0; i < traj.size(); ++i) {
    const auto& s = traj[i];
    if (!std::isfinite(s.t) || !s.T.p.allFinite() || !s.T.q.coeffs().allFinite())
      throw std::invalid_argument("trajectory pose " + std::to_string(i) + " is not finite");
    if (i > 0 && !(s.t > traj[i - 1].t))
      throw std::invalid_argument("trajectory pose " + std::to_string(i) +
                                  ": time not increasing");
  }
}

}  // namespace

core::Trajectory readTrajectory(const std::string& path, TrajectoryFormat format) {
  if (format == TrajectoryFormat::kAuto)
    format = looksLikeCsv(path) ? TrajectoryFormat::kEsimCsv : TrajectoryFormat::kTum;
  return readImpl(path, format == TrajectoryFormat::kEsimCsv);
}

void writeTumTrajectory(const std::string& path, const core::Trajectory& traj) {
  checkWritable(traj);
  AtomicTextWriter w(path);
  w.write("# t tx ty tz qx qy qz qw  (T_ItoG: p_IinG, Hamilton q_ItoG; t in s)\n");
  std::string line;
  for (const auto& s : traj) {
    line.clear();
    appendDouble(&line, s.t);
    for (double v : {s.T.p.x(), s.T.p.y(), s.T.p.z(), s.T.q.x(), s.T.q.y(), s.T.q.z(), s.T.q.w()}) {
      line += ' ';
      appendDouble(&line, v);
    }
    line += '\n';
    w.write(line);
  }
  w.commit();
}

void writeEsimCsvTrajectory(const std::string& path, const core::Trajectory& traj) {
  checkWritable(traj);
  AtomicTextWriter w(path);
  w.write("# timestamp, x, y, z, qx, qy, qz, qw\n");
  std::string line;
  int64_t prev_ns = 0;
  for (std::size_t i = 0; i < traj.size(); ++i) {
    const auto& s = traj[i];
    const int64_t ns = std::llround(s.t * 1e9);
    if (i > 0 && ns <= prev_ns)
      throw std::invalid_argument("trajectory pose " + std::to_string(i) +
                                  ": two poses in the same nanosecond");
    prev_ns = ns;
    line = std::to_string(ns);
    for (double v : {s.T.p.x(), s.T.p.y(), s.T.p.z(), s.T.q.x(), s.T.q.y(), s.T.q.z(), s.T.q.w()}) {
      line += ',';
      appendDouble(&line, v);
    }
    line += '\n';
    w.write(line);
  }
  w.commit();
}

}  // namespace esvio::io
