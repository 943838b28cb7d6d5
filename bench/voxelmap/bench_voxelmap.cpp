// Voxel map hot paths (estimator/voxelmap), each next to a baseline in the same binary, on maps
// of 10^3 .. 10^6 points that grow with explored space as a long run does: a single-storey
// building of 3 x 3 x 2.5 m rooms on a 4 m grid (1 m between the walls of two rooms, more than a
// 5x5x5 neighbourhood reaches), 1000 points on the inner surfaces of each room (1 cm off-plane
// noise, at most `capacity` 5 per 0.3 m voxel), 10^6 points = 1000 rooms over 128 x 128 m. Room 0
// is the same in every map (seeded by room) and nothing else is within reach of its
// neighbourhoods, so a frame that looks at it does the same selection work whatever the map size.
//  - BM_Select_Voxel: PointSelector on one frame (~150 seeds on the wall in view, 5x5x5
//    neighbourhoods, budget 30, stereo frustum of 640x480 fx = 320 cameras) vs
//    BM_Select_NaiveFrustum: one global std::vector of points, each projected into both
//    cameras, then the 30 best-observed of those in an image. Counters: the selection's stats,
//    the neighbour keys of the seed voxels (lookups without PointSelector's stamp grid) vs the
//    distinct keys among them (with it), and its spread over the image (cells of a 4x4 grid
//    holding a selected point vs a seed).
//  - BM_Manage_*: PointManager::registerBatch of 10 candidates into the last explored room,
//    then as many removals (oldest first) as acceptances, so N stays constant.
//  - BM_Rebucket_*: VoxelMap::move of 40 in-state points by 2-5 cm and back (some cross a face).
//  - BM_RemoveInsert_*: remove the oldest point and insert a new one at its place.
//  - BM_Lookup_*: random voxel lookups, half hits, half misses next to occupied voxels.
// The *_Std baselines run the same operation on StdVoxelMap below: the same layout with
// std::unordered_map<VoxelKey, std::vector<uint32_t>, VoxelKeyHash> for the voxels and
// std::unordered_map<uint64_t, uint32_t> for the ids (what Abseil's flat_hash_map replaces).
// Maps are built once per size and group of benchmarks (static cache; the group's maps are
// dropped when the next group starts, to bound memory); a mutating benchmark keeps N constant.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <map>
#include <memory>
#include <numeric>
#include <random>
#include <string>
#include <tuple>
#include <type_traits>
#include <unordered_map>
#include <vector>

#include "estimator/voxelmap/point_manager.h"
#include "estimator/voxelmap/point_selector.h"
#include "estimator/voxelmap/voxel_map.h"
#include "tests/voxelmap/pinhole_camera.h"

using namespace esvio::voxelmap;

namespace {

constexpr double kVoxel = 0.3;
constexpr int kCapacity = 5;
constexpr int kPointsPerRoom = 1000;
constexpr double kRoom = 4.0, kWall = 0.5, kHeight = 2.5;

// ---- the std baseline ---------------------------------------------------------------------------

struct StdVoxelMap {
  explicit StdVoxelMap(double size) : inv(1.0 / size) {}
  double inv;
  std::vector<MapPoint> points;
  std::vector<uint8_t> live;
  std::vector<uint32_t> free_slots;
  std::unordered_map<uint64_t, uint32_t> index;
  std::unordered_map<VoxelKey, std::vector<uint32_t>, VoxelKeyHash> voxels;
  uint64_t next_sequence = 0;

  VoxelKey keyOf(const Vec3& p) const { return voxelKeyOf(p, inv); }
  double voxelSize() const { return 1.0 / inv; }
  std::size_t size() const { return index.size(); }
  const MapPoint& point(uint32_t s) const { return points[s]; }
  const std::vector<uint32_t>* voxel(const VoxelKey& k) const {
    auto it = voxels.find(k);
    return it == voxels.end() ? nullptr : &it->second;
  }
  const MapPoint* find(uint64_t id) const {
    auto it = index.find(id);
    return it == index.end() ? nullptr : &points[it->second];
  }
  void link(uint32_t s) {
    points[s].voxel = keyOf(points[s].p_FinG);
    voxels[points[s].voxel].push_back(s);
  }
  void unlink(uint32_t s) {
    auto it = voxels.find(points[s].voxel);
    auto& v = it->second;
    v.erase(std::find(v.begin(), v.end(), s));
    if (v.empty()) voxels.erase(it);
  }
  bool insert(uint64_t id, const Vec3& p, double t, int obs) {
    if (!p.allFinite() || index.count(id)) return false;
    uint32_t s;
    if (!free_slots.empty()) {
      s = free_slots.back();
      free_slots.pop_back();
    } else {
      s = static_cast<uint32_t>(points.size());
      points.emplace_back();
      live.push_back(0);
    }
    MapPoint& m = points[s];
    m = MapPoint{};
    m.id = id;
    m.p_FinG = p;
    m.host_time = t;
    m.observations = obs;
    m.sequence = next_sequence++;
    live[s] = 1;
    index.emplace(id, s);
    link(s);
    return true;
  }
  bool move(uint64_t id, const Vec3& p) {
    auto it = index.find(id);
    if (it == index.end() || !p.allFinite()) return false;
    MapPoint& m = points[it->second];
    m.p_FinG = p;
    if (keyOf(p) != m.voxel) {
      unlink(it->second);
      link(it->second);
    }
    return true;
  }
  bool remove(uint64_t id) {
    auto it = index.find(id);
    if (it == index.end()) return false;
    unlink(it->second);
    live[it->second] = 0;
    free_slots.push_back(it->second);
    index.erase(it);
    return true;
  }
  // Estimate of the heap held per point (libstdc++ nodes: next pointer + value (+ cached hash
  // for VoxelKeyHash), malloc rounding to 16 B, min chunk 32 B; one vector buffer per voxel).
  double bytesPerPoint() const {
    const double slots = points.capacity() * (sizeof(MapPoint) + 1.0) + free_slots.capacity() * 4.0;
    const double idx = index.bucket_count() * 8.0 + index.size() * 32.0;
    double vox = voxels.bucket_count() * 8.0 + voxels.size() * 64.0;
    for (const auto& [k, v] : voxels) vox += std::max<double>(32.0, 16.0 * std::ceil((v.capacity() * 4.0 + 8.0) / 16.0));
    return (slots + idx + vox) / static_cast<double>(index.size());
  }
};

const VoxelMap::Voxel* slotsOf(const VoxelMap& m, const VoxelKey& k) { return m.voxel(k); }
std::size_t nslots(const VoxelMap::Voxel* v) { return v->slots.size(); }
const auto& slotList(const VoxelMap::Voxel* v) { return v->slots; }
const std::vector<uint32_t>* slotsOf(const StdVoxelMap& m, const VoxelKey& k) { return m.voxel(k); }
std::size_t nslots(const std::vector<uint32_t>* v) { return v->size(); }
const auto& slotList(const std::vector<uint32_t>* v) { return *v; }

// PointManager::registerBatch with its default options (kReject), line for line, on any map: the
// baseline's management. (Checked once against PointManager on the Abseil map, see checkPort.)
template <class Map>
void registerBatchPort(Map& map, const ManagementOptions& o, const std::vector<Candidate>& batch,
                       std::vector<int>& order, std::vector<Decision>* dec) {
  dec->assign(batch.size(), Decision::kInvalid);
  order.resize(batch.size());
  for (std::size_t i = 0; i < batch.size(); ++i) order[i] = static_cast<int>(i);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) {
    return batch[a].observations > batch[b].observations;
  });
  const double d2 = o.min_distance * o.min_distance;
  for (int i : order) {
    const Candidate& c = batch[i];
    if (!c.p_FinG.allFinite() || map.find(c.id)) continue;
    if (c.observations < o.min_observations) {
      (*dec)[i] = Decision::kTemporal;
      continue;
    }
    const VoxelKey k = map.keyOf(c.p_FinG);
    bool close = false;
    for (int dx = -1; dx <= 1 && !close; ++dx)
      for (int dy = -1; dy <= 1 && !close; ++dy)
        for (int dz = -1; dz <= 1 && !close; ++dz) {
          const auto* v = slotsOf(map, k.offset(dx, dy, dz));
          if (!v) continue;
          for (uint32_t s : slotList(v))
            if ((map.point(s).p_FinG - c.p_FinG).squaredNorm() < d2) {
              close = true;
              break;
            }
        }
    if (close) {
      (*dec)[i] = Decision::kProximity;
      continue;
    }
    const auto* v = slotsOf(map, k);
    if (v && static_cast<int>(nslots(v)) >= o.capacity) {
      (*dec)[i] = Decision::kCapacity;
      continue;
    }
    if (map.insert(c.id, c.p_FinG, c.host_time, c.observations)) (*dec)[i] = Decision::kAccepted;
  }
}

// ---- the world ------------------------------------------------------------------------------------

struct Rng {  // xorshift64*, cheap enough to run inside the timed loops
  uint64_t s;
  uint64_t next() {
    s ^= s >> 12;
    s ^= s << 25;
    s ^= s >> 27;
    return s * 2685821657736338717ull;
  }
  double uniform() { return (next() >> 11) * (1.0 / 9007199254740992.0); }
};

// A point on the inner surfaces of room r (floor, ceiling, four walls; by area), 1 cm noise.
Vec3 roomPoint(int r, int side, Rng& g) {
  const double x0 = (r % side) * kRoom + kWall, y0 = (r / side) * kRoom + kWall;
  const double w = kRoom - 2 * kWall;  // 3 m inside
  const double a = g.uniform() * w, b = g.uniform(), t = g.uniform() * (2 * w * w + 4 * w * kHeight);
  const double n = 0.01 * (2 * g.uniform() - 1);
  Vec3 p;
  if (t < w * w) p = Vec3(x0 + a, y0 + b * w, n);
  else if (t < 2 * w * w) p = Vec3(x0 + a, y0 + b * w, kHeight + n);
  else {
    const int wall = static_cast<int>((t - 2 * w * w) / (w * kHeight)) & 3;
    const double h = b * kHeight;
    switch (wall) {
      case 0: p = Vec3(x0 + n, y0 + a, h); break;
      case 1: p = Vec3(x0 + w + n, y0 + a, h); break;
      case 2: p = Vec3(x0 + a, y0 + n, h); break;
      default: p = Vec3(x0 + a, y0 + w + n, h); break;
    }
  }
  return p;
}

int gridSide(int rooms) { return std::max(1, static_cast<int>(std::ceil(std::sqrt(rooms)))); }

// Fills any map with n points, room after room; `ids` receives the ids in insertion order.
template <class Map>
void buildWorld(Map& map, int n, std::vector<uint64_t>* ids) {
  const int rooms = (n + kPointsPerRoom - 1) / kPointsPerRoom, side = gridSide(rooms);
  uint64_t id = 1;
  int left = n;
  for (int r = 0; r < rooms; ++r) {
    Rng g{0x9E3779B97F4A7C15ull * (r + 1)};
    int in_room = 0;
    while (in_room < kPointsPerRoom && left > 0) {
      const Vec3 p = roomPoint(r, side, g);
      const int obs = 2 + static_cast<int>(g.next() % 39);
      const auto* v = slotsOf(map, map.keyOf(p));
      if (v && static_cast<int>(nslots(v)) >= kCapacity) continue;
      map.insert(id, p, 0.0, obs);
      if (ids) ids->push_back(id);
      ++id;
      ++in_room;
      --left;
    }
  }
}

using test_support::pinhole;  // tests/voxelmap/pinhole_camera.h

// The current frame: in room 0, 1.5 m from its +x wall, looking at it; stereo baseline 10 cm.
Frustum frameFrustum() {
  Frustum f;
  const Vec3 p(kWall + 1.5, kWall + 1.5, 1.25);
  f.cam[0] = pinhole(p, 0.0);
  f.cam[1] = pinhole(p + Vec3(0.0, -0.1, 0.0), 0.0);
  f.num_cams = 2;
  f.near = 0.1;
  f.far = 20.0;
  return f;
}

bool inImage(const Frustum::Camera& c, const Vec3& p_G, double near, double far) {
  const Vec3 p = c.R_GtoC * p_G + c.p_GinC;
  if (p.z() < near || p.z() > far) return false;
  const double u = c.fx * p.x() / p.z() + c.cx, v = c.fy * p.y() / p.z() + c.cy;
  return u >= 0 && u < c.width && v >= 0 && v < c.height;
}

// ~150 seeds: points of room 0 in view of camera 0 (what the frame's stereo matches triangulate
// to), 1 cm jitter. Room 0 is the same in every map, so are the seeds.
std::vector<Vec3> frameSeeds(const VoxelMap& map, const Frustum& f) {
  std::vector<Vec3> vis;
  map.forEachPoint([&](const MapPoint& m) {
    if (m.p_FinG.x() < kRoom && m.p_FinG.y() < kRoom && inImage(f.cam[0], m.p_FinG, 0.3, 4.0))
      vis.push_back(m.p_FinG);
  });
  std::sort(vis.begin(), vis.end(), [](const Vec3& a, const Vec3& b) {
    return std::tie(a.x(), a.y(), a.z()) < std::tie(b.x(), b.y(), b.z());
  });
  Rng g{12345};
  std::vector<Vec3> seeds;
  for (std::size_t i = 0; i < vis.size() && seeds.size() < 150; i += std::max<std::size_t>(1, vis.size() / 150))
  {
    const double dz = g.uniform(), dy = g.uniform(), dx = g.uniform();  // gcc's order
    seeds.push_back(vis[i] + 0.01 * Vec3(dx - 0.5, dy - 0.5, dz - 0.5));
  }
  // In no spatial order (stereo matches come in track order).
  std::shuffle(seeds.begin(), seeds.end(), std::mt19937_64(7));
  return seeds;
}

// ---- the cache ------------------------------------------------------------------------------------

struct World {
  VoxelMap map{VoxelMapOptions{kVoxel}};
  StdVoxelMap std_map{kVoxel};
  std::vector<uint64_t> ids;  // insertion order (the same ids in both maps)
  // Selection group.
  PointSelector selector{[] {
    SelectionOptions o;
    o.budget = 30;  // as the naive baseline
    return o;
  }()};
  struct NaivePoint {
    uint64_t id;
    Vec3 p;
    int obs;
  };
  std::vector<NaivePoint> naive;
  std::vector<Vec3> seeds;
  Frustum frustum;
  uint64_t next_id = 0;
  // Mutating groups: the ids to remove next, oldest first, per side (0 Abseil, 1 std); they
  // persist across the calls Google Benchmark makes of one benchmark.
  std::deque<uint64_t> fifo[2];
  bool fifo_ready[2] = {false, false};
  Rng rng{777};  // the newcomers' draws, persistent too
};

std::string g_group;
std::map<int, std::unique_ptr<World>> g_worlds;

// The world of size n for a group of benchmarks ("select", "manage", ...): built on first use;
// the previous group's worlds are dropped.
World& world(const std::string& group, int n, bool with_std, bool headroom = false) {
  if (group != g_group) {
    g_worlds.clear();
    g_group = group;
  }
  auto& w = g_worlds[n];
  if (!w) {
    w = std::make_unique<World>();
    // Headroom: a batch registers its newcomers before the removals that follow, so the slot
    // arrays must not reallocate (72 MB at 10^6) inside a timed iteration.
    // (Only for the mutating groups: the read-only ones report bytesPerPoint at the exact size.)
    const int room = headroom ? n + 4096 : n;
    w->map.reserve(room);
    buildWorld(w->map, n, &w->ids);
    if (with_std) {
      w->std_map.index.reserve(room);
      w->std_map.points.reserve(room);
      w->std_map.live.reserve(room);
      buildWorld(w->std_map, n, nullptr);
    }
    w->next_id = static_cast<uint64_t>(n) + 1;
    w->frustum = frameFrustum();
    if (static_cast<int>(w->map.size()) != n) std::abort();
  }
  return *w;
}

void sizes(benchmark::internal::Benchmark* b) {
  b->RangeMultiplier(10)->Range(1000, 1000000)->Unit(benchmark::kMicrosecond)->MinWarmUpTime(0.02);
}

// ---- selection ------------------------------------------------------------------------------------

void BM_Select_Voxel(benchmark::State& state) {
  World& w = world("select", static_cast<int>(state.range(0)), false);
  if (w.seeds.empty()) w.seeds = frameSeeds(w.map, w.frustum);
  std::vector<uint64_t> out;
  SelectionStats st;
  const std::function<bool(const MapPoint&)> usable = [](const MapPoint& m) {
    return m.gate_failures < 3;
  };
  for (auto _ : state) {
    w.selector.select(w.map, w.seeds, w.frustum, usable, &out, &st);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["seeds"] = st.seeds;
  state.counters["seed_vox"] = st.seed_voxels;
  {
    // Spread over the image: cells of a 4x4 grid over camera 0's image holding a selected point,
    // vs holding a seed.
    auto cells = [&](const std::vector<Vec3>& pts) {
      std::vector<int> hit(16, 0);
      for (const Vec3& pG : pts) {
        const Frustum::Camera& c = w.frustum.cam[0];
        const Vec3 p = c.R_GtoC * pG + c.p_GinC;
        if (p.z() <= 0) continue;
        const int u = static_cast<int>((c.fx * p.x() / p.z() + c.cx) / 160),
                  v = static_cast<int>((c.fy * p.y() / p.z() + c.cy) / 120);
        if (u >= 0 && u < 4 && v >= 0 && v < 4) hit[4 * v + u] = 1;
      }
      return std::accumulate(hit.begin(), hit.end(), 0);
    };
    std::vector<Vec3> sel;
    for (uint64_t id : out) sel.push_back(w.map.find(id)->p_FinG);
    state.counters["img_cells_selected"] = cells(sel);
    state.counters["img_cells_seeds"] = cells(w.seeds);
  }
  {
    // Neighbour keys of the seed voxels (seed voxels x 125) and the distinct keys among them,
    // which is what PointSelector looks up in the hash map thanks to its stamp grid.
    std::vector<std::tuple<int, int, int>> keys, seeds_k;
    for (const Vec3& p : w.seeds) {
      const VoxelKey k = w.map.keyOf(p);
      seeds_k.emplace_back(k.x, k.y, k.z);
    }
    std::sort(seeds_k.begin(), seeds_k.end());
    seeds_k.erase(std::unique(seeds_k.begin(), seeds_k.end()), seeds_k.end());
    const int R = w.selector.options().neighbourhood;
    for (const auto& [x, y, z] : seeds_k)
      for (int dx = -R; dx <= R; ++dx)
        for (int dy = -R; dy <= R; ++dy)
          for (int dz = -R; dz <= R; ++dz) keys.emplace_back(x + dx, y + dy, z + dz);
    state.counters["lookups"] = static_cast<double>(keys.size());
    std::sort(keys.begin(), keys.end());
    state.counters["distinct_keys"] =
        static_cast<double>(std::unique(keys.begin(), keys.end()) - keys.begin());
  }
  state.counters["visited_vox"] = st.visited_voxels;
  state.counters["frustum_vox"] = st.frustum_voxels;
  state.counters["candidates"] = st.candidates;
  state.counters["selected"] = st.selected;
  state.counters["bytes_per_pt"] = w.map.bytesPerPoint();
}
BENCHMARK(BM_Select_Voxel)->Apply(sizes);

void BM_Select_NaiveFrustum(benchmark::State& state) {
  World& w = world("select", static_cast<int>(state.range(0)), false);
  if (w.naive.empty()) {
    w.naive.reserve(w.map.size());
    w.map.forEachPoint([&](const MapPoint& m) { w.naive.push_back({m.id, m.p_FinG, m.observations}); });
  }
  const Frustum& f = w.frustum;
  std::vector<std::pair<int, uint64_t>> cand;
  std::vector<uint64_t> out;
  const int budget = 30;
  for (auto _ : state) {
    cand.clear();
    for (const auto& p : w.naive)
      for (int c = 0; c < f.num_cams; ++c)
        if (inImage(f.cam[c], p.p, f.near, f.far)) {
          cand.emplace_back(p.obs, p.id);
          break;
        }
    const std::size_t k = std::min<std::size_t>(budget, cand.size());
    std::partial_sort(cand.begin(), cand.begin() + k, cand.end(),
                      [](const auto& a, const auto& b) { return a.first > b.first; });
    out.clear();
    for (std::size_t i = 0; i < k; ++i) out.push_back(cand[i].second);
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["candidates"] = static_cast<double>(cand.size());
  state.counters["selected"] = static_cast<double>(out.size());
}
BENCHMARK(BM_Select_NaiveFrustum)->Apply(sizes);

// ---- management -------------------------------------------------------------------------------------

// 10 candidates on the surfaces of the last explored room, observations 2..40 (a fifth below
// min_observations 6).
void makeBatch(World& w, int n, Rng& g, std::vector<Candidate>* b) {
  const int rooms = (n + kPointsPerRoom - 1) / kPointsPerRoom, side = gridSide(rooms);
  b->clear();
  for (int i = 0; i < 10; ++i)
    b->push_back(Candidate{w.next_id++, roomPoint(rooms - 1, side, g), 0.0,
                           2 + static_cast<int>(g.next() % 39)});
}

void manageBatch(VoxelMap& map, PointManager& pm, const std::vector<Candidate>& batch,
                 std::vector<int>&, std::vector<Decision>* dec) {
  pm.registerBatch(map, batch, dec, nullptr, nullptr);
}
void manageBatch(StdVoxelMap& map, PointManager& pm, const std::vector<Candidate>& batch,
                 std::vector<int>& order, std::vector<Decision>* dec) {
  registerBatchPort(map, pm.options(), batch, order, dec);
}

// Every accepted newcomer is followed by the removal of the oldest point of the FIFO (first the
// points of the last room, then the newcomers). The candidates are drawn inside the timed loop
// (~100 ns per batch, the same on both sides).
template <class Map>
void manageLoop(benchmark::State& state, World& w, Map& map, int side) {
  const int n = static_cast<int>(state.range(0));
  std::deque<uint64_t>& fifo = w.fifo[side];
  if (!w.fifo_ready[side]) {
    fifo.assign(w.ids.end() - std::min<std::size_t>(w.ids.size(), kPointsPerRoom), w.ids.end());
    w.fifo_ready[side] = true;
  }
  PointManager pm;  // defaults: the paper's rule (kReject, capacity 5, 0.05 m, 6 observations)
  Rng& g = w.rng;
  std::vector<Candidate> batch;
  std::vector<Decision> dec;
  std::vector<int> order;
  uint64_t accepted = 0, candidates = 0;
  for (auto _ : state) {
    makeBatch(w, n, g, &batch);
    manageBatch(map, pm, batch, order, &dec);
    for (std::size_t i = 0; i < batch.size(); ++i)
      if (dec[i] == Decision::kAccepted) {
        fifo.push_back(batch[i].id);
        map.remove(fifo.front());
        fifo.pop_front();
        ++accepted;
      }
    candidates += batch.size();
  }
  if (static_cast<int>(map.size()) != n) state.SkipWithError("map size drifted");
  state.counters["accept_rate"] = candidates ? static_cast<double>(accepted) / candidates : 0.0;
  state.SetItemsProcessed(static_cast<int64_t>(candidates));
}

void BM_Manage_Absl(benchmark::State& state) {
  World& w = world("manage", static_cast<int>(state.range(0)), true, true);
  manageLoop(state, w, w.map, 0);
}
BENCHMARK(BM_Manage_Absl)->Apply(sizes);

void BM_Manage_Std(benchmark::State& state) {
  World& w = world("manage", static_cast<int>(state.range(0)), true, true);
  manageLoop(state, w, w.std_map, 1);
}
BENCHMARK(BM_Manage_Std)->Apply(sizes);

// ---- re-bucketing -----------------------------------------------------------------------------------

// 40 in-state points (room 0, in view) moved by a fixed 2-5 cm offset and back, alternately.
template <class Map>
void rebucketLoop(benchmark::State& state, World& w, Map& map) {
  std::vector<uint64_t> ids(w.ids.begin(), w.ids.begin() + std::min<std::size_t>(40, w.ids.size()));
  std::vector<Vec3> base, moved;
  Rng g{99};
  int crossing = 0;
  for (uint64_t id : ids) {
    base.push_back(map.find(id)->p_FinG);
    const double dz = g.uniform(), dy = g.uniform(), dx = g.uniform();  // gcc's order
    Vec3 d(dx - 0.5, dy - 0.5, dz - 0.5);
    d = d.normalized() * (0.02 + 0.03 * g.uniform());
    moved.push_back(base.back() + d);
    crossing += map.keyOf(base.back()) != map.keyOf(moved.back());
  }
  bool there = false;
  for (auto _ : state) {
    const std::vector<Vec3>& to = there ? base : moved;
    for (std::size_t i = 0; i < ids.size(); ++i) map.move(ids[i], to[i]);
    there = !there;
    benchmark::ClobberMemory();
  }
  if (there)  // leave the map as found
    for (std::size_t i = 0; i < ids.size(); ++i) map.move(ids[i], base[i]);
  state.counters["crossing"] = crossing;
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * ids.size()));
}

void BM_Rebucket_Absl(benchmark::State& state) {
  World& w = world("rebucket", static_cast<int>(state.range(0)), true, true);
  rebucketLoop(state, w, w.map);
}
BENCHMARK(BM_Rebucket_Absl)->Apply(sizes);

void BM_Rebucket_Std(benchmark::State& state) {
  World& w = world("rebucket", static_cast<int>(state.range(0)), true, true);
  rebucketLoop(state, w, w.std_map);
}
BENCHMARK(BM_Rebucket_Std)->Apply(sizes);

// ---- remove / insert cycle --------------------------------------------------------------------------

template <class Map>
void removeInsertLoop(benchmark::State& state, World& w, Map& map, int side) {
  std::deque<uint64_t>& fifo = w.fifo[side];
  if (!w.fifo_ready[side]) {
    fifo.assign(w.ids.begin(), w.ids.end());  // the same ids in both maps (same generator)
    w.fifo_ready[side] = true;
  }
  uint64_t& next_id = w.next_id;
  for (auto _ : state) {
    const uint64_t id = fifo.front();
    fifo.pop_front();
    const MapPoint* m = map.find(id);
    const Vec3 p = m->p_FinG;
    const int obs = m->observations;
    map.remove(id);
    map.insert(next_id, p, 0.0, obs);
    fifo.push_back(next_id++);
  }
  if (map.size() != w.ids.size()) state.SkipWithError("map size drifted");
  state.SetItemsProcessed(state.iterations());
}

void BM_RemoveInsert_Absl(benchmark::State& state) {
  World& w = world("removeinsert", static_cast<int>(state.range(0)), true, true);
  removeInsertLoop(state, w, w.map, 0);
}
BENCHMARK(BM_RemoveInsert_Absl)->Apply(sizes);

void BM_RemoveInsert_Std(benchmark::State& state) {
  World& w = world("removeinsert", static_cast<int>(state.range(0)), true, true);
  removeInsertLoop(state, w, w.std_map, 1);
}
BENCHMARK(BM_RemoveInsert_Std)->Apply(sizes);

// ---- lookups ---------------------------------------------------------------------------------------

struct Queries {
  std::vector<VoxelKey> keys;  // 4096, shuffled: 2048 occupied, 2048 empty neighbours of occupied
};
std::map<int, Queries> g_queries;

const Queries& queries(World& w, int n) {
  Queries& q = g_queries[n];
  if (!q.keys.empty()) return q;
  std::vector<VoxelKey> occ;
  w.map.forEachPoint([&](const MapPoint& m) { occ.push_back(m.voxel); });
  Rng g{4242};
  std::vector<VoxelKey> hits, misses;
  while (hits.size() < 2048) hits.push_back(occ[g.next() % occ.size()]);
  while (misses.size() < 2048) {
    // The object first (C++17), then the arguments in gcc's order (last first).
    const VoxelKey base = occ[g.next() % occ.size()];
    const int oz = static_cast<int>(g.next() % 5) - 2, oy = static_cast<int>(g.next() % 5) - 2,
              ox = static_cast<int>(g.next() % 5) - 2;
    const VoxelKey k = base.offset(ox, oy, oz);
    if (!w.map.voxel(k)) misses.push_back(k);
  }
  q.keys = hits;
  q.keys.insert(q.keys.end(), misses.begin(), misses.end());
  std::shuffle(q.keys.begin(), q.keys.end(), std::mt19937_64(1));
  return q;
}

void BM_Lookup_Absl(benchmark::State& state) {
  World& w = world("lookup", static_cast<int>(state.range(0)), true);
  const Queries& q = queries(w, static_cast<int>(state.range(0)));
  const VoxelMap& map = w.map;
  std::size_t found = 0;
  for (auto _ : state) {
    for (const VoxelKey& k : q.keys) found += map.voxel(k) != nullptr;
    benchmark::DoNotOptimize(found);
  }
  state.counters["hit_rate"] = static_cast<double>(found) / (state.iterations() * q.keys.size());
  state.counters["bytes_per_pt"] = w.map.bytesPerPoint();
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * q.keys.size()));
}
BENCHMARK(BM_Lookup_Absl)->Apply(sizes);

void BM_Lookup_Std(benchmark::State& state) {
  World& w = world("lookup", static_cast<int>(state.range(0)), true);
  const Queries& q = queries(w, static_cast<int>(state.range(0)));
  const StdVoxelMap& map = w.std_map;
  std::size_t found = 0;
  for (auto _ : state) {
    for (const VoxelKey& k : q.keys) found += map.voxel(k) != nullptr;
    benchmark::DoNotOptimize(found);
  }
  state.counters["hit_rate"] = static_cast<double>(found) / (state.iterations() * q.keys.size());
  state.counters["bytes_per_pt"] = w.std_map.bytesPerPoint();
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * q.keys.size()));
}
BENCHMARK(BM_Lookup_Std)->Apply(sizes);

// ---- sanity: the baseline's management port decides as PointManager does -------------------------

void BM_CheckManagementPort(benchmark::State& state) {
  VoxelMap a{VoxelMapOptions{kVoxel}}, b{VoxelMapOptions{kVoxel}};
  buildWorld(a, 3000, nullptr);
  buildWorld(b, 3000, nullptr);
  PointManager pm;
  Rng g{5};
  World dummy;
  dummy.next_id = 100000;
  std::vector<Candidate> batch;
  std::vector<Decision> da, db;
  std::vector<int> order;
  int mismatches = 0;
  for (int i = 0; i < 2000; ++i) {
    makeBatch(dummy, 3000, g, &batch);
    pm.registerBatch(a, batch, &da, nullptr, nullptr);
    registerBatchPort(b, pm.options(), batch, order, &db);
    mismatches += da != db;
  }
  for (auto _ : state) benchmark::DoNotOptimize(mismatches);
  if (mismatches) state.SkipWithError("the std baseline's management port differs from PointManager");
  state.counters["mismatches"] = mismatches;
}
BENCHMARK(BM_CheckManagementPort)->Iterations(1);

}  // namespace
