#!/usr/bin/python3
"""Snakemake --cluster submit command: one rule (or group) job -> one sbatch job; prints its job id.

    submit.py [EXTRA SBATCH ARGUMENTS ...] JOBSCRIPT

Snakemake (tools/eval/run.sh --slurm) appends the jobscript it wrote for the job; the job's threads and
resources (in its "# properties = {...}" line, snakemake.utils.read_job_properties) become sbatch options,
with the resource names of Snakemake's own --slurm executor, so one Snakefile serves both:
    threads                      -> --cpus-per-task
    resources.mem_mb (MiB)       -> --mem (MiB)          resources.mem_mb_per_cpu -> --mem-per-cpu
    resources.runtime (minutes)  -> --time               resources.slurm_partition -> --partition
    resources.slurm_account      -> --account            resources.slurm_extra    -> appended verbatim
EXTRA SBATCH ARGUMENTS (run.sh --sbatch "...") come after these and so override them (sbatch keeps the
last of a repeated option). The job's output (Snakemake's log of the job) goes to
slurm/<rule>/<wildcards>-<jobid>.log (<rule>-<jobid>.log without wildcards) in the evaluation folder (the working directory here).
Prints the job id only (sbatch --parsable, without a ";cluster" suffix): Snakemake passes it to
status.py. Exits non-zero with sbatch's message when the submission is refused.
"""
import os
import re
import shlex
import subprocess
import sys

from snakemake.utils import read_job_properties


def job_label(props):
    """<rule> and a file-name-safe form of the wildcards (or the group id for a group job)."""
    if props.get("type") == "group":
        return "group_" + str(props.get("groupid", "job")), str(props.get("jobid", ""))
    rule = props.get("rule", "job")
    wc = props.get("wildcards") or {}
    label = "-".join(f"{v}" for _, v in sorted(wc.items())) or rule
    return rule, re.sub(r"[^A-Za-z0-9_.+-]", "_", label)


def sbatch_args(props):
    """The sbatch options from the job's threads and resources."""
    res = props.get("resources") or {}
    rule, label = job_label(props)
    log_dir = os.path.join("slurm", rule)
    os.makedirs(log_dir, exist_ok=True)  # sbatch does not create it: the job would fail unseen
    args = ["--parsable", f"--job-name=pong-{rule}-{label}", f"--output={log_dir}/{label}-%j.log",
            f"--cpus-per-task={int(props.get('threads', 1))}"]
    if res.get("mem_mb_per_cpu"):
        args.append(f"--mem-per-cpu={int(res['mem_mb_per_cpu'])}")
    elif res.get("mem_mb"):
        args.append(f"--mem={int(res['mem_mb'])}")
    if res.get("runtime"):
        args.append(f"--time={int(res['runtime'])}")
    if res.get("slurm_partition"):
        args.append(f"--partition={res['slurm_partition']}")
    if res.get("slurm_account"):
        args.append(f"--account={res['slurm_account']}")
    if res.get("slurm_extra"):
        args += shlex.split(str(res["slurm_extra"]))
    return args


def main(argv):
    if len(argv) < 2:
        sys.exit("usage: submit.py [SBATCH ARGS ...] JOBSCRIPT")
    jobscript, extra = argv[-1], argv[1:-1]
    props = read_job_properties(jobscript)
    cmd = ["sbatch"] + sbatch_args(props) + extra + [jobscript]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"submit.py: sbatch refused {os.path.basename(jobscript)}: {r.stderr.strip() or r.stdout.strip()}")
    jobid = r.stdout.strip().split(";")[0]
    if not jobid.isdigit():
        sys.exit(f"submit.py: sbatch printed {r.stdout.strip()!r}, expected a job id")
    print(jobid)


if __name__ == "__main__":
    main(sys.argv)
