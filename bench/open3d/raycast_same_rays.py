#!/usr/bin/env python3
"""Open3D RaycastingScene (Embree) on the very triangles and rays quadnav casts:
`raycast_same_rays.py DIR [THREADS]` reads DIR/office.obj and DIR/rays.f32 written by
`cargo run --release --example raycast_bench -- DIR` and prints rays/s, best of 5."""
import sys, time
import numpy as np, open3d as o3d

d = sys.argv[1]; threads = int(sys.argv[2]) if len(sys.argv) > 2 else 1
v, f = [], []
for line in open(f"{d}/office.obj"):
    p = line.split()
    if not p: continue
    if p[0] == "v": v.append([float(x) for x in p[1:4]])
    elif p[0] == "f": f.append([int(x) - 1 for x in p[1:4]])
mesh = o3d.t.geometry.TriangleMesh()
mesh.vertex.positions = o3d.core.Tensor(np.array(v, np.float32))
mesh.triangle.indices = o3d.core.Tensor(np.array(f, np.int32))
scene = o3d.t.geometry.RaycastingScene(); scene.add_triangles(mesh)
rays = o3d.core.Tensor(np.fromfile(f"{d}/rays.f32", np.float32).reshape(-1, 6))
n = rays.shape[0]; best = 1e9
for _ in range(5):
    t0 = time.perf_counter(); r = scene.cast_rays(rays, nthreads=threads); best = min(best, time.perf_counter() - t0)
hit = np.isfinite(r["t_hit"].numpy()).mean()
print(f"open3d {o3d.__version__}: {len(f)} triangles, {n} rays, {threads} thread(s): "
      f"{n/best/1e6:.2f} M rays/s (best of 5), hit fraction {hit:.2f}")
