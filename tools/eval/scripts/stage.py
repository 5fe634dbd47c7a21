"""Runs one stage command for one object and records the outcome, never failing the workflow rule.

  stage.py --stage NAME --status objects/<obj>/status/NAME.json [--upstream STATUS ...] -- COMMAND ...

Writes the status file (atomically) as {"stage", "status": "done" | "failed" | "skipped" | "disabled",
"reason", "seconds", "command", "log"}: "failed" carries the command's one-line error (pong prints
"pong: error: ..."), "skipped" says which upstream stage did not finish, "disabled" that the settings
switch the stage off (no command): the stages after a disabled one run.
The command's output goes to <status dir>/NAME.log.
"""
import argparse
import json
import os
import shlex
import subprocess
import sys
import time


def write_status(path, record):
    os.makedirs(os.path.dirname(path) or ".", exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        json.dump(record, f, indent=2)
        f.write("\n")
    os.replace(tmp, path)


def reason_from(output, code):
    lines = [l.strip() for l in output.splitlines() if l.strip()]
    for l in reversed(lines):
        if l.startswith("pong: error:") or l.startswith("pong: internal error:"):
            return l
    return (lines[-1] if lines else "no output") + f" (exit code {code})"


def main():
    argv = sys.argv[1:]
    cmd = argv[argv.index("--") + 1:] if "--" in argv else []
    ap = argparse.ArgumentParser()
    ap.add_argument("--stage", required=True)
    ap.add_argument("--status", required=True)
    ap.add_argument("--upstream", action="append", default=[])
    a = ap.parse_args(argv[: argv.index("--")] if "--" in argv else argv)
    rec = {"stage": a.stage, "command": " ".join(shlex.quote(c) for c in cmd), "seconds": 0.0}
    for up in a.upstream:
        try:
            with open(up) as f:
                u = json.load(f)
        except (OSError, ValueError) as e:
            u = {"stage": os.path.basename(up), "status": f"unreadable ({e})"}
        if u.get("status") not in ("done", "disabled"):
            # Name the root cause once: a skipped upstream already carries it.
            why = u.get("reason", "") if u.get("status") == "skipped" else f"upstream {u.get('stage')} {u.get('status')}: {u.get('reason', '')}"
            rec.update(status="skipped", reason=why.strip())
            write_status(a.status, rec)
            return 0
    if not cmd:
        rec.update(status="disabled", reason=f"{a.stage}: disabled in the settings")
        write_status(a.status, rec)
        return 0
    log = os.path.splitext(a.status)[0] + ".log"
    os.makedirs(os.path.dirname(log) or ".", exist_ok=True)
    t0 = time.monotonic()
    with open(log, "w") as f:
        p = subprocess.run(cmd, stdout=f, stderr=subprocess.STDOUT)
    rec["seconds"] = time.monotonic() - t0
    rec["log"] = log
    with open(log) as f:
        out = f.read()
    if p.returncode == 0:
        rec.update(status="done", reason="")
    else:
        rec.update(status="failed", reason=reason_from(out, p.returncode), exit_code=p.returncode)
    write_status(a.status, rec)
    return 0


if __name__ == "__main__":
    sys.exit(main())
