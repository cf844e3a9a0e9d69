"""Renders a lobe bench scene with Mitsuba 3 and prints its render time as JSON.

    python mitsuba_render.py VARIANT SCENE.toml OUT.exr RUNS [-D key=value ...]

Same camera, film, spp, path length and box filter as lobe; no Russian roulette when the
scene turns it off; every surface two-sided as lobe's are. The time is the median of RUNS
renders; for llvm, after one untimed warm-up render (its JIT compilation). Scene loading
is not timed."""

import json
import statistics
import sys
import time

import drjit as dr
import mitsuba as mi

import scene as bench_scene


def bsdf(m):
    if m["type"] == "lambert":
        inner = {"type": "diffuse", "reflectance": {"type": "rgb", "value": m["rd"]}}
    else:  # an anisotropic metal: Beckmann of the matching widths, no Fresnel darkening
        inner = {
            "type": "roughconductor", "distribution": "beckmann", "material": "none",
            "alpha_u": bench_scene.beckmann_alpha(m["nu"]), "alpha_v": bench_scene.beckmann_alpha(m["nv"]),
            "specular_reflectance": {"type": "rgb", "value": m["rs"]},
        }
    return {"type": "twosided", "bsdf": inner}


def to_mitsuba(s):
    T = mi.ScalarTransform4f
    c = s["camera"]
    d = {
        "type": "scene",
        "integrator": {
            "type": "path",
            # Mitsuba counts path segments from the camera; lobe counts surface interactions.
            "max_depth": s["max_bounces"] + 1,
            "rr_depth": s["rr_depth"] + 1,
        },
        "sensor": {
            "type": "perspective",
            "fov": c["fov_y"],
            "fov_axis": "y",
            "to_world": T().look_at(origin=c["position"], target=c["look_at"], up=c.get("up", [0, 1, 0])),
            "film": {"type": "hdrfilm", "width": s["width"], "height": s["height"], "rfilter": {"type": "box"}, "pixel_format": "rgb"},
            "sampler": {"type": "independent", "sample_count": s["spp"]},
        },
    }
    for name, m in s["materials"].items():
        d["bsdf_" + name] = bsdf(m) | {"id": "bsdf_" + name}
    for i, sh in enumerate(s["shapes"]):
        ref = {"type": "ref", "id": "bsdf_" + sh["material"]}
        if sh["type"] == "quad":
            d[f"shape{i}"] = {"type": "rectangle", "to_world": T(bench_scene.quad_frame(sh)), "bsdf": ref}
        else:
            t = T().translate(sh["translate"]) @ T().rotate([0, 1, 0], sh["rotate_y"]) @ T().scale(sh["scale"])
            d[f"shape{i}"] = {"type": "obj", "filename": sh["file"], "to_world": t, "face_normals": not sh["normals"], "bsdf": ref}
    for i, l in enumerate(s["lights"]):
        d[f"light{i}"] = {
            "type": "rectangle", "to_world": T(bench_scene.quad_frame(l)),
            "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0, 0, 0]}},
            "emitter": {"type": "area", "radiance": {"type": "rgb", "value": l["radiance"]}},
        }
    if s["environment"] is not None:
        d["environment"] = {"type": "constant", "radiance": {"type": "rgb", "value": s["environment"]}}
    return d


def main():
    variant, path, out, runs = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
    defines = [a for a in sys.argv[5:] if a != "-D"]
    mi.set_variant(variant)
    if variant.startswith("llvm"):
        dr.set_thread_count(int(__import__("os").environ.get("THREADS", "0")) or __import__("os").cpu_count())
    s = bench_scene.load(path, defines)
    t = time.perf_counter()
    scene = mi.load_dict(to_mitsuba(s))
    load = time.perf_counter() - t
    warm_up = 1 if variant.startswith("llvm") else 0
    times = []
    for k in range(runs + warm_up):
        t = time.perf_counter()
        image = mi.render(scene, seed=k)
        dr.eval(image)
        dr.sync_thread()
        if k >= warm_up:
            times.append(time.perf_counter() - t)
    mi.util.write_bitmap(out, image)
    print(json.dumps({"variant": variant, "load_seconds": load, "seconds": statistics.median(times), "runs": times}))


main()
