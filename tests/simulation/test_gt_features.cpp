#include <gtest/gtest.h>

#include <unistd.h>

#include <fstream>
#include <set>

#include "simulator/render/obj_writer.h"
#include "simulator/sim/gt_features.h"
#include "simulator/sim/rig_presets.h"
#include "simulator/sim/trajectory_source.h"
#include "tests/simulation/sim_fixture.h"
#include "tests/test_util.h"

using namespace esvio;
using namespace esvio::sim;
namespace test = esvio::test;

namespace {
// The textured 4 x 4 x 3 m room plus an opaque 1 x 1 m panel standing inside it.
render::Scene roomWithPanel(const std::filesystem::path& dir) {
  render::Scene scene = render::Scene::load(fixture::writeRoomScene(dir));
  render::ObjWriter w;
  w.material("panel", "wall.png");
  w.box("panel", {0.8, 0.0, 1.4}, {0.05, 1.0, 1.0}, 0.5);
  w.write(dir.string(), "panel");
  scene.addModel(dir / "panel.obj", core::Pose());
  return scene;
}

bool onRoomOrPanel(const core::Vec3& p) {
  const double tol = 2e-3;
  const bool wall = std::abs(std::abs(p.x()) - 2.0) < tol ||
                    std::abs(std::abs(p.y()) - 2.0) < tol || std::abs(p.z()) < tol ||
                    std::abs(p.z() - 3.0) < tol;
  const bool panel = std::abs(p.x() - 0.8) <= 0.025 + tol && std::abs(p.y()) <= 0.5 + tol &&
                     std::abs(p.z() - 1.4) <= 0.5 + tol;
  return wall || panel;
}
}  // namespace

TEST(GtFeatures, PointsLieOnTheSurfacesAndObservationsAreExactAndUnoccluded) {
  const auto dir = test::scratchDir();
  const render::Scene scene = roomWithPanel(dir);
  const core::RigCalibration rig = fixture::smallRig();
  const Se3Spline traj = makeTrajectory("handheld", motionRegionOf(scene), rig, 3.0, 5);
  GtFeatureOptions opt;
  GtFeatureTracker tracker(rig, scene, opt);
  const std::vector<GtFeatureFrame> frames = tracker.run(traj, traj.t0(), traj.t0() + 2.0);
  ASSERT_EQ(frames.size(), 41u);  // 20 Hz over 2 s, both ends
  size_t n_left = 0, n_right = 0, max_len = 0;
  std::map<uint64_t, size_t> len;
  for (const GtFeatureFrame& f : frames) {
    for (const GtFeatureObservation& o : f.obs) {
      const core::Vec3& p_W = tracker.points().at(o.id);
      // The observation is the exact projection of its point, and nothing stands in between:
      // the segment from the camera to the point does not cross the panel's mid-plane x = 0.8
      // inside the panel, unless the point is on the panel itself.
      const core::Pose T_CtoW = traj.pose(f.t_imu) * rig.cam[o.cam].T_CtoI;
      core::Vec2 uv;
      ASSERT_TRUE(rig.cam[o.cam].model.project(T_CtoW.inverse() * p_W, &uv));
      EXPECT_LT((uv - o.uv).norm(), 1e-9);
      const core::Vec3 c = T_CtoW.p;
      if ((c.x() - 0.8) * (p_W.x() - 0.8) < 0.0 && std::abs(p_W.x() - 0.8) > 0.03) {
        const double s = (0.8 - c.x()) / (p_W.x() - c.x());
        const core::Vec3 hit = c + s * (p_W - c);
        EXPECT_FALSE(std::abs(hit.y()) < 0.45 && std::abs(hit.z() - 1.4) < 0.45)
            << "point " << o.id << " seen through the panel";
      }
      (o.cam == 0 ? n_left : n_right)++;
      if (o.cam == 0) max_len = std::max(max_len, ++len[o.id]);
    }
  }
  for (const auto& [id, p] : tracker.points()) EXPECT_TRUE(onRoomOrPanel(p)) << p.transpose();
  EXPECT_GT(n_left, 41u * 60u);    // a full 8 x 6 grid keeps >= 60 features per frame
  EXPECT_GT(n_right, n_left / 2);  // most are seen by both cameras
  EXPECT_GE(max_len, 10u);         // tracks last
}

TEST(GtFeatures, PixelNoiseHasTheConfiguredSpreadAndSeedsReproduce) {
  const auto dir = test::scratchDir();
  const render::Scene scene = render::Scene::load(fixture::writeRoomScene(dir));
  const core::RigCalibration rig = fixture::smallRig();
  const Se3Spline traj = makeTrajectory("handheld", motionRegionOf(scene), rig, 2.0, 6);
  GtFeatureOptions opt;
  opt.pixel_noise = 1.0;
  auto run = [&]() {
    GtFeatureTracker tracker(rig, scene, opt);
    return tracker.run(traj, traj.t0(), traj.t0() + 1.0);
  };
  const auto a = run(), b = run();
  double sum2 = 0.0;
  size_t n = 0;
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].obs.size(), b[k].obs.size());
    for (size_t j = 0; j < a[k].obs.size(); ++j) {
      EXPECT_EQ(a[k].obs[j].uv, b[k].obs[j].uv);
      sum2 += (a[k].obs[j].uv - a[k].obs[j].uv_true).squaredNorm();
      n += 2;
    }
  }
  ASSERT_GT(n, 2000u);
  EXPECT_NEAR(std::sqrt(sum2 / n), 1.0, 0.05);
}

namespace {
// Resident set of this process [bytes] (Linux /proc/self/statm, second field, in pages); < 0
// when it cannot be read.
double residentBytes() {
  std::ifstream f("/proc/self/statm");
  long size = 0, resident = 0;
  if (!(f >> size >> resident)) return -1.0;
  return static_cast<double>(resident) * static_cast<double>(sysconf(_SC_PAGESIZE));
}
}  // namespace

// The tracker draws both cameras with one renderer; the VECtor rig's two virtual images differ
// in size. When the renderer re-allocated its buffers at every size change, the process grew by
// ~5 MB per render (esvio_sim office / vector, 30 Hz: 0.99 GB after 3 s, 2.7 GB after 9 s,
// 11.9 GB after 60 s); with buffers that only grow it stays at ~0.2-0.3 GB.
TEST(GtFeatures, MemoryStaysFlatOnAVgaRig) {
#if defined(__SANITIZE_ADDRESS__)
#define ESVIO_TEST_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define ESVIO_TEST_ASAN 1
#endif
#endif
#ifdef ESVIO_TEST_ASAN
  GTEST_SKIP() << "AddressSanitizer keeps freed memory resident (its quarantine)";
#endif
  const render::Scene scene = render::Scene::load(test::sourceDir() / "scenes" / "office.yaml");
  core::RigCalibration rig;
  ASSERT_TRUE(rigPreset("vector", &rig));
  const Se3Spline traj = makeTrajectory("handheld", motionRegionOf(scene), rig, 4.0, 1);
  GtFeatureOptions opt;
  opt.rate = 30.0;
  GtFeatureTracker tracker(rig, scene, opt);
  tracker.run(traj, traj.t0(), traj.t0() + 0.5);  // warm-up: llvmpipe's pools, the map caches
  const double before = residentBytes();
  if (before < 0.0) GTEST_SKIP() << "/proc/self/statm cannot be read";
  const auto frames = tracker.run(traj, traj.t0() + 0.5, traj.t0() + 2.5);
  const double growth = residentBytes() - before;
  std::printf("resident growth over %zu frames (%zu renders): %.1f MB\n", frames.size(),
              2 * frames.size(), growth / 1e6);
  EXPECT_LT(growth, 80e6);  // the frames themselves are < 5 MB
}

// corruptGtTracks: the configured share of tracks slides, by 3-10 px, in one camera, never at
// birth, and stays off to the end; the truth (uv_true) is untouched; a seed reproduces.
TEST(GtFeatures, CorruptionSlidesTheConfiguredShareOfTracksInOneCamera) {
  const auto dir = test::scratchDir();
  const render::Scene scene = roomWithPanel(dir);
  const core::RigCalibration rig = fixture::smallRig();
  const Se3Spline traj = makeTrajectory("handheld", motionRegionOf(scene), rig, 4.0, 5);
  GtFeatureOptions opt;
  GtFeatureTracker tracker(rig, scene, opt);
  const std::vector<GtFeatureFrame> clean = tracker.run(traj, traj.t0(), traj.t0() + 3.0);
  GtCorruptionOptions co;
  co.fraction = 0.2;
  co.seed = 7;
  std::vector<GtFeatureFrame> bad = clean, again = clean;
  const GtCorruptionStats st = corruptGtTracks(&bad, rig, opt.border, co);
  corruptGtTracks(&again, rig, opt.border, co);
  ASSERT_EQ(bad.size(), clean.size());
  // Per track: first frame, the camera and offset of its wrong observations.
  std::map<uint64_t, size_t> born;
  std::map<uint64_t, std::pair<int, core::Vec2>> off;
  std::map<uint64_t, size_t> first_bad;
  uint64_t n_bad = 0, n_obs = 0;
  for (size_t k = 0; k < bad.size(); ++k) {
    for (const GtFeatureObservation& o : bad[k].obs) {
      ++n_obs;
      born.try_emplace(o.id, k);
      const core::Vec2 d = o.uv - o.uv_true;
      if (d.norm() < 1e-12) {
        // A track that slid stays off in its camera to its end.
        if (off.count(o.id)) {
          EXPECT_NE(off[o.id].first, o.cam) << "track " << o.id;
        }
        continue;
      }
      ++n_bad;
      EXPECT_GE(d.norm(), 3.0 - 1e-9);
      EXPECT_LE(d.norm(), 10.0 + 1e-9);
      EXPECT_GT(k, born[o.id]) << "slid at birth";
      auto [it, first] = off.try_emplace(o.id, o.cam, d);
      if (first) first_bad[o.id] = k;
      EXPECT_EQ(it->second.first, o.cam);
      EXPECT_LT((it->second.second - d).norm(), 1e-9);
    }
  }
  for (size_t k = 0; k < bad.size(); ++k) {
    ASSERT_EQ(bad[k].obs.size(), again[k].obs.size());
    for (size_t i = 0; i < bad[k].obs.size(); ++i) EXPECT_EQ(bad[k].obs[i].uv, again[k].obs[i].uv);
  }
  EXPECT_EQ(st.corrupted_observations, n_bad);
  EXPECT_EQ(st.observations - st.dropped_observations, n_obs);
  EXPECT_EQ(st.tracks, born.size());
  // About 20 % of the tracks are chosen; some end before they slide.
  const double share = static_cast<double>(st.corrupted_tracks) / st.tracks;
  std::printf("%llu tracks, %llu chosen (%.3f), %zu slid, %llu of %llu observations wrong\n",
              static_cast<unsigned long long>(st.tracks),
              static_cast<unsigned long long>(st.corrupted_tracks), share, off.size(),
              static_cast<unsigned long long>(n_bad), static_cast<unsigned long long>(n_obs));
  EXPECT_NEAR(share, 0.2, 0.05);
  EXPECT_LE(st.slid_tracks, st.corrupted_tracks);
  EXPECT_LE(off.size(), st.slid_tracks);
  EXPECT_GE(off.size(), st.slid_tracks * 9 / 10);  // a slid track seen again in its camera
  EXPECT_GT(st.slid_tracks, st.corrupted_tracks / 3);
  co.fraction = 0.0;
  std::vector<GtFeatureFrame> none = clean;
  EXPECT_EQ(corruptGtTracks(&none, rig, opt.border, co).corrupted_observations, 0u);
  co.fraction = 1.5;
  EXPECT_THROW(corruptGtTracks(&none, rig, opt.border, co), std::invalid_argument);
}

// redetect: an empty cell takes a known point visible there again, so ids come back after a gap
// (never twice in a frame, never while active); corruption then treats each return as a new
// track: its first frame is clean.
TEST(GtFeatures, RedetectionBringsIdsBackAndCorruptionStartsEachReturnAfresh) {
  const auto dir = test::scratchDir();
  const render::Scene scene = roomWithPanel(dir);
  const core::RigCalibration rig = fixture::smallRig();
  const Se3Spline traj = makeTrajectory("handheld", motionRegionOf(scene), rig, 6.0, 5);
  GtFeatureOptions opt;
  opt.redetect = true;
  GtFeatureTracker tracker(rig, scene, opt);
  const std::vector<GtFeatureFrame> frames = tracker.run(traj, traj.t0(), traj.t0() + 5.0);
  GtFeatureOptions plain_opt;
  GtFeatureTracker plain(rig, scene, plain_opt);
  const std::vector<GtFeatureFrame> plain_frames = plain.run(traj, traj.t0(), traj.t0() + 5.0);
  std::map<uint64_t, long> last;  // id -> last frame seen
  uint64_t returns = 0;
  for (size_t k = 0; k < frames.size(); ++k) {
    std::set<std::pair<uint64_t, int>> rows;
    for (const GtFeatureObservation& o : frames[k].obs) {
      EXPECT_TRUE(rows.insert({o.id, o.cam}).second) << "twice in frame " << k;
      if (o.cam != 0) continue;
      auto it = last.find(o.id);
      if (it != last.end() && it->second + 1 < static_cast<long>(k)) ++returns;
      last[o.id] = static_cast<long>(k);
    }
  }
  std::printf("%llu returns; %zu points with redetect, %zu without\n",
              static_cast<unsigned long long>(returns), tracker.points().size(),
              plain.points().size());
  EXPECT_EQ(returns, tracker.redetected());
  EXPECT_GT(returns, 100u);
  EXPECT_LT(tracker.points().size(), plain.points().size());
  EXPECT_EQ(plain.redetected(), 0u);

  GtCorruptionOptions co;
  co.fraction = 1.0;  // every track chosen
  co.slide_probability = 0.5;
  std::vector<GtFeatureFrame> bad = frames;
  const GtCorruptionStats st = corruptGtTracks(&bad, rig, opt.border, co);
  EXPECT_GT(st.tracks, last.size());  // returns count as tracks of their own
  std::map<uint64_t, long> seen;
  for (size_t k = 0; k < bad.size(); ++k)
    for (const GtFeatureObservation& o : bad[k].obs) {
      auto it = seen.find(o.id);
      const bool first = it == seen.end() || it->second + 1 < static_cast<long>(k);
      if (first && o.cam == 0) {
        EXPECT_LT((o.uv - o.uv_true).norm(), 1e-12) << "a track starts off its point";
      }
      if (o.cam == 0) seen[o.id] = static_cast<long>(k);
    }
}
