"""Reading a pong-dataset manifest (datasets/generator/dataset.h) and building the stage commands.

Objects are names of builtin objects / object folders, or {"name", "source", "resolution"} entries;
the first capture entry gives the capture settings (views, size, elevations_deg, fov_deg, noise).
Settings files (tools/eval/settings/*.json) override per stage: {"capture": {"views": 12, ...},
"reconstruct": {"resolution": 64, ...}, "surface": {"faces": 0}, "decompose": {"pieces": 16}}.
"""
import json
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


def decompose_command(pong, odir, settings):
    if settings.get("skip"):
        return ""
    args = [pong, "surface", "decompose", f"{odir}/surface", "--out", f"{odir}/surface/hulls"]
    for key in ("pieces", "hull_vertices", "concavity"):
        if key in settings:
            args += ["--" + key.replace("_", "-"), settings[key]]
    return " ".join(_q(a) for a in args)


def template_command(pong, odir, settings):
    """A stage given as a command template ({pong}, {dir}); empty (the stage is skipped) without one."""
    t = settings.get("command", "")
    return t.format(pong=_q(pong), dir=_q(odir)) if t else ""
