#!/usr/bin/env python3
"""Mitsuba 3 as the peer of our renderer's error study (`pipeline bench render --error`).

    python3 scripts/mitsuba_peer.py [--config pipeline.toml] [--out out] [--scene NAME]
                                    [--llvm libLLVM-19.so] [--previews] ...

Renders the frame that `pipeline bench render --error` measures with Mitsuba 3 (its path
tracer, `llvm_ad_rgb` variant), measures Mitsuba's error against time exactly as
src/render_error.rs measures ours, and puts the two side by side:

1. Reads the config (pipeline.toml: `[render]`, the scene's `[stage]` and cameras, its
   `inherits` chain merged as src/inherit.rs does) and builds the same scene in Mitsuba:
   the water mesh of frame 0 (OUT/<scene>/meshes/frame_000000.ply), the camera, floor,
   backdrop and sky described below.
2. Renders a reference at --reference-spp (1,024) samples per pixel with other seeds, then
   4, 8, 16, 32 and 64 spp, each timed: the wall time of `mi.render` and of reading its
   image back, after a warm-up render of the same setting with another seed, so that
   Dr.Jit's compilation of the kernel (once per sample count) is not counted; the scene's
   loading (PLY reading, BVH build) is timed apart and not counted either.
3. The error of each setting against the reference is defined as ours
   (src/render_error.rs `error`): over all pixels of the linear radiance, the relative RMSE
   sqrt(sum |x - r|^2 / sum |r|^2), the largest per-pixel error |x - r| (RGB length) and
   the fireflies (pixels whose error is above 10 times the mean).
4. Reads our OUT/<scene>/bench/render_error.csv (--ours-csv) and writes, in
   OUT/<scene>/bench/ (--out-dir): mitsuba_peer.md (the tables), mitsuba_peer.csv (both
   renderers' rows; for each of ours, the time Mitsuba needs for the same error,
   interpolated log-log between its settings or, beyond them, extrapolated on the power
   law fitted to them, and ours over Mitsuba's), mitsuba_peer.png (error against time,
   log-log; only when matplotlib is installed) and the reference, kept as
   mitsuba_reference_<hash>.npy for the next run. Where our study's reference is kept
   (OUT/<scene>/bench/reference_*.f32), the two converged images are compared too
   (mitsuba_vs_ours_reference.png: ours left, Mitsuba right).
   With --previews, each camera is also rendered as the render stage draws the frame (the
   film's sheet included) to mitsuba_<camera>.png, and beside our PNG of the frame
   (OUT/<scene>/png/<camera>/frame_000000.png) in mitsuba_vs_ours_<camera>.png.

What is matched (render/src/: scene.rs, camera.rs, environment.rs, integrator.rs,
scattering.rs):
- Camera: pinhole at `position` looking at `target`, z up (y when looking straight up or
  down), vertical field of view `fov_deg`, width x height px, one box-filtered sample per
  position in the pixel (Mitsuba `perspective`, `fov_axis = y`, `box` filter).
- Water: a smooth dielectric of index `ior` in air of index exactly 1 (Mitsuba's
  `dielectric`; its default outside index is air's 1.000277), the PLY's vertex normals as
  shading normals, one branch (reflect or refract) chosen by the Fresnel reflectance.
- Film (only where drawn: the previews, or --film on): the sheet
  OUT/<scene>/meshes/film_000000.ply as Mitsuba's `thindielectric` of index `ior`: the
  incoherent slab, reflectance 2R/(1 + R), passed straight through otherwise. Ours is the
  same above 2 um (the film's 45 um here), but averages 2R/(1 + R) over the two
  polarisations where Mitsuba takes 2R/(1 + R) of their mean (differences below 1e-3).
- Floor: the plane z = tank bottom, in front of the backdrop; the checker of
  `checker_size` squares and `checker_albedo` over the tank's bottom, `floor_albedo`
  outside, times `floor_light`, emitted as radiance (ours shades it with a uniform light
  and ends the path there, so it is an emitter that reflects nothing: an `area` emitter
  with a black delta BSDF, so that Mitsuba samples no light at it either).
- Backdrop (y = tank back + `backdrop_distance`, above the floor): `backlight` (radiance
  `backlight_radiance`, 0.55 of it on grid lines `grid_line_width` wide every
  `checker_size` in x and z from the tank's corner) or `checker` (the floor's checker in
  x and z, lit like it), the same kind of emitter; `none`: no backdrop.
  Floor and backdrop are 50 m squares, ours unbounded planes: only a ray that runs further
  than 50 m before it meets them sees the sky instead.
- Units: Mitsuba's scene is in millimetres. Mitsuba starts each new ray (1 + max |p|)
  8.9e-5 scene units off the surface it leaves (ours 1e-5 of the mesh's extent, 5e-7 m):
  in metres that is 0.09 mm, and the rays that leave the water through its bottom (the
  mesher closes the water there with a face that lies from 5 um under to 0.16 mm over the
  floor) would start under the floor and see the sky's ground colour.
- Where the floor lies: Mitsuba's is lowered under the water's lowest vertex by twice that
  offset (about 18 um here; the header of mitsuba_peer.md gives it), so that every ray
  through the pool crosses the water's bottom face before the floor. Ours meets its
  analytic floor first where the bottom face lies under it (17% of its area at frame 0)
  and crosses the face (an air gap of up to 0.16 mm) elsewhere: there Mitsuba's floor
  seen through the water lacks ours' 2% Fresnel loss at that face.
- Sky: `studio` (`sky_ground` below the horizon, horizon to zenith blended by sqrt(z)
  above) or `uniform`, as an equirectangular `envmap` of 1,024 rows (bilinear between
  rows: the horizon's step is spread over 0.2 degrees); an `environment_map` .hdr is
  passed to `envmap` as it is (ours reads it with nearest texels).
- Path termination: Russian roulette from `max_depth` bounces on (Mitsuba `rr_depth`),
  with probability min(max throughput, 0.95) of going on (Mitsuba's also times eta^2,
  which is 1 for a path that leaves the water it entered); no path longer than
  4 max_depth + 64 bounces (ours' hard stop; Mitsuba `max_depth`).
- Output: linear RGB radiance; PNGs as ours (times `exposure`, clamped, sRGB, 8 bit).

What is not matched, or only in part:
- The mesh. `pipeline bench render --error` meshes frame 0 again with
  `mesher::reconstruct` (not the mesh stage's `reconstruct_against` the walls, whose
  smoothing leaves the water's edge along a wall where it is), and renders the water
  alone: no film sheet, no rim thread, no drops (src/bench.rs `bench_render`), with the
  scene's first camera in name order (`oblique`). No command writes that mesh, so this
  script renders the cached one (the mesh stage's: the same triangles at frame 0, its
  edges along the walls square where the study's are rounded off), without the film
  (--film off, the default), from the first camera in name order (--camera). The two
  converged images differ by a relative RMSE of about 0.29, nearly all of it along the
  walls and at the rim of the cavity (mitsuba_vs_ours_reference.png). On the same mesh
  the two renderers agree: ours of the cached mesh (`pipeline render --mesh`, 128 spp,
  denoised, its 8-bit PNG linearised) against Mitsuba's 1,024-spp reference, relative
  RMSE 0.047, mean radiance within 0.1%, the difference all noise and edges.
- Absorption. Ours attenuates each segment inside the water by exp(-absorption t)
  (about 2% in red over the 5 cm a path crosses here). Mitsuba's `path` integrator has
  no media; --absorption puts a homogeneous absorbing medium inside the water and uses
  `volpath`, which absorbs by random termination (more noise, slower), so it is off by
  default.
- Sampling. Ours stratifies each pixel's positions and first reflect-or-refract choice
  (Owen-scrambled Sobol) and splits a film hit's two branches at the first two hits, and
  ends with Open Image Denoise (the `denoise` rows). Mitsuba's `independent` sampler is the
  one that keeps the sample counts as asked (`ldsampler`, `stratified`, `multijitter`,
  `orthogonal` round 8 and 32 up, see --sampler; the table shows the count used), and
  Mitsuba has no denoiser in its path tracer (its OptiX denoiser needs CUDA).
- Time. Ours is `render::render_frame`'s wall time, which builds the Embree BVH (about
  0.05 s here) and denoises each time; Mitsuba's excludes its scene loading (shown apart)
  and its JIT compilation. Both use every core of the machine (rayon; Dr.Jit's pool).
- The denoiser's albedo and normal guides: Mitsuba renders none.

References: Mitsuba 3 (Jakob, Speierer, Roussel, Nimier-David, Vicini, Zeltner, Nicolet,
Crespo, Leroy & Zhang 2022, https://mitsuba.readthedocs.io), plugins `path`, `volpath`,
`dielectric`, `thindielectric`, `area`, `envmap`, `bitmap`, `perspective`, `hdrfilm`,
`box`, `independent`; Dr.Jit (Jakob, Speierer, Roussel & Vicini 2022, "Dr.Jit: a
just-in-time compiler for differentiable rendering", ACM TOG 41(4)); pbrt-v4 (Pharr, Jakob
& Humphreys 2023) for the dielectric and Russian roulette that both follow.

Needs: `pip install mitsuba==3.9.1` (numpy comes with it; matplotlib for the plot) and,
for the llvm variants, libLLVM (16 or later; Debian's LLVM 15 aborts in Mitsuba's path
tracer): `apt-get download libllvm19 && dpkg-deb -x libllvm19_*.deb DIR`, then
`--llvm DIR/usr/lib/x86_64-linux-gnu/libLLVM-19.so` or DRJIT_LIBLLVM_PATH set to it.
"""
import argparse
import copy
import csv
import hashlib
import json
import math
import os
import re
import sys
import time
import tomllib
from pathlib import Path

try:
    import numpy as np
except ImportError:
    sys.exit("mitsuba_peer: numpy is missing: `pip install numpy mitsuba==3.9.1` (see the docstring for libLLVM)")

# Defaults of render::RenderParams and render::Stage (render/src/lib.rs, scene.rs).
RENDER_DEFAULTS = {
    "width": 512,
    "height": 384,
    "spp": 6,
    "max_depth": 8,
    "split_depth": 0,
    "ior": 1.333,
    "absorption": [0.45, 0.07, 0.02],
    "environment": "studio",
    "environment_map": None,
    "environment_scale": 1.0,
    "sky_zenith": [1.0, 1.0, 1.0],
    "sky_horizon": [0.55, 0.6, 0.68],
    "sky_ground": [0.2, 0.2, 0.2],
    "floor_light": [1.0, 1.0, 1.0],
    "exposure": 1.0,
    "seed": 0,
    "denoise": True,
    "denoise_quality": "high",
}
STAGE_DEFAULTS = {
    "checker_size": 0.01,
    "checker_albedo": [[0.8, 0.8, 0.8], [0.15, 0.15, 0.18]],
    "floor_albedo": [0.35, 0.35, 0.35],
    "backdrop_distance": 0.05,
    "backdrop": "backlight",
    "backlight_radiance": [1.0, 1.0, 1.0],
    "grid_line_width": 0.08,
}
DEFAULT_FOV = 40.0
# Half the side of the floor and backdrop squares, m (ours are unbounded planes).
FAR = 50.0
# Mitsuba's scene is in millimetres: it offsets each new ray from the surface it leaves by
# (1 + max |p|) 1500 2^-24 (Interaction::offset_p), 0.09 mm in metres, which would put the
# rays that leave the water's bottom (which lies within 0.2 mm of the floor) under it.
SCALE = 1000.0
RAY_EPSILON = 1500.0 * 2.0**-24
# Rows of the sky's equirectangular map.
SKY_ROWS = 1024
# The settings compared (src/render_error.rs SPPS).
SPPS = [4, 8, 16, 32, 64]
LLVM_HELP = (
    "Mitsuba's llvm variants need libLLVM 16 or later (Debian's LLVM 15 aborts in its path tracer). Get LLVM 19 without installing it:\n"
    "    apt-get download libllvm19 && dpkg-deb -x libllvm19_*.deb DIR\n"
    "then pass --llvm DIR/usr/lib/x86_64-linux-gnu/libLLVM-19.so or set DRJIT_LIBLLVM_PATH to it."
)
MITSUBA_HELP = "install it with `pip install mitsuba==3.9.1` (it brings drjit and numpy); " + LLVM_HELP


def fail(msg):
    sys.exit(f"mitsuba_peer: {msg}")


# --- the config ------------------------------------------------------------------------


def merge(base, over):
    """`over` merged into a copy of `base`: deep for tables, a value or array replaces."""
    out = copy.deepcopy(base)
    for k, v in over.items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else copy.deepcopy(v)
    return out


def resolve_scene(scenes, name, chain=()):
    if name not in scenes:
        fail(f"the config has no scene `{name}`; its scenes: {', '.join(sorted(scenes))}")
    if name in chain:
        fail(f"scene inheritance cycle: {' -> '.join(chain + (name,))}")
    own = scenes[name]
    parent = own.get("inherits")
    if parent is None:
        return own
    return merge(resolve_scene(scenes, parent, chain + (name,)), {k: v for k, v in own.items() if k != "inherits"})


def tank(geometry):
    """The tank's inside, (min, max) corners, m (sim::scenes::Geometry::tank)."""
    kind = geometry.get("kind")
    if kind == "dam_break":
        return [0.0, 0.0, 0.0], [geometry["tank_length"], geometry["tank_depth"], geometry["tank_height"]]
    if kind == "bubble":
        w = geometry["tank_width"]
        return [0.0, 0.0, 0.0], [w, w, geometry["tank_height"]]
    fail(f"geometry kind `{kind}` has no tank this script knows (dam_break, bubble)")


def read_config(path, scene_name):
    try:
        with open(path, "rb") as f:
            cfg = tomllib.load(f)
    except FileNotFoundError:
        fail(f"no config {path} (run from the repository root, or give --config)")
    except tomllib.TOMLDecodeError as e:
        fail(f"{path}: {e}")
    name = scene_name or cfg.get("default_scene")
    if not name:
        fail(f"{path} names no default_scene: give --scene")
    scene = resolve_scene(cfg.get("scenes", {}), name)
    render = merge(RENDER_DEFAULTS, cfg.get("render", {}))
    stage = merge(STAGE_DEFAULTS, scene.get("stage", {}))
    stage["tank"] = tank(scene["geometry"])
    cameras = {k: {"position": v["position"], "target": v["target"], "fov_deg": v.get("fov_deg", DEFAULT_FOV)} for k, v in scene.get("cameras", {}).items()}
    if not cameras:
        fail(f"scene `{name}` has no camera")
    return name, render, stage, dict(sorted(cameras.items())), float(scene.get("frame_rate", 1.0))


# --- the PLY headers -------------------------------------------------------------------


def ply_header(path):
    """(comments as a dict, vertex count, face count) of a PLY file."""
    comments, counts = {}, {}
    with open(path, "rb") as f:
        if f.readline().strip() != b"ply":
            fail(f"{path} is not a PLY file")
        for raw in f:
            line = raw.decode("latin-1").strip()
            if line == "end_header":
                break
            if line.startswith("comment "):
                parts = line[8:].split(" ", 1)
                comments[parts[0]] = parts[1] if len(parts) > 1 else ""
            elif line.startswith("element "):
                _, what, n = line.split()
                counts[what] = int(n)
    return comments, counts.get("vertex", 0), counts.get("face", 0)


def ply_z_range(path):
    """The lowest and highest vertex z and the largest |coordinate| of a binary PLY (m)."""
    types = {"float": "<f4", "float32": "<f4", "double": "<f8", "float64": "<f8", "uchar": "u1", "uint8": "u1", "char": "i1", "int8": "i1", "short": "<i2", "ushort": "<u2", "int": "<i4", "int32": "<i4", "uint": "<u4", "uint32": "<u4"}
    with open(path, "rb") as f:
        head, props, n, element = b"", [], 0, None
        while not head.endswith(b"end_header\n"):
            line = f.readline()
            if not line:
                fail(f"{path}: no end_header")
            head += line
            w = line.decode("latin-1").split()
            if w[:1] == ["format"] and w[1] != "binary_little_endian":
                fail(f"{path}: only binary_little_endian PLY files are read here")
            if w[:1] == ["element"]:
                element = w[1]
                if element == "vertex":
                    n = int(w[2])
            elif w[:1] == ["property"] and element == "vertex":
                if w[1] == "list" or w[1] not in types:
                    fail(f"{path}: vertex property `{' '.join(w[1:])}` is not read here")
                props.append((w[-1], types[w[1]]))
        v = np.frombuffer(f.read(n * np.dtype(props).itemsize), dtype=np.dtype(props), count=n)
    xyz = np.stack([v["x"], v["y"], v["z"]], axis=1).astype(np.float64)
    return float(xyz[:, 2].min()), float(xyz[:, 2].max()), float(np.abs(xyz).max())


# --- Mitsuba ---------------------------------------------------------------------------


def import_mitsuba(variant, llvm):
    if variant.startswith("llvm"):
        lib = llvm or os.environ.get("DRJIT_LIBLLVM_PATH")
        if not lib:
            for guess in ["/usr/lib/x86_64-linux-gnu/libLLVM-19.so", "/usr/lib/llvm-19/lib/libLLVM.so", "/usr/lib/x86_64-linux-gnu/libLLVM-18.so"]:
                if Path(guess).exists():
                    lib = guess
                    break
        if not lib:
            fail("no libLLVM given.\n" + LLVM_HELP)
        if not Path(lib).is_file():
            fail(f"libLLVM {lib} is not a file.\n" + LLVM_HELP)
        m = re.search(r"LLVM-?(\d+)", Path(lib).name) or re.search(r"llvm-(\d+)", str(lib))
        if m and int(m.group(1)) < 16:
            fail(f"{lib} is LLVM {m.group(1)}, which aborts in Mitsuba's path tracer.\n" + LLVM_HELP)
        os.environ["DRJIT_LIBLLVM_PATH"] = str(lib)
    try:
        import drjit as dr
        import mitsuba as mi
    except ImportError as e:
        fail(f"cannot import Mitsuba 3 ({e}): {MITSUBA_HELP}")
    try:
        mi.set_variant(variant)
    except Exception as e:  # a variant missing from the build, or LLVM failing to load
        fail(f"Mitsuba's variant `{variant}` is not available ({e}). Its variants here: {', '.join(mi.variants())}.\n" + LLVM_HELP)
    return mi, dr


def srgb8(rgb, exposure):
    """Linear radiance to the 8-bit sRGB image ours writes (render::LinearImage::to_rgb8)."""
    v = np.clip(rgb * exposure, 0.0, 1.0)
    s = np.where(v <= 0.0031308, 12.92 * v, 1.055 * np.power(v, 1.0 / 2.4) - 0.055)
    return (s * 255.0 + 0.5).astype(np.uint8)


class Peer:
    """The Mitsuba scene of one frame, its cameras as sensors named as in the config."""

    def __init__(self, mi, dr, args, render, stage, cameras, water, film):
        self.mi, self.dr, self.args, self.render, self.stage, self.cameras = mi, dr, args, render, stage, cameras
        self.water, self.film = water, film
        # The floor just under the lowest point of the water (and film), by twice the ray
        # offset: ours meets the floor's analytic plane first where the water's bottom
        # lies below it, and a ray that leaves the bottom above it starts 5e-7 m from it;
        # Mitsuba's offset would start such a ray under a floor at the tank's bottom.
        lo_z = stage["tank"][0][2]
        zmin, reach = lo_z, 0.0
        for p in [water] + ([film[0]] if film else []):
            z0, _, r = ply_z_range(p)
            zmin, reach = min(zmin, z0), max(reach, r)
        reach = max(reach, max(abs(c) for c in stage["tank"][1]) + stage["backdrop_distance"])
        offset = (1.0 + reach * SCALE) * RAY_EPSILON / SCALE
        self.floor_z = zmin - 2.0 * offset
        self.floor_drop = lo_z - self.floor_z

    def emitter_plane(self, name, corners, uv, radiance):
        """A quad (corners counter-clockwise seen from the side it lights) emitting
        `radiance` (an RGB triple, or a bitmap texture over `uv`) and reflecting nothing."""
        mi = self.mi
        props = mi.Properties()
        # A black delta BSDF: the path ends here and no light is sampled at it.
        props["bsdf"] = mi.load_dict({"type": "conductor", "specular_reflectance": 0.0})
        rad = {"type": "rgb", "value": list(radiance)} if isinstance(radiance, (list, tuple)) else radiance
        props["emitter"] = mi.load_dict({"type": "area", "radiance": rad})
        mesh = mi.Mesh(name, 4, 2, props, has_vertex_normals=False, has_vertex_texcoords=True)
        p = mi.traverse(mesh)
        p["vertex_positions"] = mi.Float((np.asarray(corners, dtype=np.float64) * SCALE).astype(np.float32).ravel())
        p["faces"] = mi.UInt32(np.array([0, 1, 2, 0, 2, 3], dtype=np.uint32))
        p["vertex_texcoords"] = mi.Float(np.asarray(uv, dtype=np.float32).ravel())
        p.update()
        return mesh

    def bitmap(self, texels):
        """A repeating, nearest-texel texture; row j of `texels` covers v in [j, j+1)/rows."""
        return {"type": "bitmap", "bitmap": self.mi.Bitmap(np.ascontiguousarray(texels, dtype=np.float32)), "raw": True, "filter_type": "nearest", "wrap_mode": "repeat"}

    def set_pieces(self):
        """Floor and backdrop (render::RenderScene::intersect, floor, backdrop)."""
        st, light = self.stage, np.array(self.render["floor_light"], dtype=np.float64)
        (lo, hi), s = st["tank"], max(st["checker_size"], 1e-6)
        z = self.floor_z
        albedo = np.array(st["checker_albedo"], dtype=np.float64)
        # The 2 x 2 checker, parity (floor(u/s) + floor(v/s)) mod 2, over uv = (u, v) / 2s.
        checker = np.array([[albedo[0], albedo[1]], [albedo[1], albedo[0]]]) * light
        pieces = {}
        backdrop = st["backdrop"]
        back_y = hi[1] + st["backdrop_distance"]
        y_end = back_y if backdrop != "none" else FAR
        # The checker over the tank's bottom; the plain floor around it, up to the backdrop.
        quad = lambda x0, x1, y0, y1: [[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z]]
        uv = lambda x0, x1, y0, y1: [[(x - lo[0]) / (2 * s), (y - lo[1]) / (2 * s)] for x, y in [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]]
        x0, x1, y0, y1 = lo[0], hi[0], lo[1], min(hi[1], y_end)
        pieces["floor_checker"] = self.emitter_plane("floor_checker", quad(x0, x1, y0, y1), uv(x0, x1, y0, y1), self.bitmap(checker))
        plain = list(np.array(st["floor_albedo"]) * light)
        for name, (a, b, c, d) in {
            "floor_front": (-FAR, FAR, -FAR, y0),
            "floor_back": (-FAR, FAR, y1, y_end),
            "floor_left": (-FAR, x0, y0, y1),
            "floor_right": (x1, FAR, y0, y1),
        }.items():
            if b > a and d > c:
                pieces[name] = self.emitter_plane(name, quad(a, b, c, d), uv(a, b, c, d), plain)
        if backdrop == "none":
            return pieces
        # Facing -y (towards the tank), from the floor up; u = x - lo.x, v = z - lo.z.
        corners = [[-FAR, back_y, z], [FAR, back_y, z], [FAR, back_y, FAR], [-FAR, back_y, FAR]]
        if backdrop == "checker":
            tex = self.bitmap(checker)
            k = 2 * s
        elif backdrop == "backlight":
            # One grid cell of 100 texels: a line where the cell's fraction is below half
            # the width or above 1 minus it, 0.55 of the panel's radiance.
            n = 100
            f = (np.arange(n) + 0.5) / n
            half = 0.5 * st["grid_line_width"]
            line = (f < half) | (f > 1 - half)
            on = line[:, None] | line[None, :]
            panel = np.array(st["backlight_radiance"], dtype=np.float64)
            tex = self.bitmap(np.where(on[..., None], 0.55 * panel, panel))
            k = s
        else:
            fail(f"backdrop `{backdrop}` is none of backlight, checker, none")
        uvs = [[(p[0] - lo[0]) / k, (p[2] - lo[2]) / k] for p in corners]
        pieces["backdrop"] = self.emitter_plane("backdrop", corners, uvs, tex)
        return pieces

    def sky(self):
        """The environment (render::Environment) as an equirectangular map, z up."""
        mi, r = self.mi, self.render
        rot = mi.ScalarTransform4f().rotate(axis=[1, 0, 0], angle=90.0)  # Mitsuba's +y up to +z
        if r.get("environment_map"):
            return {"type": "envmap", "filename": str(r["environment_map"]), "scale": r["environment_scale"], "to_world": rot}
        if r["environment"] == "uniform":
            return {"type": "constant", "radiance": {"type": "rgb", "value": list(r["sky_zenith"])}}
        if r["environment"] != "studio":
            fail(f"environment `{r['environment']}` is neither studio nor uniform")
        theta = (np.arange(SKY_ROWS) + 0.5) / SKY_ROWS * np.pi
        zc = np.cos(theta)[:, None]
        zen, hor, gnd = (np.array(r[k], dtype=np.float64) for k in ["sky_zenith", "sky_horizon", "sky_ground"])
        t = np.sqrt(np.clip(zc, 0.0, 1.0))
        rows = np.where(zc < 0.0, gnd, hor + (zen - hor) * t)
        texels = np.repeat(rows[:, None, :], 8, axis=1).astype(np.float32)
        return {"type": "envmap", "bitmap": mi.Bitmap(texels), "to_world": rot}

    def sensor(self, cam, spp):
        mi, r = self.mi, self.render
        o, t = np.array(cam["position"], float), np.array(cam["target"], float)
        fwd = (t - o) / np.linalg.norm(t - o)
        up = [0, 1, 0] if abs(fwd[2]) > 0.999 else [0, 0, 1]
        sampler = {"type": self.args.sampler, "sample_count": spp}
        return {
            "type": "perspective",
            "fov": cam["fov_deg"],
            "fov_axis": "y",
            "near_clip": 1e-5 * SCALE,
            "far_clip": 10 * FAR * SCALE,
            "to_world": mi.ScalarTransform4f().look_at(origin=list(o * SCALE), target=list(t * SCALE), up=up),
            "sampler": sampler,
            "film": {"type": "hdrfilm", "width": r["width"], "height": r["height"], "pixel_format": "rgb", "rfilter": {"type": "box"}},
        }

    def load(self, with_film, spp):
        """The Mitsuba scene, every camera a sensor; returns it and its loading time (s)."""
        mi, r = self.mi, self.render
        rr = r["max_depth"]
        absorb = self.args.absorption
        to_mm = mi.ScalarTransform4f().scale(SCALE)
        water = {"type": "ply", "filename": str(self.water), "to_world": to_mm, "bsdf": {"type": "dielectric", "int_ior": r["ior"], "ext_ior": 1.0}}
        if absorb:
            water["interior"] = {"type": "homogeneous", "sigma_t": {"type": "rgb", "value": list(r["absorption"])}, "albedo": 0.0, "scale": 1.0 / SCALE}
        d = {
            "type": "scene",
            "integrator": {"type": "volpath" if absorb else "path", "max_depth": 4 * rr + 64, "rr_depth": rr},
            "sky": self.sky(),
            "water": water,
        }
        if with_film:
            if self.film is None:
                fail("--film on, but the frame has no film sheet")
            d["film"] = {"type": "ply", "filename": str(self.film[0]), "to_world": to_mm, "bsdf": {"type": "thindielectric", "int_ior": r["ior"], "ext_ior": 1.0}}
        t0 = time.perf_counter()
        d.update(self.set_pieces())
        for name, cam in self.cameras.items():
            d[f"camera_{name}"] = self.sensor(cam, spp)
        try:
            scene = mi.load_dict(d)
        except Exception as e:
            fail(f"Mitsuba could not load the scene: {e}")
        sensors = {s.id().removeprefix("camera_"): s for s in scene.sensors()}
        return scene, sensors, time.perf_counter() - t0


def render_once(mi, scene, sensor, spp, seed):
    """One render's linear image (H, W, 3) and its wall time (s), read back included."""
    t0 = time.perf_counter()
    img = np.array(mi.render(scene, sensor=sensor, spp=spp, seed=seed), dtype=np.float32)
    return img[..., :3], time.perf_counter() - t0


def error(img, ref):
    """Relative RMSE, largest pixel error, fireflies: src/render_error.rs `error`."""
    e = np.sqrt(np.sum((img.astype(np.float64) - ref.astype(np.float64)) ** 2, axis=-1)).ravel()
    num = float(np.sum(e * e))
    den = float(np.sum(ref.astype(np.float64) ** 2))
    mean = float(e.mean()) if e.size else 0.0
    return math.sqrt(num / max(den, sys.float_info.min)), float(e.max(initial=0.0)), int(np.sum(e > 10.0 * mean))


def time_for_error(points, target):
    """The time at which the (time, error) `points` reach error `target`: log-log
    interpolation between the two settings around it, else the least-squares power law of
    all points (extrapolated). Returns (seconds, how)."""
    pts = sorted(points)
    if len(pts) < 2:
        return float("nan"), "one setting only"
    for (t0, e0), (t1, e1) in zip(pts, pts[1:]):
        if min(e0, e1) <= target <= max(e0, e1) and e0 != e1:
            f = (math.log(target) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + f * (math.log(t1) - math.log(t0))), "interpolated"
    lt, le = np.log([p[0] for p in pts]), np.log([p[1] for p in pts])
    k, c = np.polyfit(lt, le, 1)
    if k >= 0:
        return float("nan"), "no trend"
    return math.exp((math.log(target) - c) / k), "extrapolated"


def read_ours(path):
    if not path.exists():
        return None
    rows = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            rows.append({"spp": int(r["spp"]), "denoise": r["denoise"].strip().lower() == "true", "seconds": float(r["seconds"]), "rel_rmse": float(r["rel_rmse"]), "max_pixel_error": float(r["max_pixel_error"]), "fireflies": int(r["fireflies"])})
    return rows


def plot(path, ours, mits, shipped, cross):
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    fig, ax = plt.subplots(figsize=(7.6, 4.4), dpi=100)
    if ours:
        for den, style, label in [(False, "o-", "ours, path tracer"), (True, "s-", "ours, path tracer + denoiser")]:
            rs = [r for r in ours if r["denoise"] == den]
            ax.plot([r["seconds"] for r in rs], [r["rel_rmse"] for r in rs], style, label=label)
            for r in rs:
                ax.annotate(str(r["spp"]), (r["seconds"], r["rel_rmse"]), textcoords="offset points", xytext=(4, 3), fontsize=7)
    ax.plot([r["seconds"] for r in mits], [r["rel_rmse"] for r in mits], "^-", label="Mitsuba 3, path tracer")
    for r in mits:
        ax.annotate(str(r["spp"]), (r["seconds"], r["rel_rmse"]), textcoords="offset points", xytext=(4, -9), fontsize=7)
    if shipped:
        ax.plot([shipped["seconds"]], [shipped["rel_rmse"]], "k*", ms=12, label=f"ours as shipped ({shipped['spp']} spp)")
        if cross and math.isfinite(cross[0]):
            ax.axhline(shipped["rel_rmse"], color="k", lw=0.6, ls=":")
            ax.plot([cross[0]], [shipped["rel_rmse"]], "kx", ms=9, label=f"Mitsuba at that error ({cross[1]})")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("time per frame (s)")
    ax.set_ylabel("relative RMSE (each against its own reference)")
    ax.set_title("Render error against time: ours and Mitsuba 3")
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return True


def write_png(mi, path, rgb8):
    mi.Bitmap(np.ascontiguousarray(rgb8)).write(str(path))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter, epilog="See the module's docstring for what is matched.")
    ap.add_argument("--config", type=Path, default=Path("pipeline.toml"))
    ap.add_argument("--out", type=Path, default=Path("out"), help="the pipeline's output folder (OUT/<scene>/...)")
    ap.add_argument("--scene", help="default: the config's default_scene")
    ap.add_argument("--frame", type=int, default=0, help="the cached frame (default 0, the one the error study measures)")
    ap.add_argument("--camera", help="default: the scene's first camera in name order, as `bench render --error`")
    ap.add_argument("--mesh", type=Path, help="the water mesh (default OUT/<scene>/meshes/frame_NNNNNN.ply)")
    ap.add_argument("--film", choices=["off", "on"], default="off", help="draw the film's sheet in the study (default off: `bench render --error` renders the water alone)")
    ap.add_argument("--ours-csv", type=Path, help="our study's CSV (default OUT/<scene>/bench/render_error.csv)")
    ap.add_argument("--out-dir", type=Path, help="default OUT/<scene>/bench")
    ap.add_argument("--ours-reference", type=Path, help="our study's reference image (default: the newest OUT/<scene>/bench/reference_*.f32 of the image's size), compared with Mitsuba's")
    ap.add_argument("--reference-spp", type=int, default=1024)
    ap.add_argument("--spps", default=",".join(map(str, SPPS)), help="the settings, comma separated (default 4,8,16,32,64)")
    ap.add_argument("--pass-spp", type=int, default=64, help="samples per pixel of each pass of the reference, which is their mean (memory: one pass holds width x height x spp paths)")
    ap.add_argument("--sampler", default="independent", help="Mitsuba sampler (default independent: the others round 8 and 32 spp up)")
    ap.add_argument("--absorption", action="store_true", help="Beer-Lambert absorption in the water (volpath and a homogeneous medium; slower)")
    ap.add_argument("--previews", action="store_true", help="also render every camera as the render stage draws the frame, beside our PNG")
    ap.add_argument("--preview-spp", type=int, default=64)
    ap.add_argument("--variant", default="llvm_ad_rgb")
    ap.add_argument("--llvm", help="libLLVM (16 or later) for the llvm variants (default: DRJIT_LIBLLVM_PATH)")
    ap.add_argument("--no-cache", action="store_true", help="render the reference even where one is kept")
    args = ap.parse_args()

    scene_name, render, stage, cameras, frame_rate = read_config(args.config, args.scene)
    cam_name = args.camera or next(iter(cameras))
    if cam_name not in cameras:
        fail(f"scene `{scene_name}` has no camera `{cam_name}`; its cameras: {', '.join(cameras)}")
    spps = sorted({int(s) for s in args.spps.split(",") if s.strip()})
    root = args.out / scene_name
    out_dir = args.out_dir or root / "bench"
    remake = f"`pipeline --out {args.out} --scene {scene_name} mesh --frames {args.frame}` (after `pipeline --out {args.out} --scene {scene_name} sim --until {args.frame / frame_rate:g}` where frame {args.frame} is not simulated yet)"
    water = args.mesh or root / "meshes" / f"frame_{args.frame:06}.ply"
    if not water.exists():
        fail(f"no water mesh {water}: make it with {remake}")
    film_path = root / "meshes" / f"film_{args.frame:06}.ply"
    film = None
    if film_path.exists():
        comments, _, _ = ply_header(film_path)
        try:
            h = float(comments["film_thickness"])
            assert h > 0 and math.isfinite(h)
        except (KeyError, ValueError, AssertionError):
            fail(f"{film_path} names no positive `film_thickness` (m) in its header: make it again with {remake}")
        film = (film_path, h)
    if args.film == "on" and film is None:
        fail(f"--film on, but frame {args.frame} has no film sheet {film_path} (the mesh stage writes one where `[mesh] film_sheet` is on and the frame has a real film: {remake})")
    _, n_vert, n_tri = ply_header(water)
    ours_csv = args.ours_csv or root / "bench" / "render_error.csv"
    ours = read_ours(ours_csv)

    mi, dr = import_mitsuba(args.variant, args.llvm)
    out_dir.mkdir(parents=True, exist_ok=True)
    peer = Peer(mi, dr, args, render, stage, cameras, water, film)
    study_film = args.film == "on"
    scene, sensors, load_s = peer.load(study_film, spps[0])
    sensor = sensors[cam_name]
    threads = dr.thread_count() if hasattr(dr, "thread_count") else os.cpu_count()
    print(f"mitsuba_peer: scene `{scene_name}` frame {args.frame}, camera `{cam_name}`, {render['width']} x {render['height']} px, {n_tri} triangles{', with the film' if study_film else ''}; Mitsuba {mi.__version__} {args.variant}, {threads} threads; loaded in {load_s:.2f} s", flush=True)

    # The reference: passes of --pass-spp with their own seeds, averaged (kept for the next run).
    key = hashlib.sha256()
    for p in [water] + ([film[0]] if study_film else []):
        key.update(Path(p).read_bytes())
    key.update(json.dumps([render, stage, cameras[cam_name], args.sampler, study_film, args.absorption, args.reference_spp, args.variant, mi.__version__], sort_keys=True, default=str).encode())
    cached = out_dir / f"mitsuba_reference_{key.hexdigest()[:16]}.npy"
    if cached.exists() and not args.no_cache:
        reference, ref_s = np.load(cached), float("nan")
        print(f"mitsuba_peer: the reference is {cached}", flush=True)
    else:
        passes = max(1, math.ceil(args.reference_spp / args.pass_spp))
        per = args.reference_spp // passes
        print(f"mitsuba_peer: the reference at {per * passes} spp ({passes} passes of {per}), kept in {cached}", flush=True)
        acc, ref_s = None, 0.0
        for i in range(passes):
            img, s = render_once(mi, scene, sensor, per, seed=(1 << 20) + i)
            acc = img.astype(np.float64) if acc is None else acc + img
            ref_s += s
        reference = (acc / passes).astype(np.float32)
        np.save(cached, reference)

    rows = []
    for spp in spps:
        render_once(mi, scene, sensor, spp, seed=(1 << 30) + spp)  # warm-up: compiles this spp's kernel
        img, s = render_once(mi, scene, sensor, spp, seed=int(render["seed"]) & 0xFFFFFFFF)
        used = int(sensor.sampler().sample_count())  # the count the sampler rounded spp to
        rel, mx, ff = error(img, reference)
        rows.append({"spp": used, "asked": spp, "seconds": s, "rel_rmse": rel, "max_pixel_error": mx, "fireflies": ff})
        print(f"  Mitsuba {used:>3} spp{'' if used == spp else f' (asked {spp})'}: {s:.3f} s, relative RMSE {rel:.4f}", flush=True)

    # Mitsuba's converged image against ours (the study's reference, kept by `bench render --error`).
    n_px = render["width"] * render["height"]
    candidates = [args.ours_reference] if args.ours_reference else sorted((root / "bench").glob("reference_*.f32"), key=lambda p: p.stat().st_mtime, reverse=True)
    ours_ref = next((p for p in candidates if p and p.exists() and p.stat().st_size == n_px * 12), None)
    cross_ref = None
    if ours_ref is not None:
        o = np.fromfile(ours_ref, dtype="<f4").reshape(render["height"], render["width"], 3)
        cross_ref = (ours_ref, error(reference, o)[0], float(reference.mean() / max(o.mean(), 1e-30)))
        gap = np.full((o.shape[0], 8, 3), 255, np.uint8)
        write_png(mi, out_dir / "mitsuba_vs_ours_reference.png", np.concatenate([srgb8(o, render["exposure"]), gap, srgb8(reference, render["exposure"])], axis=1))
        print(f"mitsuba_peer: Mitsuba's reference against ours ({ours_ref.name}): relative RMSE {cross_ref[1]:.4f}, mean radiance ratio {cross_ref[2]:.4f}", flush=True)

    # Mitsuba's time to our error, for each of our rows; the shipped one first.
    mpts = [(r["seconds"], r["rel_rmse"]) for r in rows]
    shipped, cross = None, None
    if ours:
        for r in ours:
            r["mitsuba_seconds"], r["how"] = time_for_error(mpts, r["rel_rmse"])
            r["ratio"] = r["seconds"] / r["mitsuba_seconds"] if math.isfinite(r["mitsuba_seconds"]) else float("nan")
        shipped = next((r for r in ours if r["spp"] == render["spp"] and r["denoise"] == bool(render["denoise"])), None)
        if shipped:
            cross = (shipped["mitsuba_seconds"], shipped["how"])

    # Previews: each camera as the render stage draws the frame (the film included).
    previews = []
    if args.previews:
        pscene, psensors, _ = peer.load(film is not None, args.preview_spp)
        for name in cameras:
            img, s = render_once(mi, pscene, psensors[name], args.preview_spp, seed=7)
            rgb8 = srgb8(img, render["exposure"])
            p = out_dir / f"mitsuba_{name}.png"
            write_png(mi, p, rgb8)
            previews.append(p)
            ours_png = root / "png" / name / f"frame_{args.frame:06}.png"
            if ours_png.exists():
                o = np.array(mi.Bitmap(str(ours_png)), dtype=np.uint8)[..., :3]
                if o.shape == rgb8.shape:
                    gap = np.full((o.shape[0], 8, 3), 255, np.uint8)
                    q = out_dir / f"mitsuba_vs_ours_{name}.png"
                    write_png(mi, q, np.concatenate([o, gap, rgb8], axis=1))
                    previews.append(q)
            print(f"mitsuba_peer: preview `{name}` at {args.preview_spp} spp in {s:.2f} s", flush=True)

    # The files.
    header = (
        f"Scene `{scene_name}`, frame {args.frame}, camera `{cam_name}`, {render['width']} x {render['height']} px, "
        f"{n_tri} triangles (the cached mesh {water.name}){', the film sheet drawn' if study_film else ', no film (as `bench render --error`)'}. "
        f"Mitsuba {mi.__version__}, variant `{args.variant}`, {threads} threads, integrator `{'volpath' if args.absorption else 'path'}` "
        f"(Russian roulette from {render['max_depth']} bounces, at most {4 * render['max_depth'] + 64}), sampler `{args.sampler}`, box filter; "
        f"reference {args.reference_spp} spp ({'kept from an earlier run' if math.isnan(ref_s) else f'in {ref_s:.1f} s'}); scene loading {load_s:.2f} s, not counted. "
        "Each time is one `mi.render` call and its read-back, after a warm-up render of the same setting (Dr.Jit compiles one kernel per sample count). "
        f"Mitsuba's floor lies {peer.floor_drop * 1e6:.0f} um under the tank's bottom, under the lowest point of the water's mesh (see the script's docstring)."
    )
    md = ["# Mitsuba 3 beside our renderer: error against time", "", header, ""]
    md += [
        "Relative RMSE of the linear radiance against each renderer's own reference, sqrt(sum |x - r|^2 / sum |r|^2) (src/render_error.rs); "
        "the largest per-pixel error (RGB length); fireflies: pixels whose error is above 10 times the mean. "
        "Generated by `scripts/mitsuba_peer.py`; ours from " + (f"`{ours_csv}`." if ours else f"nothing (`{ours_csv}` is missing: run `pipeline --out {args.out} bench render --error`)."),
        "",
        "| renderer | spp | denoiser | time (s) | relative RMSE | largest pixel error | fireflies | Mitsuba's time to this error (s) | ours / Mitsuba |",
        "|:---|---:|:---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        asked = "" if r["spp"] == r["asked"] else f" (asked {r['asked']})"
        md.append(f"| Mitsuba 3 | {r['spp']}{asked} | none | {r['seconds']:.3f} | {r['rel_rmse']:.4f} | {r['max_pixel_error']:.3f} | {r['fireflies']} | | |")
    for r in ours or []:
        tag = " (shipped)" if r is shipped else ""
        ms = f"{r['mitsuba_seconds']:.3f}{'' if r['how'] == 'interpolated' else ' (' + r['how'] + ')'}" if math.isfinite(r["mitsuba_seconds"]) else r["how"]
        md.append(f"| ours | {r['spp']}{tag} | {'on' if r['denoise'] else 'off'} | {r['seconds']:.3f} | {r['rel_rmse']:.4f} | {r['max_pixel_error']:.3f} | {r['fireflies']} | {ms} | {r['ratio']:.2f} |")
    md.append("")
    if shipped and not math.isfinite(shipped["mitsuba_seconds"]):
        md.append(f"**As shipped** ({shipped['spp']} spp): ours reaches relative RMSE {shipped['rel_rmse']:.4f} in {shipped['seconds']:.3f} s; Mitsuba's time to it is not found ({shipped['how']}).")
        md.append("")
    elif shipped:
        md.append(
            f"**As shipped** ({shipped['spp']} spp, denoiser {'on' if shipped['denoise'] else 'off'}): ours reaches relative RMSE {shipped['rel_rmse']:.4f} in {shipped['seconds']:.3f} s; "
            f"Mitsuba needs {shipped['mitsuba_seconds']:.3f} s for it ({shipped['how']} log-log between its settings), so ours takes {shipped['ratio']:.2f} times Mitsuba's time."
        )
        md.append("")
    made_plot = plot(out_dir / "mitsuba_peer.png", ours, rows, shipped, cross)
    if cross_ref:
        md.append(
            f"The two converged images of this frame: Mitsuba's reference against ours (`{cross_ref[0].name}`, the study's own mesh) differs by relative RMSE {cross_ref[1]:.4f}; "
            f"Mitsuba's mean radiance is {cross_ref[2]:.4f} of ours (`mitsuba_vs_ours_reference.png`: ours left, Mitsuba right)."
        )
        md.append("")
    md.append("![relative RMSE against time](mitsuba_peer.png)" if made_plot else "(No plot: matplotlib is not installed; `pip install matplotlib` for mitsuba_peer.png.)")
    if previews:
        md += ["", "Previews (as the render stage draws the frame; ours left, Mitsuba right): " + ", ".join(f"`{p.name}`" for p in previews)]
    (out_dir / "mitsuba_peer.md").write_text("\n".join(md) + "\n")
    with open(out_dir / "mitsuba_peer.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["renderer", "spp", "denoise", "seconds", "rel_rmse", "max_pixel_error", "fireflies", "mitsuba_seconds_same_error", "ours_over_mitsuba", "how"])
        for r in rows:
            w.writerow(["mitsuba", r["spp"], "false", r["seconds"], r["rel_rmse"], r["max_pixel_error"], r["fireflies"], "", "", ""])
        for r in ours or []:
            w.writerow(["ours", r["spp"], str(r["denoise"]).lower(), r["seconds"], r["rel_rmse"], r["max_pixel_error"], r["fireflies"], r["mitsuba_seconds"], r["ratio"], r["how"]])
    written = [out_dir / "mitsuba_peer.md", out_dir / "mitsuba_peer.csv"] + ([out_dir / "mitsuba_peer.png"] if made_plot else []) + ([out_dir / "mitsuba_vs_ours_reference.png"] if cross_ref else []) + previews
    print("\n".join(md[md.index("| renderer | spp | denoiser | time (s) | relative RMSE | largest pixel error | fireflies | Mitsuba's time to this error (s) | ours / Mitsuba |"):]))
    if not made_plot:
        print("mitsuba_peer: no plot (matplotlib is not installed: `pip install matplotlib`)")
    if ours is None:
        print(f"mitsuba_peer: no {ours_csv}: run `pipeline --out {args.out} bench render --error` for ours beside Mitsuba's")
    print("mitsuba_peer: wrote " + ", ".join(str(p) for p in written))


if __name__ == "__main__":
    main()
