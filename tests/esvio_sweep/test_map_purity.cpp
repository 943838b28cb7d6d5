// Map purity against exact answers: ray-cast ranges in the test room (a 4 x 4 x 3 m box centred
// at (0, 0, 1.5)), points on and off its walls seen from known poses (also through an estimate
// whose global frame differs from the world by a rigid transform, which must not matter), and
// the noise share of a birth pixel from hand-made events and labels.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "estimator/io/dsec_event_writer.h"
#include "estimator/io/dsec_labels.h"
#include "estimator/io/input_error.h"
#include "simulator/render/scene.h"
#include "tests/simulation/sim_fixture.h"
#include "tests/test_util.h"
#include "tools/esvio_sweep/map_purity.h"

using namespace esvio;
using namespace esvio::tools::sweep;
namespace fs = std::filesystem;

namespace {

core::Trajectory staticTrajectory(const core::Pose& T_ItoW, double t0, double t1) {
  core::Trajectory gt;
  for (double t = t0; t <= t1 + 1e-9; t += 0.1) gt.push_back({t, T_ItoW});
  return gt;
}

}  // namespace

TEST(MapPurity, RaycastRangesInTheRoomAreExact) {
  const fs::path dir = test::scratchDir();
  const render::Scene scene = render::Scene::load(sim::fixture::writeRoomScene(dir));
  SurfaceRaycaster rc(scene);
  // Walls at x, y = +-2, floor z = 0, ceiling z = 3.
  EXPECT_NEAR(rc.range({0, 0, 1.5}, {1, 0, 0}), 2.0, 1e-5);
  EXPECT_NEAR(rc.range({0.5, 0, 1.5}, {-1, 0, 0}), 2.5, 1e-5);
  EXPECT_NEAR(rc.range({0, 0, 1.0}, {0, 0, -1}), 1.0, 1e-5);
  EXPECT_NEAR(rc.range({0, 0, 1.0}, {0, 0, 1}), 2.0, 1e-5);
  const core::Vec3 oblique = core::Vec3(1, 0.5, 0).normalized();  // meets x = 2 at y = 1
  EXPECT_NEAR(rc.range({0, 0, 1.5}, oblique), std::sqrt(5.0), 1e-4);
  // From outside, looking away from the room: nothing.
  EXPECT_TRUE(std::isinf(rc.range({3, 0, 1.5}, {1, 0, 0})));
}

TEST(MapPurity, PointsOnAndOffTheWallsCountExactly) {
  const fs::path dir = test::scratchDir();
  const render::Scene scene = render::Scene::load(sim::fixture::writeRoomScene(dir));
  SurfaceRaycaster rc(scene);
  core::RigCalibration rig = sim::fixture::smallRig();
  rig.timeshift_cam_imu = 0.0;
  // The IMU at (0, 0, 1.5) in the world; the left camera's pose follows from the rig.
  const core::Pose T_ItoW(core::Quat::Identity(), core::Vec3(0, 0, 1.5));
  const core::Trajectory gt = staticTrajectory(T_ItoW, 0.0, 2.0);
  const core::Vec3 c = (T_ItoW * rig.cam[0].T_CtoI).p;
  // The estimator's global frame G is the world moved by T_WtoG (the gauge of a VIO run).
  const core::Pose T_WtoG(core::expQuat(core::Vec3(0.02, -0.01, 0.7)), core::Vec3(0.4, -1.2, 0.1));
  auto record = [&](const core::Vec3& p_W, uint64_t id) {
    MapPointRecord m;
    m.id = id;
    m.host_time = 0.5;
    m.t_imu = 1.0;
    m.T_ItoG = T_WtoG * T_ItoW;
    m.p_FinG = T_WtoG * p_W;
    return m;
  };
  // Points on the walls along rays from the camera, then moved along the ray by d.
  std::vector<MapPointRecord> pts;
  const std::vector<core::Vec3> dirs = {core::Vec3(1, 0.1, 0).normalized(),
                                        core::Vec3(-1, 0.3, 0.2).normalized(),
                                        core::Vec3(0.2, 1, -0.1).normalized()};
  const std::vector<double> offsets = {0.0, 0.015, -0.015, 0.05, -0.08};
  int expect_within = 0;
  for (const core::Vec3& u : dirs) {
    const double r = rc.range(c, u);
    const double depth = r * u.dot((T_ItoW * rig.cam[0].T_CtoI).R().col(2));
    for (double d : offsets) {
      pts.push_back(record(c + (r + d) * u, pts.size()));
      expect_within += std::abs(d) <= std::max(0.02, 0.01 * std::max(depth, 0.0));
    }
  }
  EXPECT_EQ(expect_within, 9);  // the 0 and +-1.5 cm points; the walls are 1.8-2.2 m away
  PurityOptions po;
  const GeometricPurity g = geometricPurity(pts, gt, rig, rc, po);
  EXPECT_EQ(g.points, 15);
  EXPECT_EQ(g.evaluated, 15);
  EXPECT_EQ(g.within, expect_within);
  EXPECT_NEAR(g.purity, 9.0 / 15.0, 1e-12);
  EXPECT_NEAR(g.median_abs_error_m, 0.015, 1e-4);
  // A looser tolerance takes the 5 cm points in; a point without ground truth at its time is
  // not judged.
  po.abs_m = 0.06;
  pts.push_back(record(c, 99));
  pts.back().t_imu = 5.0;
  const GeometricPurity loose = geometricPurity(pts, gt, rig, rc, po);
  EXPECT_EQ(loose.evaluated, 15);
  EXPECT_EQ(loose.within, 12);
  po.abs_m = 0.0;
  EXPECT_THROW(geometricPurity(pts, gt, rig, rc, po), std::invalid_argument);
}

TEST(MapPurity, MapPointsCsvReadsEsvioRunsFormatAndRejectsBadRows) {
  const fs::path dir = test::scratchDir();
  const std::string header =
      "id,state,host_time,t_imu,x,y,z,observations,tx,ty,tz,qx,qy,qz,qw,birth_t,birth_u,birth_v\n";
  const std::string good = test::writeFile(
      dir, "good.csv",
      header +
          "7,left,1.5,2.25,1,2,3,14,0.1,0.2,0.3,0,0,0,1,1.2,40.5,31.25\n"
          "9,final,1.75,3,4,5,6,8,0,0,0,0,0,0.70710678118654757,0.70710678118654757,,,\n");
  const std::vector<MapPointRecord> r = readMapPointsCsv(good);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].id, 7u);
  EXPECT_FALSE(r[0].final);
  EXPECT_EQ(r[0].t_imu, 2.25);
  EXPECT_EQ(r[0].p_FinG, core::Vec3(1, 2, 3));
  EXPECT_TRUE(r[0].has_birth);
  EXPECT_EQ(r[0].birth_uv, core::Vec2(40.5, 31.25));
  EXPECT_TRUE(r[1].final);
  EXPECT_FALSE(r[1].has_birth);
  EXPECT_NEAR((r[1].T_ItoG.R() * core::Vec3(1, 0, 0) - core::Vec3(0, 1, 0)).norm(), 0.0, 1e-12);

  auto error = [&](const std::string& text) {
    const std::string p = test::writeFile(dir, "bad.csv", text);
    try {
      readMapPointsCsv(p);
    } catch (const io::InputError& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  const std::string bad = (dir / "bad.csv").string();
  EXPECT_EQ(error("id,x\n").find(bad + ":1: expected the header"), 0u);
  EXPECT_EQ(error(header + "1,gone,0,0,0,0,0,1,0,0,0,0,0,0,1,,,\n"),
            bad + ":2: column 2 (state) must be left or final, got 'gone'");
  EXPECT_EQ(error(header + "1,left,0,0,0,0,0,1,0,0,0,0,0,0,1,1,,\n"),
            bad + ":2: birth_t, birth_u, birth_v must be all given or all empty");
  EXPECT_EQ(error(header + "1,left,0,0,0,0,0,1,0,0,0,0,0,0,2,,,\n"),
            bad + ":2: the quaternion (columns 12-15) is not unit");
  EXPECT_NE(error(header + "1,left,0,0,nan,0,0,1,0,0,0,0,0,0,1,,,\n").find(":2: column 5 (x)"),
            std::string::npos);
}

TEST(MapPurity, NoiseShareOfABirthPixelWeighsTheLatestEventOfEachPixel) {
  const fs::path dir = test::scratchDir();
  const int W = 32, H = 24;
  const std::string ev_path = (dir / "events_left.h5").string();
  const std::string lab_path = (dir / "labels_left.h5").string();
  // Around pixel (10, 10): signal events on a 3 x 3 block at t = 1.00 s; then at t = 1.02 s a
  // hot pixel fires at (10, 10) (its latest event replaces the signal there) and shot noise at
  // (11, 11). Far away, at (25, 5) and (26, 5), only noise.
  core::EventArray ev;
  std::vector<uint8_t> lab;
  auto add = [&](double t, int x, int y, uint8_t l) {
    ev.t.push_back(t);
    ev.x.push_back(static_cast<uint16_t>(x));
    ev.y.push_back(static_cast<uint16_t>(y));
    ev.p.push_back(1);
    lab.push_back(l);
  };
  for (int y = 9; y <= 11; ++y)
    for (int x = 9; x <= 11; ++x) add(1.00, x, y, 0);
  add(1.02, 10, 10, 3);
  add(1.02, 11, 11, 1);
  add(1.02, 25, 5, 1);
  add(1.03, 26, 5, 2);
  {
    io::DsecEventWriter::Options o;
    o.width = W;
    o.height = H;
    o.compression = io::H5Compression::kNone;
    io::DsecEventWriter w(ev_path, o);
    w.append(ev);
    w.close();
    io::DsecLabelWriter::Options lo;
    lo.compression = io::H5Compression::kNone;
    io::DsecLabelWriter l(lab_path, lo);
    l.append(lab);
    l.close();
  }
  NoiseSupportOptions no;
  no.radius_px = 1;
  no.eta = 0.025;
  auto birth = [](double t, double u, double v) {
    MapPointRecord m;
    m.has_birth = true;
    m.birth_t = t;
    m.birth_uv = {u, v};
    return m;
  };
  const double t = 1.05;
  const double w_sig = std::exp(-(t - 1.00) / no.eta), w_noise = std::exp(-(t - 1.02) / no.eta);
  const double share_center = 2 * w_noise / (7 * w_sig + 2 * w_noise);
  // The support of (12, 12), 11..13 x 11..13, holds one pixel with events: (11, 11), noise.
  const std::vector<MapPointRecord> pts = {birth(t, 10.2, 9.8), birth(t, 12, 12), birth(t, 25, 5),
                                           birth(t, 5, 20), birth(0.9, 10, 10)};
  const NoiseBirth nb = noiseBorn(pts, ev_path, lab_path, W, H, no);
  // (5, 20) and the birth before any event see nothing: not judged.
  EXPECT_EQ(nb.evaluated, 3);
  EXPECT_EQ(nb.noise_born, 2);  // (12, 12) and (25, 5)
  EXPECT_NEAR(nb.share_born, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(nb.mean_noise_share, (share_center + 1.0 + 1.0) / 3.0, 1e-9);
  EXPECT_LT(share_center, 0.5);
  // With a radius of 0 the centre pixel alone is the hot pixel: noise-born.
  no.radius_px = 0;
  EXPECT_EQ(noiseBorn({birth(t, 10, 10)}, ev_path, lab_path, W, H, no).noise_born, 1);
  // Events older than max_age_eta * eta do not count: at t = 1.30 s with max_age_eta 2 only
  // events after 1.25 s would, and there are none.
  no.max_age_eta = 2.0;
  EXPECT_EQ(noiseBorn({birth(1.30, 10, 10)}, ev_path, lab_path, W, H, no).evaluated, 0);
  EXPECT_EQ(detectorSupportRadius(3, 3), 3);
  EXPECT_EQ(detectorSupportRadius(5, 0), 3);
  // Label file of another length: one-line error naming it.
  {
    io::DsecLabelWriter::Options lo;
    io::DsecLabelWriter l((dir / "short.h5").string(), lo);
    l.append({0, 0});
    l.close();
  }
  try {
    noiseBorn(pts, ev_path, (dir / "short.h5").string(), W, H, NoiseSupportOptions{});
    FAIL() << "no error";
  } catch (const io::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("short.h5:/labels: 2 labels for 13 events"),
              std::string::npos)
        << e.what();
  }
}
