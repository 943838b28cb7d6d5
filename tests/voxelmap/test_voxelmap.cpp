// The voxel map (estimator/voxelmap): voxel keys and their hash, the map's bookkeeping, the
// voxel-aware management and the voxel-based selection. Every assertion is an exact count or is
// checked against a brute-force reference written here from the header comments (floor(p / size)
// keys, all-pairs distances, full enumeration of the neighbourhoods).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <tuple>
#include <unordered_set>
#include <vector>

#include "estimator/voxelmap/point_manager.h"
#include "estimator/voxelmap/point_selector.h"
#include "estimator/voxelmap/voxel_key.h"
#include "estimator/voxelmap/voxel_map.h"
#include "tests/voxelmap/pinhole_camera.h"

using namespace esvio::voxelmap;

namespace {

using K = std::tuple<int, int, int>;
K tk(const VoxelKey& k) { return {k.x, k.y, k.z}; }
VoxelKey fromK(const K& k) { return {std::get<0>(k), std::get<1>(k), std::get<2>(k)}; }

// The reference key: the header's definition, floor(p / size) per axis (division, not the
// multiplication by the inverse the implementation uses).
VoxelKey refKey(const Vec3& p, double size) {
  return {static_cast<int>(std::floor(p.x() / size)), static_cast<int>(std::floor(p.y() / size)),
          static_cast<int>(std::floor(p.z() / size))};
}

int chebyshev(const VoxelKey& a, const VoxelKey& b) {
  return std::max({std::abs(a.x - b.x), std::abs(a.y - b.y), std::abs(a.z - b.z)});
}

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// ------------------------------------------------------------------------------------------------
// VoxelKey
// ------------------------------------------------------------------------------------------------

TEST(VoxelKey, FloorDivisionOnNegativeCoordinatesAndBoundaries) {
  const double s = 0.3, inv = 1.0 / s;
  auto cx = [&](double x) { return voxelKeyOf(Vec3(x, 0.0, 0.0), inv).x; };
  EXPECT_EQ(cx(-1e-12), -1);  // truncation would give 0
  EXPECT_EQ(cx(-0.0), 0);
  EXPECT_EQ(cx(0.0), 0);
  EXPECT_EQ(cx(1e-12), 0);
  EXPECT_EQ(cx(-0.3), -1);
  EXPECT_EQ(cx(-0.2999999), -1);
  EXPECT_EQ(cx(-0.3000001), -2);
  EXPECT_EQ(cx(0.2999999), 0);
  EXPECT_EQ(cx(0.3), 1);
  EXPECT_EQ(cx(0.3000001), 1);
  EXPECT_EQ(cx(-0.6), -2);
  EXPECT_EQ(cx(-0.6000001), -3);
  EXPECT_EQ(cx(0.6), 2);
  EXPECT_EQ(cx(-1.05), -4);
  EXPECT_EQ(cx(1.05), 3);
  // The three axes are independent.
  const VoxelKey k = voxelKeyOf(Vec3(-1e-12, 0.45, -0.61), inv);
  EXPECT_EQ(k, (VoxelKey{-1, 1, -3}));
  // Exact boundaries k * s: the same cell as floor(x / s), on both sides of the origin, on every
  // axis; and through the map's keyOf.
  VoxelMap map(VoxelMapOptions{s});
  int mismatches = 0;
  for (int i = -3000; i <= 3000; ++i) {
    const double x = i * s;
    const VoxelKey r = refKey(Vec3(x, -x, x), s);
    if (voxelKeyOf(Vec3(x, -x, x), inv) != r) ++mismatches;
    if (map.keyOf(Vec3(x, -x, x)) != r) ++mismatches;
    // Just below / above the boundary.
    const double lo = std::nextafter(x, -kInf), hi = std::nextafter(x, kInf);
    if (voxelKeyOf(Vec3(lo, hi, lo), inv) != refKey(Vec3(lo, hi, lo), s)) ++mismatches;
  }
  EXPECT_EQ(mismatches, 0);
  // Far coordinates clamp instead of overflowing.
  EXPECT_EQ(voxelKeyOf(Vec3(1e12, -1e12, 0.0), inv), (VoxelKey{INT32_MAX, INT32_MIN, 0}));
}

TEST(VoxelKey, CellsAroundTheOriginHaveTheSameSizeAsTheOthers) {
  // A grid of step s/6 offset by half a step (no grid point on a cell boundary) over
  // [-0.9, 0.9)^3: 36^3 points, 6^3 cells, each must hold exactly 6^3 = 216 points. Truncation
  // toward zero would give the cells touching a coordinate plane through the origin 2x (faces),
  // 4x (edges) or 8x (the corner at the origin) as many.
  const double s = 0.3, step = s / 6.0;
  std::map<K, int> count;
  for (int i = -18; i < 18; ++i)
    for (int j = -18; j < 18; ++j)
      for (int l = -18; l < 18; ++l)
        ++count[tk(voxelKeyOf(Vec3((i + 0.5) * step, (j + 0.5) * step, (l + 0.5) * step), 1 / s))];
  EXPECT_EQ(count.size(), 216u);
  for (const auto& [k, n] : count) {
    EXPECT_EQ(n, 216) << std::get<0>(k) << " " << std::get<1>(k) << " " << std::get<2>(k);
    EXPECT_GE(std::get<0>(k), -3);
    EXPECT_LE(std::get<0>(k), 2);
  }
  // 1-D, finer: 30 points per cell on the x axis, from cell -10 to 9.
  std::map<int, int> c1;
  for (int i = -300; i < 300; ++i) ++c1[voxelKeyOf(Vec3((i + 0.5) * 0.01, 0, 0), 1 / s).x];
  EXPECT_EQ(c1.size(), 20u);
  for (const auto& [k, n] : c1) EXPECT_EQ(n, 30) << k;
}

TEST(VoxelKey, HashHasNoCollisionsOnA64CubedBlock) {
  // All keys of a 64^3 block straddling the origin (negative coordinates are the sign-extended
  // half of the packing): 262144 distinct 64-bit hashes.
  VoxelKeyHash h;
  std::vector<uint64_t> hs;
  hs.reserve(64 * 64 * 64);
  for (int x = -32; x < 32; ++x)
    for (int y = -32; y < 32; ++y)
      for (int z = -32; z < 32; ++z) hs.push_back(h(VoxelKey{x, y, z}));
  std::sort(hs.begin(), hs.end());
  EXPECT_EQ(std::adjacent_find(hs.begin(), hs.end()), hs.end());
  // The low 32 bits (what any table below 2^32 buckets sees): 2^18 keys into 2^32 values give
  // n^2 / 2^33 = 8 expected collisions for a random function; require no more than 25.
  std::vector<uint32_t> lo(hs.size());
  for (std::size_t i = 0; i < hs.size(); ++i) lo[i] = static_cast<uint32_t>(hs[i]);
  std::sort(lo.begin(), lo.end());
  int lo_coll = 0;
  for (std::size_t i = 1; i < lo.size(); ++i) lo_coll += lo[i] == lo[i - 1];
  EXPECT_LE(lo_coll, 25);  // Poisson(8): P(> 25) ~ 1e-6
  // Equal keys hash equally (the hash is a function).
  EXPECT_EQ(h(VoxelKey{-5, 7, 9}), h(VoxelKey{-5, 7, 9}));
}

TEST(VoxelKey, HashLowBitsSpreadABlockOverTheBuckets) {
  // The 32^3 = 32768 keys of a block in [-16, 16)^3 into 1024 buckets by the low 10 bits (what an
  // open-addressing table of 1024 slots uses). A uniformly random hash gives Poisson(32) loads:
  // sd 5.7; P(load >= 64) ~ 3e-7 per bucket, 3e-4 over 1024 buckets; P(load <= 8) ~ 1e-6 per
  // bucket. So max < 64 and min > 8 hold for a good hash. The block is sheared (y step 2, z
  // downwards) and shifted to three origins; the plain packing x + 32 y + 1024 z fails the same
  // test (every other bucket empty), which shows that the test can tell.
  VoxelKeyHash h;
  {
    std::vector<int> bucket(1024, 0);
    for (int x = 0; x < 32; ++x)
      for (int y = 0; y < 32; ++y)
        for (int z = 0; z < 32; ++z)
          ++bucket[static_cast<uint32_t>(x + 32 * (2 * y) + 1024 * (-z)) & 1023u];
    EXPECT_EQ(*std::min_element(bucket.begin(), bucket.end()), 0);
  }
  for (int origin : {-16, 1000, -77777}) {
    std::vector<int> bucket(1024, 0);
    for (int x = 0; x < 32; ++x)
      for (int y = 0; y < 32; ++y)
        for (int z = 0; z < 32; ++z)
          ++bucket[h(VoxelKey{origin + x, origin + 2 * y, origin - z}) & 1023u];
    const int mx = *std::max_element(bucket.begin(), bucket.end());
    const int mn = *std::min_element(bucket.begin(), bucket.end());
    double chi2 = 0;
    for (int b : bucket) chi2 += (b - 32.0) * (b - 32.0) / 32.0;
    EXPECT_LT(mx, 64) << origin;
    EXPECT_GT(mn, 8) << origin;
    // chi-square with 1023 dof: mean 1023, sd sqrt(2046) = 45; +-5 sd.
    EXPECT_GT(chi2, 1023 - 5 * 45.2) << origin;
    EXPECT_LT(chi2, 1023 + 5 * 45.2) << origin;
  }
}

// ------------------------------------------------------------------------------------------------
// VoxelMap
// ------------------------------------------------------------------------------------------------

TEST(VoxelMap, InsertFindRemove) {
  VoxelMap map;
  EXPECT_EQ(map.voxelSize(), 0.3);
  EXPECT_EQ(map.bytesPerPoint(), 0.0);
  EXPECT_TRUE(map.insert(10, Vec3(0.1, 0.1, 0.1), 1.5, 7));
  EXPECT_TRUE(map.insert(11, Vec3(0.2, 0.1, 0.1), 1.6, 8));   // same voxel
  EXPECT_TRUE(map.insert(12, Vec3(-0.1, 0.1, 0.1), 1.7, 9));  // voxel (-1, 0, 0)
  EXPECT_EQ(map.size(), 3u);
  EXPECT_EQ(map.numVoxels(), 2u);
  const MapPoint* m = map.find(12);
  ASSERT_NE(m, nullptr);
  EXPECT_EQ(m->id, 12u);
  EXPECT_EQ(m->p_FinG, Vec3(-0.1, 0.1, 0.1));
  EXPECT_EQ(m->host_time, 1.7);
  EXPECT_EQ(m->observations, 9);
  EXPECT_EQ(m->gate_failures, 0);
  EXPECT_EQ(m->voxel, (VoxelKey{-1, 0, 0}));
  EXPECT_EQ(m->sequence, 2u);
  EXPECT_EQ(map.find(10)->sequence, 0u);
  EXPECT_EQ(map.find(11)->sequence, 1u);
  EXPECT_EQ(map.find(13), nullptr);
  ASSERT_NE(map.voxel(VoxelKey{0, 0, 0}), nullptr);
  EXPECT_EQ(map.voxel(VoxelKey{0, 0, 0})->slots.size(), 2u);
  EXPECT_EQ(map.voxel(VoxelKey{-1, 0, 0})->slots.size(), 1u);
  EXPECT_EQ(map.voxel(VoxelKey{1, 0, 0}), nullptr);
  EXPECT_GT(map.bytesPerPoint(), static_cast<double>(sizeof(MapPoint)));
  // find gives a mutable point.
  map.find(10)->observations += 3;
  EXPECT_EQ(map.find(10)->observations, 10);

  EXPECT_FALSE(map.remove(13));
  EXPECT_TRUE(map.remove(12));
  EXPECT_FALSE(map.remove(12));
  EXPECT_EQ(map.find(12), nullptr);
  EXPECT_EQ(map.size(), 2u);
  EXPECT_EQ(map.numVoxels(), 1u);  // (-1, 0, 0) became empty and was dropped
  EXPECT_EQ(map.voxel(VoxelKey{-1, 0, 0}), nullptr);
  EXPECT_TRUE(map.remove(10));
  EXPECT_TRUE(map.remove(11));
  EXPECT_EQ(map.size(), 0u);
  EXPECT_EQ(map.numVoxels(), 0u);
  EXPECT_EQ(map.bytesPerPoint(), 0.0);
}

TEST(VoxelMap, DuplicateIdAndNonFinitePointRefused) {
  VoxelMap map;
  ASSERT_TRUE(map.insert(1, Vec3(0.1, 0.1, 0.1), 0.0, 5));
  EXPECT_FALSE(map.insert(1, Vec3(5.0, 5.0, 5.0), 9.0, 50));  // duplicate id: original kept
  EXPECT_EQ(map.find(1)->p_FinG, Vec3(0.1, 0.1, 0.1));
  EXPECT_EQ(map.find(1)->observations, 5);
  EXPECT_FALSE(map.insert(2, Vec3(kNaN, 0.0, 0.0), 0.0, 5));
  EXPECT_FALSE(map.insert(3, Vec3(0.0, kInf, 0.0), 0.0, 5));
  EXPECT_FALSE(map.insert(4, Vec3(0.0, 0.0, -kInf), 0.0, 5));
  EXPECT_EQ(map.size(), 1u);
  EXPECT_EQ(map.numVoxels(), 1u);
  EXPECT_EQ(map.find(2), nullptr);
  // A refused id can be inserted later with a finite point.
  EXPECT_TRUE(map.insert(2, Vec3(1.0, 0.0, 0.0), 0.0, 5));
  // move: unknown id and non-finite target refused, the point stays.
  EXPECT_FALSE(map.move(99, Vec3(0, 0, 0)));
  EXPECT_FALSE(map.move(1, Vec3(kNaN, 0, 0)));
  EXPECT_EQ(map.find(1)->p_FinG, Vec3(0.1, 0.1, 0.1));
  EXPECT_EQ(map.find(1)->voxel, (VoxelKey{0, 0, 0}));
  EXPECT_EQ(map.size(), 2u);
  EXPECT_EQ(map.numVoxels(), 2u);
}

TEST(VoxelMap, MoveRebucketsAcrossVoxelBoundaries) {
  VoxelMap map;
  ASSERT_TRUE(map.insert(1, Vec3(0.29, 0.1, 0.1), 0.0, 5));
  ASSERT_TRUE(map.insert(2, Vec3(0.75, 0.1, 0.1), 0.0, 5));  // voxel (2, 0, 0)
  const uint32_t slot1 =
      static_cast<uint32_t>(map.find(1) - &map.point(0));  // slots are indices in the array
  EXPECT_EQ(map.numVoxels(), 2u);
  // Within the voxel: same voxel, same slot list.
  EXPECT_TRUE(map.move(1, Vec3(0.01, 0.29, 0.2)));
  EXPECT_EQ(map.find(1)->p_FinG, Vec3(0.01, 0.29, 0.2));
  EXPECT_EQ(map.find(1)->voxel, (VoxelKey{0, 0, 0}));
  ASSERT_NE(map.voxel(VoxelKey{0, 0, 0}), nullptr);
  EXPECT_EQ(map.voxel(VoxelKey{0, 0, 0})->slots.size(), 1u);
  EXPECT_EQ(map.numVoxels(), 2u);
  // Across a face into an empty voxel: the old one (now empty) is dropped, the new one lists it.
  EXPECT_TRUE(map.move(1, Vec3(0.01, 0.31, 0.2)));
  EXPECT_EQ(map.find(1)->voxel, (VoxelKey{0, 1, 0}));
  EXPECT_EQ(map.voxel(VoxelKey{0, 0, 0}), nullptr);
  ASSERT_NE(map.voxel(VoxelKey{0, 1, 0}), nullptr);
  ASSERT_EQ(map.voxel(VoxelKey{0, 1, 0})->slots.size(), 1u);
  EXPECT_EQ(map.voxel(VoxelKey{0, 1, 0})->slots[0], slot1);  // same slot, not a new point
  EXPECT_EQ(map.numVoxels(), 2u);
  EXPECT_EQ(map.size(), 2u);
  // Across an edge and into the occupied voxel of point 2 (negative side of 0 on the way):
  // numVoxels drops to 1 and that voxel lists both.
  EXPECT_TRUE(map.move(1, Vec3(-0.01, 0.31, 0.2)));
  EXPECT_EQ(map.find(1)->voxel, (VoxelKey{-1, 1, 0}));
  EXPECT_TRUE(map.move(1, Vec3(0.61, 0.01, 0.01)));
  EXPECT_EQ(map.find(1)->voxel, (VoxelKey{2, 0, 0}));
  EXPECT_EQ(map.numVoxels(), 1u);
  EXPECT_EQ(map.voxel(VoxelKey{-1, 1, 0}), nullptr);
  ASSERT_NE(map.voxel(VoxelKey{2, 0, 0}), nullptr);
  EXPECT_EQ(map.voxel(VoxelKey{2, 0, 0})->slots.size(), 2u);
  // And out again: point 2's voxel keeps only point 2.
  EXPECT_TRUE(map.move(1, Vec3(-5.0, -5.0, -5.0)));
  EXPECT_EQ(map.find(1)->voxel, refKey(Vec3(-5.0, -5.0, -5.0), 0.3));
  ASSERT_EQ(map.voxel(VoxelKey{2, 0, 0})->slots.size(), 1u);
  EXPECT_EQ(map.point(map.voxel(VoxelKey{2, 0, 0})->slots[0]).id, 2u);
  EXPECT_EQ(map.numVoxels(), 2u);
}

TEST(VoxelMap, RemovalFreesTheSlotForALaterInsertion) {
  VoxelMap map;
  for (uint64_t id = 0; id < 10; ++id)
    ASSERT_TRUE(map.insert(id, Vec3(0.3 * id + 0.1, 0.1, 0.1), 0.0, 1));
  EXPECT_EQ(map.size(), 10u);
  EXPECT_EQ(map.numVoxels(), 10u);
  const MapPoint* p3 = map.find(3);
  const MapPoint* p7 = map.find(7);
  ASSERT_TRUE(map.remove(3));
  ASSERT_TRUE(map.remove(7));
  EXPECT_EQ(map.size(), 8u);
  EXPECT_EQ(map.numVoxels(), 8u);
  // The next insertions take the freed slots (last freed first), no new slot at the end.
  ASSERT_TRUE(map.insert(100, Vec3(-3.0, 0.1, 0.1), 2.0, 4));
  ASSERT_TRUE(map.insert(101, Vec3(-6.0, 0.1, 0.1), 2.0, 4));
  EXPECT_EQ(map.find(100), p7);
  EXPECT_EQ(map.find(101), p3);
  EXPECT_EQ(map.size(), 10u);
  EXPECT_EQ(map.numVoxels(), 10u);
  // The reused slot is a fresh point: fresh fields, new sequence, in its own voxel.
  EXPECT_EQ(map.find(100)->id, 100u);
  EXPECT_EQ(map.find(100)->sequence, 10u);
  EXPECT_EQ(map.find(101)->sequence, 11u);
  EXPECT_EQ(map.find(100)->voxel, refKey(Vec3(-3.0, 0.1, 0.1), 0.3));
  EXPECT_EQ(map.voxel(refKey(Vec3(0.3 * 7 + 0.1, 0.1, 0.1), 0.3)), nullptr);
  // A new slot at the end only once no slot is free: exactly 11 slots exist now.
  ASSERT_TRUE(map.insert(102, Vec3(9.0, 0.1, 0.1), 2.0, 4));
  EXPECT_EQ(map.find(102), &map.point(10));
  int visited = 0;
  map.forEachPoint([&](const MapPoint&) { ++visited; });
  EXPECT_EQ(visited, 11);
}

TEST(VoxelMap, RandomOperationsAgainstAReference) {
  // Random insert / move / remove in a 2 m box (many voxel crossings, slot reuse); after every
  // 100 operations the map must equal the reference: forEachPoint visits exactly the live points
  // once, each voxel lists exactly the reference points of floor(p / size), numVoxels = number
  // of distinct reference keys.
  const double s = 0.3;
  VoxelMap map(VoxelMapOptions{s});
  std::map<uint64_t, Vec3> ref;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> U(-1.0, 1.0);
  std::uniform_int_distribution<int> op(0, 9), idd(0, 599);
  for (int it = 0; it < 6000; ++it) {
    const uint64_t id = idd(rng);
    const int o = op(rng);
    // Draws in named locals, last argument first: the order gcc evaluated the former
    // Vec3(U(rng), U(rng), U(rng)) in (argument order is unspecified: clang goes left to right),
    // so the data stay gcc's on every compiler.
    const double uz = U(rng), uy = U(rng), ux = U(rng);
    const Vec3 p(ux, uy, uz);
    if (o < 5) {
      EXPECT_EQ(map.insert(id, p, 0.0, 1), ref.count(id) == 0);
      ref.emplace(id, p);
    } else if (o < 8) {
      const bool known = ref.count(id) > 0;
      // Small moves (crossing a face now and then) and large ones.
      Vec3 q = p;
      if (known && o == 5) {
        const double dz = U(rng), dy = U(rng), dx = U(rng);
        q = ref[id] + 0.05 * Vec3(dx, dy, dz);
      }
      EXPECT_EQ(map.move(id, q), known);
      if (known) ref[id] = q;
    } else {
      EXPECT_EQ(map.remove(id), ref.erase(id) == 1);
    }
    if (it % 100 != 99) continue;
    ASSERT_EQ(map.size(), ref.size());
    std::map<uint64_t, int> seen;
    map.forEachPoint([&](const MapPoint& m) {
      ++seen[m.id];
      auto r = ref.find(m.id);
      ASSERT_NE(r, ref.end());
      EXPECT_EQ(m.p_FinG, r->second);
      EXPECT_EQ(m.voxel, refKey(m.p_FinG, s));
    });
    ASSERT_EQ(seen.size(), ref.size());
    for (const auto& [i, n] : seen) EXPECT_EQ(n, 1);
    std::map<K, std::set<uint64_t>> vox;
    for (const auto& [i, q] : ref) vox[tk(refKey(q, s))].insert(i);
    ASSERT_EQ(map.numVoxels(), vox.size());
    for (const auto& [k, ids] : vox) {
      const VoxelMap::Voxel* v = map.voxel(fromK(k));
      ASSERT_NE(v, nullptr);
      std::set<uint64_t> got;
      for (uint32_t slot : v->slots) got.insert(map.point(slot).id);
      EXPECT_EQ(got, ids);
      EXPECT_EQ(v->slots.size(), ids.size());
    }
    for (const auto& [i, q] : ref) EXPECT_EQ(map.find(i)->p_FinG, q);
  }
}

TEST(VoxelMap, OptionsValidate) {
  EXPECT_EQ(VoxelMapOptions{0.3}.validate(), "");
  EXPECT_NE(VoxelMapOptions{0.0}.validate(), "");
  EXPECT_NE(VoxelMapOptions{-1.0}.validate(), "");
  EXPECT_NE(VoxelMapOptions{kNaN}.validate(), "");
  EXPECT_NE(VoxelMapOptions{1000.0}.validate(), "");
}

// ------------------------------------------------------------------------------------------------
// PointManager
// ------------------------------------------------------------------------------------------------

Candidate cand(uint64_t id, const Vec3& p, int obs) { return Candidate{id, p, 0.0, obs}; }

// n candidates inside voxel (0, 0, 0) on a grid of step 0.06 m (> min_distance 0.05): rows of 5
// along x at height z, starting at y and stepping 0.06 in y every 5 (n <= 15).
std::vector<Candidate> rowInVoxel(uint64_t first_id, int n, int obs, double y = 0.15,
                                  double z = 0.15) {
  std::vector<Candidate> b;
  for (int i = 0; i < n; ++i)
    b.push_back(cand(first_id + i, Vec3(0.01 + 0.06 * (i % 5), y + 0.06 * (i / 5), z), obs));
  return b;
}

TEST(PointManager, CapacityRejectsExactlyTheSurplus) {
  VoxelMap map;
  PointManager pm;  // defaults: capacity 5, kReject, min_distance 0.05, min_observations 6
  ASSERT_EQ(pm.options().validate(), "");
  // 8 candidates in voxel (0,0,0), pairwise >= 0.06 apart, equal observations: batch order kept
  // (stable ranking), so the first 5 are accepted and the last 3 refused by capacity.
  const std::vector<Candidate> b = rowInVoxel(1, 8, 10, 0.05);
  for (const Candidate& c : b) ASSERT_EQ(map.keyOf(c.p_FinG), (VoxelKey{0, 0, 0}));
  std::vector<Decision> dec;
  std::vector<uint64_t> ev;
  ManagementStats st;
  pm.registerBatch(map, b, &dec, &ev, &st);
  ASSERT_EQ(dec.size(), 8u);
  for (int i = 0; i < 8; ++i)
    EXPECT_EQ(dec[i], i < 5 ? Decision::kAccepted : Decision::kCapacity) << i;
  EXPECT_TRUE(ev.empty());
  EXPECT_EQ(st.candidates, 8u);
  EXPECT_EQ(st.accepted, 5u);
  EXPECT_EQ(st.rejected_capacity, 3u);
  EXPECT_EQ(st.rejected_proximity, 0u);
  EXPECT_EQ(st.rejected_temporal, 0u);
  EXPECT_EQ(st.replaced, 0u);
  EXPECT_EQ(map.size(), 5u);
  EXPECT_EQ(map.voxel(VoxelKey{0, 0, 0})->slots.size(), 5u);
  // A later batch into the full voxel: refused even with many observations (kReject); a
  // candidate in the next voxel is accepted. Counters accumulate.
  pm.registerBatch(map, {cand(20, Vec3(0.2, 0.25, 0.25), 100), cand(21, Vec3(0.4, 0.1, 0.1), 6)},
                   &dec, &ev, &st);
  EXPECT_EQ(dec[0], Decision::kCapacity);
  EXPECT_EQ(dec[1], Decision::kAccepted);
  EXPECT_EQ(st.candidates, 10u);
  EXPECT_EQ(st.accepted, 6u);
  EXPECT_EQ(st.rejected_capacity, 4u);
  EXPECT_EQ(map.size(), 6u);
  EXPECT_EQ(map.numVoxels(), 2u);
  EXPECT_STREQ(toString(Decision::kCapacity), "voxel capacity");
}

TEST(PointManager, ReplaceWeakerEvictsOnlyForStrictlyMoreObservations) {
  ManagementOptions o;
  o.full_voxel = FullVoxelPolicy::kReplaceWeaker;
  PointManager pm(o);
  VoxelMap map;
  // Residents with observations 9, 7, 11, 7, 10 (ids 1..5): two weakest tie at 7 (ids 2, 4).
  std::vector<Candidate> b = rowInVoxel(1, 5, 0, 0.05);
  const int obs[5] = {9, 7, 11, 7, 10};
  for (int i = 0; i < 5; ++i) b[i].observations = obs[i];
  ManagementStats st;
  std::vector<Decision> dec;
  std::vector<uint64_t> ev;
  pm.registerBatch(map, b, &dec, &ev, &st);
  ASSERT_EQ(st.accepted, 5u);
  // Equal observations (7): refused, nothing evicted.
  const Vec3 free_spot(0.25, 0.25, 0.25);
  pm.registerBatch(map, {cand(50, free_spot, 7)}, &dec, &ev, &st);
  EXPECT_EQ(dec[0], Decision::kCapacity);
  EXPECT_TRUE(ev.empty());
  EXPECT_EQ(st.replaced, 0u);
  EXPECT_EQ(st.rejected_capacity, 1u);
  EXPECT_NE(map.find(2), nullptr);
  EXPECT_NE(map.find(4), nullptr);
  // 8 > 7: evicts the weakest; of the two 7s the newest (id 4, inserted after id 2).
  pm.registerBatch(map, {cand(51, free_spot, 8)}, &dec, &ev, &st);
  EXPECT_EQ(dec[0], Decision::kAccepted);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_EQ(ev[0], 4u);
  EXPECT_EQ(map.find(4), nullptr);
  EXPECT_NE(map.find(51), nullptr);
  EXPECT_EQ(map.voxel(VoxelKey{0, 0, 0})->slots.size(), 5u);
  EXPECT_EQ(st.replaced, 1u);
  EXPECT_EQ(st.accepted, 6u);
  // A batch of two strong newcomers: each evicts the then weakest (id 2 with 7, then id 51 with
  // 8); `evicted` lists this batch's evictions only, in order.
  pm.registerBatch(map, {cand(52, Vec3(0.25, 0.05, 0.25), 20), cand(53, Vec3(0.25, 0.15, 0.25), 30)},
                   &dec, &ev, &st);
  EXPECT_EQ(dec[0], Decision::kAccepted);
  EXPECT_EQ(dec[1], Decision::kAccepted);
  ASSERT_EQ(ev.size(), 2u);
  EXPECT_EQ(ev[0], 2u);   // 53 (30 obs) is ranked first and evicts the weakest: id 2 (7)
  EXPECT_EQ(ev[1], 51u);  // then 52 (20 obs) evicts 51 (8)
  EXPECT_EQ(st.replaced, 3u);
  EXPECT_EQ(map.size(), 5u);
  std::set<int> left;
  for (uint32_t s : map.voxel(VoxelKey{0, 0, 0})->slots) left.insert(map.point(s).observations);
  EXPECT_EQ(left, (std::set<int>{9, 10, 11, 20, 30}));
  // kReject with the same setup never evicts.
  VoxelMap map2;
  PointManager rej;
  pm = rej;
  pm.registerBatch(map2, b, &dec, &ev, &st);
  pm.registerBatch(map2, {cand(51, free_spot, 1000)}, &dec, &ev, &st);
  EXPECT_EQ(dec[0], Decision::kCapacity);
  EXPECT_TRUE(ev.empty());
}

TEST(PointManager, ProximityCullingWorksAcrossVoxelFaces) {
  VoxelMap map;
  PointManager pm;  // min_distance 0.05
  ManagementStats st;
  std::vector<Decision> dec;
  pm.registerBatch(map, {cand(1, Vec3(0.299, 0.15, 0.15), 10), cand(2, Vec3(0.299, 0.299, 0.299), 10),
                         cand(3, Vec3(-0.001, 0.15, 0.15), 10)},
                   &dec, nullptr, &st);
  ASSERT_EQ(st.accepted, 3u);
  ASSERT_EQ(map.numVoxels(), 2u);
  // 0.011 m from point 1 but in voxel (1,0,0): refused.
  // 0.0035 m from point 2 across a corner (voxel (1,1,1)): refused.
  // 0.002 m from point 3 across the face x = 0 (voxel (0,0,0) vs (-1,0,0)): refused.
  // 0.061 m from point 1 across the face: accepted.
  pm.registerBatch(map, {cand(10, Vec3(0.31, 0.15, 0.15), 10), cand(11, Vec3(0.301, 0.301, 0.301), 10),
                         cand(12, Vec3(0.001, 0.15, 0.15), 10), cand(13, Vec3(0.36, 0.15, 0.15), 10)},
                   &dec, nullptr, &st);
  EXPECT_EQ(dec[0], Decision::kProximity);
  EXPECT_EQ(dec[1], Decision::kProximity);
  EXPECT_EQ(dec[2], Decision::kProximity);
  EXPECT_EQ(dec[3], Decision::kAccepted);
  EXPECT_EQ(st.rejected_proximity, 3u);
  EXPECT_EQ(st.accepted, 4u);
  // Inside one batch: the second of two close newcomers meets the first, now in the map.
  pm.registerBatch(map, {cand(20, Vec3(1.0, 1.0, 1.0), 10), cand(21, Vec3(1.0, 1.0, 1.04), 10)},
                   &dec, nullptr, &st);
  EXPECT_EQ(dec[0], Decision::kAccepted);
  EXPECT_EQ(dec[1], Decision::kProximity);
  // min_distance larger than the voxel (0.7 m with 0.3 m voxels): two voxels apart and more.
  ManagementOptions far;
  far.min_distance = 0.7;
  PointManager pmf(far);
  VoxelMap m2;
  pmf.registerBatch(m2, {cand(1, Vec3(0.01, 0.01, 0.01), 10)}, &dec, nullptr, &st);
  pmf.registerBatch(m2, {cand(2, Vec3(0.69, 0.01, 0.01), 10), cand(3, Vec3(-0.39, -0.39, -0.39), 10),
                         cand(4, Vec3(0.72, 0.01, 0.01), 10), cand(5, Vec3(-0.40, -0.40, -0.40), 10)},
                    &dec, nullptr, &st);
  ASSERT_EQ(m2.keyOf(Vec3(0.69, 0.01, 0.01)), (VoxelKey{2, 0, 0}));
  ASSERT_EQ(m2.keyOf(Vec3(-0.39, -0.39, -0.39)), (VoxelKey{-2, -2, -2}));
  EXPECT_EQ(dec[0], Decision::kProximity);  // 0.68 m, two voxels along x
  EXPECT_EQ(dec[1], Decision::kProximity);  // 0.40 sqrt(3) = 0.693 m, two voxels diagonally
  EXPECT_EQ(dec[2], Decision::kAccepted);   // 0.71 m
  EXPECT_EQ(dec[3], Decision::kAccepted);   // 0.41 sqrt(3) = 0.710 m
}

TEST(PointManager, TemporalConsistencyRanksTheBatchByObservations) {
  // A voxel with 3 residents (capacity 5) and 4 newcomers with 6, 20, 8, 15 observations: the
  // 20 and the 15 win the two free places whatever the batch order (all 24 permutations).
  std::vector<Candidate> nc = {cand(101, Vec3(0.05, 0.25, 0.05), 6), cand(102, Vec3(0.12, 0.25, 0.05), 20),
                               cand(103, Vec3(0.19, 0.25, 0.05), 8), cand(104, Vec3(0.26, 0.25, 0.05), 15)};
  std::vector<int> perm = {0, 1, 2, 3};
  int runs = 0;
  do {
    VoxelMap map;
    PointManager pm;
    ManagementStats st;
    std::vector<Decision> dec;
    pm.registerBatch(map, rowInVoxel(1, 3, 10, 0.05), &dec, nullptr, &st);
    ASSERT_EQ(st.accepted, 3u);
    std::vector<Candidate> b;
    for (int i : perm) b.push_back(nc[i]);
    pm.registerBatch(map, b, &dec, nullptr, &st);
    for (std::size_t i = 0; i < b.size(); ++i) {
      const bool win = b[i].observations >= 15;
      EXPECT_EQ(dec[i], win ? Decision::kAccepted : Decision::kCapacity) << b[i].id;
      EXPECT_EQ(map.find(b[i].id) != nullptr, win);
    }
    EXPECT_EQ(st.accepted, 5u);
    EXPECT_EQ(st.rejected_capacity, 2u);
    ++runs;
  } while (std::next_permutation(perm.begin(), perm.end()));
  EXPECT_EQ(runs, 24);
  // Short tracks are refused outright (min_observations 6): 5 refused, 6 accepted.
  VoxelMap map;
  PointManager pm;
  ManagementStats st;
  std::vector<Decision> dec;
  pm.registerBatch(map, {cand(1, Vec3(1, 1, 1), 5), cand(2, Vec3(2, 2, 2), 6), cand(3, Vec3(3, 3, 3), 0)},
                   &dec, nullptr, &st);
  EXPECT_EQ(dec[0], Decision::kTemporal);
  EXPECT_EQ(dec[1], Decision::kAccepted);
  EXPECT_EQ(dec[2], Decision::kTemporal);
  EXPECT_EQ(st.rejected_temporal, 2u);
  EXPECT_EQ(st.accepted, 1u);
  // With the filter switched off: batch order decides and short tracks pass.
  ManagementOptions o;
  o.temporal_consistency = false;
  PointManager off(o);
  VoxelMap m2;
  ManagementStats s2;
  off.registerBatch(m2, rowInVoxel(1, 3, 10, 0.05), &dec, nullptr, &s2);
  off.registerBatch(m2, nc, &dec, nullptr, &s2);  // batch order 6, 20, 8, 15
  EXPECT_EQ(dec[0], Decision::kAccepted);
  EXPECT_EQ(dec[1], Decision::kAccepted);
  EXPECT_EQ(dec[2], Decision::kCapacity);
  EXPECT_EQ(dec[3], Decision::kCapacity);
  off.registerBatch(m2, {cand(200, Vec3(5, 5, 5), 1)}, &dec, nullptr, &s2);
  EXPECT_EQ(dec[0], Decision::kAccepted);
  EXPECT_EQ(s2.rejected_temporal, 0u);
}

TEST(PointManager, DisabledAcceptsEverything) {
  ManagementOptions o;
  o.enabled = false;
  PointManager pm(o);
  VoxelMap map;
  // 12 candidates in one voxel (above capacity 5 and above the voxel's 8 inline slots), some
  // 1 mm apart, some with 1 observation: all registered.
  std::vector<Candidate> b;
  for (int i = 0; i < 12; ++i) b.push_back(cand(i + 1, Vec3(0.1 + 0.001 * i, 0.1, 0.1), i % 3));
  std::vector<Decision> dec;
  ManagementStats st;
  pm.registerBatch(map, b, &dec, nullptr, &st);
  for (int i = 0; i < 12; ++i) EXPECT_EQ(dec[i], Decision::kAccepted) << i;
  EXPECT_EQ(st.accepted, 12u);
  EXPECT_EQ(st.rejected_capacity + st.rejected_proximity + st.rejected_temporal, 0u);
  EXPECT_EQ(map.voxel(VoxelKey{0, 0, 0})->slots.size(), 12u);
  // Invalid candidates are still refused (duplicate id, non-finite): kInvalid, no reject counter.
  pm.registerBatch(map, {cand(1, Vec3(2, 2, 2), 10), cand(99, Vec3(kNaN, 0, 0), 10)}, &dec, nullptr,
                   &st);
  EXPECT_EQ(dec[0], Decision::kInvalid);
  EXPECT_EQ(dec[1], Decision::kInvalid);
  EXPECT_EQ(st.candidates, 14u);
  EXPECT_EQ(st.accepted, 12u);
  EXPECT_EQ(map.size(), 12u);
}

// Brute-force model of the cascade (header of point_manager.h): plain vectors, all-pairs
// distances, voxel occupancy by counting floor(p / size).
struct RefManager {
  struct P {
    uint64_t id;
    Vec3 p;
    int obs;
    uint64_t seq;
  };
  ManagementOptions o;
  double size;
  std::vector<P> pts;
  uint64_t seq = 0;
  ManagementStats st;
  void reg(const std::vector<Candidate>& b, std::vector<Decision>* dec, std::vector<uint64_t>* ev) {
    dec->assign(b.size(), Decision::kInvalid);
    ev->clear();
    st.candidates += b.size();
    std::vector<int> order(b.size());
    for (std::size_t i = 0; i < b.size(); ++i) order[i] = static_cast<int>(i);
    if (o.enabled && o.temporal_consistency)
      std::stable_sort(order.begin(), order.end(),
                       [&](int x, int y) { return b[x].observations > b[y].observations; });
    for (int i : order) {
      const Candidate& c = b[i];
      bool dup = false;
      for (const P& q : pts) dup |= q.id == c.id;
      if (!c.p_FinG.allFinite() || dup) continue;
      if (o.enabled && o.temporal_consistency && c.observations < o.min_observations) {
        (*dec)[i] = Decision::kTemporal;
        ++st.rejected_temporal;
        continue;
      }
      if (o.enabled && o.proximity_culling && o.min_distance > 0) {
        bool close = false;
        for (const P& q : pts) close |= (q.p - c.p_FinG).norm() < o.min_distance;
        if (close) {
          (*dec)[i] = Decision::kProximity;
          ++st.rejected_proximity;
          continue;
        }
      }
      if (o.enabled && o.capacity_limit) {
        const VoxelKey k = refKey(c.p_FinG, size);
        int n = 0, weakest = -1;
        for (std::size_t j = 0; j < pts.size(); ++j) {
          if (refKey(pts[j].p, size) != k) continue;
          ++n;
          if (weakest < 0 || pts[j].obs < pts[weakest].obs ||
              (pts[j].obs == pts[weakest].obs && pts[j].seq > pts[weakest].seq))
            weakest = static_cast<int>(j);
        }
        if (n >= o.capacity) {
          if (o.full_voxel == FullVoxelPolicy::kReplaceWeaker && c.observations > pts[weakest].obs) {
            ev->push_back(pts[weakest].id);
            pts.erase(pts.begin() + weakest);
            ++st.replaced;
          } else {
            (*dec)[i] = Decision::kCapacity;
            ++st.rejected_capacity;
            continue;
          }
        }
      }
      pts.push_back({c.id, c.p_FinG, c.observations, seq++});
      (*dec)[i] = Decision::kAccepted;
      ++st.accepted;
    }
  }
};

TEST(PointManager, RandomBatchesAgainstABruteForceReference) {
  // Dense random candidates in a 1.2 m cube (64 voxels): every filter fires often. Four
  // configurations: the default, kReplaceWeaker, a min_distance above the voxel size, and
  // management off; plus duplicate ids and non-finite points in the batches.
  struct Cfg {
    FullVoxelPolicy pol;
    double min_d;
    bool enabled;
    int cap;
  };
  for (const Cfg& cfg : {Cfg{FullVoxelPolicy::kReject, 0.05, true, 5},
                         Cfg{FullVoxelPolicy::kReplaceWeaker, 0.05, true, 5},
                         Cfg{FullVoxelPolicy::kReplaceWeaker, 0.32, true, 1},
                         Cfg{FullVoxelPolicy::kReject, 0.05, false, 5}}) {
    ManagementOptions o;
    o.full_voxel = cfg.pol;
    o.min_distance = cfg.min_d;
    o.enabled = cfg.enabled;
    o.capacity = cfg.cap;
    ASSERT_EQ(o.validate(), "");
    PointManager pm(o);
    VoxelMap map;
    RefManager ref{o, map.voxelSize(), {}, 0, {}};
    ManagementStats st;
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> U(0.0, 1.2);
    std::uniform_int_distribution<int> ob(0, 30), bs(1, 20), pick(0, 99);
    uint64_t next_id = 1;
    for (int batch = 0; batch < 150; ++batch) {
      std::vector<Candidate> b;
      const int n = bs(rng);
      for (int i = 0; i < n; ++i) {
        const int obs = ob(rng);
        const double uz = U(rng), uy = U(rng), ux = U(rng);
        Candidate c = cand(next_id++, Vec3(ux, uy, uz), obs);
        const int r = pick(rng);
        if (r < 3) c.p_FinG.y() = kNaN;
        if (r >= 3 && r < 6 && next_id > 10) c.id = 1 + next_id % 9;  // likely in the map
        b.push_back(c);
      }
      std::vector<Decision> dec, rdec;
      std::vector<uint64_t> ev, rev;
      pm.registerBatch(map, b, &dec, &ev, &st);
      ref.reg(b, &rdec, &rev);
      ASSERT_EQ(dec, rdec) << "batch " << batch;
      ASSERT_EQ(ev, rev) << "batch " << batch;
      ASSERT_EQ(map.size(), ref.pts.size());
      for (const RefManager::P& q : ref.pts) {
        const MapPoint* m = map.find(q.id);
        ASSERT_NE(m, nullptr);
        EXPECT_EQ(m->p_FinG, q.p);
        EXPECT_EQ(m->observations, q.obs);
      }
    }
    EXPECT_EQ(st.candidates, ref.st.candidates);
    EXPECT_EQ(st.accepted, ref.st.accepted);
    EXPECT_EQ(st.rejected_temporal, ref.st.rejected_temporal);
    EXPECT_EQ(st.rejected_proximity, ref.st.rejected_proximity);
    EXPECT_EQ(st.rejected_capacity, ref.st.rejected_capacity);
    EXPECT_EQ(st.replaced, ref.st.replaced);
    // Every filter did fire in the enabled configurations (the test exercises them).
    if (cfg.enabled) {
      EXPECT_GT(st.rejected_temporal, 0u);
      EXPECT_GT(st.rejected_proximity, 0u);
      EXPECT_GT(st.rejected_capacity, 0u);
      if (cfg.pol == FullVoxelPolicy::kReplaceWeaker) {
        EXPECT_GT(st.replaced, 0u);
      }
      // The capacity holds in every voxel.
      std::map<K, int> occ;
      map.forEachPoint([&](const MapPoint& m) { ++occ[tk(m.voxel)]; });
      for (const auto& [k, c] : occ) EXPECT_LE(c, cfg.cap);
    }
  }
}

// ------------------------------------------------------------------------------------------------
// Frustum and PointSelector
// ------------------------------------------------------------------------------------------------

using test_support::pinhole;  // tests/voxelmap/pinhole_camera.h

Frustum stereo(const Vec3& p_CinG, double yaw, double baseline = 0.1) {
  Frustum f;
  f.cam[0] = pinhole(p_CinG, yaw);
  f.cam[1] = pinhole(p_CinG + baseline * Vec3(std::sin(yaw), -std::cos(yaw), 0.0), yaw);
  f.num_cams = 2;
  f.near = 0.1;
  f.far = 20.0;
  return f;
}

TEST(Frustum, SpheresInFrontBehindOutsideAndStraddling) {
  Frustum f;
  f.num_cams = 1;
  f.cam[0] = pinhole(Vec3::Zero(), 0.0);  // looks along +x, image x along -y, image y along -z
  f.near = 0.1;
  f.far = 20.0;
  f.margin_px = 10.0;
  // In front, inside the image.
  EXPECT_TRUE(f.intersectsSphere(Vec3(5.0, 0.0, 0.0), 0.1));
  EXPECT_TRUE(f.intersectsSphere(Vec3(5.0, 3.0, -2.0), 0.1));  // u = 128, v = 368
  // Behind the camera.
  EXPECT_FALSE(f.intersectsSphere(Vec3(-5.0, 0.0, 0.0), 0.1));
  EXPECT_FALSE(f.intersectsSphere(Vec3(-0.5, 0.0, 0.0), 0.3));  // z + r = -0.2 < near
  // Far outside the image (projects at u = -2880) and above (v = -400).
  EXPECT_FALSE(f.intersectsSphere(Vec3(5.0, 50.0, 0.0), 0.1));
  EXPECT_FALSE(f.intersectsSphere(Vec3(5.0, 0.0, 10.0), 0.1));
  // Beyond far / before near.
  EXPECT_FALSE(f.intersectsSphere(Vec3(25.0, 0.0, 0.0), 1.0));
  EXPECT_FALSE(f.intersectsSphere(Vec3(0.05, 0.0, 0.0), 0.01));
  // Straddling the right border (u = 640 at y = -z_C): centre 25 px outside, radius 32 px.
  const double z = 5.0;
  EXPECT_TRUE(f.intersectsSphere(Vec3(z, -(z + 25.0 * z / 320.0), 0.0), 0.5));
  // Straddling the bottom border (v = 480 at -z_G = 0.75 z_C): centre on it.
  EXPECT_TRUE(f.intersectsSphere(Vec3(z, 0.0, -0.75 * z), 0.2));
  // The same sphere outside the image by 5 radii + margin is out.
  EXPECT_FALSE(f.intersectsSphere(Vec3(z, -(z + 200.0 * z / 320.0), 0.0), 0.5));
  // A sphere containing the camera centre covers every pixel.
  EXPECT_TRUE(f.intersectsSphere(Vec3(0.1, 0.0, 0.0), 0.3));
  // Stereo: a sphere seen only by the second camera (3 m to the right, along -y).
  Frustum s = f;
  s.num_cams = 2;
  s.cam[1] = pinhole(Vec3(0.0, -3.0, 0.0), 0.0);
  const Vec3 only_right(1.0, -3.9, 0.0);  // cam 0: u = 320 + 320 * 3.9 = 1568; cam 1: u = 608
  EXPECT_FALSE(f.intersectsSphere(only_right, 0.01));
  EXPECT_TRUE(s.intersectsSphere(only_right, 0.01));
}

TEST(Frustum, ConservativeForSpheresReachingIntoTheView) {
  // Brute force: random spheres around the view; a sphere of which some sampled point (surface
  // and interior) projects into the image with a depth in [near, far] must be reported in.
  Frustum f;
  f.num_cams = 1;
  f.cam[0] = pinhole(Vec3::Zero(), 0.0);
  f.near = 0.1;
  f.far = 20.0;
  f.margin_px = 10.0;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-1.0, 1.0), U01(0.0, 1.0);
  std::normal_distribution<double> N;
  int in = 0, out = 0, missed = 0;
  for (int t = 0; t < 20000; ++t) {
    const double r = 0.26 * (0.5 + U01(rng));  // around the half-diagonal of a 0.3 m voxel
    const double zc = 0.3 + 6.0 * U01(rng);
    const double uy = U(rng), ux = U(rng);
    const Vec3 cC(2.0 * zc * ux, 1.5 * zc * uy, zc);  // camera frame
    const Vec3 cG = f.cam[0].R_GtoC.transpose() * (cC - f.cam[0].p_GinC);
    const bool got = f.intersectsSphere(cG, r);
    got ? ++in : ++out;
    if (got) continue;
    for (int s = 0; s < 100; ++s) {
      const double nz = N(rng), ny = N(rng), nx = N(rng);
      const Vec3 d(nx, ny, nz);
      const Vec3 q = cC + r * std::cbrt(U01(rng)) * d.normalized();
      if (q.z() < f.near || q.z() > f.far) continue;
      const double u = 320 * q.x() / q.z() + 320, v = 320 * q.y() / q.z() + 240;
      if (u >= 0 && u <= 640 && v >= 0 && v <= 480) {
        ++missed;
        break;
      }
    }
  }
  EXPECT_GT(in, 1000);
  EXPECT_GT(out, 1000);
  EXPECT_EQ(missed, 0);
}

TEST(Frustum, PinholeBoundWithoutMarginOffAxis) {
  // Regression. With margin_px = 0 the test must still be conservative for a pinhole camera
  // ("true when a sphere reaches into the view"; the margin is for distortion). An earlier
  // version bounded the sphere's image by f r / (z - r) around the centre's projection, which
  // holds on the optical axis only: off-axis the image of a sphere is stretched radially (by up
  // to 1 / cos^2 of the ray angle, 2x at the 45 deg border of this camera). Here a voxel's
  // bounding sphere (r = 0.26 m, the half-diagonal of 0.3 m) at depth
  // 1.733 m crosses the right side plane of the view pyramid by 3.8 cm; its point nearest the
  // plane projects at u = 631, inside the 640 px image, the old test reported it out (its
  // centre projects at 698, the on-axis bound gives 56.5 px: 641.5 > 640).
  Frustum f;
  f.num_cams = 1;
  f.cam[0] = pinhole(Vec3::Zero(), 0.0);
  f.margin_px = 0.0;
  const double r = 0.26, z = 1.7325, d = 0.222;    // d: distance of the centre to the plane x = z
  const Vec3 cC(z + d * std::sqrt(2.0), 0.0, z);   // camera frame
  const Vec3 n = Vec3(1.0, 0.0, -1.0).normalized();  // outward normal of the right side plane
  const Vec3 q = cC - r * n;                          // the sphere's point deepest in the view
  const double u = 320 * q.x() / q.z() + 320;
  ASSERT_LT(u, 632.0);
  ASSERT_GT(q.z(), f.near);
  const Vec3 cG = f.cam[0].R_GtoC.transpose() * (cC - f.cam[0].p_GinC);
  EXPECT_TRUE(f.intersectsSphere(cG, r)) << "a sphere reaching 9 px into the image is culled";
}

// A room [0, 6] x [0, 4] x [0, 3] with points on its six surfaces and some clutter inside,
// observations in [1, 25]; a fifth of the points are removed and as many inserted again, so that
// slots are reused and slot order differs from insertion order.
struct Room {
  VoxelMap map;
  std::vector<uint64_t> inserted;  // ids in insertion order (successful insertions only)
  explicit Room(int n, uint64_t seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> U(0.0, 1.0);
    std::uniform_int_distribution<int> ob(1, 25);
    uint64_t id = 1000;
    auto randomPoint = [&]() {
      const double a = U(rng), b = U(rng), side = U(rng);
      const double area[6] = {24, 24, 18, 18, 12, 12};  // z=0, z=3, y=0, y=4, x=0, x=6
      double t = side * 108.0;
      int face = 0;
      while (face < 5 && t > area[face]) t -= area[face++];
      if (U(rng) < 0.1) return Vec3(6 * a, 4 * b, 3 * U(rng));  // clutter
      switch (face) {
        case 0: return Vec3(6 * a, 4 * b, 0.0);
        case 1: return Vec3(6 * a, 4 * b, 3.0);
        case 2: return Vec3(6 * a, 0.0, 3 * b);
        case 3: return Vec3(6 * a, 4.0, 3 * b);
        case 4: return Vec3(0.0, 4 * a, 3 * b);
        default: return Vec3(6.0, 4 * a, 3 * b);
      }
    };
    auto add = [&]() {
      const uint64_t i = id;
      id += 1 + (rng() % 3);
      const int obs = ob(rng);
      const Vec3 p = randomPoint();
      if (map.insert(i, p, 0.0, obs)) inserted.push_back(i);
    };
    for (int i = 0; i < n; ++i) add();
    std::vector<uint64_t> ids = inserted;
    std::shuffle(ids.begin(), ids.end(), rng);
    for (int i = 0; i < n / 5; ++i) map.remove(ids[i]);
    for (int i = 0; i < n / 5; ++i) add();
  }
};

bool usableId(const MapPoint& m) { return m.id % 7 != 3; }

// Brute force of the selection's voxel sets (header of point_selector.h).
struct RefSelection {
  int seed_voxels = 0;
  std::set<K> visited, kept;
  std::map<K, std::vector<const MapPoint*>> groups;  // usable points of kept voxels, best first
  std::map<uint64_t, K> voxel_of;                    // id -> voxel, for the candidates
  int candidates = 0;
};

RefSelection reference(const VoxelMap& map, const std::vector<Vec3>& seeds, const Frustum& fr,
                       int R, bool use_frustum, bool (*usable)(const MapPoint&)) {
  RefSelection r;
  const double s = map.voxelSize();
  std::set<K> seed_keys;
  for (const Vec3& p : seeds)
    if (p.allFinite()) seed_keys.insert(tk(refKey(p, s)));
  r.seed_voxels = static_cast<int>(seed_keys.size());
  std::map<K, std::vector<const MapPoint*>> occupied;
  map.forEachPoint([&](const MapPoint& m) { occupied[tk(refKey(m.p_FinG, s))].push_back(&m); });
  const double half_diag = 0.5 * std::sqrt(3.0) * s;
  for (const auto& [k, pts] : occupied) {
    bool near = false;
    for (const K& sk : seed_keys) near |= chebyshev(fromK(k), fromK(sk)) <= R;
    if (!near) continue;
    r.visited.insert(k);
    const VoxelKey key = fromK(k);
    const Vec3 c((key.x + 0.5) * s, (key.y + 0.5) * s, (key.z + 0.5) * s);
    if (use_frustum && !fr.intersectsSphere(c, half_diag)) continue;
    r.kept.insert(k);
    std::vector<const MapPoint*> g;
    for (const MapPoint* m : pts)
      if (usable(*m)) g.push_back(m);
    std::sort(g.begin(), g.end(),
              [](const MapPoint* a, const MapPoint* b) { return a->observations > b->observations; });
    r.candidates += static_cast<int>(g.size());
    for (const MapPoint* m : g) r.voxel_of[m->id] = k;
    if (!g.empty()) r.groups[k] = g;
  }
  return r;
}

// Checks one voxel-mode selection against the reference: ids unique, usable, from kept voxels;
// the r-th point a voxel gives has the r-th highest observation count of its usable points
// (best first); round robin: before any voxel gives its c-th point, every voxel with >= c - 1
// usable points has given c - 1; the count is min(budget, candidates).
void checkSelection(const VoxelMap& map, const std::vector<uint64_t>& out, const RefSelection& ref,
                    int budget, bool (*usable)(const MapPoint&)) {
  ASSERT_EQ(static_cast<int>(out.size()), std::min(budget, ref.candidates));
  std::set<uint64_t> uniq(out.begin(), out.end());
  EXPECT_EQ(uniq.size(), out.size()) << "an id selected twice";
  std::map<K, int> given;
  for (const auto& [k, g] : ref.groups) given[k] = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const MapPoint* m = map.find(out[i]);
    ASSERT_NE(m, nullptr);
    EXPECT_TRUE(usable(*m));
    auto v = ref.voxel_of.find(out[i]);
    ASSERT_NE(v, ref.voxel_of.end()) << "selected point not a candidate of a kept voxel";
    const auto& g = ref.groups.at(v->second);
    const int c = ++given[v->second];
    ASSERT_LE(c, static_cast<int>(g.size()));
    EXPECT_EQ(m->observations, g[c - 1]->observations) << "not the voxel's rank-" << c << " point";
    for (const auto& [k, n] : given)
      if (static_cast<int>(ref.groups.at(k).size()) >= c - 1 && k != v->second) {
        ASSERT_GE(n, c - 1) << "round robin broken at output " << i;
      }
  }
}

// Seeds: up to n map points visible in camera 0 (what the current stereo matches triangulate
// to), jittered by 2 cm, plus one non-finite seed (ignored).
std::vector<Vec3> seedsInView(const VoxelMap& map, const Frustum& fr, int n, std::mt19937_64& rng) {
  std::vector<Vec3> vis;
  map.forEachPoint([&](const MapPoint& m) {
    const Vec3 p = fr.cam[0].R_GtoC * m.p_FinG + fr.cam[0].p_GinC;
    if (p.z() < 0.3) return;
    const double u = 320 * p.x() / p.z() + 320, v = 320 * p.y() / p.z() + 240;
    if (u >= 0 && u < 640 && v >= 0 && v < 480) vis.push_back(m.p_FinG);
  });
  std::shuffle(vis.begin(), vis.end(), rng);
  if (static_cast<int>(vis.size()) > n) vis.resize(n);
  std::normal_distribution<double> N(0.0, 0.02);
  for (Vec3& p : vis) {
    const double nz = N(rng), ny = N(rng), nx = N(rng);
    p += Vec3(nx, ny, nz);
  }
  vis.push_back(Vec3(kNaN, 1.0, 1.0));
  return vis;
}

TEST(PointSelector, VoxelModeAgainstABruteForceReference) {
  Room room(3000, 21);
  const VoxelMap& pristine = room.map;
  ASSERT_GT(pristine.size(), 2900u);
  // Every selector works on its own copy of the map; the two long-lived selectors keep their copy
  // over the 12 frames, which checks the stamps from frame to frame.
  VoxelMap map_big = pristine, map_small = pristine;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  SelectionOptions big;
  big.budget = 100000;
  ASSERT_EQ(big.validate(), "");
  SelectionOptions small;
  small.budget = 30;
  PointSelector sel_big(big), sel_small(small);
  int frames = 0, checked_small_one_per_voxel = 0;
  for (int frame = 0; frame < 12; ++frame) {
    const double uz = U(rng), uy = U(rng), ux = U(rng);
    const Vec3 pos(1.0 + 4.0 * ux, 1.0 + 2.0 * uy, 1.0 + uz);
    const double yaw = 2 * M_PI * U(rng);
    const Frustum fr = stereo(pos, yaw);
    const std::vector<Vec3> seeds = seedsInView(pristine, fr, 150, rng);
    const RefSelection ref = reference(pristine, seeds, fr, 2, true, usableId);
    ASSERT_GT(ref.candidates, 60) << "frame " << frame;
    ASSERT_GT(ref.visited.size(), ref.kept.size()) << "the frustum should cut something";
    // (a) huge budget: exactly the reference candidates; (d) stats.
    std::vector<uint64_t> out;
    SelectionStats st;
    sel_big.select(map_big, seeds, fr, usableId, &out, &st);
    std::set<uint64_t> got(out.begin(), out.end()), want;
    for (const auto& [id, k] : ref.voxel_of) want.insert(id);
    EXPECT_EQ(got, want) << "frame " << frame;
    EXPECT_EQ(st.seeds, static_cast<int>(seeds.size()));
    EXPECT_EQ(st.seed_voxels, ref.seed_voxels);
    EXPECT_EQ(st.visited_voxels, static_cast<int>(ref.visited.size()));
    EXPECT_EQ(st.frustum_voxels, static_cast<int>(ref.kept.size()));
    EXPECT_EQ(st.candidates, ref.candidates);
    EXPECT_EQ(st.selected, static_cast<int>(out.size()));
    checkSelection(pristine, out, ref, big.budget, usableId);
    // (b) budget 30: one point per voxel first (when there are >= 30 non-empty kept voxels),
    // each its voxel's best.
    sel_small.select(map_small, seeds, fr, usableId, &out, &st);
    EXPECT_EQ(st.visited_voxels, static_cast<int>(ref.visited.size()));
    EXPECT_EQ(st.frustum_voxels, static_cast<int>(ref.kept.size()));
    EXPECT_EQ(st.candidates, ref.candidates);
    EXPECT_EQ(st.selected, 30);
    checkSelection(pristine, out, ref, 30, usableId);
    if (ref.groups.size() >= 30) {
      std::set<K> vox;
      for (uint64_t id : out) vox.insert(ref.voxel_of.at(id));
      EXPECT_EQ(vox.size(), out.size()) << "a voxel gave a second point before all gave one";
      ++checked_small_one_per_voxel;
    }
    // A budget between the number of non-empty voxels and the candidates: a partial 2nd round.
    {
      SelectionOptions o;
      o.budget = static_cast<int>(ref.groups.size()) + 17;
      ASSERT_LT(o.budget, ref.candidates);
      VoxelMap m = pristine;
      PointSelector s(o);
      s.select(m, seeds, fr, usableId, &out, &st);
      checkSelection(pristine, out, ref, o.budget, usableId);
    }
    // Frustum off: every usable point of the neighbourhoods.
    {
      SelectionOptions o = big;
      o.frustum = false;
      VoxelMap m = pristine;
      PointSelector s(o);
      const RefSelection rn = reference(pristine, seeds, fr, 2, false, usableId);
      s.select(m, seeds, fr, usableId, &out, &st);
      EXPECT_EQ(st.frustum_voxels, st.visited_voxels);
      EXPECT_EQ(st.visited_voxels, static_cast<int>(rn.visited.size()));
      EXPECT_EQ(st.candidates, rn.candidates);
      checkSelection(pristine, out, rn, o.budget, usableId);
    }
    // Neighbourhood 0 (the seed voxels only) and 1 (3x3x3).
    for (int R : {0, 1}) {
      SelectionOptions o = big;
      o.neighbourhood = R;
      VoxelMap m = pristine;
      PointSelector s(o);
      const RefSelection rr = reference(pristine, seeds, fr, R, true, usableId);
      s.select(m, seeds, fr, usableId, &out, &st);
      EXPECT_EQ(st.visited_voxels, static_cast<int>(rr.visited.size())) << R;
      EXPECT_EQ(st.frustum_voxels, static_cast<int>(rr.kept.size())) << R;
      EXPECT_EQ(st.candidates, rr.candidates) << R;
      checkSelection(pristine, out, rr, o.budget, usableId);
    }
    ++frames;
  }
  EXPECT_EQ(frames, 12);
  EXPECT_GT(checked_small_one_per_voxel, 6);
}

TEST(PointSelector, RepeatedFramesGiveTheSameSelection) {
  // The per-frame visit stamps: the same frame twice through the same selector gives the same
  // output and stats (no voxel considered already visited by the previous pass).
  Room room(2000, 5);
  std::mt19937_64 rng(9);
  const Frustum fr = stereo(Vec3(1.0, 2.0, 1.5), 0.0);
  const std::vector<Vec3> seeds = seedsInView(room.map, fr, 150, rng);
  PointSelector sel;
  std::vector<uint64_t> a, b;
  SelectionStats sa, sb;
  sel.select(room.map, seeds, fr, usableId, &a, &sa);
  sel.select(room.map, seeds, fr, usableId, &b, &sb);
  EXPECT_EQ(a, b);
  EXPECT_EQ(sa.visited_voxels, sb.visited_voxels);
  EXPECT_EQ(static_cast<int>(a.size()), SelectionOptions{}.budget);
}

TEST(PointSelector, TwoSelectorsOnOneMap) {
  // Regression: the visit stamp was once counted per PointSelector but stored in the map's
  // voxels, so a second (or a fresh) selector on the same map reused stamp values, took every
  // voxel as already visited and selected nothing. The map hands out the stamps now.
  Room room(2000, 5);
  std::mt19937_64 rng(9);
  const Frustum fr = stereo(Vec3(1.0, 2.0, 1.5), 0.0);
  const std::vector<Vec3> seeds = seedsInView(room.map, fr, 150, rng);
  PointSelector first, second;
  std::vector<uint64_t> a, b;
  SelectionStats sa, sb;
  first.select(room.map, seeds, fr, usableId, &a, &sa);
  second.select(room.map, seeds, fr, usableId, &b, &sb);
  EXPECT_EQ(static_cast<int>(a.size()), SelectionOptions{}.budget);
  EXPECT_EQ(a, b);
  EXPECT_EQ(sa.visited_voxels, sb.visited_voxels);
  EXPECT_EQ(sa.candidates, sb.candidates);
}

TEST(PointSelector, SequentialModeTakesTheFirstUsablePointsInInsertionOrder) {
  Room room(3000, 33);
  // The slots were reused (Room removes and re-inserts), so slot order != insertion order: check
  // that this test can tell the two apart.
  std::vector<uint64_t> slot_order;
  room.map.forEachPoint([&](const MapPoint& m) { slot_order.push_back(m.id); });
  std::vector<uint64_t> live_inserted;
  for (uint64_t id : room.inserted)
    if (room.map.find(id)) live_inserted.push_back(id);
  ASSERT_EQ(live_inserted.size(), room.map.size());
  ASSERT_NE(slot_order, live_inserted);
  std::vector<uint64_t> want;
  for (uint64_t id : live_inserted)
    if (usableId(*room.map.find(id))) want.push_back(id);
  for (int budget : {0, 1, 30, 500, 100000}) {
    SelectionOptions o;
    o.mode = SelectionMode::kSequential;
    o.budget = budget;
    PointSelector sel(o);
    std::vector<uint64_t> out = {42};  // cleared first
    SelectionStats st;
    // Seeds and frustum are irrelevant in this mode: none given, a frustum that sees nothing.
    Frustum nothing;
    nothing.num_cams = 0;
    sel.select(room.map, {}, nothing, usableId, &out, &st);
    const std::size_t n = std::min<std::size_t>(budget, want.size());
    EXPECT_EQ(out, std::vector<uint64_t>(want.begin(), want.begin() + n)) << budget;
    EXPECT_EQ(st.candidates, static_cast<int>(want.size()));
    EXPECT_EQ(st.selected, static_cast<int>(n));
  }
}

TEST(PointSelector, UsablePredicateIsRespected) {
  Room room(2000, 8);
  std::mt19937_64 rng(4);
  const Frustum fr = stereo(Vec3(3.0, 2.0, 1.5), 1.0);
  const std::vector<Vec3> seeds = seedsInView(room.map, fr, 150, rng);
  SelectionOptions o;
  o.budget = 100000;
  PointSelector sel(o);
  std::vector<uint64_t> out;
  SelectionStats st;
  // Nothing usable: nothing selected, voxels still visited.
  sel.select(room.map, seeds, fr, [](const MapPoint&) { return false; }, &out, &st);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(st.candidates, 0);
  EXPECT_GT(st.frustum_voxels, 0);
  // Only well-observed points: all selected ones have > 20 observations, and all such points of
  // the kept voxels are selected.
  auto strong = [](const MapPoint& m) { return m.observations > 20; };
  sel.select(room.map, seeds, fr, strong, &out, &st);
  const RefSelection ref = reference(room.map, seeds, fr, 2, true,
                                     [](const MapPoint& m) { return m.observations > 20; });
  EXPECT_EQ(static_cast<int>(out.size()), ref.candidates);
  for (uint64_t id : out) EXPECT_GT(room.map.find(id)->observations, 20);
  // Sequential mode too.
  o.mode = SelectionMode::kSequential;
  PointSelector seq(o);
  seq.select(room.map, seeds, fr, strong, &out, &st);
  int n_strong = 0;
  room.map.forEachPoint([&](const MapPoint& m) { n_strong += strong(m); });
  EXPECT_EQ(static_cast<int>(out.size()), n_strong);
  for (uint64_t id : out) EXPECT_GT(room.map.find(id)->observations, 20);
  // No seeds: nothing visited.
  sel.select(room.map, {}, fr, usableId, &out, &st);
  EXPECT_TRUE(out.empty());
  EXPECT_EQ(st.visited_voxels, 0);
  EXPECT_EQ(st.seed_voxels, 0);
}

TEST(PointSelector, OptionsValidate) {
  SelectionOptions o;
  EXPECT_EQ(o.validate(), "");
  o.neighbourhood = -1;
  EXPECT_NE(o.validate(), "");
  o.neighbourhood = 6;
  EXPECT_NE(o.validate(), "");
  o = SelectionOptions{};
  o.budget = -1;
  EXPECT_NE(o.validate(), "");
  ManagementOptions m;
  EXPECT_EQ(m.validate(), "");
  m.capacity = 0;
  EXPECT_NE(m.validate(), "");
  m = ManagementOptions{};
  m.min_distance = -0.1;
  EXPECT_NE(m.validate(), "");
}

}  // namespace
