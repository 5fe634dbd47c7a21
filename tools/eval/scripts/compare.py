"""One markdown table comparing evaluations (summary.json of aggregate.py), e.g. ground-truth against
reconstructed surfaces, or objectives:

  compare.py eval/sim5_gt/summary.json eval/sim5/summary.json [--out compare.md]

One row per evaluation x objective: surface source, grasps, feasible, median synthesis time, success
unperturbed / perturbed overall and for L_fc >= 0.05, against the paper's 59% / 75%.
"""
import argparse
import json
import os


def pct(x, n=None):
    if x is None:
        return "-"
    return f"{100 * x:.0f}%" + (f" ({round(x * n)}/{n})" if n is not None else "")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("summaries", nargs="+")
    ap.add_argument("--out")
    a = ap.parse_args()
    lines = ["| evaluation | surface | objective | grasps | feasible | median synthesis s | success unperturbed | success perturbed "
             "| L_fc >= 0.05 unperturbed | L_fc >= 0.05 perturbed |", "|---|---|---|---|---|---|---|---|---|---|"]
    for path in a.summaries:
        with open(path) as f:
            s = json.load(f)
        name = os.path.basename(os.path.dirname(os.path.abspath(path)))
        for o, e in s["objectives"].items():
            u, p = e["unperturbed"], e["perturbed"]
            ms = "-" if e["median_synthesis_seconds"] is None else f"{e['median_synthesis_seconds']:.2f}"
            lines.append(f"| {name} | {s.get('surface_source', '?')} | {o} | {e['grasps']} | {e['feasible']} | {ms} | "
                         f"{pct(u['success_rate'], u['n'])} | {pct(p['success_rate'], p['n'])} | "
                         f"{pct(u['success_rate_lfc_ge_0.05'], u['n_lfc_ge_0.05'])} | {pct(p['success_rate_lfc_ge_0.05'], p['n_lfc_ge_0.05'])} |")
    text = "\n".join(lines) + "\n"
    if a.out:
        with open(a.out + ".tmp", "w") as f:
            f.write(text)
        os.replace(a.out + ".tmp", a.out)
    print(text, end="")


if __name__ == "__main__":
    main()
