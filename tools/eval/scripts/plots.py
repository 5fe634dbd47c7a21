"""Plots of an evaluation table (aggregate.py's table.json), matplotlib with the Agg backend.

Always: reconstruction_quality.png (held-out PSNR and SSIM per object; failed objects marked).
When grasp / execute results exist (table.json "grasps" / "trials"): the paper's Fig. 6 histograms
of successes and failures against L_fc (fig6_lfc_histograms.png), the success rate per L_fc bin
(success_vs_lfc.png, with counts) and the synthesis-time distribution (synthesis_time.png).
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


def fig6(trials, path):
    succ = [t["L_fc"] for t in trials if t["success"] and t["L_fc"] is not None]
    fail = [t["L_fc"] for t in trials if not t["success"] and t["L_fc"] is not None]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    bins = [i * 0.025 for i in range(0, 21)]
    ax.hist([succ, fail], bins=bins, label=[f"success ({len(succ)})", f"failure ({len(fail)})"], color=["#55a868", "#c44e52"])
    ax.set_xlabel("L_fc (lower bound on P(force closure))")
    ax.set_ylabel("grasps")
    ax.legend()
    ax.set_title("Successes and failures against L_fc (cf. PONG Fig. 6)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def success_vs_lfc(trials, path, edges=(0.0, 0.01, 0.025, 0.05, 0.1, 0.2, 1.0)):
    rates, labels, counts = [], [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = [t for t in trials if t["L_fc"] is not None and lo <= t["L_fc"] < hi]
        counts.append(len(sel))
        rates.append(sum(t["success"] for t in sel) / len(sel) if sel else 0.0)
        labels.append(f"[{lo:g}, {hi:g})")
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.bar(range(len(rates)), rates, color="#4c72b0")
    for i, n in enumerate(counts):
        ax.text(i, rates[i] + 0.02, f"n={n}", ha="center", fontsize=8)
    ax.set_xticks(range(len(rates)))
    ax.set_xticklabels(labels, rotation=20)
    ax.set_ylim(0, 1.1)
    ax.set_xlabel("L_fc bin")
    ax.set_ylabel("success rate")
    ax.set_title("Success rate per L_fc bin")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def synthesis_time(grasps, path):
    t = [g["synthesis_seconds"] for g in grasps if isinstance(g.get("synthesis_seconds"), (int, float))]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.hist(t, bins=20, color="#8172b2")
    ax.set_xlabel("synthesis time per grasp (s)")
    ax.set_ylabel("grasps")
    ax.set_title(f"Synthesis time ({len(t)} grasps)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return len(t)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--table", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    with open(a.table) as f:
        table = json.load(f)
    os.makedirs(a.out, exist_ok=True)
    index = {"written": [], "not_written": {}}
    reconstruction(table["objects"], os.path.join(a.out, "reconstruction_quality.png"))
    index["written"].append("reconstruction_quality.png")
    trials = [t for t in table.get("trials", []) if t.get("L_fc") is not None]
    if trials:
        fig6(trials, os.path.join(a.out, "fig6_lfc_histograms.png"))
        success_vs_lfc(trials, os.path.join(a.out, "success_vs_lfc.png"))
        index["written"] += ["fig6_lfc_histograms.png", "success_vs_lfc.png"]
    else:
        for p in ("fig6_lfc_histograms.png", "success_vs_lfc.png"):
            index["not_written"][p] = "no simulation trials with L_fc (execute/sim.json) yet"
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
