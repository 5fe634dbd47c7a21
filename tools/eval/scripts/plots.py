"""Plots of an evaluation table (aggregate.py's table.json), matplotlib with the Agg backend.

reconstruction_quality.png (held-out PSNR and SSIM per object; failed objects marked) when the surfaces
were reconstructed, and surface_accuracy.png (Chamfer % of the diagonal and median normal error per object,
on the whole truth and on the part the capture's views see, against issue 5's 0.5% / 3 deg targets) when
the surface_accuracy stage ran. When grasp / execute results exist (table.json "grasps" / "trials" / "success"): the
paper's Fig. 6 histograms of successes and failures against L_fc, unperturbed and perturbed
(fig6_lfc_histograms.png), the success rate per L_fc bin (success_vs_lfc.png, with counts), the success
rate per objective against the paper's 59% / 75% (objectives.png) and the synthesis-time distribution
per objective (synthesis_time.png).
plots/index.json lists what was drawn and why anything was not.
"""
import argparse
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def reconstruction(rows, path):
    names = [r["object"] for r in rows]
    psnr = [r.get("heldout_psnr_db") or 0.0 for r in rows]
    ssim = [r.get("heldout_ssim") or 0.0 for r in rows]
    fig, ax = plt.subplots(figsize=(max(4, 1.2 * len(rows) + 2), 3.5))
    x = range(len(rows))
    bars = ax.bar(x, psnr, color=["#4c72b0" if r["status"] == "done" or r.get("heldout_psnr_db") else "#cccccc" for r in rows])
    for i, r in enumerate(rows):
        if not r.get("heldout_psnr_db"):
            ax.text(i, 1, f"failed\n({r.get('failed_stage')})", ha="center", va="bottom", fontsize=8, color="#a00")
        else:
            ax.text(i, psnr[i] + 0.3, f"{psnr[i]:.1f}", ha="center", va="bottom", fontsize=8)
    ax.set_xticks(list(x))
    ax.set_xticklabels(names, rotation=20)
    ax.set_ylabel("held-out PSNR (dB)")
    ax2 = ax.twinx()
    ax2.plot(list(x), ssim, "o", color="#dd8452")
    ax2.set_ylim(0, 1)
    ax2.set_ylabel("SSIM", color="#dd8452")
    ax.set_title("Reconstruction quality per object")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return bars


COLORS = {"pong": "#4c72b0", "min_weight": "#dd8452", "ferrari_canny": "#55a868"}


def surface_accuracy(rows, path):
    """Chamfer % of D and median normal error per object: the whole truth and its seen part, with the targets."""
    rows = [r for r in rows if r.get("chamfer_pct_diagonal") is not None]
    names = [r["object"] for r in rows]
    fig, axes = plt.subplots(1, 2, figsize=(max(7, 2.2 * len(rows) + 2), 3.6))
    for ax, key, seen_key, target, label in (
            (axes[0], "chamfer_pct_diagonal", "seen_chamfer_pct_diagonal", 0.5, "Chamfer, % of the diagonal"),
            (axes[1], "normal_error_median_deg", "seen_normal_error_median_deg", 3.0, "median normal error, deg")):
        xs = range(len(rows))
        ax.bar([x - 0.2 for x in xs], [r[key] for r in rows], width=0.4, color="#4c72b0", label="whole truth")
        ax.bar([x + 0.2 for x in xs], [r.get(seen_key) or 0.0 for r in rows], width=0.4, color="#55a868",
               label="seen by the capture")
        ax.axhline(target, color="#c44e52", linestyle="--", linewidth=1, label=f"target {target:g}")
        ax.set_ylim(0, 1.4 * max([target] + [r[key] for r in rows] + [r.get(seen_key) or 0.0 for r in rows]))
        ax.set_xticks(list(xs))
        ax.set_xticklabels(names, rotation=20)
        ax.set_ylabel(label)
        ax.legend(fontsize=7, loc="upper left")
    axes[0].set_title("Reconstructed surface against the truth")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def fig6(trials, path):
    """Successes and failures against L_fc, one panel per perturbation (the paper's Fig. 6), all objectives."""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.5), sharey=True)
    bins = [i * 0.025 for i in range(0, 21)]
    for ax, pert in zip(axes, (False, True)):
        sel = [t for t in trials if t["perturbed"] == pert]
        succ = [min(t["L_fc"], 0.4999) for t in sel if t["success"]]
        fail = [min(t["L_fc"], 0.4999) for t in sel if not t["success"]]
        ax.hist([succ, fail], bins=bins, label=[f"success ({len(succ)})", f"failure ({len(fail)})"], color=["#55a868", "#c44e52"])
        ax.set_xlabel("L_fc (lower bound on P(force closure))")
        ax.set_title("perturbed (shaky pickup)" if pert else "unperturbed")
        ax.legend()
    axes[0].set_ylabel("grasps")
    fig.suptitle("Successes and failures against L_fc (cf. PONG Fig. 6)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def success_vs_lfc(trials, path, edges=(0.0, 0.01, 0.025, 0.05, 0.1, 0.2, 1.0)):
    """Success rate per L_fc bin, unperturbed and perturbed, all objectives pooled (n per bin written)."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    nb = len(edges) - 1
    for k, (pert, col) in enumerate(((False, "#4c72b0"), (True, "#c44e52"))):
        rates, counts = [], []
        for lo, hi in zip(edges[:-1], edges[1:]):
            sel = [t for t in trials if t["perturbed"] == pert and t["L_fc"] is not None and lo <= t["L_fc"] < hi]
            counts.append(len(sel))
            rates.append(sum(t["success"] for t in sel) / len(sel) if sel else 0.0)
        xs = [i + (k - 0.5) * 0.38 for i in range(nb)]
        ax.bar(xs, rates, width=0.38, color=col, label="perturbed" if pert else "unperturbed")
        for x, r, n in zip(xs, rates, counts):
            ax.text(x, r + 0.02, f"n={n}", ha="center", fontsize=7)
    ax.set_xticks(range(nb))
    ax.set_xticklabels([f"[{lo:g}, {hi:g})" for lo, hi in zip(edges[:-1], edges[1:])], rotation=20)
    ax.set_ylim(0, 1.15)
    ax.set_xlabel("L_fc bin")
    ax.set_ylabel("success rate")
    ax.legend(loc="upper left")
    ax.set_title("Success rate per L_fc bin")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def synthesis_time(grasps, path):
    """Synthesis time per grasp (all starts, feasible or not), one histogram per objective."""
    by = {}
    for g in grasps:
        if isinstance(g.get("synthesis_seconds"), (int, float)):
            by.setdefault(g.get("objective") or "?", []).append(g["synthesis_seconds"])
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.hist(list(by.values()), bins=20, label=[f"{o} ({len(v)})" for o, v in by.items()],
            color=[COLORS.get(o, "#8172b2") for o in by])
    ax.set_xlabel("synthesis time per grasp (s)")
    ax.set_ylabel("grasps")
    ax.legend()
    ax.set_title(f"Synthesis time ({sum(len(v) for v in by.values())} grasps)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return sum(len(v) for v in by.values())


def objectives(success, path):
    """Success rate per objective: unperturbed and perturbed, overall and for L_fc >= 0.05, with the paper's figures."""
    objs = list(success["objectives"])
    fig, ax = plt.subplots(figsize=(7, 3.5))
    keys = [("unperturbed", "success_rate"), ("perturbed", "success_rate"), ("unperturbed", "success_rate_lfc_ge_0.05"),
            ("perturbed", "success_rate_lfc_ge_0.05")]
    labels = ["unperturbed", "perturbed", "unpert., L_fc >= 0.05", "pert., L_fc >= 0.05"]
    w = 0.8 / len(objs)
    for i, o in enumerate(objs):
        e = success["objectives"][o]
        vals = [e[p][k] if e[p][k] is not None else 0.0 for p, k in keys]
        ax.bar([j + (i - (len(objs) - 1) / 2) * w for j in range(len(keys))], vals, width=w, label=o, color=COLORS.get(o))
    ax.axhline(success["paper"]["overall"], color="#444", ls="--", lw=1, label="paper 59% / 75%")
    ax.axhline(success["paper"]["lfc_ge_0.05"], color="#444", ls="--", lw=1)
    ax.set_xticks(range(len(keys)))
    ax.set_xticklabels(labels, fontsize=8)
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate")
    ax.legend(fontsize=8)
    ax.set_title("Shaky-pickup success per objective (same objects and seeds)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--table", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    with open(a.table) as f:
        table = json.load(f)
    os.makedirs(a.out, exist_ok=True)
    index = {"written": [], "not_written": {}}
    if any(r.get("heldout_psnr_db") or r.get("capture_status") for r in table["objects"]):
        reconstruction(table["objects"], os.path.join(a.out, "reconstruction_quality.png"))
        index["written"].append("reconstruction_quality.png")
    else:
        index["not_written"]["reconstruction_quality.png"] = "no reconstruction (surface_source ground_truth)"
    if any(r.get("chamfer_pct_diagonal") is not None for r in table["objects"]):
        surface_accuracy(table["objects"], os.path.join(a.out, "surface_accuracy.png"))
        index["written"].append("surface_accuracy.png")
    else:
        index["not_written"]["surface_accuracy.png"] = "no surface accuracy (surface_accuracy.json) yet"
    trials = [t for t in table.get("trials", []) if t.get("L_fc") is not None]
    if trials:
        fig6(trials, os.path.join(a.out, "fig6_lfc_histograms.png"))
        success_vs_lfc(trials, os.path.join(a.out, "success_vs_lfc.png"))
        index["written"] += ["fig6_lfc_histograms.png", "success_vs_lfc.png"]
    else:
        for p in ("fig6_lfc_histograms.png", "success_vs_lfc.png"):
            index["not_written"][p] = "no simulation trials with L_fc (execute/sim.json) yet"
    if table.get("success") and any(e["both"]["n"] for e in table["success"]["objectives"].values()):
        objectives(table["success"], os.path.join(a.out, "objectives.png"))
        index["written"].append("objectives.png")
    else:
        index["not_written"]["objectives.png"] = "no simulation trials (execute/sim.json) yet"
    if any(isinstance(g.get("synthesis_seconds"), (int, float)) for g in table.get("grasps", [])):
        synthesis_time(table["grasps"], os.path.join(a.out, "synthesis_time.png"))
        index["written"].append("synthesis_time.png")
    else:
        index["not_written"]["synthesis_time.png"] = "no grasps with synthesis_seconds (grasp/grasps.json) yet"
    with open(os.path.join(a.out, "index.json.tmp"), "w") as f:
        json.dump(index, f, indent=2)
        f.write("\n")
    os.replace(os.path.join(a.out, "index.json.tmp"), os.path.join(a.out, "index.json"))
    print("plots: " + ", ".join(index["written"]))


if __name__ == "__main__":
    main()
