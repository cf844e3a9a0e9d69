"""Times Embree (through embreex) on the triangles and incoherent rays `lobe bench --dump DIR`
wrote, and prints JSON: BVH build seconds, closest-hit Mrays/s, and how many rays hit.

    python embree_rays.py DIR SCENE

embreex traces one ray after another from a Cython loop on one thread, so its figure is set
beside lobe's one-thread incoherent rate. A warm-up batch of 10,000 rays runs first.

That loop costs time of its own on every ray (copying it in, writing its answer out), which
is not Embree's tracing. It is measured as `floor_ns_per_ray`: the same number of rays from
outside the scene's bounding box pointing away from it, which Embree rejects at the root.
`mrays_per_second_net` takes that floor off the time per ray, so it is an upper bound on
Embree's own rate (the floor includes Embree's root test and ray set-up, a few ns), where
`mrays_per_second_1_thread` is a lower bound."""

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
    best, ids = fastest(scene, o, dirs, tmax)
    lo, hi = tris.reshape(-1, 3).min(axis=0), tris.reshape(-1, 3).max(axis=0)
    away = np.full_like(o, 1.0 / np.sqrt(3.0))
    outside = np.ascontiguousarray(np.broadcast_to(hi + (hi - lo) + 1.0, o.shape), dtype=np.float32)
    floor, missed = fastest(scene, outside, away, tmax)
    assert (missed < 0).all(), "rays from outside the box, pointing away, hit nothing"
    print(json.dumps({
        "triangles": len(tris), "rays": len(rays), "hits": int((ids >= 0).sum()),
        "build_seconds": build, "mrays_per_second_1_thread": len(rays) / best / 1e6,
        "floor_ns_per_ray": floor / len(rays) * 1e9,
        "mrays_per_second_net": len(rays) / (best - floor) / 1e6,
    }))


def fastest(scene, o, dirs, tmax):
    """The best of 3 timings of tracing the batch, and its hit ids."""
    best = float("inf")
    for _ in range(3):
        t = time.perf_counter()
        ids = scene.run(o, dirs, dists=tmax)
        best = min(best, time.perf_counter() - t)
    return best, ids


main()
