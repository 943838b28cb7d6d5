// MSCKF hot paths: IMU propagation per sample (mean + covariance with an 11-clone window) and the
// MSCKF update per frame (11 clones, 100 features seen by both cameras in every clone), with and
// without online calibration (extrinsics + intrinsics + time offset). The update is measured in
// three variants in the same process: the default information-form compression on 1 and 2
// threads, and the explicit nullspace + stacked-QR path as the baseline (ratio = baseline / x).
#include <benchmark/benchmark.h>

#include <random>

#include "estimator/msckf/measurement.h"
#include "estimator/msckf/propagator.h"
#include "estimator/msckf/updater_msckf.h"

using namespace esvio;
using namespace esvio::msckf;

namespace {

core::RigCalibration rig() {
  core::RigCalibration r;
  Mat3 R;
  R.col(0) = Vec3(0, -1, 0);
  R.col(1) = Vec3(0, 0, -1);
  R.col(2) = Vec3(1, 0, 0);
  for (int i = 0; i < 2; ++i) {
    r.cam[i].model =
        core::CameraModel(640, 480, core::Vec4(320, 320, 320, 240), core::DistortionModel::kRadTan,
                          core::Vec4(-0.03, 0.005, 2e-4, -1e-4));
    r.cam[i].T_CtoI = Pose(R, Vec3(0.04, i == 0 ? 0.085 : -0.085, 0.02));
  }
  return r;
}

StateOptions calibOptions(bool calib) {
  StateOptions so;
  so.calib_extrinsics = so.calib_intrinsics = so.calib_time_offset = calib;
  return so;
}

State windowState(bool calib, int clones) {
  State s(calibOptions(calib), rig(), ImuState{}, Mat15::Identity() * 1e-4,
          CalibrationPriorStds{.sigma_ext_rot = 0.01,
                               .sigma_ext_pos = 0.01,
                               .sigma_focal_center = 2.0,
                               .sigma_distortion = 0.005,
                               .sigma_time_offset = 0.002});
  for (int k = 0; k < clones; ++k) {
    s.imu.p_IinG = Vec3(0.02 * k, 0.08 * k, 0.01 * k);
    s.imu.q_ItoG = core::expQuat(Vec3(0.005 * k, -0.004 * k, 0.02 * k));
    s.imu.v_IinG = Vec3(0.4, 1.6, 0.2);
    s.augmentClone(0.05 * k, Vec3(0.1, -0.08, 0.4));
    // Process noise between clones so P is well conditioned.
    s.P.block<15, 15>(0, 0) += Mat15::Identity() * 1e-6;
  }
  return s;
}

void BM_PropagatePerImuSample(benchmark::State& st) {
  const bool calib = st.range(0) != 0;
  const int n_samples = 20000;
  PropagatorOptions po;
  po.buffer_keep = 1e9;
  Propagator prop(po);
  for (int k = 0; k < n_samples; ++k) {
    const double t = k / 200.0;
    prop.feedImu({t, Vec3(0.3 * std::sin(t), 0.2, 0.1), Vec3(0.2, 0.1 * std::cos(t), 9.81)});
  }
  const State s0 = windowState(calib, 11);
  State s = s0;
  s.imu.t = 0.0;
  int k = 1;
  for (auto _ : st) {
    if (k >= n_samples) {
      st.PauseTiming();
      s = s0;
      s.imu.t = 0.0;
      k = 1;
      st.ResumeTiming();
    }
    prop.propagateTo(s, k / 200.0);
    ++k;
    benchmark::DoNotOptimize(s.P.data());
  }
  st.counters["state_dim"] = s.dim();
}
BENCHMARK(BM_PropagatePerImuSample)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_UpdatePerFrame(benchmark::State& st) {
  const bool calib = st.range(0) != 0;
  const int variant = static_cast<int>(st.range(1));  // 0: info 1 thread, 1: info 2, 2: QR
  const State s0 = windowState(calib, 11);
  std::mt19937 g(1);
  std::uniform_real_distribution<double> U(-1, 1);
  std::normal_distribution<double> N(0, 1);
  FeatureDatabase db;
  std::vector<uint64_t> ids;
  uint64_t id = 1;
  while (ids.size() < 100) {
    const double uz = U(g), uy = U(g), ux = U(g);  // gcc's order: last argument first
    const Vec3 pf(4.0 + 2.0 * ux, 2.5 * uy + 0.4, 1.8 * uz);
    bool all = true;
    std::vector<FeatureObservation> obs;
    for (const auto& [t, c] : s0.clones)
      for (int cam = 0; cam < 2; ++cam) {
        core::Vec2 uv;
        if (!projectFeature(c.T_ItoG, s0.cam[cam], pf, &uv) ||
            !s0.cam[cam].model.inImage(uv, 2.0)) {
          all = false;
          continue;
        }
        const double nv = N(g), nu = N(g);  // gcc's order: last argument first
        obs.push_back({id, cam, uv + 0.5 * core::Vec2(nu, nv), t});
      }
    if (!all) continue;
    for (const auto& o : obs) db.add(o);
    ids.push_back(id++);
  }
  UpdaterOptions uo;
  uo.threads = variant == 1 ? 2 : 1;
  uo.compression = variant == 2 ? Compression::kQr : Compression::kInformation;
  UpdaterMsckf up(uo);
  UpdateStats last;
  for (auto _ : st) {
    st.PauseTiming();
    State s = s0;
    st.ResumeTiming();
    last = up.update(s, db, ids);
    benchmark::DoNotOptimize(s.P.data());
  }
  st.counters["features_used"] = last.used;
  st.counters["rows"] = last.rows;
  st.counters["state_dim"] = s0.dim();
}
BENCHMARK(BM_UpdatePerFrame)
    ->ArgNames({"calib", "variant"})
    ->ArgsProduct({{0, 1}, {0, 1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
