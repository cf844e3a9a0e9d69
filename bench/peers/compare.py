"""Renders every bench scene and variant with lobe and the peers, on this machine, in one run,
and prints their times side by side (see run.sh, which sets up the peers first).

    python compare.py [--runs N] [--only cornell,bunny] [--no-scalar] [--no-cycles] [--rays-only]

Every renderer gets the same scene (scene.py reads lobe's TOML), camera, film, spp, path
length and box filter. Times are render time only, medians of N runs (lobe: `render_seconds`
of `lobe render --stats`; Mitsuba: see mitsuba_render.py; Cycles: see cycles_render.py).
Beside each peer's time is the ratio of its image mean to lobe's: ~1.000 says the two
rendered the same scene. Mitsuba's llvm variant renders the glossy variants with the same
BRDF (ashikhmin_shirley.py, compiled into its kernel); Mitsuba scalar and Cycles with an
anisotropic Beckmann conductor of matching width, not Ashikhmin–Shirley, so their glossy
means differ by design. Results go to target/peers/results.json (record.py files them in docs/runs/). LOBE=path runs another lobe
binary (this script's and equal_error.py's), to set two builds side by side."""

import argparse
import datetime
import json
import os
import statistics
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
OUT = os.path.join(ROOT, "target", "peers")
LOBE = os.environ.get("LOBE", os.path.join(ROOT, "target", "release", "lobe"))
PY = sys.executable
# Medians whose runs differ by more than this factor are flagged.
SPREAD = 1.3


def run_json(cmd, env=None):
    p = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=HERE)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{p.stderr[-2000:]}")
    text = p.stdout.strip()
    return json.loads(text if text.startswith("{\n") else text.splitlines()[-1])


def defines(items):
    """`-D key=value` arguments, for lobe and for the peers' scripts alike."""
    return sum((["-D", d] for d in items), [])


def lobe_render(scene, exr, seed, args):
    """Renders `scene` with lobe into `exr` (its stats beside it, .json for .exr) with the extra
    command-line `args`; returns the render time, `render_seconds` of `--stats`."""
    stats = exr.removesuffix(".exr") + ".json"
    subprocess.run([LOBE, "render", scene, "-o", exr, "--stats", stats, "--seed", str(seed)] + args, check=True, capture_output=True)
    with open(stats) as f:
        return json.load(f)["render_seconds"]


def image_mean(path):
    import numpy as np
    import mitsuba as mi
    return float(np.array(mi.Bitmap(path))[..., :3].mean())


def cpu():
    """The processor and its widest vector extension: the machine kind's hosts differ in both
    (an Intel Xeon with AVX-512, an AMD EPYC with AVX2), and Mitsuba's llvm variant compiles
    its kernel as wide as the host's vectors (8 lanes on that AMD host), so a run's
    ratios hold for the host they were measured on."""
    info = {}
    with open("/proc/cpuinfo") as f:
        for line in f:
            key, _, value = line.partition(":")
            info.setdefault(key.strip(), value.strip())
    flags = info.get("flags", "").split()
    simd = next((x for x in ("avx512f", "avx2", "sse4_2") if x in flags), "sse2")
    return f"{info.get('model name', '?')}, {simd}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--only", default="")
    ap.add_argument("--no-scalar", action="store_true")
    ap.add_argument("--no-cycles", action="store_true")
    ap.add_argument("--rays-only", action="store_true", help="only lobe bench's rays and BVH beside Embree's: no renders")
    args = ap.parse_args()
    os.makedirs(OUT, exist_ok=True)
    only = [s for s in args.only.split(",") if s]
    print("lobe bench (rays, BVH, memory) ...", file=sys.stderr)
    bench = run_json([LOBE, "bench", "--json", "--dump", OUT, "--dir", os.path.join(ROOT, "scenes", "bench")]
                     + (["--only", ",".join(only)] if only else [])
                     # Its path-tracing figures are not reported then: take them short.
                     + (["--spp", "1", "--scaling-spp", "1"] if args.rays_only else []))
    import mitsuba as mi
    mi.set_variant("scalar_rgb")
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True, cwd=ROOT).stdout.strip()
    when = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M")
    results = {"when": when, "lobe_commit": commit, "threads": bench["threads"], "cpu": cpu(), "scenes": []}
    for sc in bench["scenes"]:
        name, file = sc["scene"], sc["file"]
        emb = run_json([PY, "embree_rays.py", OUT, name])
        entry = {"scene": name, "lobe_bench": sc, "embree": emb, "variants": []}
        for v in [] if args.rays_only else sc["variants"]:
            defs = defines(v["overrides"])
            tag = f"{name}-{v['name']}"
            print(f"{tag}: lobe", file=sys.stderr)
            lobe_exr = os.path.join(OUT, f"{tag}-lobe.exr")
            # lobe's default sampler (correlated multi-jittered) costs more per sample than the
            # peers' independent one and buys less noise per sample; the independent runs
            # time the same work as the peers do. Interleaved, so that drift falls on both; the
            # default's run last, so that the image the peers' means are set against is its.
            times, independent = [], []
            for k in range(args.runs):
                # The default run names no sampler: whatever lobe's default is, it is timed.
                for sampler, out in [(defines(["render.sampler=independent"]), independent), ([], times)]:
                    out.append(lobe_render(file, lobe_exr, k, sampler + defs))
            row = {"variant": v["name"], "lobe_seconds": statistics.median(times), "lobe_runs": times,
                   "lobe_independent_seconds": statistics.median(independent), "lobe_independent_runs": independent}
            base = image_mean(lobe_exr)
            # The scalar variant would call the Python BSDF per ray: it gets Mitsuba's own.
            peers = [("mitsuba_llvm", [PY, "mitsuba_render.py", "llvm_ad_rgb", file], args.runs, [])]
            if not args.no_scalar:
                peers.append(("mitsuba_scalar", [PY, "mitsuba_render.py", "scalar_rgb", file], 1, ["--brdf", "beckmann"]))
            if not args.no_cycles:
                peers.append(("cycles", [PY, "cycles_render.py", file], 1, []))
            for peer, cmd, runs, options in peers:
                print(f"{tag}: {peer}", file=sys.stderr)
                exr = os.path.join(OUT, f"{tag}-{peer}.exr")
                cmd = cmd + [exr, str(runs)] + options + defs
                try:
                    r = run_json(cmd)
                except (RuntimeError, json.JSONDecodeError) as e:
                    print(f"{tag}: {peer} failed: {e}", file=sys.stderr)
                    continue
                row[peer] = {"seconds": r["seconds"], "runs": r["runs"], "mean_ratio": image_mean(exr) / base}
                if r.get("llvm_target"):
                    results["mitsuba_llvm_target"] = r["llvm_target"]
            entry["variants"].append(row)
        results["scenes"].append(entry)
    with open(os.path.join(OUT, "results.json"), "w") as f:
        json.dump(results, f, indent=2)
    report(results)


def report(results):
    llvm = results.get("mitsuba_llvm_target")
    print(f"on {results.get('cpu', 'an unrecorded processor')}"
          + (f"; Mitsuba llvm compiled for {llvm['cpu']}, {llvm['vector_width']} lanes" if llvm else ""))
    if any(e["variants"] for e in results["scenes"]):
        print(f"render seconds, {results['threads']} threads, 512x512, 64 spp, 8 path segments; "
              "ratio = peer time / lobe time (> 1: lobe faster); mean = peer image mean / lobe's; "
              "lobe indep: lobe with the peers' independent sampler, and Mitsuba llvm's time over it")
        print(f"{'scene':<8} {'variant':<8} {'lobe':>7} {'mitsuba llvm':>13} {'ratio':>6} {'mean':>6} "
              f"{'lobe indep':>10} {'ratio':>6} "
              f"{'mitsuba scalar':>15} {'ratio':>6} {'cycles':>7} {'ratio':>6} {'mean':>6}")
        spread = []
        for e in results["scenes"]:
            for v in e["variants"]:
                def seconds(runs, median):
                    # Runs of one program on one scene that disagree this much are the machine
                    # stalling, not the program: the row wants a rerun.
                    if len(runs) > 1 and max(runs) > SPREAD * min(runs):
                        spread.append(f"{e['scene']} {v['variant']}: " + ", ".join(f"{r:.2f}" for r in runs))
                        return f"{median:.2f}!"
                    return f"{median:.2f}"
                def cell(peer):
                    p = v.get(peer)
                    return (seconds(p["runs"], p["seconds"]), f"{p['seconds'] / v['lobe_seconds']:.2f}", f"{p['mean_ratio']:.3f}") if p else ("-", "-", "-")
                lobe = seconds(v["lobe_runs"], v["lobe_seconds"])
                ml, ms, cy = cell("mitsuba_llvm"), cell("mitsuba_scalar"), cell("cycles")
                if "lobe_independent_seconds" in v:
                    ind = seconds(v["lobe_independent_runs"], v["lobe_independent_seconds"])
                    llvm = v.get("mitsuba_llvm")
                    ind_ratio = f"{llvm['seconds'] / v['lobe_independent_seconds']:.2f}" if llvm else "-"
                else:
                    ind, ind_ratio = "-", "-"
                print(f"{e['scene']:<8} {v['variant']:<8} {lobe:>7} {ml[0]:>13} {ml[1]:>6} {ml[2]:>6} "
                      f"{ind:>10} {ind_ratio:>6} "
                      f"{ms[0]:>15} {ms[1]:>6} {cy[0]:>7} {cy[1]:>6} {cy[2]:>6}")
        if spread:
            print(f"! runs more than {SPREAD}x apart (on a shared machine, most likely a stall: rerun with --only): " + "; ".join(spread))
        print()
    print("incoherent rays, 1 thread; floor: ns per ray rejected at the root (set-up; for embreex also its "
          "per-ray loop); Embree's rate as timed and net of its floor bound Embree's own from below and above")
    print(f"{'scene':<8} {'triangles':>9} {'lobe build s':>12} {'embree build s':>14} {'lobe Mrays/s':>12} {'floor ns':>8} "
          f"{'embree Mrays/s':>14} {'floor ns':>8} {'embree net':>10} {'lobe/embree':>11} {'hits lobe/embree':>17}")
    for e in results["scenes"]:
        b, m = e["lobe_bench"], e["embree"]
        inc = b["incoherent_1_thread"]
        print(f"{e['scene']:<8} {b['triangles']:>9} {b['build_seconds_all_threads']:>12.3f} {m['build_seconds']:>14.3f} "
              f"{inc['mrays_per_second']:>12.2f} {1e3 / b['floor_1_thread']['mrays_per_second']:>8.1f} "
              f"{m['mrays_per_second_1_thread']:>14.2f} {m['floor_ns_per_ray']:>8.1f} "
              f"{m['mrays_per_second_net']:>10.2f} "
              f"{inc['mrays_per_second'] / m['mrays_per_second_net']:>5.2f}-{inc['mrays_per_second'] / m['mrays_per_second_1_thread']:<5.2f} "
              f"{inc['hits']:>8}/{m['hits']:<8}")
    print("lobe's thread scaling (lobe bench: best of 3 interleaved renders on 1 thread and on all; "
          "in brackets the all-thread render's busy share, its threads' time spent rendering tiles): "
          + ", ".join(f"{e['scene']} {100 * e['lobe_bench']['scaling_efficiency']:.1f} %"
                      + (f" ({100 * e['lobe_bench']['scaling_busy_all_threads']:.1f} %)" if 'scaling_busy_all_threads' in e['lobe_bench'] else "")
                      for e in results["scenes"]))


def cli(main, report, results):
    """`--report` reprints the tables of the last run, from `results` (a file in OUT); anything
    else runs `main`."""
    if len(sys.argv) > 1 and sys.argv[1] == "--report":
        with open(os.path.join(OUT, results)) as f:
            report(json.load(f))
    else:
        main()


if __name__ == "__main__":
    cli(main, report, "results.json")
