"""Per-object figures of every stage, per-grasp trial rows and the success-rate summary of an evaluation.

Reads, per object under objects/<name>/: status/<stage>.json, reconstruct/metrics.json,
surface/surface.json, surface_accuracy.json (`pong surface compare --capture`), surface/hulls/decomposition.json
and, per grasp objective, <objective>/grasp/grasps.json
(format pong.grasps: ranked grasps with feasible, L_fc, lbar_star, ferrari_canny, solve_seconds) and
<objective>/execute/sim.json (format pong.sim_summary: one run per simulated grasp and perturbation, with
success, reason, failure_time_s). Writes:

  table.csv / table.json   one row per object (stage statuses and times, reconstruction and surface figures,
                           the first objective's grasp and success figures); table.json also holds "grasps"
                           (one row per grasp: the trial table), "trials" (one row per simulation) and "summary"
  trials.csv               the trial table: object, objective, surface source, rank, L_fc, lbar*, FC, feasible,
                           unperturbed / perturbed success with failure reason and time, synthesis seconds
  summary.json / .md       success rates per objective and perturbation: overall, for L_fc >= 0.05 (the paper's
                           59% / 75%), per L_fc bin; grasps, feasible, synthesis times
"""
import argparse
import csv
import json
import os

RECON_STAGES = ["capture", "reconstruct", "surface", "surface_accuracy", "decompose"]
ACCURACY_COLUMNS = ["chamfer_pct_diagonal", "normal_error_median_deg", "f_score_1mm", "f_score_2mm",
                    "seen_area_fraction", "seen_chamfer_pct_diagonal", "seen_normal_error_median_deg",
                    "unseen_normal_error_median_deg"]
OBJECT_COLUMNS = ["object", "status", "failed_stage", "reason",
                  "heldout_psnr_db", "heldout_ssim", "heldout_psnr_object_db", "depth_error_median", "fit_seconds",
                  "level", "level_method", "triangles", "watertight", "volume_m3"] + ACCURACY_COLUMNS + [
                  "pieces", "excess_volume_pct", "uncovered_pct_of_diagonal", "outside_pct_of_diagonal",
                  "grasps", "feasible", "best_L_fc", "trials", "success_rate", "success_rate_unperturbed",
                  "success_rate_perturbed"]
TRIAL_COLUMNS = ["object", "objective", "surface_source", "pieces_source", "rank", "feasible", "L_fc", "lbar_star",
                 "ferrari_canny", "synthesis_seconds", "solver_status", "success_unperturbed", "reason_unperturbed",
                 "failure_time_unperturbed_s", "success_perturbed", "reason_perturbed", "failure_time_perturbed_s"]
LFC_EDGES = (0.0, 0.01, 0.025, 0.05, 0.1, 0.2, 1.0)
PAPER = {"overall": 0.59, "lfc_ge_0.05": 0.75}   # PONG paper, shaky pickup success on its dataset


def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def num(x):
    return float(x) if isinstance(x, (int, float)) and not isinstance(x, bool) else None


def grasp_rows(name, objective, source, d):
    """One row per grasp of <objective>/grasp/grasps.json joined with its simulations in execute/sim.json."""
    g = load(os.path.join(d, objective, "grasp", "grasps.json"))
    if not g:
        return [], []
    sim = load(os.path.join(d, objective, "execute", "sim.json")) or {}
    pieces_source = (sim.get("figures") or {}).get("pieces_source")
    runs = {(r.get("rank"), bool(r.get("perturbed"))): r for r in sim.get("runs", [])}
    rows, trials = [], []
    for gr in g.get("grasps", []):
        rank = gr.get("rank")
        row = {"object": name, "objective": objective, "surface_source": source, "pieces_source": pieces_source,
               "rank": rank, "feasible": bool(gr.get("feasible")), "L_fc": num(gr.get("L_fc")),
               "lbar_star": num(gr.get("lbar_star")), "ferrari_canny": num(gr.get("ferrari_canny")),
               "synthesis_seconds": num(gr.get("solve_seconds")), "solver_status": gr.get("solver_status")}
        for pert, key in ((False, "unperturbed"), (True, "perturbed")):
            r = runs.get((rank, pert))
            if r is None:
                continue
            row["success_" + key] = bool(r.get("success"))
            row["reason_" + key] = r.get("reason") or ""
            row["failure_time_" + key + "_s"] = num(r.get("failure_time_s"))
            trials.append({"object": name, "objective": objective, "surface_source": source, "grasp": rank,
                           "perturbed": pert, "success": bool(r.get("success")), "reason": r.get("reason") or "",
                           "L_fc": row["L_fc"]})
        rows.append(row)
    return rows, trials


def object_row(name, stages, objectives, source, all_grasps, all_trials):
    d = os.path.join("objects", name)
    row = {"object": name, "status": "done", "failed_stage": "", "reason": ""}
    for s in stages:
        st = load(os.path.join(d, "status", s + ".json")) or {"status": "missing"}
        row[s + "_status"] = st.get("status")
        row[s + "_seconds"] = round(st.get("seconds", 0.0), 3)
        if st.get("status") == "failed" and not row["failed_stage"]:
            row.update(status="failed", failed_stage=s, reason=st.get("reason", ""))
        elif st.get("status") not in ("done", "skipped", "disabled") and not row["failed_stage"]:
            row.update(status="incomplete", failed_stage=s, reason=st.get("reason", st.get("status", "")))
    m = load(os.path.join(d, "reconstruct", "metrics.json"))
    if m:
        h = m.get("heldout", {})
        row.update(heldout_psnr_db=h.get("psnr_db"), heldout_ssim=h.get("ssim"), heldout_psnr_object_db=h.get("psnr_object_db"),
                   depth_error_median=h.get("depth_error_median"), fit_seconds=m.get("fit", {}).get("fit_seconds"))
    s = load(os.path.join(d, "surface", "surface.json"))
    if s:
        row.update(level=s.get("level", {}).get("value"), level_method=s.get("level", {}).get("method"),
                   triangles=s.get("mesh", {}).get("faces"), watertight=s.get("mesh", {}).get("watertight"),
                   volume_m3=s.get("mesh", {}).get("volume_m3"))
    acc = load(os.path.join(d, "surface_accuracy.json"))
    if acc:
        row.update(accuracy_figures(acc))
    dec = load(os.path.join(d, "surface", "hulls", "decomposition.json"))
    if dec:
        row.update(pieces=dec.get("pieces"), excess_volume_pct=dec.get("excess_volume_pct"),
                   uncovered_pct_of_diagonal=dec.get("uncovered_pct_of_diagonal"),
                   outside_pct_of_diagonal=dec.get("outside_pct_of_diagonal"))
    for i, objective in enumerate(objectives):
        rows, trials = grasp_rows(name, objective, source, d)
        all_grasps += rows
        all_trials += trials
        if i == 0 and rows:
            # The object table shows the first objective (the settings' primary one); summary.json has all.
            vals = [r["L_fc"] for r in rows if r["L_fc"] is not None and r["feasible"]]
            row.update(grasps=len(rows), feasible=sum(r["feasible"] for r in rows), best_L_fc=max(vals) if vals else None)
            if trials:
                row.update(trials=len(trials), success_rate=rate(trials),
                           success_rate_unperturbed=rate([t for t in trials if not t["perturbed"]]),
                           success_rate_perturbed=rate([t for t in trials if t["perturbed"]]))
    return row


def accuracy_figures(acc):
    """The ACCURACY_COLUMNS of a `pong surface compare` JSON (seen / unseen only when it had --capture)."""
    f = {round(1000 * x["threshold_m"]): x["f_score"] for x in acc.get("f_scores", [])}
    seen, unseen = acc.get("seen", {}), acc.get("unseen", {})
    return {"chamfer_pct_diagonal": acc.get("chamfer_pct_diagonal"), "normal_error_median_deg": acc.get("normal_error_median_deg"),
            "f_score_1mm": f.get(1), "f_score_2mm": f.get(2), "seen_area_fraction": seen.get("reference_area_fraction"),
            "seen_chamfer_pct_diagonal": seen.get("chamfer_pct_diagonal"),
            "seen_normal_error_median_deg": seen.get("normal_error_median_deg"),
            "unseen_normal_error_median_deg": unseen.get("normal_error_median_deg")}


def rate(trials):
    return sum(t["success"] for t in trials) / len(trials) if trials else None


def summarise(grasps, trials, objectives):
    """Success rates per objective x perturbation (and both together): overall, L_fc >= 0.05, per L_fc bin."""
    out = {"paper": PAPER, "lfc_bins": list(LFC_EDGES), "objectives": {}}
    for o in objectives:
        g = [r for r in grasps if r["objective"] == o]
        t = [r for r in trials if r["objective"] == o]
        secs = sorted(r["synthesis_seconds"] for r in g if r["synthesis_seconds"] is not None)
        feas = [r for r in g if r["feasible"]]
        e = {"grasps": len(g), "feasible": len(feas),
             "median_synthesis_seconds": secs[len(secs) // 2] if secs else None,
             "mean_L_fc_feasible": sum(r["L_fc"] or 0 for r in feas) / len(feas) if feas else None}
        for key, sel in (("unperturbed", [x for x in t if not x["perturbed"]]), ("perturbed", [x for x in t if x["perturbed"]]),
                         ("both", t)):
            hi = [x for x in sel if x["L_fc"] is not None and x["L_fc"] >= 0.05]
            bins = []
            for lo, up in zip(LFC_EDGES[:-1], LFC_EDGES[1:]):
                b = [x for x in sel if x["L_fc"] is not None and lo <= x["L_fc"] < up]
                bins.append({"lo": lo, "hi": up, "n": len(b), "success_rate": rate(b)})
            e[key] = {"n": len(sel), "successes": sum(x["success"] for x in sel), "success_rate": rate(sel),
                      "n_lfc_ge_0.05": len(hi), "success_rate_lfc_ge_0.05": rate(hi), "bins": bins}
        out["objectives"][o] = e
    return out


def pct(x):
    return "-" if x is None else f"{100 * x:.0f}%"


def markdown(summary, source, objects):
    lines = [f"Surface source: {source}; objects: {', '.join(objects)}.", "",
             "| objective | grasps | feasible | median synthesis s | sims (unpert. / pert.) | success unperturbed | success perturbed "
             "| L_fc >= 0.05: n, unperturbed / perturbed |", "|---|---|---|---|---|---|---|---|"]
    for o, e in summary["objectives"].items():
        u, p = e["unperturbed"], e["perturbed"]
        ms = "-" if e["median_synthesis_seconds"] is None else f"{e['median_synthesis_seconds']:.2f}"
        lines.append(f"| {o} | {e['grasps']} | {e['feasible']} | {ms} | {u['n']} / {p['n']} | {pct(u['success_rate'])} "
                     f"({u['successes']}/{u['n']}) | {pct(p['success_rate'])} ({p['successes']}/{p['n']}) | "
                     f"{u['n_lfc_ge_0.05']}: {pct(u['success_rate_lfc_ge_0.05'])} / {pct(p['success_rate_lfc_ge_0.05'])} |")
    lines += ["", "Success rate per L_fc bin (unperturbed / perturbed, n = grasps in the bin):", "",
              "| objective | " + " | ".join(f"[{lo:g}, {hi:g})" for lo, hi in zip(LFC_EDGES[:-1], LFC_EDGES[1:])) + " |",
              "|---|" + "---|" * (len(LFC_EDGES) - 1)]
    for o, e in summary["objectives"].items():
        cells = []
        for bu, bp in zip(e["unperturbed"]["bins"], e["perturbed"]["bins"]):
            cells.append("-" if bu["n"] == 0 else f"{pct(bu['success_rate'])} / {pct(bp['success_rate'])} (n={bu['n']})")
        lines.append(f"| {o} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_atomic(path, text):
    with open(path + ".tmp", "w", newline="") as f:
        f.write(text)
    os.replace(path + ".tmp", path)


def write_csv(path, columns, rows):
    with open(path + ".tmp", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in columns})
    os.replace(path + ".tmp", path)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--objects", nargs="+", required=True)
    ap.add_argument("--stages", nargs="+", default=RECON_STAGES + ["grasp_pong", "execute_pong"])
    ap.add_argument("--objectives", nargs="+", default=["pong"])
    ap.add_argument("--surface-source", default="reconstructed")
    ap.add_argument("--csv", required=True)
    ap.add_argument("--json", required=True)
    ap.add_argument("--trials")
    ap.add_argument("--summary")
    ap.add_argument("--markdown")
    a = ap.parse_args()
    grasps, trials = [], []
    rows = [object_row(o, a.stages, a.objectives, a.surface_source, grasps, trials) for o in a.objects]
    counts = {"objects": len(rows), "done": sum(r["status"] == "done" for r in rows),
              "failed": sum(r["status"] != "done" for r in rows)}
    summary = summarise(grasps, trials, a.objectives)
    summary.update(surface_source=a.surface_source, objects=a.objects)
    write_atomic(a.json, json.dumps({"summary": counts, "surface_source": a.surface_source, "objectives": a.objectives,
                                     "stages": a.stages, "objects": rows, "grasps": grasps, "trials": trials,
                                     "success": summary}, indent=2) + "\n")
    write_csv(a.csv, OBJECT_COLUMNS + [s + "_seconds" for s in a.stages] + [s + "_status" for s in a.stages], rows)
    if a.trials:
        write_csv(a.trials, TRIAL_COLUMNS, grasps)
    if a.summary:
        write_atomic(a.summary, json.dumps(summary, indent=2) + "\n")
    if a.markdown:
        write_atomic(a.markdown, markdown(summary, a.surface_source, a.objects))
    print(f"table: {counts['objects']} objects, {counts['done']} done, {counts['failed']} failed, "
          f"{len(grasps)} grasps, {len(trials)} simulations -> {a.csv}, {a.json}")


if __name__ == "__main__":
    main()
