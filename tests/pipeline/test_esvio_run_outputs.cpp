// esvio_run --out DIR end to end on small simulated rooms: the four files and their content
// (trajectory.txt, timing.csv, map.ply, summary.json), their determinism, the ATE against
// esvio_eval's, and the exit status: 0 complete, 3 complete with faults, 1 failed.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "estimator/io/calibration_io.h"
#include "estimator/io/imu_csv.h"
#include "estimator/io/trajectory_io.h"
#include "tests/pipeline/pipeline_fixture.h"
#include "tests/test_util.h"

using namespace esvio;
namespace test = esvio::test;
namespace tp = esvio::test::pipeline;
namespace fs = std::filesystem;

namespace {

constexpr int kTimeout = 120;  // a hang fails (exit 124) instead of blocking the suite

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

nlohmann::json readJson(const fs::path& p) { return nlohmann::json::parse(tp::readAll(p)); }

// The room, no events (esvio_sim --no-events: IMU, ground truth and gt tracks only, cheap).
fs::path gtRoom(const fs::path& dir, double duration) {
  tp::SimSpec spec;
  spec.duration = duration;
  spec.no_events = true;
  return tp::simulateRoom(dir, spec);
}

tp::ToolResult runGt(const fs::path& dir, const fs::path& ds, const fs::path& out,
                     const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args = {"--dataset",  ds.string(), "--out",  out.string(),
                                   "--features", "gt",        "--quiet"};
  args.insert(args.end(), extra.begin(), extra.end());
  return tp::runTool("esvio_run", args, dir, kTimeout);
}

// A copy of dataset ds without the IMU samples in (t0 + from, t0 + to), t0 its first sample.
fs::path withImuGap(const fs::path& ds, const fs::path& to_dir, double from, double to) {
  fs::create_directories(to_dir);
  for (const auto& e : fs::directory_iterator(ds))
    fs::copy_file(e.path(), to_dir / e.path().filename(), fs::copy_options::overwrite_existing);
  std::vector<core::ImuSample> imu;
  io::ImuCsvReader r((ds / "imu.csv").string());
  double t0 = NAN;
  for (core::ImuSample m; r.next(&m);) {
    if (std::isnan(t0)) t0 = m.t;
    if (!(m.t > t0 + from && m.t < t0 + to)) imu.push_back(m);
  }
  io::writeImuCsv((to_dir / "imu.csv").string(), imu);
  return to_dir;
}

// summary.json without its wall-clock part.
nlohmann::json withoutTiming(nlohmann::json j) {
  j.erase("timing");
  return j;
}

}  // namespace

// The folder's four files on a 3 s room with map points on: every file's content checked
// against the others, against --stats and against esvio_eval; a second run gives the same
// bytes (but for the wall-clock parts); --out FILE.tum still writes the trajectory alone.
TEST(EsvioRunOutputs, FolderHoldsTrajectoryTimingMapAndSummary) {
  const auto dir = test::scratchDir();
  const fs::path ds = gtRoom(dir, 3.0);
  ASSERT_FALSE(ds.empty());
  // A short window (4 clones, default 11): tracks span it within the 3 s and become map points,
  // so that the map holds points at the end (measured: 17 of 101 registered).
  const std::string cfg = test::writeFile(dir, "window.yaml", "msckf: {max_clones: 4}\n");
  const std::vector<std::string> map_on = {"--init", "groundtruth", "--map-points",
                                           "on",     "--config",    cfg};
  const fs::path out = dir / "run", stats = dir / "stats.json";
  std::vector<std::string> with_stats = map_on;
  with_stats.insert(with_stats.end(), {"--stats", stats.string()});
  const tp::ToolResult r = runGt(dir, ds, out, with_stats);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const nlohmann::json s = readJson(out / "summary.json");
  const nlohmann::json st = readJson(stats);
  EXPECT_EQ(s["status"], "complete");
  EXPECT_EQ(s["exit_code"], 0);

  // trajectory.txt: TUM, one pose per processed frame.
  const core::Trajectory traj = io::readTrajectory((out / "trajectory.txt").string());
  const std::size_t frames = s["frames"]["total"].get<std::size_t>();
  EXPECT_EQ(frames, 91u);  // gt frames at 30 Hz over [t0, t0 + 3] s, both ends
  EXPECT_EQ(traj.size(), s["frames"]["poses"].get<std::size_t>());
  EXPECT_EQ(traj.size(), s["frames"]["filtered"].get<std::size_t>());
  EXPECT_EQ(traj.size(), frames);  // ground-truth init: every frame gives a pose

  // timing.csv: a header and one row per frame; the rows with a pose are trajectory.txt's.
  const std::vector<std::string> rows = lines(tp::readAll(out / "timing.csv"));
  ASSERT_EQ(rows.size(), frames + 1);
  EXPECT_EQ(rows[0],
            "t,a_event_processing_ms,b_tracking_ms,c_msckf_odometry_ms,d_voxel_map_ms,total_ms,"
            "pose");
  std::size_t with_pose = 0;
  double t_prev = -1e300, voxel_sum = 0.0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    double t, a, b, c, d, total;
    int pose;
    ASSERT_EQ(std::sscanf(rows[i].c_str(), "%lf,%lf,%lf,%lf,%lf,%lf,%d", &t, &a, &b, &c, &d, &total,
                          &pose),
              7)
        << rows[i];
    EXPECT_GT(t, t_prev);
    t_prev = t;
    EXPECT_EQ(a, 0.0);  // ground-truth tracks: no front-end
    EXPECT_EQ(b, 0.0);
    EXPECT_GE(c, 0.0);
    EXPECT_GE(d, 0.0);
    EXPECT_NEAR(total, a + b + c + d, 3e-4);  // each printed to 1e-4
    voxel_sum += d;
    if (pose) {
      ASSERT_LT(with_pose, traj.size());
      EXPECT_NEAR(traj[with_pose].t, t, 1e-6);
      ++with_pose;
    }
  }
  EXPECT_EQ(with_pose, traj.size());
  EXPECT_GT(voxel_sum, 0.0);

  // map.ply: header vertex count = the map size of summary.json and --stats; one line per
  // vertex, its voxel key that of its position.
  const std::vector<std::string> ply = lines(tp::readAll(out / "map.ply"));
  ASSERT_GE(ply.size(), 12u);
  EXPECT_EQ(ply[0], "ply");
  EXPECT_EQ(ply[1], "format ascii 1.0");
  std::size_t header_end = 0, n_vertex = 0;
  double voxel_size = 0.0;
  for (std::size_t i = 0; i < ply.size(); ++i) {
    if (std::sscanf(ply[i].c_str(), "element vertex %zu", &n_vertex) == 1) continue;
    if (std::sscanf(ply[i].c_str(), "comment voxel_size %lf", &voxel_size) == 1) continue;
    if (ply[i] == "end_header") {
      header_end = i;
      break;
    }
  }
  ASSERT_GT(header_end, 0u);
  EXPECT_EQ(n_vertex, s["map"]["size"].get<std::size_t>());
  EXPECT_EQ(n_vertex, st["map_points"]["map_size"].get<std::size_t>());
  EXPECT_EQ(ply.size(), header_end + 1 + n_vertex);
  EXPECT_GT(n_vertex, 0u) << "no map point at the end: the test checks nothing of the rows";
  EXPECT_EQ(voxel_size, s["map"]["voxel_size_m"].get<double>());
  for (std::size_t i = header_end + 1; i < ply.size(); ++i) {
    double x, y, z;
    int ix, iy, iz, nobs;
    ASSERT_EQ(
        std::sscanf(ply[i].c_str(), "%lf %lf %lf %d %d %d %d", &x, &y, &z, &ix, &iy, &iz, &nobs), 7)
        << ply[i];
    EXPECT_EQ(ix, static_cast<int>(std::floor(x / voxel_size))) << ply[i];
    EXPECT_EQ(iy, static_cast<int>(std::floor(y / voxel_size))) << ply[i];
    EXPECT_EQ(iz, static_cast<int>(std::floor(z / voxel_size))) << ply[i];
    EXPECT_GE(nobs, 2) << ply[i];
  }

  // map_points.csv: every registered point once, those that left the map first, then the final
  // map (the rows of map.ply, same positions, in the same order), each with the pose estimate of
  // its last moment and the first left observation of its track.
  {
    const std::vector<std::string> mp = lines(tp::readAll(out / "map_points.csv"));
    ASSERT_GE(mp.size(), 1u);
    EXPECT_EQ(mp[0],
              "id,state,host_time,t_imu,x,y,z,observations,tx,ty,tz,qx,qy,qz,qw,birth_t,birth_u,"
              "birth_v");
    EXPECT_EQ(mp.size() - 1, st["map_points"]["registered"].get<std::size_t>());
    std::set<unsigned long long> ids;
    std::size_t finals = 0;
    bool final_seen = false;
    for (std::size_t i = 1; i < mp.size(); ++i) {
      unsigned long long id;
      char state[8];
      double host, t, x, y, z, tx, ty, tz, qx, qy, qz, qw, bt, bu, bv;
      int nobs;
      ASSERT_EQ(
          std::sscanf(mp[i].c_str(),
                      "%llu,%5[a-z],%lf,%lf,%lf,%lf,%lf,%d,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf,%lf",
                      &id, state, &host, &t, &x, &y, &z, &nobs, &tx, &ty, &tz, &qx, &qy, &qz, &qw,
                      &bt, &bu, &bv),
          18)
          << mp[i];
      EXPECT_TRUE(ids.insert(id).second) << mp[i];
      const bool is_final = std::string(state) == "final";
      EXPECT_TRUE(is_final || std::string(state) == "left") << mp[i];
      EXPECT_FALSE(final_seen && !is_final) << "a left point after the final ones: " << mp[i];
      final_seen = final_seen || is_final;
      EXPECT_NEAR(qx * qx + qy * qy + qz * qz + qw * qw, 1.0, 1e-9) << mp[i];
      EXPECT_LE(bt, host) << "born after its registration: " << mp[i];
      EXPECT_LE(host, t + 1e-9) << mp[i];
      EXPECT_GE(t, traj.front().t - 1e-9);
      EXPECT_LE(t, traj.back().t + 1e-9);
      if (is_final) {
        double px, py, pz;
        ASSERT_EQ(std::sscanf(ply[header_end + 1 + finals].c_str(), "%lf %lf %lf", &px, &py, &pz),
                  3);
        EXPECT_EQ(px, x);
        EXPECT_EQ(py, y);
        EXPECT_EQ(pz, z);
        ++finals;
      }
    }
    EXPECT_EQ(finals, n_vertex);
    EXPECT_GT(mp.size() - 1, finals) << "no point left the map: the history rows are unchecked";
  }

  // summary.json: the ATE is esvio_eval's on the same files (se3 and posyaw), to 1e-9.
  for (const char* align : {"se3", "posyaw"}) {
    const fs::path ej = dir / (std::string("eval_") + align + ".json");
    const tp::ToolResult e =
        tp::runTool("esvio_eval",
                    {"--gt", (ds / "groundtruth.txt").string(), "--est",
                     (out / "trajectory.txt").string(), "--align", align, "--json", ej.string()},
                    dir, kTimeout);
    ASSERT_EQ(e.exit_code, 0) << e.err;
    const nlohmann::json ev = readJson(ej);
    const nlohmann::json& a = s["ate"][align];
    EXPECT_NEAR(a["rmse_m"].get<double>(), ev["ate"]["trans_m"]["rmse"].get<double>(), 1e-9)
        << align;
    EXPECT_NEAR(a["gt_path_length_m"].get<double>(), ev["gt_path_length_m"].get<double>(), 1e-9);
    EXPECT_EQ(a["matched"], ev["poses"]["matched"]);
    std::printf("[outputs] ATE %s %.4f m over %.2f m, map %zu points\n", align,
                a["rmse_m"].get<double>(), a["gt_path_length_m"].get<double>(), n_vertex);
    EXPECT_LT(a["rmse_m"].get<double>(), 0.02);  // test_esvio_run.cpp (a)'s bound
  }
  EXPECT_EQ(s["initialisation"]["method"], "groundtruth");
  {
    // The state after the first frame of a ground-truth start: the truth, up to that frame's
    // update and the central difference of the ground truth's 200 Hz samples.
    const nlohmann::json& e = s["initialisation"]["error_vs_ground_truth"];
    ASSERT_TRUE(e.is_object()) << s["initialisation"].dump();
    EXPECT_LT(e["tilt_deg"].get<double>(), 0.1);
    EXPECT_LT(e["velocity_error_m_s"].get<double>(), 0.01);
    EXPECT_NEAR(e["speed_ratio"].get<double>(), 1.0, 0.01);
  }
  EXPECT_EQ(s["faults"]["resets"], 0);
  EXPECT_EQ(s["map"]["enabled"], true);
  // calibration: nothing estimated by default, so the dataset's rig comes back unchanged.
  {
    const core::RigCalibration rig = io::readRigCalibration((ds / "calib.yaml").string());
    const nlohmann::json& c = s["calibration"];
    EXPECT_EQ(c["estimated"]["extrinsics"], false);
    EXPECT_EQ(c["estimated"]["intrinsics"], false);
    EXPECT_EQ(c["estimated"]["time_offset"], false);
    EXPECT_EQ(c["timeshift_cam_imu_s"].get<double>(), rig.timeshift_cam_imu);
    EXPECT_FALSE(c.contains("timeshift_cam_imu_sigma_s"));
    ASSERT_EQ(c["cameras"].size(), 2u);
    for (int i = 0; i < 2; ++i) {
      const auto& cj = c["cameras"][i];
      for (int k = 0; k < 3; ++k)
        EXPECT_EQ(cj["p_CinI"][k].get<double>(), rig.cam[i].T_CtoI.p[k]) << i << " " << k;
      EXPECT_EQ(cj["q_CtoI_wxyz"][0].get<double>(), rig.cam[i].T_CtoI.q.w()) << i;
      for (int k = 0; k < 4; ++k)
        EXPECT_EQ(cj["intrinsics_fx_fy_cx_cy"][k].get<double>(), rig.cam[i].model.intrinsics()[k])
            << i << " " << k;
    }
  }
  EXPECT_GT(s["features"]["left_per_frame"]["mean"].get<double>(), 20.0);
  for (const char* m : {"a_event_processing", "b_tracking", "c_msckf_odometry", "d_voxel_map"})
    for (const char* k : {"mean_ms", "median_ms", "p99_ms"})
      EXPECT_TRUE(s["timing"][m].contains(k)) << m << " " << k;
  EXPECT_NE(r.out.find("ATE se3"), std::string::npos) << r.out;

  // Deterministic: the same run again gives the same bytes, but for the wall-clock timing.
  const fs::path again = dir / "again";
  ASSERT_EQ(runGt(dir, ds, again, map_on).exit_code, 0);
  for (const char* f : {"trajectory.txt", "map.ply"})
    EXPECT_EQ(tp::readAll(again / f), tp::readAll(out / f)) << f;
  EXPECT_EQ(withoutTiming(readJson(again / "summary.json")).dump(), withoutTiming(s).dump());
  EXPECT_EQ(lines(tp::readAll(again / "timing.csv")).size(), rows.size());

  // --out FILE.tum (and .txt): the trajectory alone, as before.
  const fs::path tum = dir / "alone.tum";
  ASSERT_EQ(runGt(dir, ds, tum, map_on).exit_code, 0);
  EXPECT_EQ(tp::readAll(tum), tp::readAll(out / "trajectory.txt"));

  // Map points off: map.ply is empty but valid, the summary says so.
  const fs::path off = dir / "off";
  ASSERT_EQ(runGt(dir, ds, off, {"--init", "groundtruth"}).exit_code, 0);
  const std::string ply_off = tp::readAll(off / "map.ply");
  EXPECT_NE(ply_off.find("element vertex 0\n"), std::string::npos) << ply_off;
  EXPECT_EQ(ply_off.substr(ply_off.size() - 11), "end_header\n");
  EXPECT_EQ(readJson(off / "summary.json")["map"]["size"], 0);
  // No temporary left behind.
  for (const fs::path& d : {out, again, off})
    for (const auto& e : fs::directory_iterator(d))
      EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

// The exit status: 0 complete (above), 3 complete with faults, 1 failed. A 0.5 s IMU gap with
// ground-truth init: the filter resets and starts again, exit 3. The same gap near the end with
// auto init: no time to initialise again, the run ended on the fault, exit 1, outputs written
// with the trajectory up to the gap. A malformed imu.csv: exit 1, nothing written.
// With the time offset estimated online, summary.json carries the estimate and its standard
// deviation. The room's clocks agree (timeshift 0), so the estimate must be within 3 sigma of 0
// (plus 0.5 ms of pixel-noise bias) and the sigma far below the 10 ms prior.
TEST(EsvioRunOutputs, SummaryReportsTheEstimatedTimeOffsetAndItsSigma) {
  const auto dir = test::scratchDir();
  const fs::path ds = gtRoom(dir, 3.0);
  ASSERT_FALSE(ds.empty());
  const fs::path out = dir / "run";
  const tp::ToolResult r =
      runGt(dir, ds, out, {"--init", "groundtruth", "--set", "msckf.state.calib_time_offset=true"});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json c = readJson(out / "summary.json")["calibration"];
  EXPECT_EQ(c["estimated"]["time_offset"], true);
  EXPECT_EQ(c["estimated"]["extrinsics"], false);
  ASSERT_TRUE(c.contains("timeshift_cam_imu_sigma_s"));
  const double dt = c["timeshift_cam_imu_s"].get<double>();
  const double sigma = c["timeshift_cam_imu_sigma_s"][0].get<double>();
  std::printf("[outputs] time offset %.6f s, sigma %.6f s\n", dt, sigma);
  EXPECT_GT(sigma, 0.0);
  EXPECT_LT(sigma, 0.002);
  EXPECT_LT(std::abs(dt), 3.0 * sigma + 5e-4);
}

TEST(EsvioRunOutputs, ExitStatusSaysCompleteWithFaultsOrFailed) {
  const auto dir = test::scratchDir();
  const fs::path ds = gtRoom(dir, 3.0);
  ASSERT_FALSE(ds.empty());

  const fs::path gap = withImuGap(ds, dir / "gap", 1.5, 2.0);
  const fs::path out3 = dir / "faulted";
  const tp::ToolResult r3 = runGt(dir, gap, out3, {"--init", "groundtruth"});
  EXPECT_EQ(r3.exit_code, 3) << r3.err;
  const nlohmann::json s3 = readJson(out3 / "summary.json");
  EXPECT_EQ(s3["status"], "complete_with_faults");
  EXPECT_EQ(s3["exit_code"], 3);
  // With ground-truth init every frame inside the gap is started from the ground truth again
  // and cannot be propagated to: one reset per such frame (measured: 14, the 30 Hz frames in
  // the 0.5 s), every one an IMU gap.
  const int gaps = s3["faults"]["imu_gaps"].get<int>();
  EXPECT_GE(gaps, 1);
  EXPECT_LE(gaps, 16);
  EXPECT_EQ(s3["faults"]["resets"], gaps);
  EXPECT_EQ(s3["faults"]["input_warnings"].size(), 1u);
  ASSERT_EQ(s3["faults"]["log"].size(), static_cast<std::size_t>(gaps));
  for (const auto& l : s3["faults"]["log"])
    EXPECT_NE(l.get<std::string>().find("IMU gap of 0.5"), std::string::npos) << l;
  // Two lines: the input warning, the resets.
  const std::vector<std::string> err3 = lines(r3.err);
  ASSERT_EQ(err3.size(), 2u) << r3.err;
  EXPECT_NE(err3[0].find("imu.csv: 1 gap(s)"), std::string::npos) << r3.err;
  EXPECT_NE(err3[1].find("the filter reset " + std::to_string(gaps) + " time(s)"),
            std::string::npos)
      << r3.err;
  EXPECT_GT(io::readTrajectory((out3 / "trajectory.txt").string()).size(), 60u);

  // Auto init (a 1 s dynamic window, as test_esvio_run.cpp) and the gap 0.3 s before the end.
  const std::string cfg = test::writeFile(
      dir, "init.yaml", "msckf: {initializer: {dynamic: {window: 1.0, min_span: 0.8}}}\n");
  const fs::path late = withImuGap(ds, dir / "late_gap", 2.2, 2.7);
  const fs::path out1 = dir / "failed";
  const tp::ToolResult r1 = runGt(dir, late, out1, {"--init", "auto", "--config", cfg});
  EXPECT_EQ(r1.exit_code, 1) << r1.err;
  const nlohmann::json s1 = readJson(out1 / "summary.json");
  EXPECT_EQ(s1["status"], "failed");
  EXPECT_EQ(s1["initialisation"]["initialized_at_end"], false);
  const std::vector<std::string> err1 = lines(r1.err);
  ASSERT_FALSE(err1.empty());
  EXPECT_EQ(err1.back().rfind("esvio_run: error: the run ended on a fault", 0), 0u) << r1.err;
  EXPECT_NE(err1.back().find("IMU gap of 0.5"), std::string::npos) << r1.err;
  const core::Trajectory kept = io::readTrajectory((out1 / "trajectory.txt").string());
  ASSERT_FALSE(kept.empty());
  const double t0 = io::readTrajectory((ds / "groundtruth.txt").string()).front().t;
  EXPECT_LT(kept.back().t, t0 + 2.2 + 1e-6);  // nothing after the gap

  // Failing input: one line, exit 1, no folder.
  const fs::path bad = withImuGap(ds, dir / "bad", 10.0, 10.0);
  std::ofstream(bad / "imu.csv", std::ios::app) << "1x,0,0,0,0,0,9.81\n";
  const fs::path out_bad = dir / "bad_out";
  const tp::ToolResult rb = runGt(dir, bad, out_bad, {"--init", "groundtruth"});
  EXPECT_EQ(rb.exit_code, 1);
  EXPECT_EQ(tp::countLines(rb.err), 1) << rb.err;
  EXPECT_NE(rb.err.find("imu.csv"), std::string::npos) << rb.err;
  EXPECT_FALSE(fs::exists(out_bad));
  // --out naming an existing file that is no trajectory file: one line, before any work.
  const std::string file = test::writeFile(dir, "a_file", "x\n");
  const tp::ToolResult rf = runGt(dir, ds, file, {"--init", "groundtruth"});
  EXPECT_EQ(rf.exit_code, 1);
  EXPECT_NE(rf.err.find("exists and is not a folder"), std::string::npos) << rf.err;
  EXPECT_EQ(tp::readAll(file), "x\n");
}

// The two run-time faults the filter's numbers do not show, end to end: 1.2 s without a feature
// frame (the gt tracks cut out) and a pose jump beyond the motion bound (the bound set below the
// hand-held speed). Each is counted, worded on stderr and in summary.json, and the filter starts
// again (ground-truth init), so the run completes with faults: exit 3.
TEST(EsvioRunOutputs, NoFeaturesAndPoseJumpsAreCountedFaults) {
  const auto dir = test::scratchDir();
  const fs::path ds = gtRoom(dir, 3.0);
  ASSERT_FALSE(ds.empty());
  const double t0 = io::readTrajectory((ds / "groundtruth.txt").string()).front().t;

  // gt_features.csv without the frames in (t0 + 1.0, t0 + 2.2).
  const fs::path blind = withImuGap(ds, dir / "blind", 10.0, 10.0);
  {
    const std::vector<std::string> csv = lines(tp::readAll(ds / "gt_features.csv"));
    std::string kept = csv[0] + "\n";
    for (std::size_t i = 1; i < csv.size(); ++i) {
      const double t = std::stod(csv[i].substr(0, csv[i].find(',')));
      if (!(t > t0 + 1.0 && t < t0 + 2.2)) kept += csv[i] + "\n";
    }
    std::ofstream(blind / "gt_features.csv") << kept;
  }
  const fs::path out_blind = dir / "blind_out";
  // The bound at 1 s (the default, 2 s, would ride the 1.2 s out on the IMU).
  const std::string blind_cfg = test::writeFile(
      dir, "featureless.yaml", "msckf:\n  faults:\n    max_featureless_time: 1.0\n");
  const tp::ToolResult rb =
      runGt(dir, blind, out_blind, {"--init", "groundtruth", "--config", blind_cfg});
  EXPECT_EQ(rb.exit_code, 3) << rb.err;
  EXPECT_EQ(tp::countLines(rb.err), 1) << rb.err;
  EXPECT_NE(rb.err.find("no features 1) and initialised again; last: "), std::string::npos)
      << rb.err;
  EXPECT_NE(rb.err.find("no features for 1.2"), std::string::npos) << rb.err;
  const nlohmann::json sb = readJson(out_blind / "summary.json");
  EXPECT_EQ(sb["faults"]["featureless"], 1);
  EXPECT_EQ(sb["faults"]["resets"], 1);
  EXPECT_EQ(sb["status"], "complete_with_faults");

  // A motion bound of 1.3 m/s inside the hand-held speed range (0.93-1.44 m/s on this room):
  // the filter is reset whenever it moves faster, and started again from the ground truth.
  const std::string cfg = test::writeFile(dir, "slow.yaml", "msckf: {faults: {max_speed: 1.3}}\n");
  const fs::path out_jump = dir / "jump_out";
  const tp::ToolResult rj = runGt(dir, ds, out_jump, {"--init", "groundtruth", "--config", cfg});
  // 3: the last frames are slower than the bound (1 if the run ended on a jump); measured 33
  // jumps, 58 poses of 91 frames.
  EXPECT_EQ(rj.exit_code, 3) << rj.err;
  const nlohmann::json sj = readJson(out_jump / "summary.json");
  EXPECT_GT(sj["faults"]["pose_jumps"].get<int>(), 0);
  EXPECT_EQ(sj["faults"]["pose_jumps"], sj["faults"]["divergences"]);
  EXPECT_NE(sj["faults"]["log"][0].get<std::string>().find("pose jump: velocity"),
            std::string::npos)
      << sj["faults"]["log"][0];
  EXPECT_EQ(tp::countLines(rj.err), 1) << rj.err;
  EXPECT_NE(rj.err.find("pose jump"), std::string::npos) << rj.err;
  // An out-of-range bound is refused in one line.
  const std::string bad = test::writeFile(dir, "bad.yaml", "msckf: {faults: {max_speed: -1}}\n");
  const tp::ToolResult rr = runGt(dir, ds, dir / "x.tum", {"--config", bad});
  EXPECT_EQ(rr.exit_code, 1);
  EXPECT_NE(rr.err.find("msckf.faults.max_speed: must be in"), std::string::npos) << rr.err;
}

// The events path in the folder: (a) and (b) are measured per frame, events per second and the
// feature counts are in the summary; auto init on a 1.5 s room (the output folder given with a
// trailing slash).
TEST(EsvioRunOutputs, EventsRunFillsTheFrontEndColumnsAndRates) {
  const auto dir = test::scratchDir();
  tp::SimSpec spec;
  spec.duration = 1.5;
  spec.gt_rate = 0.0;
  const fs::path ds = tp::simulateRoom(dir, spec);
  ASSERT_FALSE(ds.empty());
  const std::string cfg = test::writeFile(
      dir, "init.yaml", "msckf: {initializer: {dynamic: {window: 1.0, min_span: 0.8}}}\n");
  const fs::path out = dir / "run";
  const tp::ToolResult r = tp::runTool("esvio_run",
                                       {"--dataset", ds.string(), "--out", out.string() + "/",
                                        "--init", "auto", "--config", cfg, "--quiet"},
                                       dir, kTimeout);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json s = readJson(out / "summary.json");
  const std::vector<std::string> rows = lines(tp::readAll(out / "timing.csv"));
  EXPECT_EQ(rows.size(), s["frames"]["total"].get<std::size_t>() + 1);
  // 30 Hz frames from one period after the first event t0 to the last event: t0 + k / 30 for
  // k = 1..44.
  EXPECT_EQ(s["frames"]["total"], 44);
  double a_sum = 0.0, b_sum = 0.0;
  for (std::size_t i = 1; i < rows.size(); ++i) {
    double t, a, b;
    ASSERT_EQ(std::sscanf(rows[i].c_str(), "%lf,%lf,%lf", &t, &a, &b), 3);
    a_sum += a;
    b_sum += b;
  }
  EXPECT_GT(a_sum, 0.0);
  EXPECT_GT(b_sum, 0.0);
  EXPECT_GT(s["events"]["per_second"].get<double>(), 1e5);
  const double events = s["events"]["left"].get<double>() + s["events"]["right"].get<double>();
  EXPECT_NEAR(s["events"]["per_second"].get<double>() * s["data_duration_s"].get<double>(), events,
              1e-6 * events);
  EXPECT_EQ(s["initialisation"]["method"], "dynamic");
  {
    // The dynamic initialiser's state against the truth, within a few times what it measures on
    // the 10 s event datasets of estimator/pipeline/README.md (0.2-0.8 deg, 3-8 cm/s).
    const nlohmann::json& e = s["initialisation"]["error_vs_ground_truth"];
    ASSERT_TRUE(e.is_object()) << s["initialisation"].dump();
    std::printf("[events] initial tilt error %.3f deg, velocity error %.3f m/s\n",
                e["tilt_deg"].get<double>(), e["velocity_error_m_s"].get<double>());
    EXPECT_LT(e["tilt_deg"].get<double>(), 3.0);
    EXPECT_LT(e["velocity_error_m_s"].get<double>(), 0.3);
  }
  EXPECT_GT(s["features"]["stereo_per_frame"]["mean"].get<double>(), 5.0);
  EXPECT_TRUE(s["ate"]["posyaw"].contains("rmse_m")) << s["ate"].dump();
  std::printf("[events] ATE posyaw %.4f m, %.3g events/s, init %.2f s\n",
              s["ate"]["posyaw"]["rmse_m"].get<double>(), s["events"]["per_second"].get<double>(),
              s["initialisation"]["delay_s"].get<double>());
  EXPECT_LT(s["ate"]["posyaw"]["rmse_m"].get<double>(), 0.1);  // as (b) with auto init
}
