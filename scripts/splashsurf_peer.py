#!/usr/bin/env python3
"""splashsurf (its Python package, pysplashsurf 0.14) on the particles `pipeline bench mesh
--roughness` hands it: the peer its figures are measured beside.

    python3 scripts/splashsurf_peer.py POINTS.f32 L0 OUT_DIR [REPEAT]

POINTS.f32: the particles' positions (m), float32 x, y, z, little endian. Writes, in OUT_DIR:
  plain.ply     the reconstruction alone;
  smoothed.ply  with splashsurf's weighted Laplacian smoothing (25 iterations), normal
                smoothing (10) and marching-cubes cleanup, as its documentation recommends
                (Loschner, Bottcher, Jeske & Bender 2023);
  times.json    each one's wall time (s), the fastest of REPEAT runs (default 1), as the
                bench times ours.
Both at particle radius l0/2, smoothing length 2 radii, cube size 1 radius, iso 0.6 (the
settings of splashsurf's README for a fluid at rest density), all threads.
"""
import json
import sys
import time

import numpy as np
import pysplashsurf


def write_ply(path, vertices, normals, triangles):
    vertices = np.asarray(vertices, dtype="<f4")
    normals = np.asarray(normals, dtype="<f4")
    triangles = np.asarray(triangles, dtype="<i4")
    with open(path, "wb") as f:
        f.write(
            (
                "ply\nformat binary_little_endian 1.0\n"
                f"element vertex {len(vertices)}\n"
                "property float x\nproperty float y\nproperty float z\n"
                "property float nx\nproperty float ny\nproperty float nz\n"
                f"element face {len(triangles)}\n"
                "property list uchar int vertex_indices\nend_header\n"
            ).encode()
        )
        vn = np.hstack([vertices, normals]).astype("<f4")
        f.write(vn.tobytes())
        rec = np.zeros(len(triangles), dtype=[("n", "u1"), ("v", "<i4", 3)])
        rec["n"] = 3
        rec["v"] = triangles
        f.write(rec.tobytes())


def run(points, l0, smoothed):
    extra = (
        dict(mesh_cleanup=True, mesh_smoothing_iters=25, mesh_smoothing_weights=True, normals_smoothing_iters=10)
        if smoothed
        else dict(mesh_smoothing_weights=False)
    )
    t0 = time.perf_counter()
    out = pysplashsurf.reconstruction_pipeline(
        points,
        particle_radius=0.5 * l0,
        rest_density=1000.0,
        smoothing_length=2.0,
        cube_size=1.0,
        iso_surface_threshold=0.6,
        compute_normals=True,
        **extra,
    )
    wall = time.perf_counter() - t0
    mesh_with_data = out[0]
    mesh = mesh_with_data.mesh
    vertices = np.asarray(mesh.vertices)
    triangles = np.asarray(mesh.triangles)
    normals = mesh_with_data.point_attributes.get("normals") if hasattr(mesh_with_data, "point_attributes") else None
    if normals is None:
        normals = np.zeros_like(vertices)
    return vertices, np.nan_to_num(np.asarray(normals)), triangles, wall


def main():
    if len(sys.argv) not in (4, 5):
        sys.exit(__doc__)
    points = np.fromfile(sys.argv[1], dtype="<f4").reshape(-1, 3).astype(np.float64)
    l0 = float(sys.argv[2])
    repeat = max(1, int(sys.argv[4])) if len(sys.argv) == 5 else 1
    times = {}
    for name, smoothed in [("plain", False), ("smoothed", True)]:
        runs = [run(points, l0, smoothed) for _ in range(repeat)]
        v, n, t, _ = runs[-1]
        write_ply(f"{sys.argv[3]}/{name}.ply", v, n, t)
        times[name] = min(r[3] for r in runs)
    with open(f"{sys.argv[3]}/times.json", "w") as f:
        json.dump(times, f)


if __name__ == "__main__":
    main()
