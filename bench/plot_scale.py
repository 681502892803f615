#!/usr/bin/env python3
"""Draws scale_bench's JSON as a log-log SVG (no third-party packages).

usage: bench/plot_scale.py scale.json out.svg

Left panel: POST cycle and prioritize p50 (ms) and peak RSS (MiB) against tests per cycle.
Right panel: RSS (MiB) and cold / warm prioritize p50 (ms) against the number of projects.
"""
import json
import math
import sys

W, H, PAD = 460, 320, 56
COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd"]


def panel(x0, title, xlabel, xs, series):
    """series: [(label, [y...]), ...]; returns SVG elements for one log-log panel at x offset x0."""
    ys = [y for _, vals in series for y in vals if y > 0]
    lx = (math.log10(min(xs)), math.log10(max(xs)))
    ly = (math.floor(math.log10(min(ys))), math.ceil(math.log10(max(ys))))
    if lx[0] == lx[1]:
        lx = (lx[0] - 0.5, lx[1] + 0.5)
    if ly[0] == ly[1]:
        ly = (ly[0] - 1, ly[1] + 1)

    def px(x):
        return x0 + PAD + (math.log10(x) - lx[0]) / (lx[1] - lx[0]) * (W - 2 * PAD)

    def py(y):
        return H - PAD - (math.log10(y) - ly[0]) / (ly[1] - ly[0]) * (H - 2 * PAD)

    out = [f'<text x="{x0 + W / 2}" y="20" text-anchor="middle" font-weight="bold">{title}</text>']
    out.append(f'<rect x="{x0 + PAD}" y="{PAD}" width="{W - 2 * PAD}" height="{H - 2 * PAD}" fill="none" stroke="#888"/>')
    for e in range(ly[0], ly[1] + 1):
        y = py(10 ** e)
        out.append(f'<line x1="{x0 + PAD}" y1="{y}" x2="{x0 + W - PAD}" y2="{y}" stroke="#ddd"/>')
        out.append(f'<text x="{x0 + PAD - 6}" y="{y + 4}" text-anchor="end" font-size="11">1e{e}</text>')
    for x in xs:
        out.append(f'<text x="{px(x)}" y="{H - PAD + 16}" text-anchor="middle" font-size="11">{x:,}</text>')
    out.append(f'<text x="{x0 + W / 2}" y="{H - 12}" text-anchor="middle" font-size="12">{xlabel}</text>')
    for k, (label, vals) in enumerate(series):
        c = COLORS[k % len(COLORS)]
        pts = " ".join(f"{px(x):.1f},{py(y):.1f}" for x, y in zip(xs, vals) if y > 0)
        out.append(f'<polyline points="{pts}" fill="none" stroke="{c}" stroke-width="2"/>')
        for x, y in zip(xs, vals):
            if y > 0:
                out.append(f'<circle cx="{px(x):.1f}" cy="{py(y):.1f}" r="3" fill="{c}"/>')
        out.append(f'<text x="{x0 + PAD + 8}" y="{PAD + 16 + 15 * k}" font-size="12" fill="{c}">{label}</text>')
    return out


def main():
    data = json.load(open(sys.argv[1]))
    sizes = data["sizes"]
    projects = data["projects"]
    left = panel(0, "cost per cycle size", "tests per cycle", [r["tests"] for r in sizes], [
        ("POST cycle p50, ms", [r["post"]["p50_ms"] for r in sizes]),
        ("prioritize p50, ms", [r["prioritize"]["p50_ms"] for r in sizes]),
        ("peak RSS, MiB", [r["peak_rss_mib"] for r in sizes]),
    ])
    right = panel(W, "many projects (1,000 tests each)", "projects", [r["projects"] for r in projects], [
        ("RSS, MiB", [r["rss_mib"] for r in projects]),
        ("cold prioritize p50, ms", [r["cold_prioritize"]["p50_ms"] for r in projects]),
        ("warm prioritize p50, ms", [r["warm_prioritize"]["p50_ms"] for r in projects]),
    ])
    svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{2 * W}" height="{H}" font-family="sans-serif">',
           f'<rect width="{2 * W}" height="{H}" fill="white"/>'] + left + right + ["</svg>"]
    open(sys.argv[2], "w").write("\n".join(svg) + "\n")


if __name__ == "__main__":
    main()
