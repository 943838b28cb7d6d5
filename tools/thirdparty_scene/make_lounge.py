#!/usr/bin/env python3
"""Builds the `lounge` scene from third-party furniture with photographic textures.

The meshes and textures come from Debian's `sweethome3d-furniture` package (Sweet Home 3D's
additional furniture libraries: BlendSwap CC0, Kator Legaz CC-BY 3.0 US, Scopia CC-BY 3.0; see
scenes/README.md). They are not copied into the repository: this script extracts the models the
scene uses from the package's .sh3f archives (zip files) into scenes/thirdparty/ (git-ignored).

    sudo apt-get install sweethome3d-furniture        # tools/install_deps.sh does both steps
    python3 tools/thirdparty_scene/make_lounge.py      # extracts into scenes/thirdparty/

With --write-scene it also rewrites scenes/lounge.yaml and the room shell
scenes/meshes/lounge_room.{obj,mtl} (this project's own geometry, textured with the package's
photographs); the committed files are its output, so they only need rewriting when the furniture
list below changes. Everything is deterministic: the placement scale of each model comes from
the catalogue's size in cm (as Sweet Home 3D scales a model to it) and the model's own bounds.

It writes scenes/thirdparty/.complete last, holding a hash of the lists below; with
--if-stale it does nothing when that marker is current (tools/install_deps.sh runs it so).
Exit status 1 with a one-line reason when the package or a listed model is missing.
"""
import argparse
import hashlib
import math
import os
import re
import sys
import zipfile

SH3F_DIR = "/usr/share/sweethome3d/furniture"

# Room: x in [-3.5, 3.5], y in [-3, 3], z in [0, 2.8] (metres, z up), like the office scene.
ROOM = dict(x0=-3.5, x1=3.5, y0=-3.0, y1=3.0, z1=2.8)

# Room surfaces: (texture inside the package or None for a plain paint, tile size [m] along u
# and v). The ceiling is plain, as real ceilings are; the photographs' contrast is their own.
SURFACES = {
    "floor": ("scopia/kids_wooden_desk/rojiza_tileable.jpg", 0.8, 0.8),
    "ceiling": (None, 1.0, 1.0),
    "wall_stone": ("blendswap-cc-0/stoneLantern/1K-cave_rock_1-diffuse.jpg", 1.0, 1.0),
    "wall_tiles": ("scopia/swimming-pool/swimming-pool-tiles.jpg", 1.0, 1.0),
    "wall_wood": ("scopia/wooden_office_alder_table/alder_tileable.jpg", 0.9, 0.9),
    "wall_teak": ("scopia/wooden_office_teak_table/teak_tile.jpg", 0.9, 0.9),
}

# Furniture: (archive, obj inside the archive, x, y, z of the bottom centre [m], yaw [deg]).
# Sweet Home 3D's front is the model's +z; here it faces -y at yaw 0.
FURNITURE = [
    # +y wall (fronts face -y, yaw 0): three full bookcases, a fireplace between them.
    ("KatorLegaz", "katorlegaz/full-bookcase/full-bookcase.obj", -2.6, 2.8, 0.0, 0),
    ("KatorLegaz", "katorlegaz/full-bookcase/full-bookcase.obj", -1.7, 2.8, 0.0, 0),
    ("Scopia", "scopia/fireplace2/fireplace2.obj", 0.0, 2.75, 0.0, 0),
    ("KatorLegaz", "katorlegaz/full-bookcase/full-bookcase.obj", 1.7, 2.8, 0.0, 0),
    ("Scopia", "scopia/wood_logs/wood_logs.obj", 0.95, 2.5, 0.0, 0),
    # -x wall (fronts face +x, yaw 90): television cabinet, a ficus, a dart board.
    ("BlendSwap-CC-0", "blendswap-cc-0/televisionCabinet/televisionCabinet.obj", -3.15, 0.2, 0.0, 90),
    ("Scopia", "scopia/ficus/ficus.obj", -3.1, -1.4, 0.0, 90),
    ("Scopia", "scopia/dart_game/dart_game.obj", -3.41, -2.2, 1.3, 90),
    # Centre: an oriental rug, the couch facing the TV, a coffee table, a bonsai on it.
    ("KatorLegaz", "katorlegaz/oriental-rug/oriental-rug.obj", -1.2, 0.2, 0.0, 90),
    ("BlendSwap-CC-0", "blendswap-cc-0/couch2/couch2.obj", 0.0, 0.2, 0.0, -90),
    ("Scopia", "scopia/coffee-table2/coffee-table2.obj", -1.3, 0.2, 0.0, 90),
    ("Scopia", "scopia/bonsai-tree/bonsai-tree.obj", -1.3, 0.2, 0.477, 0),
    # +x half: the pool table, a barrel and crates in the corner, an aquarium on a cabinet
    # against the +x wall (fronts face -x, yaw -90).
    ("BlendSwap-CC-0", "blendswap-cc-0/poolTable/poolTable.obj", 2.0, -0.6, 0.0, 90),
    ("BlendSwap-CC-0", "blendswap-cc-0/barrel/barrel.obj", 3.0, 2.45, 0.0, 20),
    ("BlendSwap-CC-0", "blendswap-cc-0/crate/crate.obj", 3.05, 1.5, 0.0, -80),
    ("BlendSwap-CC-0", "blendswap-cc-0/crate/crate.obj", 3.0, 1.45, 0.594, -55),
    ("BlendSwap-CC-0", "blendswap-cc-0/drawersCabinet/drawersCabinet.obj", 3.15, -2.3, 0.0, -90),
    ("Scopia", "scopia/aquarium/aquarium.obj", 3.2, -2.3, 0.885, -90),
    # -y wall (fronts face +y, yaw 180): a table with chairs, a Japanese screen, a football
    # table, an extinguisher.
    ("BlendSwap-CC-0", "blendswap-cc-0/oakTable/oakTable.obj", -1.6, -2.1, 0.0, 0),
    ("BlendSwap-CC-0", "blendswap-cc-0/oakChair/oakChair.obj", -2.35, -2.1, 0.0, 90),
    ("BlendSwap-CC-0", "blendswap-cc-0/oakChair/oakChair.obj", -0.85, -2.1, 0.0, -90),
    ("Scopia", "scopia/japanese_style_screen/japanese_style_screen.obj", -0.3, -2.85, 0.0, 180),
    ("BlendSwap-CC-0", "blendswap-cc-0/table_football/table_football.obj", 1.4, -2.3, 0.0, 180),
    ("BlendSwap-CC-0", "blendswap-cc-0/fireExtinguisher/fireExtinguisher.obj", 2.6, -2.85, 0.0, 180),
]


def fail(msg):
    print(f"make_lounge: {msg}", file=sys.stderr)
    sys.exit(1)


def catalogue(archive):
    """Model path (as in the archive, no leading slash) -> (width, depth, height) in cm."""
    with zipfile.ZipFile(os.path.join(SH3F_DIR, archive + ".sh3f")) as z:
        text = z.read("PluginFurnitureCatalog.properties").decode("utf-8", "replace")
    fields = {}
    for line in text.splitlines():
        m = re.match(r"(\w+)#(\d+)=(.*)", line.strip())
        if m:
            fields.setdefault(int(m.group(2)), {})[m.group(1)] = m.group(3)
    out = {}
    for f in fields.values():
        if "model" in f and "width" in f:
            out[f["model"].lstrip("/")] = (float(f["width"]), float(f["depth"]), float(f["height"]),
                                           f.get("modelRotation", ""))
    return out


def extract(out_dir):
    """Extracts every folder of a listed model (and of the room textures) into out_dir."""
    if not os.path.isdir(SH3F_DIR):
        fail(f"{SH3F_DIR}: not found (install the Debian package sweethome3d-furniture)")
    wanted = {}
    for archive, obj, *_ in FURNITURE:
        wanted.setdefault(archive, set()).add(os.path.dirname(obj) + "/")
    for tex, _, _ in SURFACES.values():
        if tex is None:
            continue
        archive = {"scopia": "Scopia", "katorlegaz": "KatorLegaz",
                   "blendswap-cc-0": "BlendSwap-CC-0"}[tex.split("/")[0]]
        wanted.setdefault(archive, set()).add(os.path.dirname(tex) + "/")
    count = 0
    for archive, folders in sorted(wanted.items()):
        path = os.path.join(SH3F_DIR, archive + ".sh3f")
        if not os.path.isfile(path):
            fail(f"{path}: not found (install the Debian package sweethome3d-furniture)")
        with zipfile.ZipFile(path) as z:
            names = z.namelist()
            for folder in sorted(folders):
                members = [n for n in names if n.startswith(folder) and not n.endswith("/")]
                if not members:
                    fail(f"{path}: no folder {folder}")
                for n in members:
                    z.extract(n, out_dir)
                    count += 1
                for n in members:
                    if n.lower().endswith(".mtl"):
                        repair_mtl(os.path.join(out_dir, n))
            # The licence files of the archive itself.
            for n in names:
                if n.upper().startswith("LICENSE"):
                    data = z.read(n)
                    with open(os.path.join(out_dir, f"{archive}-{os.path.basename(n)}"), "wb") as f:
                        f.write(data)
    return count


def repair_mtl(path):
    """A texture named by an absolute path of its author's machine (the Kator Legaz rug) is
    replaced by the one image of the model's folder, when there is exactly one."""
    folder = os.path.dirname(path)
    images = sorted(f for f in os.listdir(folder)
                    if f.lower().endswith((".jpg", ".jpeg", ".png")) and "icon" not in f.lower())
    lines = open(path, encoding="utf-8", errors="replace").read().splitlines()
    changed = False
    for i, line in enumerate(lines):
        m = re.match(r"(\s*map_Kd\s+)(.*)$", line)
        if m and not os.path.isfile(os.path.join(folder, m.group(2).strip())) and len(images) == 1:
            lines[i] = m.group(1) + images[0]
            changed = True
    if changed:
        with open(path, "w", encoding="utf-8") as f:
            f.write("\n".join(lines) + "\n")


def obj_bounds(path):
    lo = [math.inf] * 3
    hi = [-math.inf] * 3
    with open(path, encoding="utf-8", errors="replace") as f:
        for line in f:
            if line.startswith("v "):
                p = [float(t) for t in line.split()[1:4]]
                for i in range(3):
                    lo[i] = min(lo[i], p[i])
                    hi[i] = max(hi[i], p[i])
    if lo[0] == math.inf:
        fail(f"{path}: no vertices")
    return lo, hi


def rotation_matrix(text):
    """Sweet Home 3D's modelRotation (row-major 3x3), identity when absent."""
    if not text.strip():
        return [[1, 0, 0], [0, 1, 0], [0, 0, 1]]
    v = [float(t) for t in text.split()]
    return [v[0:3], v[3:6], v[6:9]]


def matmul(a, b):
    return [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]


def to_quaternion(r):
    """Hamilton quaternion (w, x, y, z) of a rotation matrix."""
    t = r[0][0] + r[1][1] + r[2][2]
    if t > 0:
        s = math.sqrt(t + 1.0) * 2
        q = (0.25 * s, (r[2][1] - r[1][2]) / s, (r[0][2] - r[2][0]) / s, (r[1][0] - r[0][1]) / s)
    elif r[0][0] > r[1][1] and r[0][0] > r[2][2]:
        s = math.sqrt(1.0 + r[0][0] - r[1][1] - r[2][2]) * 2
        q = ((r[2][1] - r[1][2]) / s, 0.25 * s, (r[0][1] + r[1][0]) / s, (r[0][2] + r[2][0]) / s)
    elif r[1][1] > r[2][2]:
        s = math.sqrt(1.0 + r[1][1] - r[0][0] - r[2][2]) * 2
        q = ((r[0][2] - r[2][0]) / s, (r[0][1] + r[1][0]) / s, 0.25 * s, (r[1][2] + r[2][1]) / s)
    else:
        s = math.sqrt(1.0 + r[2][2] - r[0][0] - r[1][1]) * 2
        q = ((r[1][0] - r[0][1]) / s, (r[0][2] + r[2][0]) / s, (r[1][2] + r[2][1]) / s, 0.25 * s)
    if q[0] < 0:
        q = tuple(-c for c in q)
    return q


def placement(obj_path, size_cm, model_rotation, x, y, z, yaw_deg):
    """T_MtoW (p, q) and the per-axis scale (model frame) of one piece of furniture.

    Sweet Home 3D: the model is first turned by modelRotation, its bounding box is then scaled
    to width (x) x height (y) x depth (z) and its bottom centre put on the floor; y is up and the
    front looks along +z. Here: R_MtoW = Rz(yaw) * A * M with A = (x, y, z) -> (x, -z, y) (y up to
    z up, front to -y). A per-axis scale in the model frame only commutes with M when M permutes
    axes, which is the case for every listed model (checked below)."""
    lo, hi = obj_bounds(obj_path)
    m = rotation_matrix(model_rotation)
    for row in m:
        if sorted(abs(round(c, 6)) for c in row) != [0, 0, 1]:
            fail(f"{obj_path}: modelRotation is not an axis permutation")
    det = (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
           m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))
    if round(det) != 1:
        fail(f"{obj_path}: modelRotation is a reflection")
    ext = [hi[i] - lo[i] for i in range(3)]
    ctr = [(hi[i] + lo[i]) / 2 for i in range(3)]
    # Extent and centre after M (in Sweet Home 3D's frame, before scaling).
    ext_r = [sum(abs(m[i][k]) * ext[k] for k in range(3)) for i in range(3)]
    width, depth, height = size_cm
    target = [width / 100.0, height / 100.0, depth / 100.0]
    s_r = [target[i] / ext_r[i] if ext_r[i] > 0 else 1.0 for i in range(3)]
    # Scale in the model's own axes: axis k of the model becomes axis i of the rotated frame.
    scale = [0.0] * 3
    for i in range(3):
        for k in range(3):
            if abs(m[i][k]) > 0.5:
                scale[k] = s_r[i]
    a = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
    c, s = math.cos(math.radians(yaw_deg)), math.sin(math.radians(yaw_deg))
    rz = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    r = matmul(rz, matmul(a, m))
    # Bottom centre of the scaled model in its own frame: the centre with the lowest "up" value.
    scaled_ctr = [ctr[k] * scale[k] for k in range(3)]
    bottom = list(scaled_ctr)
    up_k = [k for k in range(3) if abs(m[1][k]) > 0.5][0]
    bottom[up_k] = (lo[up_k] if m[1][up_k] > 0 else hi[up_k]) * scale[up_k]
    rb = [sum(r[i][k] * bottom[k] for k in range(3)) for i in range(3)]
    p = [x - rb[0], y - rb[1], z - rb[2]]
    return p, to_quaternion(r), scale


def fmt(v):
    s = f"{v:.6f}".rstrip("0").rstrip(".")
    return "0" if s in ("-0", "") else s


def write_room(meshes_dir):
    """The room shell: six quads facing inwards, UVs in tiles of each surface's texture."""
    x0, x1, y0, y1, z1 = ROOM["x0"], ROOM["x1"], ROOM["y0"], ROOM["y1"], ROOM["z1"]
    quads = [  # (material, 4 corners counter-clockwise seen from inside, u axis, its sign,
        #          v axis): u grows to the right as seen from inside (textures not mirrored)
        ("floor", [(x0, y0, 0), (x1, y0, 0), (x1, y1, 0), (x0, y1, 0)], 0, 1, 1),
        ("ceiling", [(x0, y0, z1), (x0, y1, z1), (x1, y1, z1), (x1, y0, z1)], 0, 1, 1),
        ("wall_wood", [(x0, y1, 0), (x1, y1, 0), (x1, y1, z1), (x0, y1, z1)], 0, 1, 2),    # +y
        ("wall_teak", [(x1, y0, 0), (x0, y0, 0), (x0, y0, z1), (x1, y0, z1)], 0, -1, 2),   # -y
        ("wall_stone", [(x0, y0, 0), (x0, y1, 0), (x0, y1, z1), (x0, y0, z1)], 1, 1, 2),   # -x
        ("wall_tiles", [(x1, y1, 0), (x1, y0, 0), (x1, y0, z1), (x1, y1, z1)], 1, -1, 2),  # +x
    ]
    obj = ["# Room shell of the lounge scene (tools/thirdparty_scene/make_lounge.py): this",
           "# project's geometry, textured with photographs from sweethome3d-furniture.",
           "mtllib lounge_room.mtl"]
    vi = 1
    for name, corners, ua, us, va in quads:
        tu, tv = SURFACES[name][1], SURFACES[name][2]
        obj.append(f"o {name}")
        for p in corners:
            obj.append("v " + " ".join(fmt(c) for c in p))
        for p in corners:
            obj.append(f"vt {fmt(us * p[ua] / tu)} {fmt(p[va] / tv)}")
        obj.append(f"usemtl {name}")
        obj.append(f"f {vi}/{vi} {vi + 1}/{vi + 1} {vi + 2}/{vi + 2} {vi + 3}/{vi + 3}")
        vi += 4
    mtl = ["# Materials of lounge_room.obj: textures from sweethome3d-furniture, extracted to",
           "# scenes/thirdparty/ by tools/thirdparty_scene/make_lounge.py."]
    for name, (tex, _, _) in SURFACES.items():
        if tex is None:
            mtl += [f"newmtl {name}", "Kd 0.8 0.8 0.8", ""]
        else:
            mtl += [f"newmtl {name}", "Kd 1 1 1", f"map_Kd ../thirdparty/{tex}", ""]
    with open(os.path.join(meshes_dir, "lounge_room.obj"), "w") as f:
        f.write("\n".join(obj) + "\n")
    with open(os.path.join(meshes_dir, "lounge_room.mtl"), "w") as f:
        f.write("\n".join(mtl))


def write_scene(scenes_dir, thirdparty_dir):
    cats = {}
    lines = [
        "# Lounge: a 7 x 6 x 2.8 m room (x in [-3.5, 3.5], y in [-3, 3], z up) furnished with",
        "# third-party models with photographic textures (bookcases of real book spines, a stone",
        "# fireplace, a pool table, a couch, rugs, crates, plants), from Debian's",
        "# sweethome3d-furniture (BlendSwap CC0, Kator Legaz CC-BY 3.0 US, Scopia CC-BY 3.0; see",
        "# scenes/README.md). Made by tools/thirdparty_scene/make_lounge.py --write-scene; the",
        "# models are extracted to scenes/thirdparty/ by the same script (without the flag).",
        "name: lounge",
        "background: 0.0",
        "lighting:",
        "  ambient: 0.45",
        "  directional: 0.55",
        "  direction_inW: [0.3, -0.4, -1.0]",
        "meshes:",
        "  - file: meshes/lounge_room.obj",
    ]
    for archive, obj, x, y, z, yaw in FURNITURE:
        if archive not in cats:
            cats[archive] = catalogue(archive)
        if obj not in cats[archive]:
            fail(f"{archive}.sh3f: {obj} is not in its catalogue")
        w, d, h, rot = cats[archive][obj]
        p, q, scale = placement(os.path.join(thirdparty_dir, obj), (w, d, h), rot, x, y, z, yaw)
        lines += [
            f"  - file: thirdparty/{obj}",
            "    T_MtoW: {p: [" + ", ".join(fmt(c) for c in p) + "], q_wxyz: [" +
            ", ".join(fmt(c) for c in q) + "]}",
            "    scale: [" + ", ".join(fmt(c) for c in scale) + "]",
        ]
    lines += [
        "views:",
        "  - {name: fireplace, p_CinW: [0.0, -1.2, 1.5], look_at_W: [0.0, 3.0, 1.2]}",
        "  - {name: pool, p_CinW: [-0.8, 0.8, 1.6], look_at_W: [2.5, -1.0, 0.8]}",
        "  - {name: tv, p_CinW: [1.0, 0.2, 1.4], look_at_W: [-3.5, 0.0, 1.0]}",
    ]
    with open(os.path.join(scenes_dir, "lounge.yaml"), "w") as f:
        f.write("\n".join(lines) + "\n")


def lists_hash():
    return hashlib.sha256(repr((ROOM, SURFACES, FURNITURE)).encode()).hexdigest()


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenes", default=os.path.join(here, "..", "..", "scenes"),
                    help="the scenes folder (default: the repository's)")
    ap.add_argument("--write-scene", action="store_true",
                    help="also rewrite lounge.yaml and meshes/lounge_room.{obj,mtl}")
    ap.add_argument("--if-stale", action="store_true",
                    help="do nothing when scenes/thirdparty/.complete is current")
    args = ap.parse_args()
    scenes = os.path.abspath(args.scenes)
    out = os.path.join(scenes, "thirdparty")
    marker = os.path.join(out, ".complete")
    if args.if_stale and not args.write_scene and os.path.isfile(marker):
        with open(marker) as f:
            if f.read().strip() == lists_hash():
                return
    if os.path.isfile(marker):
        os.remove(marker)
    os.makedirs(out, exist_ok=True)
    n = extract(out)
    if args.write_scene:
        write_room(os.path.join(scenes, "meshes"))
        write_scene(scenes, out)
    with open(marker, "w") as f:
        f.write(lists_hash() + "\n")
    print(f"make_lounge: {n} files in {out}" + (" ; wrote lounge.yaml" if args.write_scene else ""))


if __name__ == "__main__":
    main()
