#include "tools/esvio_run/run_outputs.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>

#include "estimator/core/order_statistics.h"
#include "estimator/eval/evaluator.h"
#include "estimator/io/text_parse.h"
#include "estimator/pipeline/ground_truth_init.h"

namespace esvio::tools::run {

double mean(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

double median(const std::vector<double>& v) { return v.empty() ? 0.0 : core::median(v); }

double percentile(const std::vector<double>& v, double q) {
  return v.empty() ? 0.0 : core::quantileLinear(v, q);
}

nlohmann::json timingJson(const std::vector<double>& ms, double total_s) {
  return {{"mean_ms", mean(ms)},
          {"median_ms", median(ms)},
          {"p90_ms", percentile(ms, 0.9)},
          {"p99_ms", percentile(ms, 0.99)},
          {"max_ms", ms.empty() ? 0.0 : *std::max_element(ms.begin(), ms.end())},
          {"total_s", total_s},
          {"n", ms.size()}};
}

std::string timingCsv(const pipeline::ModuleTiming& tm) {
  std::string out =
      "t,a_event_processing_ms,b_tracking_ms,c_msckf_odometry_ms,d_voxel_map_ms,total_ms,pose\n";
  char line[192];
  for (const pipeline::ModuleTiming::Frame& f : tm.frames) {
    const double total = f.events_ms + f.tracking_ms + f.filter_ms + f.voxel_ms;
    std::snprintf(line, sizeof line, "%.9f,%.4f,%.4f,%.4f,%.4f,%.4f,%d\n", f.t, f.events_ms,
                  f.tracking_ms, f.filter_ms, f.voxel_ms, total, f.pose ? 1 : 0);
    out += line;
  }
  return out;
}

std::string mapPly(const voxelmap::VoxelMap* map) {
  const std::size_t n = map ? map->size() : 0;
  char line[256];
  std::string out = "ply\nformat ascii 1.0\n";
  out += "comment Voxel-ESVIO map points at the end of the run (esvio_run), global frame G, m\n";
  if (map) {
    std::snprintf(line, sizeof line, "comment voxel_size %.9g\n", map->voxelSize());
    out += line;
  } else {
    out += "comment map points off (msckf.map_points.enabled false): no map\n";
  }
  std::snprintf(line, sizeof line, "element vertex %zu\n", n);
  out += line;
  out +=
      "property double x\nproperty double y\nproperty double z\n"
      "property int ix\nproperty int iy\nproperty int iz\n"
      "property int observations\nend_header\n";
  if (!map) return out;
  map->forEachPoint([&](const voxelmap::MapPoint& p) {
    // %.17g: the positions read back bit for bit.
    std::snprintf(line, sizeof line, "%.17g %.17g %.17g %d %d %d %d\n", p.p_FinG.x(), p.p_FinG.y(),
                  p.p_FinG.z(), p.voxel.x, p.voxel.y, p.voxel.z, p.observations);
    out += line;
  });
  return out;
}

void TrackBirths::add(const std::vector<msckf::FeatureObservation>& obs) {
  for (const msckf::FeatureObservation& o : obs)
    if (o.cam == 0) births.try_emplace(o.id, TrackBirth{o.t, o.uv});
}

std::string mapPointsCsv(const msckf::MapPointSystem& maps, const core::StampedPose& end,
                         const TrackBirths& births) {
  std::string out =
      "id,state,host_time,t_imu,x,y,z,observations,tx,ty,tz,qx,qy,qz,qw,birth_t,birth_u,"
      "birth_v\n";
  char line[640];
  auto row = [&](uint64_t id, const char* state, double host_time, double t_imu,
                 const core::Vec3& p, int observations, const core::Pose& T) {
    const core::Quat& q = T.q;
    int n =
        std::snprintf(line, sizeof line,
                      "%llu,%s,%.17g,%.17g,%.17g,%.17g,%.17g,%d,%.17g,%.17g,%.17g,%.17g,%.17g,"
                      "%.17g,%.17g,",
                      static_cast<unsigned long long>(id), state, host_time, t_imu, p.x(), p.y(),
                      p.z(), observations, T.p.x(), T.p.y(), T.p.z(), q.x(), q.y(), q.z(), q.w());
    const auto b = births.births.find(id);
    if (b != births.births.end())
      std::snprintf(line + n, sizeof line - n, "%.17g,%.17g,%.17g\n", b->second.t_cam,
                    b->second.uv.x(), b->second.uv.y());
    else
      std::snprintf(line + n, sizeof line - n, ",,\n");
    out += line;
  };
  for (const msckf::RetiredPoint& r : maps.history())
    row(r.id, "left", r.host_time, r.t_imu, r.p_FinG, r.observations, r.T_ItoG);
  maps.map().forEachPoint([&](const voxelmap::MapPoint& m) {
    row(m.id, "final", m.host_time, end.t, m.p_FinG, m.observations, end.T);
  });
  return out;
}

std::map<uint64_t, core::Vec3> readGtPointsCsv(const std::string& path) {
  io::LineReader r(path);
  std::map<uint64_t, core::Vec3> out;
  std::string_view line;
  std::vector<std::string_view> f;
  bool header = false;
  while (r.next(&line)) {
    if (io::isBlankOrComment(line)) continue;
    if (!header) {
      if (io::trim(line) != "id,x,y,z") r.fail("expected the header 'id,x,y,z'");
      header = true;
      continue;
    }
    io::splitFields(line, ',', &f);
    io::expectFieldCount(r, f, {"id", "x", "y", "z"});
    const int64_t id = io::fieldInt(r, f, 0, "id");
    if (id < 0) r.fail("column 1 (id): must be >= 0");
    const core::Vec3 p(io::fieldDouble(r, f, 1, "x"), io::fieldDouble(r, f, 2, "y"),
                       io::fieldDouble(r, f, 3, "z"));
    if (!out.emplace(static_cast<uint64_t>(id), p).second) r.fail("id given twice");
  }
  if (!header) r.fail("empty file: expected the header 'id,x,y,z'");
  return out;
}

nlohmann::json gtPointPurityJson(const msckf::MapPointSystem& maps, const core::StampedPose& end,
                                 const core::Trajectory& gt,
                                 const std::map<uint64_t, core::Vec3>& truth, double abs_m,
                                 double rel) {
  std::vector<double> err;
  int64_t points = 0, within = 0;
  auto judge = [&](uint64_t id, double t, const core::Vec3& p_G, const core::Pose& T_ItoG) {
    ++points;
    const auto it = truth.find(id);
    core::Pose T_ItoW;
    if (it == truth.end() || !core::interpolateAt(gt, t, &T_ItoW)) return;
    const core::Vec3 p_I_true = T_ItoW.inverse() * it->second;
    const double e = (T_ItoG.inverse() * p_G - p_I_true).norm();
    err.push_back(e);
    within += e <= std::max(abs_m, rel * p_I_true.norm()) ? 1 : 0;
  };
  for (const msckf::RetiredPoint& r : maps.history()) judge(r.id, r.t_imu, r.p_FinG, r.T_ItoG);
  maps.map().forEachPoint(
      [&](const voxelmap::MapPoint& m) { judge(m.id, end.t, m.p_FinG, end.T); });
  nlohmann::json j = {{"points", points},
                      {"evaluated", err.size()},
                      {"within", within},
                      {"abs_m", abs_m},
                      {"rel", rel}};
  if (!err.empty()) {
    j["purity"] = static_cast<double>(within) / static_cast<double>(err.size());
    j["error_median_m"] = core::median(err);
    j["error_p90_m"] = core::quantileLinear(err, 0.9);
  }
  return j;
}

const char* toString(Outcome o) {
  switch (o) {
    case Outcome::kComplete:
      return "complete";
    case Outcome::kFailed:
      return "failed";
    case Outcome::kCompleteWithFaults:
      return "complete_with_faults";
  }
  return "?";
}

Status runStatus(const pipeline::InputFaults& input, const msckf::MsckfStats& f,
                 bool initialized_at_end, const std::vector<std::string>& run_faults) {
  char counts[160];
  std::snprintf(
      counts, sizeof counts,
      "%llu reset(s): IMU gaps %llu, divergences %llu (pose jumps %llu), no features "
      "%llu",
      static_cast<unsigned long long>(f.resets), static_cast<unsigned long long>(f.imu_gaps),
      static_cast<unsigned long long>(f.divergences), static_cast<unsigned long long>(f.pose_jumps),
      static_cast<unsigned long long>(f.featureless));
  if (f.resets > 0 && !initialized_at_end)
    return {Outcome::kFailed, std::string("the run ended on a fault (") + counts +
                                  "; the filter did not initialise again before the data "
                                  "ended); last: " +
                                  f.last_fault};
  if (f.resets > 0 || input.any() || !run_faults.empty()) {
    std::string why;
    if (input.any()) why = std::to_string(input.warnings.size()) + " input-fault warning(s)";
    if (!run_faults.empty())
      why += (why.empty() ? "" : ", ") + std::to_string(run_faults.size()) +
             " run-time sensor fault warning(s)";
    if (f.resets > 0)
      why += (why.empty() ? "" : ", ") + std::string(counts) + "; last: " + f.last_fault;
    return {Outcome::kCompleteWithFaults, why};
  }
  return {};
}

nlohmann::json initErrorJson(const core::Trajectory& gt, const msckf::ImuState& s) {
  // The initial state against the truth at its time, in quantities the gauge (yaw, position)
  // leaves alone: the tilt (angle between the estimated and the true gravity direction seen
  // from the IMU) and the velocity in the IMU frame. The truth is what a ground-truth start
  // would use (pipeline::GroundTruthInitializer: interpolated pose, central difference).
  if (gt.size() < 2) return nullptr;
  msckf::ImuState truth;
  msckf::Mat15 P0;
  if (!pipeline::GroundTruthInitializer(gt, {}, {}).stateAt(s.t, &truth, &P0)) return nullptr;
  const core::Mat3 R_true = truth.R_ItoG(), R_est = s.R_ItoG();
  const core::Vec3 g_true = R_true.transpose() * core::Vec3::UnitZ();
  const core::Vec3 g_est = R_est.transpose() * core::Vec3::UnitZ();
  const double tilt = std::atan2(g_true.cross(g_est).norm(), g_true.dot(g_est));
  const core::Vec3 vb_true = R_true.transpose() * truth.v_IinG;
  const core::Vec3 vb_est = R_est.transpose() * s.v_IinG;
  const double speed = truth.v_IinG.norm();
  nlohmann::json j = {{"t", s.t},
                      {"tilt_deg", tilt * 180.0 / M_PI},
                      {"velocity_error_m_s", (vb_est - vb_true).norm()},
                      {"speed_true_m_s", speed},
                      {"speed_ratio", nullptr},
                      {"bg_estimate_rad_s", {s.bg.x(), s.bg.y(), s.bg.z()}},
                      {"ba_estimate_m_s2", {s.ba.x(), s.ba.y(), s.ba.z()}}};
  if (speed > 1e-3) j["speed_ratio"] = s.v_IinG.norm() / speed;
  return j;
}

nlohmann::json ateJson(const core::Trajectory& gt, const core::Trajectory& est) {
  nlohmann::json j = nlohmann::json::object();
  for (const eval::AlignMethod m : {eval::AlignMethod::kSe3, eval::AlignMethod::kPosYaw}) {
    const std::string name = eval::toString(m);
    eval::EvalOptions opt;  // esvio_eval's defaults
    opt.align = m;
    opt.auto_segments = true;
    try {
      const eval::EvalResult r = eval::evaluate(gt, est, opt);
      const double path = r.gt_path_length_m;
      j[name] = {{"rmse_m", r.ate.trans.rmse},
                 {"mean_m", r.ate.trans.mean},
                 {"median_m", r.ate.trans.median},
                 {"max_m", r.ate.trans.max},
                 {"rot_rmse_deg", r.ate.rot.rmse},
                 {"percent_of_path", path > 0 ? 100.0 * r.ate.trans.rmse / path : 0.0},
                 {"gt_path_length_m", path},
                 {"matched", r.association.size()}};
    } catch (const std::exception& e) {  // EvalError: no overlap, too few matches, degenerate
      j[name] = {{"error", e.what()}};
    }
  }
  return j;
}

void FeatureCounts::add(const std::vector<msckf::FeatureObservation>& obs) {
  std::set<uint64_t> l, r;
  for (const msckf::FeatureObservation& o : obs) (o.cam == 0 ? l : r).insert(o.id);
  std::size_t both = 0;
  for (uint64_t id : l) both += r.count(id);
  left.push_back(static_cast<double>(l.size()));
  stereo.push_back(static_cast<double>(both));
}

namespace {

nlohmann::json countJson(const std::vector<double>& v) {
  return {{"mean", mean(v)},
          {"median", median(v)},
          {"min", v.empty() ? 0.0 : *std::min_element(v.begin(), v.end())},
          {"max", v.empty() ? 0.0 : *std::max_element(v.begin(), v.end())}};
}

}  // namespace

nlohmann::json msckfJson(const msckf::MsckfStats& fs) {
  return {{"imu_accepted", fs.imu_accepted},
          {"imu_rejected", fs.imu_rejected},
          {"frames_processed", fs.frames_processed},
          {"frames_before_init", fs.frames_before_init},
          {"frames_dropped", fs.frames_dropped},
          {"obs_dropped_invalid", fs.obs_dropped_invalid},
          {"keyframes", fs.keyframes},
          {"updates", fs.updates},
          {"features_used", fs.features_used},
          {"features_rejected_chi2", fs.features_rejected_chi2},
          {"features_rejected_triangulation", fs.features_rejected_triangulation},
          {"imu_gaps", fs.imu_gaps},
          {"divergences", fs.divergences},
          {"pose_jumps", fs.pose_jumps},
          {"featureless", fs.featureless},
          {"frames_imu_only", fs.frames_imu_only},
          {"imu_only_max_s", fs.imu_only_max_s},
          {"resets", fs.resets},
          {"last_fault", fs.last_fault},
          {"fault_log", fs.fault_log}};
}

nlohmann::json inputFaultsJson(const pipeline::InputFaults& in) {
  return {{"imu_samples", in.imu_samples},
          {"imu_median_interval_s", in.imu_median_interval_s},
          {"imu_gap_bound_s", in.imu_gap_bound_s},
          {"imu_gaps", in.imu_gaps},
          {"imu_gap_max_s", in.imu_gap_max_s},
          {"imu_missing_start_s", in.imu_missing_start_s},
          {"imu_missing_end_s", in.imu_missing_end_s},
          {"camera_without_events", in.camera_without_events},
          {"camera_missing_s", in.camera_missing_s},
          {"warnings", in.warnings}};
}

nlohmann::json runFaultsJson(const pipeline::OdometryStats& st,
                             const std::vector<std::string>& warnings) {
  auto pair = [](const auto& v) { return nlohmann::json({v[0], v[1]}); };
  return {{"imu_duplicates", st.imu_duplicates},
          {"imu_out_of_order", st.imu_out_of_order},
          {"imu_non_finite", st.imu_non_finite},
          {"event_cap", pair(st.event_cap)},
          {"frames_capped", pair(st.frames_capped)},
          {"events_dropped", pair(st.events_dropped)},
          {"events_max_per_frame", pair(st.events_max_per_frame)},
          {"dark_frames", pair(st.dark_frames)},
          {"dark_stretches", pair(st.dark_stretches)},
          {"dark_longest_s", pair(st.dark_longest_s)},
          {"frames_one_camera", pair(st.frames_one_camera)},
          {"frames_no_features", st.frames_no_features},
          {"frames_deferred", st.frames_deferred},
          {"events_absorbed", st.events_absorbed},
          {"warnings", warnings}};
}

nlohmann::json faultsJson(const nlohmann::json& msckf, const nlohmann::json& input,
                          const nlohmann::json& run) {
  // Counters of both cameras, summed.
  auto sum = [&](std::initializer_list<const char*> keys) {
    uint64_t s = 0;
    for (const char* k : keys) {
      const nlohmann::json& v = run.at(k);
      if (v.is_array())
        for (const nlohmann::json& x : v) s += x.get<uint64_t>();
      else
        s += v.get<uint64_t>();
    }
    return s;
  };
  nlohmann::json j = {{"input_warnings", input.at("warnings")}, {"log", msckf.at("fault_log")}};
  for (const char* k :
       {"imu_gaps", "divergences", "pose_jumps", "featureless", "resets", "imu_rejected",
        "frames_dropped", "obs_dropped_invalid", "frames_imu_only", "imu_only_max_s"})
    j[k] = msckf.at(k);
  // Sensor faults handled during the run (Odometry): --stats' run_faults, summed over the cameras.
  j["run_warnings"] = run.at("warnings");
  j["imu_dropped"] = sum({"imu_duplicates", "imu_out_of_order", "imu_non_finite"});
  for (const char* k : {"frames_capped", "events_dropped", "dark_frames", "frames_deferred"})
    j[k] = sum({k});
  return j;
}

namespace {
/// The rig as the filter ended (estimated or fixed), which parts were estimated online, and the
/// standard deviation of each estimated part (square root of P's diagonal; rotations in rad).
nlohmann::json calibrationJson(const msckf::State& x, bool initialized) {
  const msckf::StateOptions& o = x.options();
  auto sigma = [&](const msckf::Block& b) {
    std::vector<double> v;
    if (!initialized || !b.active()) return v;
    for (int k = 0; k < b.dim; ++k)
      v.push_back(std::sqrt(std::max(0.0, x.P(b.offset + k, b.offset + k))));
    return v;
  };
  nlohmann::json j;
  j["estimated"] = {{"extrinsics", o.calib_extrinsics},
                    {"intrinsics", o.calib_intrinsics},
                    {"time_offset", o.calib_time_offset}};
  j["timeshift_cam_imu_s"] = x.dt_cam_imu;
  if (o.calib_time_offset) j["timeshift_cam_imu_sigma_s"] = sigma(x.time_offset);
  nlohmann::json cams = nlohmann::json::array();
  for (int i = 0; i < 2; ++i) {
    const msckf::CameraState& c = x.cam[i];
    const core::Quat q = c.T_CtoI.q;
    nlohmann::json cj = {{"p_CinI", {c.T_CtoI.p.x(), c.T_CtoI.p.y(), c.T_CtoI.p.z()}},
                         {"q_CtoI_wxyz", {q.w(), q.x(), q.y(), q.z()}},
                         {"intrinsics_fx_fy_cx_cy",
                          {c.model.intrinsics()[0], c.model.intrinsics()[1],
                           c.model.intrinsics()[2], c.model.intrinsics()[3]}},
                         {"distortion",
                          {c.model.distortion()[0], c.model.distortion()[1],
                           c.model.distortion()[2], c.model.distortion()[3]}}};
    if (o.calib_extrinsics) cj["extrinsics_sigma_rot_rad_pos_m"] = sigma(c.extrinsics);
    if (o.calib_intrinsics) cj["intrinsics_sigma"] = sigma(c.intrinsics);
    cams.push_back(cj);
  }
  j["cameras"] = cams;
  return j;
}
}  // namespace

nlohmann::json summaryJson(const SummaryInputs& in) {
  const pipeline::Odometry& odo = *in.odometry;
  const pipeline::PipelineOptions& opt = *in.options;
  const pipeline::OdometryStats& st = odo.stats();
  const msckf::MsckfStats& fs = odo.filter().stats();
  const pipeline::ModuleTiming& tm = odo.timing();
  const core::Trajectory& traj = odo.trajectory();
  const double data_s = st.have_data ? st.t_last - st.t_first : 0.0;

  nlohmann::json j;
  j["tool"] = "esvio_run";
  j["dataset"] = in.dataset;
  j["status"] = toString(in.status.outcome);
  j["exit_code"] = static_cast<int>(in.status.outcome);
  j["status_reason"] = in.status.reason;
  j["features_source"] = pipeline::toString(opt.features);
  j["data_duration_s"] = data_s;
  j["frames"] = {{"total", st.frames},
                 {"to_filter", st.frames_to_filter},
                 {"filtered", st.frames_filtered},
                 {"before_init", st.frames_before_init},
                 {"poses", traj.size()}};
  const double ev = static_cast<double>(st.events[0] + st.events[1]);
  j["events"] = {{"left", st.events[0]},
                 {"right", st.events[1]},
                 {"per_second", data_s > 0 ? ev / data_s : 0.0},
                 {"per_second_per_camera", data_s > 0 ? ev / data_s / 2.0 : 0.0}};
  j["imu_samples"] = st.imu_samples;
  j["features"] = {{"left_per_frame", countJson(in.features->left)},
                   {"stereo_per_frame", countJson(in.features->stereo)},
                   {"observations", st.observations},
                   {"used", fs.features_used},
                   {"rejected_chi2", fs.features_rejected_chi2},
                   {"rejected_triangulation", fs.features_rejected_triangulation},
                   {"updates", fs.updates},
                   {"keyframes", fs.keyframes}};
  const msckf::MapPointSystem* maps = odo.filter().mapPoints();
  nlohmann::json map = {{"enabled", maps != nullptr},
                        {"size", maps ? maps->map().size() : 0},
                        {"voxels", maps ? maps->map().numVoxels() : 0}};
  if (maps) {
    const msckf::MapPointStats& ms = maps->stats();
    map["registered"] = ms.registered;
    map["points_used"] = ms.points_used;
    map["points_rejected_chi2"] = ms.points_rejected_chi2;
    map["voxel_size_m"] = maps->map().voxelSize();
    map["selection"] = msckf::toString(opt.msckf.map_points.selection.mode);
    map["management"] = opt.msckf.map_points.management.enabled ? "voxel_aware" : "none";
  }
  j["map"] = map;
  j["calibration"] = calibrationJson(odo.filter().state(), odo.filter().initialized());
  j["initialisation"] = {{"mode", pipeline::toString(opt.init)},
                         {"initialized", st.initialized},
                         {"method", opt.init == pipeline::InitMode::kGroundTruth
                                        ? std::string("groundtruth")
                                        : std::string(msckf::toString(fs.init_method))},
                         {"t_init", st.t_init},
                         {"delay_s", st.initialized ? st.t_init - st.t_first : 0.0},
                         {"initialized_at_end", odo.filter().initialized()}};
  const pipeline::InputFaults& input = in.runner->inputFaults();
  j["faults"] =
      faultsJson(msckfJson(fs), inputFaultsJson(input), runFaultsJson(st, odo.faultWarnings()));
  if (in.groundtruth && !in.groundtruth->empty() && st.initialized)
    j["initialisation"]["error_vs_ground_truth"] = initErrorJson(*in.groundtruth, st.imu_at_init);
  if (in.groundtruth && !in.groundtruth->empty() && !traj.empty()) {
    j["ate"] = ateJson(*in.groundtruth, traj);
  } else {
    j["ate"] = nullptr;
    j["ate_note"] = in.groundtruth_note.empty() ? "no ground truth" : in.groundtruth_note;
  }
  std::vector<double> total_ms;
  double total_s = 0.0;
  for (const pipeline::ModuleTiming::Frame& f : tm.frames) {
    total_ms.push_back(f.events_ms + f.tracking_ms + f.filter_ms + f.voxel_ms);
    total_s += 1e-3 * total_ms.back();
  }
  // The only wall-clock values of the file.
  j["timing"] = {{"a_event_processing", timingJson(tm.events_ms, tm.events_total_s)},
                 {"b_tracking", timingJson(tm.tracking_ms, tm.tracking_total_s)},
                 {"c_msckf_odometry", timingJson(tm.filter_ms, tm.filter_total_s)},
                 {"d_voxel_map", timingJson(tm.voxel_ms, tm.voxel_total_s)},
                 {"total_per_frame", timingJson(total_ms, total_s)},
                 {"wall_s", in.wall_s},
                 {"read_s", in.runner->readSeconds()},
                 {"real_time_factor", in.wall_s > 0 ? data_s / in.wall_s : 0.0}};
  return j;
}

}  // namespace esvio::tools::run
