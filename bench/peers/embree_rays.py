"""Times Embree (through embreex) on the triangles and incoherent rays `lobe bench --dump DIR`
wrote, and prints JSON: BVH build seconds, closest-hit Mrays/s, and how many rays hit.

    python embree_rays.py DIR SCENE

embreex traces one ray after another from a Cython loop on one thread, so its figure is set
beside lobe's one-thread incoherent rate. A warm-up batch of 10,000 rays runs first."""

import json
import sys
import time

import numpy as np
from embreex import rtcore_scene as rtcs
from embreex.mesh_construction import TriangleMesh


def main():
    d, name = sys.argv[1], sys.argv[2]
    tris = np.fromfile(f"{d}/{name}.triangles.f32", dtype="<f4").reshape(-1, 3, 3)
    rays = np.fromfile(f"{d}/{name}.rays.f32", dtype="<f4").reshape(-1, 7)
    o, dirs, tmax = np.ascontiguousarray(rays[:, 0:3]), np.ascontiguousarray(rays[:, 3:6]), np.ascontiguousarray(rays[:, 6])
    t = time.perf_counter()
    scene = rtcs.EmbreeScene()
    TriangleMesh(scene, tris)
    scene.run(o[:1], dirs[:1])  # the build happens at the first query
    build = time.perf_counter() - t
    scene.run(o[:10000], dirs[:10000], dists=tmax[:10000])
    best = float("inf")
    for _ in range(3):
        t = time.perf_counter()
        ids = scene.run(o, dirs, dists=tmax)
        best = min(best, time.perf_counter() - t)
    print(json.dumps({
        "triangles": len(tris), "rays": len(rays), "hits": int((ids >= 0).sum()),
        "build_seconds": build, "mrays_per_second_1_thread": len(rays) / best / 1e6,
    }))


main()
