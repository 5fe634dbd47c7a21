"""Reading a pong-dataset manifest (datasets/generator/dataset.h) and building the stage commands.

Objects are names of builtin objects / object folders, or {"name", "source", "resolution"} entries;
the first capture entry gives the capture settings (views, size, elevations_deg, fov_deg, noise).
Settings files (tools/eval/settings/*.json) override per stage: {"capture": {"views": 12, ...},
"reconstruct": {"resolution": 64, ...}, "surface": {"faces": 0}, "decompose": {"pieces": 16}}.
"""
import json
import os
import shlex


def _load(path):
    with open(path) as f:
        m = json.load(f)
    if m.get("format") != "pong-dataset":
        raise SystemExit(f"{path}: format: expected 'pong-dataset', got {m.get('format')!r}")
    if not isinstance(m.get("objects"), list) or not m["objects"]:
        raise SystemExit(f"{path}: objects: expected a non-empty list")
    return m


def objects(path):
    out = {}
    for i, o in enumerate(_load(path)["objects"]):
        if isinstance(o, str):
            out[o] = {"source": o}
        elif isinstance(o, dict) and isinstance(o.get("name"), str):
            out[o["name"]] = {"source": o.get("source", o["name"]), "resolution": o.get("resolution")}
        else:
            raise SystemExit(f"{path}: objects[{i}]: expected a name or an object with a name")
    return out


def first_capture(path):
    caps = _load(path).get("captures") or [{}]
    return caps[0]


def seed(path):
    return int(_load(path).get("seed", 0))


def _q(x):
    return shlex.quote(str(x))


def capture_command(pong, obj, out, capture, seed, settings):
    c = dict(capture)
    c.update(settings)
    args = [pong, "capture", "render", obj["source"], "-q", "--out", out, "--seed", seed]
    if c.get("views"):
        args += ["--views", c["views"]]
    if c.get("size"):
        args += ["--size", f"{c['size'][0]}x{c['size'][1]}"]
    if c.get("elevations_deg"):
        args += ["--elevations", ",".join(str(e) for e in c["elevations_deg"])]
    for key, opt in (("fov_deg", "--fov"), ("image_noise", "--image-noise"), ("pose_noise_rot_deg", "--pose-noise-rot"),
                     ("pose_noise_trans_m", "--pose-noise-trans")):
        if key in c:
            args += [opt, c[key]]
    if obj.get("resolution"):
        args += ["--resolution", obj["resolution"]]
    return " ".join(_q(a) for a in args)


def _csv(v):
    return ",".join(str(x) for x in v) if isinstance(v, list) else str(v)


def reconstruct_command(pong, odir, seed, settings):
    args = [pong, "reconstruct", "fit", f"{odir}/capture", "--out", f"{odir}/reconstruct", "-q", "--seed", seed]
    for key in ("resolution", "levels", "rays", "solves", "iterations", "threads", "holdout_every", "time_budget"):
        if key in settings:
            args += ["--" + key.replace("_", "-"), _csv(settings[key])]
    return " ".join(_q(a) for a in args)


def surface_command(pong, odir, settings):
    args = [pong, "surface", "extract", f"{odir}/reconstruct", "--out", f"{odir}/surface"]
    for key in ("level", "faces", "smoothing"):
        if key in settings:
            args += ["--" + key, settings[key]]
    return " ".join(_q(a) for a in args)


def surface_accuracy_command(pong, obj, odir, settings):
    """The reconstructed mesh against the true object (issue 5's figures), split into the truth the capture's
    views see and the rest: `pong surface compare` into <odir>/surface_accuracy.json. "" when skipped."""
    if settings.get("skip"):
        return ""
    args = [pong, "surface", "compare", f"{odir}/surface", "--reference", obj["source"], "--capture", f"{odir}/capture",
            "--out", f"{odir}/surface_accuracy.json"]
    if "samples" in settings:
        args += ["--samples", settings["samples"]]
    return " ".join(_q(a) for a in args)


def decompose_command(pong, odir, settings):
    if settings.get("skip"):
        return ""
    args = [pong, "surface", "decompose", f"{odir}/surface", "--out", f"{odir}/surface/hulls"]
    for key in ("pieces", "hull_vertices", "concavity"):
        if key in settings:
            args += ["--" + key.replace("_", "-"), settings[key]]
    return " ".join(_q(a) for a in args)


# Settings of the grasp and execute stages and of the ground-truth pieces, with their defaults:
#   "surface_source": "reconstructed" (grasps planned on the reconstructed surface: capture -> reconstruct ->
#                     surface -> decompose) | "ground_truth" (on the dataset object's exact surface, no capture)
#   "grasp":   {"objectives": ["pong"] (any of pong, min_weight, ferrari_canny; same seed for each, so the
#               comparison is paired), "grasps": 20, "seed": null (= the manifest's seed), "mode": "arm_hand",
#               "time_limit_s": null (the command's 5 s safety limit), "config": {grasp/synthesis_stage.h keys}}
#   "execute": {"pieces": "ground_truth" (the true object's pieces: truth/hulls for a reconstructed surface, the
#               grasp stage's own pieces of the true object for ground_truth) | "planned" (the pieces the grasp was
#               planned with), "count": "all" | N (the N best feasible grasps), "perturbed": true, "frames": false,
#               "trajectory": false, "config": {execute/execute_stage.h keys, e.g. "pickup": {...}}}
#   "truth":   {"faces": [20000, 40000, 0] (the exact surface's mesh simplified like the grasp stage's collision
#               pieces; when simplification breaks the mesh the next count is tried, 0 = not simplified),
#               "pieces": 16, "method": "ours"}
_DEFAULTS = {
    "surface_source": "reconstructed",
    "grasp": {"objectives": ["pong"], "grasps": 20, "seed": None, "mode": "arm_hand", "time_limit_s": None, "config": {}},
    "execute": {"pieces": "ground_truth", "count": "all", "perturbed": True, "frames": False, "trajectory": False,
                "config": {}},
    "truth": {"faces": [20000, 40000, 0], "pieces": 16, "method": "ours"},
}
_STAGES = ("capture", "reconstruct", "surface", "surface_accuracy", "decompose")
OBJECTIVES = ("pong", "min_weight", "ferrari_canny")


def settings(path):
    """The settings file with the defaults filled in; unknown keys and bad values refused, naming the key."""
    s = {}
    if path:
        with open(path) as f:
            s = json.load(f)
        if not isinstance(s, dict):
            raise SystemExit(f"{path}: expected a JSON object of stage settings")
    where = path or "settings"
    out = {"surface_source": s.get("surface_source", _DEFAULTS["surface_source"])}
    for k in s:
        if k not in _DEFAULTS and k not in _STAGES and not k.startswith("_"):
            raise SystemExit(f"{where}: {k}: unknown key (expected surface_source, {', '.join(_STAGES)}, grasp, execute, truth)")
    if out["surface_source"] not in ("reconstructed", "ground_truth"):
        raise SystemExit(f"{where}: surface_source: expected reconstructed or ground_truth, got {out['surface_source']!r}")
    for k in _STAGES:
        out[k] = s.get(k, {})
    for sec in ("grasp", "execute", "truth"):
        given = s.get(sec, {})
        for k in given:
            if k not in _DEFAULTS[sec]:
                raise SystemExit(f"{where}: {sec}.{k}: unknown key (expected {', '.join(_DEFAULTS[sec])})")
        out[sec] = dict(_DEFAULTS[sec], **given)
    objs = out["grasp"]["objectives"]
    if not isinstance(objs, list) or not objs or any(o not in OBJECTIVES for o in objs) or len(set(objs)) != len(objs):
        raise SystemExit(f"{where}: grasp.objectives: expected a non-empty list of distinct {', '.join(OBJECTIVES)}, got {objs!r}")
    if out["execute"]["pieces"] not in ("ground_truth", "planned"):
        raise SystemExit(f"{where}: execute.pieces: expected ground_truth or planned, got {out['execute']['pieces']!r}")
    c = out["execute"]["count"]
    if c != "all" and not (isinstance(c, int) and c >= 1):
        raise SystemExit(f"{where}: execute.count: expected \"all\" or an integer >= 1, got {c!r}")
    return out


def write_json(path, value):
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(value, f, indent=2)
        f.write("\n")
    os.replace(tmp, path)


def truth_surface_command(pong, obj, odir, truth):
    """The true object's surface (exact SDF, meshed) in the object frame, which is the synthetic capture's world frame.

    truth.faces is a face count or a list of them tried in turn: simplification can break a mesh's
    manifoldness (the teddy bear at 20,000 faces), which the decomposition refuses, so the next, finer
    count is tried (0 = not simplified), as the grasp stage's collision pieces do."""
    faces = truth.get("faces") or 0
    tries = []
    for n in faces if isinstance(faces, list) else [faces]:
        args = [pong, "surface", "extract", obj["source"], "--out", f"{odir}/truth", "--no-capture"]
        if n:
            args += ["--faces", n]
        tries.append(" ".join(_q(a) for a in args))
    if len(tries) == 1:
        return tries[0]
    return "sh -c " + _q(" || ".join(tries))


def truth_pieces_command(pong, odir, truth):
    args = [pong, "surface", "decompose", f"{odir}/truth", "--out", f"{odir}/truth/hulls", "--pieces", truth["pieces"],
            "--method", truth["method"]]
    return " ".join(_q(a) for a in args)


def grasp_command(pong, obj, odir, objective, source, seed, grasp):
    """`pong grasp synthesize` on the reconstructed surface folder or on the object itself (ground truth)."""
    inp = f"{odir}/surface" if source == "reconstructed" else obj["source"]
    s = grasp["seed"] if grasp["seed"] is not None else seed
    args = [pong, "grasp", "synthesize", inp, "--out", f"{odir}/{objective}/grasp", "--objective", objective,
            "--grasps", grasp["grasps"], "--seed", s, "--mode", grasp["mode"], "--quiet"]
    if grasp["time_limit_s"] is not None:
        args += ["--time-limit", grasp["time_limit_s"]]
    if grasp["config"]:
        # An inline grasp config goes through a file next to the output (the command takes --config FILE).
        cfg = f"{odir}/{objective}/grasp_config.json"
        os.makedirs(os.path.dirname(cfg), exist_ok=True)
        write_json(cfg, grasp["config"])
        args += ["--config", cfg]
    return " ".join(_q(a) for a in args)


def execute_command(pong, obj, odir, objective, source, config_path, execute):
    """`pong execute run` on <obj>/<objective>/ (its grasp/grasps.json); the object gives the mass."""
    args = [pong, "execute", "run", f"{odir}/{objective}", "--object", obj["source"], "--config", config_path]
    if execute["pieces"] == "ground_truth" and source == "reconstructed":
        args += ["--pieces", f"{odir}/truth/hulls", "--ground-truth"]
    elif execute["pieces"] == "ground_truth":
        args += ["--pieces", "grasp", "--ground-truth"]        # the grasp stage's pieces of the true object
    else:
        args += ["--pieces", "grasp", "--pieces-source", "reconstructed" if source == "reconstructed" else "ground_truth"]
    args += ["--all"] if execute["count"] == "all" else ["--count", execute["count"]]
    if not execute["perturbed"]:
        args.append("--no-perturbed")
    if not execute["frames"]:
        args.append("--no-frames")
    if not execute["trajectory"]:
        args.append("--no-trajectory")
    return " ".join(_q(a) for a in args)
