"""lobe against Mitsuba 3's llvm variant at equal error: how long each takes to reach a given
error on the bench scenes, each renderer with each of its samplers.

    bash bench/peers/run.sh --equal-error [--only cornell,bunny] [--size 256] [--runs 3] [--reference-spp 1024]

compare.py times the renderers at equal samples per pixel; a user waits for a noise level
instead, and samplers differ in the noise they leave per sample. Here each scene variant (the
bench scenes, Lambert and glossy, at SIZE × SIZE, the scenes' own 64 spp and path length) is
rendered RUNS times by lobe with each of its samplers (correlated multi-jittered, the default;
Owen-scrambled Sobol; independent) and by Mitsuba llvm with each of `MITSUBA_SAMPLERS` (glossy: lobe's BRDF as
ashikhmin_shirley.py), and each image's relative MSE is measured against a reference that
neither test image shares noise with: Mitsuba llvm with its independent sampler at
REFERENCE_SPP, as two halves A and B of different seeds. Test images and the reference are
independent and unbiased, so E[relMSE(x, ref)] = relMSE(x) + relMSE(ref); relMSE(ref), from
the halves, is mean((A − B)² / 4 / (ref² + 0.01)), subtracted. relMSE is pbrt's and Mitsuba's:
mean over pixels and channels of (x − ref)² / (ref² + 0.01).

Efficiency = 1 / (relMSE × render seconds): the inverse of the time to a given error, since
relMSE falls as 1 / spp (at least; faster with stratified samplers, so the measure is
conservative for them). "lobe / mitsuba" is lobe's best efficiency over Mitsuba's best: above
1, lobe reaches an error first. Results go to target/peers/equal_error.json."""

import argparse
import json
import os
import statistics
import sys

import numpy as np

from compare import OUT, PY, ROOT, cli, cpu, defines, lobe_render, run_json
from same_brdf import METAL

SCENES = os.path.join(ROOT, "scenes", "bench")
# Mitsuba 3's samplers with a power-of-two or square sample count of 64; `orthogonal` needs a
# prime-power side (64 = 8² is not), and `stratified` is multijitter without its jitter.
MITSUBA_SAMPLERS = ["independent", "multijitter", "ldsampler"]
# lobe's default (the scene files name none) first: "at equal spp" times it.
LOBE_SAMPLERS = ["multijitter", "sobol", "independent"]
# As `lobe bench` has them (src/bench.rs: SCENES, GLOSSY).
VARIANTS = [("lambert", []), ("glossy", METAL)]
SCENE_FILES = [("cornell", "cornell.toml"), ("cornell-closed", "cornell-closed.toml"), ("spheres", "spheres.toml"),
               ("bunny", "bunny.toml"), ("bunny-ground", "bunny-ground.toml"), ("big", "big.toml")]


def rgb(path):
    import mitsuba as mi
    return np.array(mi.Bitmap(path), dtype=np.float64)[..., :3]


def rel_mse(x, ref):
    return float(np.mean((x - ref) ** 2 / (ref ** 2 + 1e-2)))


def reference(file, tag, size, spp, overrides):
    """Mitsuba llvm's independent sampler at `spp`, as two halves: the reference and its own relMSE."""
    exr = os.path.join(OUT, f"{tag}-reference.exr")
    d = overrides + [f"film.width={size}", f"film.height={size}", f"render.spp={spp // 2}"]
    run_json([PY, "mitsuba_render.py", "llvm_ad_rgb", file, exr, "2", "--keep-runs", "--seed", "1000"] + defines(d))
    a, b = (rgb(exr.removesuffix(".exr") + f".run{k}.exr") for k in (0, 1))
    ref = (a + b) / 2
    return ref, float(np.mean((a - b) ** 2 / 4 / (ref ** 2 + 1e-2)))


def lobe_runs(file, tag, size, runs, sampler, overrides):
    exr = os.path.join(OUT, f"{tag}-lobe-{sampler}.exr")
    d = defines(overrides + [f"film.width={size}", f"film.height={size}", f"render.sampler={sampler}"])
    return [(lobe_render(file, exr, k + 1, d), rgb(exr)) for k in range(runs)]


def mitsuba_runs(file, tag, size, runs, sampler, overrides):
    exr = os.path.join(OUT, f"{tag}-mitsuba-{sampler}.exr")
    d = overrides + [f"film.width={size}", f"film.height={size}"]
    r = run_json([PY, "mitsuba_render.py", "llvm_ad_rgb", file, exr, str(runs), "--keep-runs", "--sampler", sampler,
                  "--seed", "1"] + defines(d))
    return [(t, rgb(exr.removesuffix(".exr") + f".run{k}.exr")) for k, t in enumerate(r["runs"])]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", default="")
    ap.add_argument("--size", type=int, default=256)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--reference-spp", type=int, default=1024)
    args = ap.parse_args()
    os.makedirs(OUT, exist_ok=True)
    only = [s for s in args.only.split(",") if s]
    import mitsuba as mi
    mi.set_variant("scalar_rgb")
    results = {"cpu": cpu(), "size": args.size, "runs": args.runs, "reference_spp": args.reference_spp, "rows": []}
    for name, file in SCENE_FILES:
        if only and name not in only:
            continue
        file = os.path.join(SCENES, file)
        for variant, overrides in VARIANTS:
            tag = f"ee-{name}-{variant}"
            print(f"{tag}: reference", file=sys.stderr)
            ref, ref_error = reference(file, tag, args.size, args.reference_spp, overrides)
            row = {"scene": name, "variant": variant, "reference_rel_mse": ref_error, "renderers": {}}
            tests = [(f"lobe {s}", lambda s=s: lobe_runs(file, tag, args.size, args.runs, s, overrides)) for s in LOBE_SAMPLERS]
            tests += [(f"mitsuba {s}", lambda s=s: mitsuba_runs(file, tag, args.size, args.runs, s, overrides)) for s in MITSUBA_SAMPLERS]
            for label, render in tests:
                print(f"{tag}: {label}", file=sys.stderr)
                runs = render()
                errors = [rel_mse(x, ref) - ref_error for _, x in runs]
                seconds = statistics.median(t for t, _ in runs)
                error = statistics.mean(errors)
                row["renderers"][label] = {"seconds": seconds, "runs": [t for t, _ in runs], "rel_mse": error,
                                           "rel_mse_runs": errors, "efficiency": 1 / (error * seconds)}
            results["rows"].append(row)
            with open(os.path.join(OUT, "equal_error.json"), "w") as f:
                json.dump(results, f, indent=2)
    report(results)


def report(results):
    labels = [f"lobe {s}" for s in LOBE_SAMPLERS] + [f"mitsuba {s}" for s in MITSUBA_SAMPLERS]
    print(f"on {results['cpu']}; {results['size']}x{results['size']}, the scenes' 64 spp, median seconds of "
          f"{results['runs']} runs, relMSE (their mean) against Mitsuba llvm at {results['reference_spp']} spp, "
          "its own relMSE subtracted; efficiency = 1 / (relMSE x seconds)")
    print(f"{'scene':<8} {'variant':<8} {'ref relMSE':>10} " + " ".join(f"{l + ' s':>22} {'relMSE':>9} {'eff':>7}" for l in labels)
          + f" {'lobe/mitsuba':>12} {'at equal spp':>12}")
    for r in results["rows"]:
        cells = []
        for l in labels:
            p = r["renderers"][l]
            cells.append(f"{p['seconds']:>22.3f} {p['rel_mse']:>9.2e} {p['efficiency']:>7.0f}")
        best = lambda who: max((p for l, p in r["renderers"].items() if l.startswith(who)), key=lambda p: p["efficiency"])
        lobe, mitsuba = best("lobe"), best("mitsuba")
        same_spp = r["renderers"]["mitsuba independent"]["seconds"] / r["renderers"][f"lobe {LOBE_SAMPLERS[0]}"]["seconds"]
        print(f"{r['scene']:<8} {r['variant']:<8} {r['reference_rel_mse']:>10.2e} " + " ".join(cells)
              + f" {lobe['efficiency'] / mitsuba['efficiency']:>12.2f} {same_spp:>12.2f}")
    print("lobe/mitsuba: lobe's best efficiency over Mitsuba's best (> 1: lobe reaches an error sooner); "
          "at equal spp: Mitsuba independent's seconds over lobe's default sampler's (compare.py's ratio, at this size)")


if __name__ == "__main__":
    cli(main, report, "equal_error.json")
