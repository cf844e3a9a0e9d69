"""lobe against Mitsuba 3 rendering the same scenes with the same BRDF (ashikhmin_shirley.py),
pixel block by pixel block: an independent check of lobe's whole light transport with its
Ashikhmin–Shirley materials, metals and dielectrics, anisotropic on meshes and on quads.

    bash bench/peers/run.sh --same-brdf [--spp N] [--seed S] [--only default,bunny-metal,...]

The cases are the default scene and the paper's figures as their scene files have them
(spheres, open cylinders, an explicit tangent rule, an environment alone), two bench scenes
as they are (Lambert), and bench scenes with their object's material replaced (the closed
Cornell box of OBJ triangles among them). Each case renders
with lobe (its independent sampler, with the variance layer) and twice with
Mitsuba's llvm variant (seeds 1 and 2; with --seed S, lobe's seed is S and Mitsuba's
3S + 1 and 3S + 2). The difference of each 16×16 block's mean (per
channel) is divided by its standard error, from lobe's per-pixel variance over spp and, for
Mitsuba, from its two runs: (M1 - M2)² / 4 estimates the variance of their mean per pixel.
The ratio is a t deviate whose degrees of freedom (Welch–Satterthwaite: spp - 1 per lobe
pixel, 1 per Mitsuba pixel) are few where a block's noise sits in a few pixels; it is mapped
to the standard normal deviate of the same tail probability. With the same expected image the
block z are standard normal, so

- `z image`, the whole image's mean difference over its standard error, lies within ±4, and
- `chi2/dof`, the mean of the squared block z (up to 3 × 1024 of them), is 1 within the
  noise of its estimate: 1 ± 0.03 for normal z; the variance estimates themselves scatter,
  so the verdict allows 1.15 (a 7 % error in every block's standard error).

Blocks without noise in either image (the constant sky alone) are left out of the z and must
agree to float rounding instead (1e-5 of the block's sum).

The last three cases render lobe mutants that must be found different: nu and nv swapped (a
lobe turned by 90°), an exponent 20 % low, Rs 20 % high. They show the check's power.
Results go to target/peers/same_brdf.json."""

import argparse
import json
import os
import subprocess
import sys

import numpy as np

from compare import HERE, OUT, ROOT, defines, lobe_render

SCENES = os.path.join(ROOT, "scenes")
BLOCK = 16
Z_IMAGE_MAX = 4.0
CHI2_MAX = 1.15


def material(rs, rd, nu, nv):
    return [f'materials.object.type="ashikhmin-shirley"', f"materials.object.rs={rs}", f"materials.object.rd={rd}",
            f"materials.object.nu={nu}", f"materials.object.nv={nv}"]


METAL = material(0.8, 0.0, 100.0, 10.0)  # the bench's glossy variant
DIELECTRIC = material(0.05, "[0.7, 0.25, 0.1]", 1000.0, 20.0)
# (name, scene under scenes/, overrides for both renderers, overrides for lobe alone, must agree)
CASES = [
    ("default", "default.toml", [], [], True),
    ("fig1", "fig1.toml", [], [], True),
    ("fig2", "fig2.toml", [], [], True),
    ("fig3", "fig3.toml", [], [], True),
    ("fig4", "fig4.toml", [], [], True),
    ("fig6", "fig6.toml", [], [], True),
    ("bunny-lambert", "bench/bunny.toml", [], [], True),
    ("cornell-lambert", "bench/cornell.toml", [], [], True),
    ("bunny-metal", "bench/bunny.toml", METAL, [], True),
    ("bunny-dielectric", "bench/bunny.toml", DIELECTRIC, [], True),
    ("spheres-metal", "bench/spheres.toml", METAL, [], True),
    ("cornell-metal", "bench/cornell.toml", METAL, [], True),
    ("cornell-dielectric", "bench/cornell.toml", material(0.05, "[0.7, 0.25, 0.1]", 400.0, 400.0), [], True),
    # Triangles from OBJ files, the default "around y" tangent rule, and box tops where it gives
    # no tangent: there the two must fall back to the same frame (ashikhmin_shirley.py).
    ("cornell-closed-metal", "bench/cornell-closed.toml", METAL, [], True),
    ("bunny-metal-swapped", "bench/bunny.toml", METAL, ["materials.object.nu=10.0", "materials.object.nv=100.0"], False),
    ("bunny-metal-nu80", "bench/bunny.toml", METAL, ["materials.object.nu=80.0"], False),
    ("bunny-dielectric-rs06", "bench/bunny.toml", DIELECTRIC, ["materials.object.rs=0.06"], False),
]


def read(path):
    import mitsuba as mi
    layers = dict(mi.Bitmap(path).split())
    return {name: np.array(b, dtype=np.float64)[..., :3] for name, b in layers.items()}


def blocks(x):
    """Sums over whole BLOCK × BLOCK blocks; a remainder at the right or bottom is left out."""
    h, w, c = x.shape
    h, w = h - h % BLOCK, w - w % BLOCK
    return x[:h, :w].reshape(h // BLOCK, BLOCK, w // BLOCK, BLOCK, c).sum(axis=(1, 3))


def normal_z(diff, var, dof):
    """diff / sqrt(var) as a standard normal deviate: a t deviate of Welch–Satterthwaite's
    `dof` mapped through its tail probability. A block whose noise sits in a few pixels has
    a variance estimate of few degrees of freedom (Mitsuba's pixels have one each), and its
    plain ratio would have the t distribution's heavy tails."""
    from scipy.special import ndtri_exp
    from scipy.stats import t as student_t
    ratio = diff / np.sqrt(var)
    q = -ndtri_exp(student_t.logsf(np.abs(ratio), dof))
    # Where the tail probability underflows (a mutant's blocks), the ratio itself stands.
    return np.sign(ratio) * np.where(np.isfinite(q), q, np.abs(ratio))


def compare(lobe_exr, spp, m1_exr, m2_exr):
    lobe = read(lobe_exr)
    L, var_L = lobe["<root>"], lobe["variance"] / spp
    M1, M2 = read(m1_exr)["<root>"], read(m2_exr)["<root>"]
    M, var_M = 0.5 * (M1 + M2), 0.25 * (M1 - M2) ** 2
    # The floor of Mitsuba's render tests (and of `lobe compare`), for pixels whose noise both
    # estimates miss: at a silhouette a sample in 64 may land on the object, in every run or
    # in none.
    var = var_L + var_M + (1e-4 + 1e-3 * np.abs(M)) ** 2
    # Welch–Satterthwaite: lobe's pixel variances have spp - 1 degrees of freedom, Mitsuba's 1.
    spread = var_L ** 2 / (spp - 1) + var_M ** 2
    image_var = var.sum(axis=(0, 1))
    z_image = normal_z((L - M).sum(axis=(0, 1)), image_var, image_var ** 2 / spread.sum(axis=(0, 1)))
    diff, block_var, block_spread = blocks(L - M), blocks(var), blocks(spread)
    # Blocks with no noise on either side (the sky alone) must agree to float rounding.
    exact = blocks(var_L + var_M) == 0
    rounding = np.abs(diff[exact]) <= 1e-5 * np.abs(blocks(L)[exact]) + 1e-30
    z = normal_z(diff[~exact], block_var[~exact], block_var[~exact] ** 2 / block_spread[~exact])
    return {
        "lobe_mean": float(L.mean()), "mitsuba_mean": float(M.mean()), "mean_ratio": float(M.mean() / L.mean()),
        "z_image": [float(v) for v in z_image], "chi2_dof": float((z ** 2).mean()),
        "blocks_over_4": int((np.abs(z) > 4).sum()), "blocks": int(z.size),
        "noiseless_blocks": int(exact.sum()), "noiseless_blocks_differing": int((~rounding).sum()),
    }


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--only", default="")
    ap.add_argument("--seed", type=int, default=0, help="lobe's seed; Mitsuba's runs take 3 SEED + 1 and + 2")
    args = ap.parse_args()
    only = [s for s in args.only.split(",") if s]
    os.makedirs(OUT, exist_ok=True)
    rows = []
    for name, file, both, lobe_only, must_agree in CASES:
        if only and name not in only:
            continue
        scene = os.path.join(SCENES, file)
        defs = both + [f"render.spp={args.spp}"]
        lobe_exr = os.path.join(OUT, f"same-{name}-lobe.exr")
        print(f"{name}: lobe", file=sys.stderr)
        lobe_seconds = lobe_render(scene, lobe_exr, args.seed,
                                   ["--layers", "variance"] + defines(['render.sampler="independent"'] + defs + lobe_only))
        print(f"{name}: mitsuba", file=sys.stderr)
        m_exr = os.path.join(OUT, f"same-{name}-mitsuba.exr")
        p = subprocess.run([sys.executable, "mitsuba_render.py", "llvm_ad_rgb", scene, m_exr, "2", "--keep-runs", "--seed", str(3 * args.seed)]
                           + defines(defs), capture_output=True, text=True, cwd=HERE)
        if p.returncode != 0:
            raise RuntimeError(f"mitsuba_render.py failed on {name}:\n{p.stderr[-2000:]}")
        mitsuba = json.loads(p.stdout.strip().splitlines()[-1])
        row = {"case": name, "spp": args.spp, "seed": args.seed, "must_agree": must_agree, "lobe_seconds": lobe_seconds,
               "mitsuba_seconds": mitsuba["seconds"]}
        row |= compare(lobe_exr, args.spp, m_exr.removesuffix(".exr") + ".run0.exr", m_exr.removesuffix(".exr") + ".run1.exr")
        row["agree"] = (max(abs(v) for v in row["z_image"]) <= Z_IMAGE_MAX and row["chi2_dof"] <= CHI2_MAX
                        and row["noiseless_blocks_differing"] == 0)
        rows.append(row)
    with open(os.path.join(OUT, "same_brdf.json"), "w") as f:
        json.dump(rows, f, indent=2)
    print(f"lobe (independent sampler) against Mitsuba 3 llvm with ashikhmin_shirley.py, each scene's film, {args.spp} spp; "
          f"z image per channel; chi2/dof over {BLOCK}x{BLOCK} blocks and channels (agree: |z| <= {Z_IMAGE_MAX:g}, chi2/dof <= {CHI2_MAX:g})")
    print(f"{'case':<22} {'lobe mean':>10} {'Mitsuba/lobe':>12} {'z image (R, G, B)':>24} {'chi2/dof':>9} {'blocks':>6} {'|z|>4':>6} "
          f"{'noiseless':>9} {'lobe s':>7} {'Mitsuba s':>9} {'verdict':>8} {'expected':>9}")
    wrong = 0
    for r in rows:
        z = ", ".join(f"{v:+.2f}" for v in r["z_image"])
        verdict = "agree" if r["agree"] else "differ"
        expected = "agree" if r["must_agree"] else "differ"
        wrong += verdict != expected
        noiseless = f"{r['noiseless_blocks'] - r['noiseless_blocks_differing']}/{r['noiseless_blocks']}"
        print(f"{r['case']:<22} {r['lobe_mean']:>10.5f} {r['mean_ratio']:>12.5f} {z:>24} {r['chi2_dof']:>9.3f} {r['blocks']:>6} "
              f"{r['blocks_over_4']:>6} {noiseless:>9} {r['lobe_seconds']:>7.2f} {r['mitsuba_seconds']:>9.2f} {verdict:>8} {expected:>9}")
    sys.exit(1 if wrong else 0)


if __name__ == "__main__":
    main()
