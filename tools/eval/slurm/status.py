#!/usr/bin/python3
"""Snakemake --cluster-status command: prints running, success or failed for one Slurm job id.

    status.py JOBID

Asks the controller (`scontrol show job`), which needs no accounting database: it knows a job while it
is pending or running and for MinJobAge (300 s by default) after it ended, far longer than Snakemake's
polling interval. A job the controller has forgotten is looked up in accounting (`sacct`), where a
cluster has it; with neither, the job is reported failed (Snakemake then re-runs or reports it). When
scontrol cannot reach the controller at all, the job is reported running (asked again at the next poll).
Snakemake 7.21's own --slurm executor asks sacct first and falls back to scontrol the same way.
"""
import subprocess
import sys

RUNNING = {"PENDING", "CONFIGURING", "RUNNING", "COMPLETING", "SUSPENDED", "REQUEUED", "REQUEUE_HOLD",
           "REQUEUE_FED", "RESIZING", "SIGNALING", "STAGE_OUT", "STOPPED", "RESV_DEL_HOLD", "SPECIAL_EXIT"}
SUCCESS = {"COMPLETED"}
# Everything else (FAILED, CANCELLED, TIMEOUT, OUT_OF_MEMORY, NODE_FAIL, BOOT_FAIL, DEADLINE, PREEMPTED,
# REVOKED) is a failure.


def verdict(state):
    state = state.split()[0].rstrip("+") if state.strip() else ""
    if state in SUCCESS:
        return "success"
    if state in RUNNING:
        return "running"
    return "failed"


class ControllerUnreachable(Exception):
    pass


def scontrol_state(jobid):
    """The job's state, None when the controller does not know the job (any more)."""
    r = subprocess.run(["scontrol", "show", "job", "-o", jobid], capture_output=True, text=True)
    if r.returncode != 0:
        if "Invalid job id" in r.stderr:
            return None
        raise ControllerUnreachable(r.stderr.strip())
    for field in r.stdout.split():
        if field.startswith("JobState="):
            return field.split("=", 1)[1]
    return None


def sacct_state(jobid):
    try:
        r = subprocess.run(["sacct", "-n", "-X", "-P", "-o", "State", "-j", jobid], capture_output=True, text=True)
    except FileNotFoundError:
        return None
    lines = [l for l in r.stdout.splitlines() if l.strip()]
    return lines[0] if r.returncode == 0 and lines else None


def main(argv):
    if len(argv) != 2 or not argv[1].isdigit():
        sys.exit("usage: status.py JOBID")
    jobid = argv[1]
    try:
        state = scontrol_state(jobid) or sacct_state(jobid)
    except ControllerUnreachable as e:
        # A controller restart or a network hiccup is not the job's failure: Snakemake asks again.
        print(f"status.py: job {jobid}: scontrol failed ({e}), asking again later", file=sys.stderr)
        print("running")
        return
    if state is None:
        print(f"status.py: job {jobid}: unknown to scontrol and sacct, taken as failed", file=sys.stderr)
        print("failed")
        return
    print(verdict(state))


if __name__ == "__main__":
    main(sys.argv)
