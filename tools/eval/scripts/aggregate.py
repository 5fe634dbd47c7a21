"""Per-object figures of every stage into table.csv and table.json.

Reads, per object under objects/<name>/: status/<stage>.json, reconstruct/metrics.json,
surface/surface.json, surface/hulls/decomposition.json and, when the grasp and execute stages have
run, grasp/grasps.json ({"grasps": [{"L_fc" | "l_fc", "synthesis_seconds", "objective", ...}]}) and
execute/sim.json ({"trials": [{"grasp", "perturbed", "success", "L_fc"?}]}, or the execute stage's
pong.sim with one "result"). table.json also holds
the per-grasp rows and the per-trial rows the plots need.
"""
import argparse
import csv
import json
import os

STAGES = ["capture", "reconstruct", "surface", "decompose", "grasp", "execute"]
COLUMNS = ["object", "status", "failed_stage", "reason",
           "heldout_psnr_db", "heldout_ssim", "heldout_psnr_object_db", "depth_error_median", "fit_seconds",
           "level", "level_method", "triangles", "watertight", "volume_m3",
           "pieces", "excess_volume_pct", "uncovered_pct_of_diagonal",
           "grasps", "best_L_fc", "trials", "success_rate"] + [s + "_seconds" for s in STAGES] + [s + "_status" for s in STAGES]


def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def lfc(g):
    for k in ("L_fc", "l_fc", "lfc"):
        if isinstance(g.get(k), (int, float)):
            return float(g[k])
    return None


def object_row(name, grasp_rows, trial_rows):
    d = os.path.join("objects", name)
    row = {"object": name, "status": "done", "failed_stage": "", "reason": ""}
    for s in STAGES:
        st = load(os.path.join(d, "status", s + ".json")) or {"status": "missing"}
        row[s + "_status"] = st.get("status")
        row[s + "_seconds"] = round(st.get("seconds", 0.0), 3)
        if st.get("status") == "failed" and not row["failed_stage"]:
            row.update(status="failed", failed_stage=s, reason=st.get("reason", ""))
        elif st.get("status") not in ("done", "skipped") and not row["failed_stage"]:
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
    dec = load(os.path.join(d, "surface", "hulls", "decomposition.json"))
    if dec:
        row.update(pieces=dec.get("pieces"), excess_volume_pct=dec.get("excess_volume_pct"),
                   uncovered_pct_of_diagonal=dec.get("uncovered_pct_of_diagonal"))
    g = load(os.path.join(d, "grasp", "grasps.json"))
    if g:
        grasps = g if isinstance(g, list) else g.get("grasps", [])
        for i, gr in enumerate(grasps):
            grasp_rows.append({"object": name, "grasp": i, "L_fc": lfc(gr), "objective": gr.get("objective", g.get("objective") if isinstance(g, dict) else None),
                               "synthesis_seconds": gr.get("synthesis_seconds")})
        vals = [v for v in (lfc(x) for x in grasps) if v is not None]
        row.update(grasps=len(grasps), best_L_fc=max(vals) if vals else None)
    sim = load(os.path.join(d, "execute", "sim.json"))
    if sim and "trials" not in sim and isinstance(sim.get("result"), dict):
        # execute/execute_stage.h's pong.sim: one simulated pick of grasp `rank`.
        sim = {"trials": [{"grasp": sim.get("rank", 0), "perturbed": bool(sim.get("settings", {}).get("perturbed", False)),
                           "success": bool(sim["result"].get("success"))}]}
    if sim and isinstance(sim.get("trials"), list):
        lookup = {r["grasp"]: r["L_fc"] for r in grasp_rows if r["object"] == name}
        ok = 0
        for t in sim["trials"]:
            l = t.get("L_fc", lookup.get(t.get("grasp")))
            trial_rows.append({"object": name, "grasp": t.get("grasp"), "perturbed": bool(t.get("perturbed", False)),
                               "success": bool(t.get("success")), "L_fc": l})
            ok += bool(t.get("success"))
        row.update(trials=len(sim["trials"]), success_rate=ok / len(sim["trials"]) if sim["trials"] else None)
    return row


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--objects", nargs="+", required=True)
    ap.add_argument("--csv", required=True)
    ap.add_argument("--json", required=True)
    a = ap.parse_args()
    grasps, trials = [], []
    rows = [object_row(o, grasps, trials) for o in a.objects]
    summary = {"objects": len(rows), "done": sum(r["status"] == "done" for r in rows),
               "failed": sum(r["status"] != "done" for r in rows)}
    for path, text in ((a.json, json.dumps({"summary": summary, "objects": rows, "grasps": grasps, "trials": trials}, indent=2) + "\n"),):
        with open(path + ".tmp", "w") as f:
            f.write(text)
        os.replace(path + ".tmp", path)
    with open(a.csv + ".tmp", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in COLUMNS})
    os.replace(a.csv + ".tmp", a.csv)
    print(f"table: {summary['objects']} objects, {summary['done']} done, {summary['failed']} failed -> {a.csv}, {a.json}")


if __name__ == "__main__":
    main()
