"""Renders a lobe bench scene with Mitsuba 3 and prints its render time as JSON.

    python mitsuba_render.py VARIANT SCENE.toml OUT.exr RUNS [--brdf exact|beckmann] [--sampler NAME] [--keep-runs] [--seed S] [-D key=value ...]

Same camera, film, spp, path length and box filter as lobe; no Russian roulette when the
scene turns it off; every surface two-sided as lobe's are. An Ashikhmin–Shirley material is
rendered with the same BRDF (ashikhmin_shirley.py, a Python plugin, which Mitsuba's llvm
variant compiles into its kernel) by default, or with `--brdf beckmann` as Mitsuba's own
anisotropic Beckmann conductor of matching widths (metals only; the scalar variant's choice,
where a Python plugin would be called per ray). The time is the median of RUNS renders; for
llvm, after one untimed warm-up render (its JIT compilation). Scene loading is not timed."""

import argparse
import json
import os
import statistics
import sys
import time

import drjit as dr
import mitsuba as mi

import scene as bench_scene


def bsdf(m, shape, exact):
    if m["type"] == "lambert":
        return {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": {"type": "rgb", "value": m["rd"]}}}
    if exact:
        rule, axis = shape["tangent"]
        text = lambda v: " ".join(repr(float(x)) for x in v)
        return {"type": "ashikhmin_shirley", "rs": text(m["rs"]), "rd": text(m["rd"]), "nu": m["nu"], "nv": m["nv"],
                "tangent": f"{rule} {text(axis)}"}
    if any(x != 0 for x in m["rd"]):
        raise ValueError("only Ashikhmin–Shirley metals (rd = 0) have a Beckmann equivalent")
    # An anisotropic metal: Beckmann of the matching widths, no Fresnel darkening.
    return {"type": "twosided", "bsdf": {
        "type": "roughconductor", "distribution": "beckmann", "material": "none",
        "alpha_u": bench_scene.beckmann_alpha(m["nu"]), "alpha_v": bench_scene.beckmann_alpha(m["nv"]),
        "specular_reflectance": {"type": "rgb", "value": m["rs"]},
    }}


def to_mitsuba(s, exact=True, sampler="independent"):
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
            "sampler": {"type": sampler, "sample_count": s["spp"]},
        },
    }
    for i, sh in enumerate(s["shapes"]):
        # A BSDF per shape: the Ashikhmin–Shirley plugin takes the shape's tangent rule.
        ref = bsdf(s["materials"][sh["material"]], sh, exact)
        if sh["type"] == "quad":
            d[f"shape{i}"] = {"type": "rectangle", "to_world": T(bench_scene.quad_frame(sh)), "bsdf": ref}
        elif sh["type"] == "sphere":
            d[f"shape{i}"] = {"type": "sphere", "center": sh["center"], "radius": sh["radius"], "bsdf": ref}
        elif sh["type"] == "cylinder":  # open at both ends, as lobe's
            top = [b + a for b, a in zip(sh["base"], sh["axis"])]
            d[f"shape{i}"] = {"type": "cylinder", "p0": sh["base"], "p1": top, "radius": sh["radius"], "bsdf": ref}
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


def llvm_target():
    """The CPU and vector width the llvm variant compiles its kernels for (it follows the host:
    8 lanes on an AMD host with AVX2). Dr.Jit's Python API does not expose them; its core
    library does, under C++ names."""
    import ctypes
    try:
        lib = ctypes.CDLL(os.path.join(os.path.dirname(dr.__file__), "libdrjit-core.so"))
        width, cpu = lib._Z21jit_llvm_vector_widthv, lib._Z19jit_llvm_target_cpuv
    except (OSError, AttributeError):
        return None
    width.restype, cpu.restype = ctypes.c_uint32, ctypes.c_char_p
    return {"cpu": cpu().decode(), "vector_width": width()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("variant")
    ap.add_argument("scene")
    ap.add_argument("out")
    ap.add_argument("runs", type=int)
    ap.add_argument("--brdf", choices=["exact", "beckmann"], default="exact")
    ap.add_argument("--keep-runs", action="store_true", help="also write each run's image, OUT less .exr + .runK.exr")
    ap.add_argument("--seed", type=int, default=0, help="run k (0 the llvm warm-up) renders with seed SEED + k")
    ap.add_argument("--sampler", default="independent", help="Mitsuba's sampler plugin: independent (the default), stratified, multijitter, orthogonal, ldsampler")
    ap.add_argument("-D", dest="defines", action="append", default=[])
    args = ap.parse_args()
    variant, path, out, runs, exact, defines = args.variant, args.scene, args.out, args.runs, args.brdf == "exact", args.defines
    mi.set_variant(variant)
    import ashikhmin_shirley  # its class derives from the variant's BSDF
    ashikhmin_shirley.register()
    if variant.startswith("llvm"):
        dr.set_thread_count(int(os.environ.get("THREADS", "0")) or os.cpu_count())
    s = bench_scene.load(path, defines)
    t = time.perf_counter()
    scene = mi.load_dict(to_mitsuba(s, exact, args.sampler))
    load = time.perf_counter() - t
    warm_up = 1 if variant.startswith("llvm") else 0
    times = []
    for k in range(runs + warm_up):
        t = time.perf_counter()
        image = mi.render(scene, seed=args.seed + k)
        dr.eval(image)
        dr.sync_thread()
        if k >= warm_up:
            times.append(time.perf_counter() - t)
            if args.keep_runs:
                mi.util.write_bitmap(out.removesuffix(".exr") + f".run{k - warm_up}.exr", image, write_async=False)
    mi.util.write_bitmap(out, image, write_async=False)
    result = {"variant": variant, "load_seconds": load, "seconds": statistics.median(times), "runs": times}
    if variant.startswith("llvm"):
        result["llvm_target"] = llvm_target()
    print(json.dumps(result))


if __name__ == "__main__":
    main()
