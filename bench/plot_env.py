#!/usr/bin/env python3
"""Time- and size-vs-error plot of bench/env_accuracy.sh's points.csv.

    python3 bench/plot_env.py OUT/points.csv docs/images/env_accuracy.png

Two panels, the same y (beauty relRMSE on 2x2 blocks, against the path-traced reference):
x = the frame time on the GPU path (the bench film) and x = the environment transfer's size.
One series per scene and map: a line through the SH orders (uncompressed), and the CPCA
settings of one order as separate markers; each point labelled (o3 ... o10, CxV).
"""
import csv
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import FuncFormatter  # noqa: E402


def load(path):
    series = defaultdict(lambda: {"orders": [], "cpca": []})
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            p = {
                "order": int(row["order"]),
                "cpca": row["cpca"],
                "mib": float(row["xfer_mib"]),
                "gpu_ms": float(row["frame_gpu_ms"]),
                "err": 100 * float(row["beauty_b2"]),
            }
            key = f'{row["scene"]} / {row["map"]}'
            series[key]["orders" if p["cpca"] == "none" else "cpca"].append(p)
    return series


def panel(ax, series, x, xlabel):
    for i, (name, s) in enumerate(sorted(series.items())):
        colour = f"C{i}"
        orders = sorted(s["orders"], key=lambda p: p["order"])
        ax.plot([p[x] for p in orders], [p["err"] for p in orders], "o-", color=colour, label=name)
        for p in orders:
            ax.annotate(f'o{p["order"]}', (p[x], p["err"]), textcoords="offset points", xytext=(4, 3),
                        fontsize=7, color=colour)
        cp = sorted(s["cpca"], key=lambda p: p["mib"])
        ax.plot([p[x] for p in cp], [p["err"] for p in cp], "s--", color=colour, mfc="none", alpha=0.8)
        for p in cp:
            ax.annotate(f'o{p["order"]} {p["cpca"]}', (p[x], p["err"]), textcoords="offset points",
                        xytext=(4, -9), fontsize=7, color=colour)
    ax.set_xscale("log")
    ax.set_yscale("log")
    plain = FuncFormatter(lambda v, _: f"{v:g}")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(plain)
        axis.set_minor_formatter(plain if axis is ax.yaxis else FuncFormatter(lambda v, _: ""))
    ax.set_xlabel(xlabel)
    ax.set_ylabel("beauty relRMSE, 2x2 blocks (%)")
    ax.grid(True, which="both", alpha=0.3)


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: plot_env.py POINTS.csv OUT.png")
    series = load(sys.argv[1])
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.2))
    panel(axes[0], series, "gpu_ms", "relit frame, GPU path (ms, bench film)")
    panel(axes[1], series, "mib", "environment transfer (MiB)")
    axes[0].legend(fontsize=8, title="circles: SH orders; squares: CPCA", title_fontsize=8)
    fig.suptitle("Environment PRT vs path-traced reference (bench/env_accuracy.sh)")
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)


if __name__ == "__main__":
    main()
