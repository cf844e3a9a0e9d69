#!/usr/bin/env python3
"""Draws docs/accuracy/mixture.svg, a heat map of the default mixture's efficiency over the
best single strategy's (max of `lobe` and `cosine`), from docs/accuracy/mixture.csv, which
`cargo run --release --example mixture_grid` writes. Plain Python, no packages.

    python3 docs/mixture.py
"""
import csv
import math
import os

HERE = os.path.dirname(os.path.abspath(__file__))
CSV = os.path.join(HERE, "accuracy", "mixture.csv")
SVG = os.path.join(HERE, "accuracy", "mixture.svg")


def colour(ratio):
    """Red below 0.8 (the issue's bound), white at 1, blue above; log scale, clipped at 4x."""
    t = max(-1.0, min(1.0, math.log(ratio) / math.log(4.0)))
    if ratio < 0.8:
        a = min(1.0, math.log(0.8 / ratio) / math.log(4.0) + 0.35)
        return f"rgb(230,{int(255 * (1 - a))},{int(255 * (1 - a))})"
    if t < 0:
        return "rgb(255,240,200)"
    return f"rgb({int(255 * (1 - 0.6 * t))},{int(255 * (1 - 0.4 * t))},255)"


def main():
    rows = list(csv.DictReader(open(CSV)))
    columns = []
    for r in rows:
        key = (r["nu"], r["nv"])
        if key not in columns:
            columns.append(key)
    lines = []
    for r in rows:
        key = (r["scene"], r["rs"], r["rd"])
        if key not in lines:
            lines.append(key)
    cell, left, top = 46, 190, 70
    width, height = left + cell * len(columns) + 20, top + cell * len(lines) // 2 + 60
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        'font-family="sans-serif" font-size="11">',
        f'<rect width="{width}" height="{height}" fill="white"/>',
        f'<text x="{left}" y="18" font-size="13">mis / max(lobe, cosine), efficiency = 1 / (relMSE x rays); '
        "red: below 0.8</text>",
    ]
    ratio = {}
    for r in rows:
        best = max(float(r["lobe"]), float(r["cosine"]))
        ratio[(r["scene"], r["rs"], r["rd"], r["nu"], r["nv"])] = float(r["mis"]) / best
    for j, (nu, nv) in enumerate(columns):
        x = left + j * cell + cell / 2
        out.append(f'<text x="{x}" y="{top - 22}" text-anchor="middle">{nu}</text>')
        out.append(f'<text x="{x}" y="{top - 8}" text-anchor="middle">{nv}</text>')
    out.append(f'<text x="{left - 8}" y="{top - 22}" text-anchor="end">nu</text>')
    out.append(f'<text x="{left - 8}" y="{top - 8}" text-anchor="end">nv</text>')
    half = cell // 2
    for i, (scene, rs, rd) in enumerate(lines):
        y = top + i * half
        out.append(f'<text x="{left - 8}" y="{y + half * 0.7}" text-anchor="end">{scene}  Rs {rs}  Rd {rd}</text>')
        for j, (nu, nv) in enumerate(columns):
            v = ratio[(scene, rs, rd, nu, nv)]
            x = left + j * cell
            out.append(f'<rect x="{x}" y="{y}" width="{cell - 1}" height="{half - 1}" fill="{colour(v)}"/>')
            out.append(f'<text x="{x + cell / 2}" y="{y + half * 0.7}" text-anchor="middle">{v:.2f}</text>')
    out.append("</svg>")
    with open(SVG, "w") as f:
        f.write("\n".join(out) + "\n")
    print(f"wrote {SVG}")


if __name__ == "__main__":
    main()
