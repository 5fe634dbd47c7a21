#!/usr/bin/python3
"""Shake sensitivity: perturbed success of an evaluation's feasible grasps for several perturbation frequency sets.

    tools/eval/scripts/shake_sweep.py EVAL_DIR OUT_DIR [--pong BINARY] [--objective pong]
        [--frequencies 0.8,0.64,0.48 1.25,1.0,0.75 2.5,2.0,1.5 3.75,3.0,2.25] [--objects camera,...]

EVAL_DIR: a finished tools/eval/run.sh folder (objects/<object>/<objective>/grasp/grasps.json + hulls, and
execute/rank_<r>_unperturbed/sim.json, whose object mass and pieces are reused). For every feasible grasp and
frequency set f = (fx, fy, fz) Hz it runs `pong execute simulate --perturb --frequency fx,fy,fz` with the
evaluation's seed (the grasp's: the same random phases as the evaluation) and everything else at the
defaults (3 cm amplitude, PickupOptions). One simulation at a time (the machine is shared). Resumes: a
simulation whose sim.json exists is not run again. Writes OUT_DIR/shake_sweep.json (per grasp outcomes and
the summary) and prints a markdown table: perturbed success overall, for L_fc >= 0.05, per object, and the
peak wrist acceleration of each set (A (2 pi f)^2 on the fastest axis; the three axes' phases are random, so
the vector peak lies between that and sqrt(sum over axes)).
"""
import argparse
import json
import math
import os
import subprocess
import sys


def feasible_grasps(eval_dir, objective, objects):
    rows = []
    for obj in sorted(os.listdir(os.path.join(eval_dir, "objects"))):
        if objects and obj not in objects:
            continue
        base = os.path.join(eval_dir, "objects", obj, objective)
        gfile = os.path.join(base, "grasp", "grasps.json")
        if not os.path.exists(gfile):
            continue
        g = json.load(open(gfile))
        for x in g["grasps"]:
            if not x["feasible"]:
                continue
            sim = os.path.join(base, "execute", f"rank_{x['rank']}_unperturbed", "sim.json")
            if not os.path.exists(sim):
                sys.exit(f"{sim}: missing (the evaluation simulated every feasible grasp?)")
            s = json.load(open(sim))
            rows.append({"object": obj, "rank": x["rank"], "L_fc": x["L_fc"], "grasps": gfile,
                         "pieces": s["pieces"], "mass_kg": s["object_mass_kg"],
                         "unperturbed_held": s["result"]["success"]})
    return rows


def peak_acceleration(f, amplitude=0.03):
    return amplitude * (2 * math.pi * max(f)) ** 2


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("eval_dir")
    ap.add_argument("out_dir")
    ap.add_argument("--pong", default=os.path.join(os.path.dirname(__file__), "../../../build/release/pong"))
    ap.add_argument("--objective", default="pong")
    ap.add_argument("--objects", default="")
    ap.add_argument("--frequencies", nargs="+",
                    default=["0.8,0.64,0.48", "1.25,1.0,0.75", "2.5,2.0,1.5", "3.75,3.0,2.25"])
    a = ap.parse_args()
    objects = [o for o in a.objects.split(",") if o]
    sets = [[float(v) for v in s.split(",")] for s in a.frequencies]
    for f in sets:
        if len(f) != 3:
            sys.exit(f"--frequencies: {f}: expected fx,fy,fz")
    grasps = feasible_grasps(a.eval_dir, a.objective, objects)
    if not grasps:
        sys.exit(f"{a.eval_dir}: no feasible {a.objective} grasps")
    os.makedirs(a.out_dir, exist_ok=True)
    results = []
    for f in sets:
        tag = "f_" + "_".join(f"{v:g}" for v in f)
        for g in grasps:
            out = os.path.join(a.out_dir, tag, g["object"], f"rank_{g['rank']}")
            sim = os.path.join(out, "sim.json")
            if not os.path.exists(sim):
                cmd = ["nice", a.pong, "execute", "simulate", "--grasps", g["grasps"], "--pieces", g["pieces"],
                       "--mass-kg", repr(g["mass_kg"]), "--rank", str(g["rank"]), "--out", out, "--perturb",
                       "--frequency", ",".join(repr(v) for v in f)]
                subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
            r = json.load(open(sim))["result"]
            results.append({**{k: g[k] for k in ("object", "rank", "L_fc", "unperturbed_held")},
                            "frequency_hz": f, "held": r["success"], "reason": r["reason"],
                            "failure_time_s": r["failure_time_s"]})
    summary = []
    for f in sets:
        rs = [r for r in results if r["frequency_hz"] == f]
        hi = [r for r in rs if r["L_fc"] >= 0.05]
        row = {"frequency_hz": f, "peak_acceleration_m_s2": peak_acceleration(f),
               "held": sum(r["held"] for r in rs), "n": len(rs),
               "held_lfc_005": sum(r["held"] for r in hi), "n_lfc_005": len(hi),
               "held_of_unperturbed_held": sum(r["held"] for r in rs if r["unperturbed_held"]),
               "n_unperturbed_held": sum(r["unperturbed_held"] for r in rs), "per_object": {}}
        for obj in sorted({r["object"] for r in rs}):
            ro = [r for r in rs if r["object"] == obj]
            row["per_object"][obj] = [sum(r["held"] for r in ro), len(ro)]
        summary.append(row)
    tmp = os.path.join(a.out_dir, "shake_sweep.json.tmp")
    json.dump({"eval_dir": os.path.abspath(a.eval_dir), "objective": a.objective, "summary": summary,
               "results": results}, open(tmp, "w"), indent=1)
    os.replace(tmp, os.path.join(a.out_dir, "shake_sweep.json"))
    objs = sorted(summary[0]["per_object"])
    print("| f (Hz) | peak accel. (m/s^2) | held perturbed | L_fc >= 0.05 | of the unperturbed-held | "
          + " | ".join(objs) + " |")
    print("|---" * (4 + len(objs)) + "|---|")
    for s in summary:
        pct = lambda h, n: f"{100 * h / n:.0f}% ({h}/{n})" if n else "-"
        print(f"| {', '.join(f'{v:g}' for v in s['frequency_hz'])} | {s['peak_acceleration_m_s2']:.2f} | "
              f"{pct(s['held'], s['n'])} | {pct(s['held_lfc_005'], s['n_lfc_005'])} | "
              f"{pct(s['held_of_unperturbed_held'], s['n_unperturbed_held'])} | "
              + " | ".join(f"{s['per_object'][o][0]}/{s['per_object'][o][1]}" for o in objs) + " |")


if __name__ == "__main__":
    main()
