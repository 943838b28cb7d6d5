// The update with map points (updater_map_points.h) on synthetic worlds with ground truth: the
// delayed initialisation's cross-covariance, the contract with the update without map points,
// and the ablations of the paper's Table V (map points on / off, voxel / sequential selection,
// voxel-aware / no management) on clean and corrupted correspondences.
#include <gtest/gtest.h>

#include <cstdio>
#include <cmath>
#include <cstdlib>
#include <map>
#include <random>

#include "tests/msckf/msckf_runner.h"

using namespace esvio;
using namespace esvio::test;

namespace {

msckf::MsckfOptions withMapPoints(voxelmap::SelectionMode sel, bool management) {
  msckf::MsckfOptions mo;
  mo.map_points.enabled = true;
  mo.map_points.selection.mode = sel;
  mo.map_points.management.enabled = management;
  mo.map_points.keep_history = true;
  return mo;
}

// Wrong correspondences as event noise makes them: a fraction of the tracks slides off its point
// at a random frame and stays off by a random 3-10 px in one camera (a KLT track caught by noise
// or repetitive texture).
void corruptTracks(World* w, double fraction, uint64_t seed) {
  std::mt19937_64 rng(seed * 104729 + 3);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::map<uint64_t, std::pair<int, core::Vec2>> bad;  // id -> (camera, offset), once slid
  std::map<uint64_t, bool> decided;
  for (Frame& f : w->frames)
    for (msckf::FeatureObservation& o : f.obs) {
      if (!decided.count(o.id)) decided[o.id] = U(rng) < fraction;
      if (!decided[o.id]) continue;
      if (!bad.count(o.id)) {
        if (U(rng) > 0.2) continue;  // slides after a few frames, not at birth
        const double a = 2 * M_PI * U(rng), r = 3.0 + 7.0 * U(rng);
        bad[o.id] = {U(rng) < 0.5 ? 0 : 1, r * core::Vec2(std::cos(a), std::sin(a))};
      }
      if (bad[o.id].first == o.cam) o.uv += bad[o.id].second;
    }
}

struct Variants {
  RunResult off, full, seq, none;  ///< no map points; full; sequential selection; no management
};
// The four variants of the paper's Table V on one world.
Variants runVariants(const World& w) {
  return {runMsckf(w, msckf::MsckfOptions{}, RunOptions{}),
          runMsckf(w, withMapPoints(voxelmap::SelectionMode::kVoxel, true), RunOptions{}),
          runMsckf(w, withMapPoints(voxelmap::SelectionMode::kSequential, true), RunOptions{}),
          runMsckf(w, withMapPoints(voxelmap::SelectionMode::kVoxel, false), RunOptions{})};
}

double pct(const RunResult& r) { return 100.0 * r.ate / r.distance; }

// The NEES worlds: 15 s hand-held, 80 tracks, world seed 40 + seed.
World neesWorld(int seed, bool stable_ids = false) {
  WorldOptions wo = handheld(15.0, 40 + seed);
  wo.max_tracks = 80;
  wo.stable_ids = stable_ids;
  return makeWorld(wo);
}
RunOptions runSeed(int seed) {
  RunOptions ro;
  ro.seed = seed;
  return ro;
}

// A state with IMU + 4 clones and a stereo track of one point seen by every clone: the fixture of
// the delayed-initialisation test.
struct InitFixture {
  msckf::State s;
  msckf::FeatureDatabase db;
  Vec3 p_true = Vec3(0.3, -0.2, 0.1);
  double t_last = 0.0;
  InitFixture() {
    const core::RigCalibration rig = makeRig();
    msckf::ImuState x;
    x.t = 0.0;
    msckf::Mat15 P0 = msckf::Mat15::Identity() * 1e-4;
    s = msckf::State(msckf::StateOptions{}, rig, x, P0);
    std::mt19937_64 rng(5);
    std::normal_distribution<double> N(0.0, 1.0);
    for (int k = 0; k < 4; ++k) {
      const double t = 0.1 * k;
      // Camera looks along IMU x; the point is 3 m ahead and the rig moves sideways.
      s.imu.t = t;
      s.imu.p_IinG = Vec3(-3.0, 0.15 * k, 0.02 * k);
      s.imu.q_ItoG = core::expQuat(Vec3(0.0, 0.0, 0.02 * k));
      s.P.block<15, 15>(0, 0) += msckf::Mat15::Identity() * 1e-5;  // as propagation would
      s.augmentClone(t, Vec3::Zero());
      const Pose T_ItoG = s.clones.at(t).T_ItoG;
      for (int c = 0; c < 2; ++c) {
        const Vec3 pc = (T_ItoG * rig.cam[c].T_CtoI).inverse() * p_true;
        core::Vec2 uv;
        EXPECT_TRUE(rig.cam[c].model.project(pc, &uv));
        const double nv = N(rng), nu = N(rng);  // gcc's order of Vec2(N(rng), N(rng))
        db.add({7, c, uv + 0.3 * core::Vec2(nu, nv), t});
      }
      t_last = t;
    }
  }
};

}  // namespace

// Delayed initialisation (QR split of H_f) gives exactly what a joint EKF update of the state
// augmented by the point with an uninformative prior gives: the point's mean, its covariance and
// its cross-covariance with every clone, and the updated clones.
TEST(MapPoints, DelayedInitEqualsJointUpdateWithUninformativePrior) {
  InitFixture fx;
  msckf::MapPointOptions mo;
  mo.enabled = true;
  msckf::UpdaterOptions uo;
  msckf::MapPointSystem sys(mo, uo);
  msckf::State a = fx.s;
  sys.registerNew(a, fx.db, {7}, fx.t_last);
  ASSERT_EQ(a.map_points.size(), 1u);
  EXPECT_EQ(sys.stats().registered, 1u);
  EXPECT_EQ(sys.map().size(), 1u);

  // Reference: triangulate and linearise the same way, add the point with a 100 m prior, update
  // with all 16 rows at once. The prior's information (1e-4 m^-2) against the rows' along the
  // depth (~3e2 m^-2: 0.45 m of parallax at 3 m) moves the result by ~1e-6 relative; a weaker
  // prior loses the comparison to cancellation in P - K S K^T. A wrong cross-covariance would
  // be off by O(1).
  msckf::State b = fx.s;
  const msckf::FeatureTrack& f = *fx.db.find(7);
  Vec3 p;
  ASSERT_EQ(msckf::Triangulator(uo.triangulator).triangulate(b, f, &p),
            msckf::TriangulationResult::kOk);
  msckf::UpdaterMsckf lin(uo);
  msckf::FeatureSystem fs;
  ASSERT_TRUE(lin.linearize(b, f, p, &fs));
  ASSERT_EQ(fs.r.rows(), 16);
  const double big = 1e4;
  b.addMapPoint(7, p, Eigen::MatrixXd(), Eigen::Matrix3d::Identity() * big);
  std::vector<int> cols;
  for (const msckf::Block& blk : fs.blocks)
    for (int k = 0; k < blk.dim; ++k) cols.push_back(blk.offset + k);
  for (int k = 0; k < 3; ++k) cols.push_back(b.map_points.at(7).block.offset + k);
  Eigen::MatrixXd H(fs.r.rows(), fs.H_x.cols() + 3);
  H << fs.H_x, fs.H_f;
  ASSERT_TRUE(msckf::UpdaterMsckf::ekfUpdate(b, H, fs.r, cols, uo.pixel_sigma));

  ASSERT_EQ(a.dim(), b.dim());
  const double scale = a.P.cwiseAbs().maxCoeff();
  EXPECT_LT((a.P - b.P).cwiseAbs().maxCoeff(), 1e-5 * scale);
  EXPECT_LT((a.map_points.at(7).p_FinG - b.map_points.at(7).p_FinG).norm(), 1e-5);
  EXPECT_LT((a.map_points.at(7).p_FinG - fx.p_true).norm(), 0.05);
  for (const auto& [t, cl] : a.clones)
    EXPECT_LT((cl.T_ItoG.p - b.clones.at(t).T_ItoG.p).norm(), 1e-6) << "clone " << t;
}

// The contract with the update without map points: a map point's observations never stay in
// the feature database (no measurement used twice), the voxel map holds exactly the points of
// the state at their state positions, and nothing is left over when map points are off.
TEST(MapPoints, StateMapAndFeatureDatabaseStayConsistent) {
  WorldOptions wo = handheld(8.0, 3);
  const World w = makeWorld(wo);
  msckf::MsckfOptions mo;
  mo.map_points.enabled = true;
  msckf::Msckf filter(mo, w.rig);
  filter.initialize(w.trueState(w.imu.front().t + 0.1), msckf::Mat15::Identity() * 1e-8);
  size_t k_imu = 0;
  int frames_with_points = 0;
  for (const Frame& f : w.frames) {
    while (k_imu < w.imu.size() && w.imu[k_imu].t <= f.t_cam + 0.01) filter.feedImu(w.imu[k_imu++]);
    if (f.t_cam < w.imu.front().t + 0.15) continue;
    filter.feedFrame(f.t_cam, f.obs);
    const msckf::State& s = filter.state();
    const msckf::MapPointSystem& maps = *filter.mapPoints();
    ASSERT_EQ(maps.map().size(), s.map_points.size());
    ASSERT_LE(static_cast<int>(s.map_points.size()), mo.map_points.max_in_state);
    for (const auto& [id, mp] : s.map_points) {
      EXPECT_EQ(filter.features().find(id), nullptr) << "map point " << id << " in the database";
      const voxelmap::MapPoint* m = maps.map().find(id);
      ASSERT_NE(m, nullptr);
      EXPECT_EQ(m->p_FinG, mp.p_FinG);
      EXPECT_EQ(m->voxel, maps.map().keyOf(mp.p_FinG));
    }
    frames_with_points += !s.map_points.empty();
  }
  EXPECT_GT(frames_with_points, 100);
  const msckf::MapPointStats& st = filter.mapPoints()->stats();
  EXPECT_GT(st.registered, 50u);
  EXPECT_GT(st.points_used, 1000u);
  msckf::Msckf off(msckf::MsckfOptions{}, w.rig);
  EXPECT_EQ(off.mapPoints(), nullptr);
}

// Paper Table V on ground-truth tracks (1 px, Kalibr IMU noise, hand-held 30 s in a room,
// synthetic_world.h): map points on against off, and the two ablations. Measured (ATE % of the
// distance, off / full / sequential / no management; map purity full / no management), seeds 1-3:
//   0.0343 / 0.0256 / 0.0258 / 0.0263, 0.781 / 0.783;  0.0355 / 0.0218 / 0.0213 / 0.0232,
//   0.828 / 0.837;  0.0315 / 0.0246 / 0.0233 / 0.0245, 0.829 / 0.824 (max_in_state 25, budget 20).
TEST(MapPoints, HandheldAblationMapPointsReduceAte) {
  double ratio_sum = 0.0;
  const int seeds = 3;
  for (uint64_t seed = 1; seed <= seeds; ++seed) {
    const World w = makeWorld(handheld(30.0, seed));
    const auto [off, full, seq, none] = runVariants(w);
    std::printf("seed %llu, %.1f m: ATE off %.4f %%, full %.4f %%, sequential %.4f %%, "
                "no management %.4f %%; map points registered %llu, used %llu; purity "
                "full %.3f, no management %.3f\n",
                static_cast<unsigned long long>(seed), off.distance, pct(off), pct(full), pct(seq),
                pct(none), static_cast<unsigned long long>(full.maps.registered),
                static_cast<unsigned long long>(full.maps.points_used), full.map_purity,
                none.map_purity);
    // Purity: max(2 cm, 1 % of depth) against the truth, relative to the pose (msckf_runner.h);
    // measured 0.78-0.83 (depth from a 0.17 m baseline at 2-4 m is the limit).
    EXPECT_GT(full.map_purity, 0.75) << "seed " << seed;
    EXPECT_LT(full.ate, off.ate) << "seed " << seed;
    EXPECT_LE(pct(full), 0.05) << "seed " << seed;
    EXPECT_GT(full.maps.points_used, 5000u);
    EXPECT_EQ(full.stats.divergences, 0u);
    ratio_sum += full.ate / off.ate;
  }
  std::printf("mean ATE ratio full / off: %.3f\n", ratio_sum / seeds);
  EXPECT_LE(ratio_sum / seeds, 0.8);
}

// Consistency with map points: NEES of orientation and position over 10 seeds (15 s hand-held).
TEST(MapPoints, NeesOverTenSeeds) {
  double nr = 0, np = 0;
  const int seeds = 10;
  for (int seed = 1; seed <= seeds; ++seed) {
    const RunResult r = runMsckf(
        neesWorld(seed), withMapPoints(voxelmap::SelectionMode::kVoxel, true), runSeed(seed));
    nr += r.nees_rot / seeds;
    np += r.nees_pos / seeds;
  }
  std::printf("map points on, 10 seeds: mean NEES orientation %.2f, position %.2f (dof 3)\n", nr,
              np);
  EXPECT_GT(nr, 0.5 * 3);
  EXPECT_LT(nr, 2.0 * 3);
  EXPECT_GT(np, 0.5 * 3);
  EXPECT_LT(np, 2.0 * 3);
}

// Not in CI (run with --gtest_also_run_disabled_tests): the ablation with 5 % of the tracks
// corrupted (CORRUPT=fraction overrides) and 3 seeds.
TEST(MapPoints, DISABLED_CorruptedTracksAblationReport) {
  const double corrupt = std::getenv("CORRUPT") ? std::atof(std::getenv("CORRUPT")) : 0.05;
  for (uint64_t seed = 1; seed <= 3; ++seed) {
    World w = makeWorld(handheld(30.0, seed));
    corruptTracks(&w, corrupt, seed);
    const auto [off, full, seq, none] = runVariants(w);
    const auto& g = full.maps.management;
    std::printf("corrupt %.2f seed %llu: ATE off %.4f %% full %.4f %% sequential %.4f %% "
                "no management %.4f %% | purity %.3f / %.3f | management refused T/P/C "
                "%llu/%llu/%llu, gate-removed %llu (none: %llu)\n",
                corrupt, static_cast<unsigned long long>(seed), pct(off), pct(full), pct(seq),
                pct(none), full.map_purity, none.map_purity, static_cast<unsigned long long>(g.rejected_temporal),
                static_cast<unsigned long long>(g.rejected_proximity),
                static_cast<unsigned long long>(g.rejected_capacity),
                static_cast<unsigned long long>(full.maps.removed_gate),
                static_cast<unsigned long long>(none.maps.removed_gate));
  }
}

// Not in CI: NEES and ATE against the number of map points in the state (budget = in state),
// 10 seeds x 15 s hand-held, 80 tracks, as NeesOverTenSeeds.
TEST(MapPoints, DISABLED_NeesAndAteAgainstStateSize) {
  for (int m : {0, 10, 25, 40, 60}) {
    double nr = 0, np = 0, ate = 0;
    const int seeds = 10;
    for (int seed = 1; seed <= seeds; ++seed) {
      const World w = neesWorld(seed);
      const RunOptions ro = runSeed(seed);
      msckf::MsckfOptions mo = withMapPoints(voxelmap::SelectionMode::kVoxel, true);
      mo.map_points.enabled = m > 0;
      mo.map_points.max_in_state = std::max(m, 1);
      mo.map_points.selection.budget = std::max(m, 1);
      const RunResult r = runMsckf(w, mo, ro);
      nr += r.nees_rot / seeds;
      np += r.nees_pos / seeds;
      ate += pct(r) / seeds;
    }
    std::printf("in state %d: NEES orientation %.2f position %.2f, ATE %.4f %%\n", m, nr, np, ate);
  }
}

// Dormant points (max_dormant) on a world whose track ids never come back: an EKF variable that
// is never observed again changes no other estimate, so the trajectory is that of the filter
// that marginalises the point at once, up to rounding. (With the management on, dormant points
// also take part in its proximity and capacity tests, so the registrations differ.)
TEST(MapPoints, DormantPointsThatNeverReturnChangeNothing) {
  const World w = makeWorld(handheld(15.0, 3));
  msckf::MsckfOptions plain = withMapPoints(voxelmap::SelectionMode::kVoxel, false);
  msckf::MsckfOptions dormant = plain;
  dormant.map_points.max_dormant = 50;
  const RunResult a = runMsckf(w, plain, RunOptions{});
  const RunResult b = runMsckf(w, dormant, RunOptions{});
  std::printf("ATE %.9f vs %.9f m; registered %llu vs %llu; evicted dormant %llu\n", a.ate, b.ate,
              static_cast<unsigned long long>(a.maps.registered),
              static_cast<unsigned long long>(b.maps.registered),
              static_cast<unsigned long long>(b.maps.evicted_dormant));
  EXPECT_EQ(a.maps.evicted_dormant, 0u);
  EXPECT_GT(b.maps.evicted_dormant, 10u);  // the budget binds
  EXPECT_EQ(b.maps.reobserved, 0u);
  EXPECT_EQ(a.maps.registered, b.maps.registered);
  EXPECT_EQ(a.maps.points_used, b.maps.points_used);
  EXPECT_NEAR(b.ate, a.ate, 1e-6 * a.ate + 1e-9);
}

// Dormant points when ids do come back (a point's feature id is always the same): the points
// seen again are updated with their old information, and the filter stays consistent. NEES over
// 10 seeds x 15 s hand-held, 80 tracks, as NeesOverTenSeeds.
TEST(MapPoints, DormantPointsSeenAgainKeepTheFilterConsistent) {
  double nr[2] = {0, 0}, np[2] = {0, 0}, ate[2] = {0, 0};
  uint64_t reobserved = 0;
  const int seeds = 10;
  for (int seed = 1; seed <= seeds; ++seed) {
    const World w = neesWorld(seed, true);
    const RunOptions ro = runSeed(seed);
    for (int v = 0; v < 2; ++v) {
      msckf::MsckfOptions mo = withMapPoints(voxelmap::SelectionMode::kVoxel, true);
      mo.map_points.max_dormant = v == 1 ? 50 : 0;
      const RunResult r = runMsckf(w, mo, ro);
      nr[v] += r.nees_rot / seeds;
      np[v] += r.nees_pos / seeds;
      ate[v] += pct(r) / seeds;
      if (v == 1) reobserved += r.maps.reobserved;
    }
  }
  std::printf(
      "ids come back, 10 seeds: without / with 50 dormant points: ATE %.4f / %.4f %%, "
      "NEES orientation %.2f / %.2f, position %.2f / %.2f; %llu points seen again\n",
      ate[0], ate[1], nr[0], nr[1], np[0], np[1], static_cast<unsigned long long>(reobserved));
  EXPECT_GT(reobserved, 100u);  // measured 364
  EXPECT_GT(nr[1], 0.5 * 3);
  EXPECT_LT(nr[1], 2.0 * 3);
  EXPECT_GT(np[1], 0.5 * 3);
  EXPECT_LT(np[1], 2.0 * 3);
  EXPECT_LT(ate[1], ate[0]);
}
