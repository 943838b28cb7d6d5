#include "tools/esvio_make_textures/scene_meshes.h"

#include <Eigen/Core>

#include "simulator/render/obj_writer.h"
#include "simulator/render/procedural_texture.h"

namespace esvio::tools {

using Eigen::Vector3d;
using render::ObjWriter;

namespace {

std::string tex(const std::string& name) { return "../textures/" + name + ".png"; }

// Materials named after their texture.
void materials(ObjWriter* w, std::initializer_list<const char*> names) {
  for (const char* n : names) w->material(n, tex(n));
}

// Room 6 x 5 x 3 m (x in [-3, 3], y in [-2.5, 2.5], z in [0, 3]) with posters, a door and a
// whiteboard 1 cm in front of the walls.
void office(const std::string& dir) {
  ObjWriter w;
  materials(&w, {"floor_tiles", "ceiling", "wall_rect", "wall_checker", "wall_blocks", "poster_1",
                 "poster_2", "poster_3", "wood"});
  const double X = 3.0, Y = 2.5, Z = 3.0;
  // Metres per texture repeat: a 512 px texture over 2.5 m of wall keeps its finest structure
  // (n/64 = 4 cm) at 10+ px in a VGA view from 2 m, and the event rate of a handheld run at that
  // of real sensors (a few M events/s) rather than 10x it.
  const double wall_m = 2.5, floor_m = 2.0, ceiling_m = 2.5;
  w.quad("floor_tiles", {-X, -Y, 0}, {X, -Y, 0}, {X, Y, 0}, {-X, Y, 0}, 2 * X / floor_m, 2 * Y / floor_m);
  w.quad("ceiling", {-X, Y, Z}, {X, Y, Z}, {X, -Y, Z}, {-X, -Y, Z}, 2 * X / ceiling_m, 2 * Y / ceiling_m);
  // Walls face the room centre; p0 is the bottom-left corner seen from inside (looking along +x
  // the right-hand side is -y, along +y it is +x, and so on), so pictures are not mirrored.
  w.quad("wall_rect", {X, Y, 0}, {X, -Y, 0}, {X, -Y, Z}, {X, Y, Z}, 2 * Y / wall_m, Z / wall_m);     // +x
  w.quad("wall_checker", {-X, -Y, 0}, {-X, Y, 0}, {-X, Y, Z}, {-X, -Y, Z}, 2 * Y / wall_m, Z / wall_m);  // -x
  w.quad("wall_blocks", {-X, Y, 0}, {X, Y, 0}, {X, Y, Z}, {-X, Y, Z}, 2 * X / wall_m, Z / wall_m);    // +y
  w.quad("wall_rect", {X, -Y, 0}, {-X, -Y, 0}, {-X, -Y, Z}, {X, -Y, Z}, 2 * X / wall_m, Z / wall_m);  // -y
  const double e = 0.01;
  // Posters on the +x wall, y in [y0, y0 + wdt] (seen from inside, +y is on the left).
  auto posterX = [&](const char* m, double y0, double z0, double wdt, double hgt) {
    w.quad(m, {X - e, y0 + wdt, z0}, {X - e, y0, z0}, {X - e, y0, z0 + hgt}, {X - e, y0 + wdt, z0 + hgt});
  };
  posterX("poster_1", -2.0, 1.2, 0.7, 1.0);
  posterX("poster_2", -0.6, 1.0, 1.2, 0.9);
  posterX("poster_3", 1.1, 1.3, 0.6, 0.8);
  // -x wall: a door and a poster.
  w.quad("wood", {-X + e, 0.9, 0}, {-X + e, 1.8, 0}, {-X + e, 1.8, 2.1}, {-X + e, 0.9, 2.1});
  w.quad("poster_3", {-X + e, -0.8, 1.1}, {-X + e, 0.2, 1.1}, {-X + e, 0.2, 1.9}, {-X + e, -0.8, 1.9});
  // +y wall: whiteboard; -y wall: two posters.
  w.quad("poster_2", {-0.5, Y - e, 0.9}, {1.5, Y - e, 0.9}, {1.5, Y - e, 2.1}, {-0.5, Y - e, 2.1});
  w.quad("poster_1", {-1.4, -Y + e, 1.0}, {-2.2, -Y + e, 1.0}, {-2.2, -Y + e, 2.0}, {-1.4, -Y + e, 2.0});
  w.quad("poster_3", {1.6, -Y + e, 1.2}, {0.5, -Y + e, 1.2}, {0.5, -Y + e, 2.0}, {1.6, -Y + e, 2.0});
  w.write(dir, "office_room");

  ObjWriter f;
  materials(&f, {"wood", "crate", "wall_checker", "poster_1", "books"});
  f.material("metal", "", Vector3d(0.35, 0.35, 0.38));
  // Desk along the +y wall.
  f.box("wood", {0.5, 1.9, 0.74}, {1.6, 0.8, 0.04}, 0.8);
  for (double sx : {-0.75, 0.75})
    for (double sy : {-0.35, 0.35}) f.box("metal", {0.5 + sx, 1.9 + sy, 0.36}, {0.04, 0.04, 0.72}, 1.0);
  // Cabinets and a bookshelf along the -y wall; a sofa-like block by the -x wall.
  f.box("crate", {-1.8, -2.15, 0.5}, {0.9, 0.6, 1.0}, 0.6, false, true);
  f.box("crate", {-0.8, -2.15, 0.45}, {0.8, 0.6, 0.9}, 0.6, false, true);
  f.box("books", {2.2, -2.25, 0.95}, {1.2, 0.45, 1.9}, 0.5, false, true);
  f.box("wall_checker", {-2.4, 0.0, 0.4}, {0.9, 2.0, 0.8}, 0.7, false, true);
  // A pillar and a low table in the middle.
  f.box("poster_1", {1.2, -0.6, 1.5}, {0.4, 0.4, 3.0}, 0.8, false, true);
  f.box("wood", {-0.8, 0.4, 0.45}, {1.0, 0.6, 0.05}, 0.5);
  f.box("metal", {-0.8, 0.4, 0.21}, {0.08, 0.08, 0.42}, 1.0);
  f.write(dir, "office_furniture");
}

// A straight road along x (200 m), sidewalks, building blocks on both sides, parked cars, a ground
// plane and a sky box. Layout drawn from the seed.
void street(const std::string& dir, std::uint64_t seed) {
  render::SplitMix64 rng(seed);
  ObjWriter w;
  materials(&w, {"asphalt", "pavement", "ground", "sky", "facade_1", "facade_2", "facade_3",
                 "facade_4", "crate", "wall_checker", "wall_rect"});
  const double L = 110.0;
  // The asphalt texture carries one dashed lane marking along u at v = 0.5: map one repeat across
  // the 8 m road so that the dashes run down the centre line.
  w.quad("asphalt", {-L, -4, 0}, {L, -4, 0}, {L, 4, 0}, {-L, 4, 0}, 2 * L / 8.0, 1.0);
  w.quad("ground", {-300, -300, -0.02}, {300, -300, -0.02}, {300, 300, -0.02}, {-300, 300, -0.02}, 150, 150);
  for (double s : {-1.0, 1.0}) w.box("pavement", {0, s * 5.5, 0.075}, {2 * L, 3.0, 0.15}, 3.0, false, true);
  w.box("sky", {0, 0, 60}, {600, 600, 140}, 60.0, true, true);
  const char* facades[] = {"facade_1", "facade_2", "facade_3", "facade_4"};
  for (double s : {-1.0, 1.0}) {
    double x = -L - 5;
    while (x < L + 5) {
      const double len = rng.uniform(12, 30), gap = rng.uniform() < 0.3 ? rng.uniform(2, 5) : 0.0;
      const double h = rng.uniform(8, 24), depth = 10.0, y0 = 7.0 + rng.uniform(0, 0.8);
      const char* m = facades[rng.integer(0, 3)];
      w.box(m, {x + len / 2, s * (y0 + depth / 2), h / 2}, {len, depth, h}, 6.0, false, true);
      x += len + gap;
    }
    // Back row, seen through the gaps.
    w.box("wall_rect", {0, s * 24, 15}, {2 * L + 20, 4, 30}, 6.0, false, true);
  }
  // Cross buildings closing both ends of the canyon.
  for (double s : {-1.0, 1.0}) w.box(facades[rng.integer(0, 3)], {s * (L + 12), 0, 14}, {10, 40, 28}, 6.0, false, true);
  // Parked cars (body + cabin) along both kerbs, a few in the driving lanes' margins.
  for (int i = 0; i < 24; ++i) {
    const double x = rng.uniform(-L + 5, L - 5), s = rng.uniform() < 0.5 ? -1.0 : 1.0;
    const double y = s * 3.0;
    const char* m = rng.uniform() < 0.5 ? "crate" : "wall_checker";
    w.box(m, {x, y, 0.55}, {4.2, 1.8, 0.8}, 1.0, false, true);
    w.box(m, {x - 0.3, y, 1.2}, {2.2, 1.6, 0.5}, 1.0);
  }
  w.write(dir, "street");
}

// Desk scene for small sensors: a 1.4 x 0.7 m desk at 0.75 m in a 3 x 3 x 2.5 m room.
void desk(const std::string& dir) {
  ObjWriter w;
  materials(&w, {"wood", "wall_rect", "wall_blocks", "floor_tiles", "ceiling", "poster_1",
                 "poster_2", "poster_3", "books", "wall_checker", "crate"});
  w.material("metal", "", Vector3d(0.3, 0.3, 0.32));
  w.box("wall_blocks", {0, 0, 1.25}, {3.0, 3.0, 2.5}, 1.5, true, true);
  w.quad("floor_tiles", {-1.5, -1.5, 0}, {1.5, -1.5, 0}, {1.5, 1.5, 0}, {-1.5, 1.5, 0}, 2.0, 2.0);
  // Poster on the wall behind the desk (+x wall, seen from the room).
  const double X = 1.5 - 0.01;
  w.quad("poster_2", {X, 0.6, 0.95}, {X, -0.6, 0.95}, {X, -0.6, 1.85}, {X, 0.6, 1.85});
  w.box("wood", {1.1, 0, 0.73}, {0.7, 1.4, 0.04}, 0.5);  // desk top, back edge near the wall
  for (double sx : {-0.3, 0.3})
    for (double sy : {-0.65, 0.65}) w.box("metal", {1.1 + sx, sy, 0.355}, {0.04, 0.04, 0.71}, 1.0);
  const double top = 0.75;
  // Monitor with a poster as screen content, keyboard, books, papers, a mug, a box.
  w.box("poster_3", {1.3, 0.1, top + 0.25}, {0.04, 0.55, 0.33}, 0.33);
  w.box("metal", {1.3, 0.1, top + 0.04}, {0.15, 0.15, 0.08}, 1.0);
  w.box("wall_checker", {1.0, 0.1, top + 0.012}, {0.16, 0.45, 0.024}, 0.16);
  w.box("books", {1.25, -0.5, top + 0.05}, {0.24, 0.3, 0.1}, 0.25);
  w.box("books", {1.2, -0.45, top + 0.13}, {0.2, 0.26, 0.06}, 0.25);
  w.box("crate", {0.95, 0.5, top + 0.05}, {0.08, 0.08, 0.1}, 0.1);
  w.box("crate", {1.2, 0.55, top + 0.07}, {0.2, 0.18, 0.14}, 0.2);
  // Papers read by someone sitting at x < 0.75 (picture up = +x, right = -y).
  w.quad("poster_1", {0.85, -0.14, top + 0.002}, {0.85, -0.35, top + 0.002}, {1.147, -0.35, top + 0.002}, {1.147, -0.14, top + 0.002});
  w.quad("poster_3", {0.8, 0.46, top + 0.002}, {0.8, 0.25, top + 0.002}, {0.95, 0.25, top + 0.002}, {0.95, 0.46, top + 0.002});
  w.write(dir, "desk");
}

void crate(const std::string& dir) {
  ObjWriter w;
  materials(&w, {"crate"});
  w.box("crate", {0, 0, 0.5}, {1, 1, 1}, 1.0);  // unit box standing on z = 0
  w.write(dir, "crate");
}

}  // namespace

void writeSceneMeshes(const std::string& dir, std::uint64_t seed) {
  office(dir);
  street(dir, seed ^ 0x5354524545545ull);
  desk(dir);
  crate(dir);
}

}  // namespace esvio::tools
