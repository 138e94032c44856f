#!/usr/bin/env python3
"""Plots and summary of bench/sweep.sh results: time against error per scene with the path
tracer's curve and the Pareto front, and a markdown summary (speed-up over the path tracer at
equal error, multiplies against the bandwidth bound).

    python3 bench/plot.py OUT_DIR      reads OUT_DIR/points.csv, OUT_DIR/pathtracer.csv
"""
import csv
import math
import platform
import os
import sys


def read(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def fit_power_law(ts, es):
    """log e = a + b log t, least squares. Returns (a, b)."""
    xs = [math.log(t) for t in ts]
    ys = [math.log(e) for e in es]
    n = len(xs)
    mx, my = sum(xs) / n, sum(ys) / n
    sxx = sum((x - mx) ** 2 for x in xs)
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx > 0 else -0.5
    return my - b * mx, b


def pt_time_for(fit, e):
    a, b = fit
    return math.exp((math.log(e) - a) / b)


def pareto(points, tkey, ekey):
    """Points not dominated in (time, error), sorted by time."""
    pts = sorted(points, key=lambda p: (float(p[tkey]), float(p[ekey])))
    front, best = [], math.inf
    for p in pts:
        if float(p[ekey]) < best:
            front.append(p)
            best = float(p[ekey])
    return front


def main():
    out = sys.argv[1]
    points = read(os.path.join(out, "points.csv"))
    pt = read(os.path.join(out, "pathtracer.csv"))
    scenes = sorted({p["scene"] for p in points})
    fits = {}
    for s in scenes:
        rows = [r for r in pt if r["scene"] == s and float(r["seconds"]) > 0]
        for ch in ("beauty", "indirect"):
            fits[(s, ch)] = fit_power_law([float(r["seconds"]) for r in rows],
                                          [float(r[f"{ch}_vs_ref"]) for r in rows])
    for p in points:
        for ch in ("beauty", "indirect"):
            t = pt_time_for(fits[(p["scene"], ch)], float(p[f"{ch}_vs_ref"]))
            p[f"pt_s_{ch}"] = t
            p[f"speedup_gpu_{ch}"] = t / (float(p["gpu_frame_ms"]) * 1e-3)
            p[f"speedup_cpu_{ch}"] = t / (float(p["cpu_frame_ms"]) * 1e-3)

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = {"K": "C0", "gather": "C1", "paths": "C2", "bounces": "C3", "view_spp": "C4"}
    fig, axes = plt.subplots(len(scenes), 2, figsize=(12, 5 * len(scenes)), squeeze=False)
    for i, s in enumerate(scenes):
        sp = [p for p in points if p["scene"] == s]
        for j, ch in enumerate(("beauty", "indirect")):
            ax = axes[i][j]
            rows = [r for r in pt if r["scene"] == s]
            ax.plot([float(r["seconds"]) for r in rows], [float(r[f"{ch}_vs_ref"]) for r in rows], "k-o",
                    label="path tracer (time per image)")
            for dev, marker in (("cpu", "s"), ("gpu", "^")):
                for sweep, c in colors.items():
                    q = [p for p in sp if p["sweep"] == sweep]
                    ax.scatter([float(p[f"{dev}_frame_ms"]) * 1e-3 for p in q], [float(p[f"{ch}_vs_ref"]) for p in q],
                               c=c, marker=marker, s=28,
                               label=f"{sweep} ({dev.upper()} frame)" if i == 0 and j == 0 else None)
                front = pareto(sp, f"{dev}_frame_ms", f"{ch}_vs_ref")
                ax.plot([float(p[f"{dev}_frame_ms"]) * 1e-3 for p in front], [float(p[f"{ch}_vs_ref"]) for p in front],
                        "--", color="grey", lw=1)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("seconds per frame (relight) / per image (path tracer)")
            ax.set_ylabel(f"{ch} relRMSE vs reference")
            ax.set_title(f"{s}: {ch} (dashed: Pareto front per device)")
            ax.grid(True, which="both", alpha=0.3)
    axes[0][0].legend(fontsize=7, loc="upper right")
    fig.suptitle(f"relight: time against error ({platform.node()}, {os.cpu_count()} cores; "
                 f"GPU path device: {points[0]['gpu_device']})")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "time_vs_error.png"), dpi=90)

    # Summary.
    lines = ["# relight bench: time against error", "",
             f"Machine: {platform.machine()}, {os.cpu_count()} cores; GPU path on {points[0]['gpu_device']}.",
             f"Results: `{out}/points.csv`, `{out}/pathtracer.csv`; plot `time_vs_error.png`.", ""]
    for s in scenes:
        sp = [p for p in points if p["scene"] == s]
        a_b, b_b = fits[(s, "beauty")]
        lines += [f"## {s}", "",
                  f"Path tracer: beauty relRMSE ∝ t^{b_b:.2f} (fit over {len([r for r in pt if r['scene'] == s])} renders).", "",
                  "| sweep | value | K | precompute s | MiB | GPU ms | CPU ms | beauty | indirect | beauty vs uncompr. | "
                  "indirect vs uncompr. | indirect mean ratio vs uncompr. | PT s at equal beauty error | "
                  "speed-up GPU / CPU | F GPU × bound | F CPU × bound |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
        for p in sp:
            lines.append(
                f"| {p['sweep']} | {p['value']} | {p['K']} | {float(p['precompute_s']):.1f} | {float(p['xfer_mib']):.1f} | "
                f"{float(p['gpu_frame_ms']):.1f} | {float(p['cpu_frame_ms']):.1f} | {float(p['beauty_vs_ref']):.4f} | "
                f"{float(p['indirect_vs_ref']):.4f} | {float(p['beauty_vs_uncompressed']):.4f} | "
                f"{float(p['indirect_vs_uncompressed']):.4f} | {float(p['indirect_ratio_vs_uncompressed']):.4f} | "
                f"{p['pt_s_beauty']:.3g} | "
                f"{p['speedup_gpu_beauty']:.3g} / {p['speedup_cpu_beauty']:.3g} | "
                f"{float(p['gpu_f_ms']) / max(1e-9, float(p['gpu_f_bound_ms'])):.1f} | "
                f"{float(p['cpu_f_ms']) / max(1e-9, float(p['cpu_f_bound_ms'])):.1f} |")
        for dev in ("cpu", "gpu"):
            front = pareto(sp, f"{dev}_frame_ms", "beauty_vs_ref")
            lines += ["", f"Pareto front (beauty, {dev.upper()} frame time): " + "; ".join(
                f"{p['sweep']}={p['value']} ({float(p[f'{dev}_frame_ms']):.1f} ms, {float(p['beauty_vs_ref']):.4f})"
                for p in front)]
        base = [p for p in sp if p["sweep"] == "K" and p["K"] == str(max(int(q["K"]) for q in sp if q["sweep"] == "gather"))]
        if base:
            p = base[0]
            lines += ["", f"Default settings (K = {p['K']}): beauty {float(p['beauty_vs_ref']):.4f}, indirect "
                      f"{float(p['indirect_vs_ref']):.4f}; GPU frame {float(p['gpu_frame_ms']):.1f} ms, CPU frame "
                      f"{float(p['cpu_frame_ms']):.1f} ms; the path tracer needs {p['pt_s_beauty']:.3g} s for the same beauty "
                      f"error: {p['speedup_cpu_beauty']:.3g}× (CPU path), {p['speedup_gpu_beauty']:.3g}× (GPU path). "
                      f"F multiply: GPU {float(p['gpu_f_ms']):.2f} ms vs bound {float(p['gpu_f_bound_ms']):.3f} ms "
                      f"({float(p['gpu_bw_gbs']):.1f} GB/s), CPU {float(p['cpu_f_ms']):.2f} ms vs bound "
                      f"{float(p['cpu_f_bound_ms']):.3f} ms ({float(p['cpu_bw_gbs']):.1f} GB/s)."]
        lines.append("")
    lines += ["Relit errors are measured on the scene's bundled lights (CPU path; the GPU path matches it to 1e-3).",
              "Frame times: the scene's lights all moving every frame (nothing cached), median. The path tracer's",
              "time at equal error is read off its fitted curve (extrapolated where the relit error lies below the",
              "curve's lowest measured point). Both errors include the reference's own noise.", ""]
    with open(os.path.join(out, "summary.md"), "w") as f:
        f.write("\n".join(lines))
    print(f"wrote {out}/time_vs_error.png and {out}/summary.md")


if __name__ == "__main__":
    main()
