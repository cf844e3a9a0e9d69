"""Records a peers run in docs/runs/ and redraws the chart of every recorded run.

    python bench/peers/record.py [target/peers/results.json]   # after bash bench/peers/run.sh
    python bench/peers/record.py --chart                        # only redraw docs/runs/ratios.svg

A run is the JSON compare.py writes (target/peers/results.json), stored as
docs/runs/<when>.json; `when` is the run's own (compare.py records it), else the file's time.
The chart plots lobe's speed over Mitsuba llvm's at equal spp (Mitsuba's seconds / lobe's),
one line per bench scene and variant, one point per run: what docs/performance.md shows."""

import datetime
import glob
import json
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
RUNS = os.path.join(os.path.dirname(os.path.dirname(HERE)), "docs", "runs")


def ratio(variant):
    """lobe / Mitsuba llvm in speed: > 1, lobe is faster."""
    if "lobe_over_mitsuba_llvm" in variant:  # runs transcribed from the notebook
        return variant["lobe_over_mitsuba_llvm"]
    m = variant.get("mitsuba_llvm")
    return m["seconds"] / variant["lobe_seconds"] if m else None


def load_runs():
    runs = []
    for path in sorted(glob.glob(os.path.join(RUNS, "*.json"))):
        with open(path) as f:
            runs.append(json.load(f))
    return sorted(runs, key=lambda r: r["when"])


def chart(runs, path):
    """An SVG line chart, written by hand so that it needs nothing installed."""
    lines = {}
    for k, run in enumerate(runs):
        for scene in run["scenes"]:
            for v in scene["variants"]:
                r = ratio(v)
                if r is not None:
                    lines.setdefault(f"{scene['scene']} {v['variant']}", []).append((k, r))
    width, height, left, right, top, bottom = 980, 460, 60, 170, 30, 120
    lo, hi = 0.0, max(1.6, max(r for pts in lines.values() for _, r in pts) * 1.05)
    x = lambda k: left + (width - left - right) * k / max(1, len(runs) - 1)
    y = lambda r: top + (height - top - bottom) * (hi - r) / (hi - lo)
    # One pair (glossy dark, Lambert light) per bench scene: six scenes, twelve lines.
    colours = ["#d62728", "#ff9896", "#1f77b4", "#aec7e8", "#2ca02c", "#98df8a", "#9467bd", "#c5b0d5",
               "#ff7f0e", "#ffbb78", "#8c564b", "#c49c94"]
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" font-family="sans-serif" font-size="12">',
           f'<rect width="{width}" height="{height}" fill="white"/>',
           f'<text x="{left}" y="18" font-size="14">lobe / Mitsuba 3 llvm_ad_rgb, samples per second at equal spp (above 1: lobe faster)</text>']
    for tick in [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5]:
        if tick <= hi:
            colour = "#000" if tick == 1.0 else "#ddd"
            out.append(f'<line x1="{left}" x2="{width - right}" y1="{y(tick):.1f}" y2="{y(tick):.1f}" stroke="{colour}"/>')
            out.append(f'<text x="{left - 8}" y="{y(tick) + 4:.1f}" text-anchor="end">{tick:.2f}</text>')
    for k, run in enumerate(runs):
        # The host's vectors set Mitsuba's width (8 lanes on AVX2, 16 on AVX-512).
        label = run["when"].replace("T", " ") + (" (AVX-512)" if "avx512" in run.get("cpu", "") else "")
        out.append(f'<text transform="translate({x(k) + 4:.1f},{height - bottom + 12}) rotate(45)">{label}</text>')
    for i, (name, pts) in enumerate(sorted(lines.items())):
        colour = colours[i % len(colours)]
        d = " ".join(f"{x(k):.1f},{y(r):.1f}" for k, r in pts)
        out.append(f'<polyline points="{d}" fill="none" stroke="{colour}" stroke-width="2"/>')
        out += [f'<circle cx="{x(k):.1f}" cy="{y(r):.1f}" r="3" fill="{colour}"/>' for k, r in pts]
        ly = top + 16 * i
        out.append(f'<line x1="{width - right + 10}" x2="{width - right + 30}" y1="{ly}" y2="{ly}" stroke="{colour}" stroke-width="2"/>')
        out.append(f'<text x="{width - right + 36}" y="{ly + 4}">{name}</text>')
    out.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(out) + "\n")


def main():
    if "--chart" not in sys.argv:
        src = next((a for a in sys.argv[1:] if not a.startswith("--")), os.path.join(RUNS, "..", "..", "target", "peers", "results.json"))
        with open(src) as f:
            run = json.load(f)
        if "when" not in run:
            run["when"] = datetime.datetime.fromtimestamp(os.path.getmtime(src), datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M")
        dest = os.path.join(RUNS, run["when"].replace(":", "-") + ".json")
        with open(dest, "w") as f:
            json.dump(run, f, indent=2)
            f.write("\n")
        print(f"wrote {dest}")
    chart(load_runs(), os.path.join(RUNS, "ratios.svg"))
    print(f"wrote {os.path.join(RUNS, 'ratios.svg')}")


if __name__ == "__main__":
    main()
