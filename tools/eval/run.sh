#!/bin/sh
# Dataset-level evaluation (tools/eval/Snakefile) over the pong stage commands.
#
#   tools/eval/run.sh MANIFEST OUT_DIR [--settings FILE] [--pong BINARY] [--cores N] [--retry-failed]
#                     [--slurm [--jobs N] [--sbatch "SBATCH ARGS"] [--fast-poll]]
#                     [-- extra snakemake arguments, e.g. --dry-run]
#
# MANIFEST: a pong-dataset manifest (datasets/manifests/*.json). OUT_DIR: the evaluation folder
# (objects/<object>/..., table.csv, table.json, plots/). Re-running resumes: finished stages are
# skipped; --retry-failed first removes the status files of failed and skipped stages so they run again.
# Defaults: --settings tools/eval/settings/default.json, --pong build/release/pong, --cores 2.
# Settings: default.json (reconstructed surfaces, PONG, simulated on the true pieces), ground_truth.json
# (the objects' exact surfaces, PONG / min-weight / Ferrari-Canny), tiny.json (seconds; the test's).
# Extra snakemake arguments may name targets, e.g. objects/*/status/execute_pong.json to run PONG first.
# --slurm: every rule is submitted as a Slurm batch job (sbatch, through Snakemake's generic --cluster
# with slurm/submit.py; job states from slurm/status.py, which uses scontrol and needs no accounting),
# at most --jobs N at a time (default 16); the rules' threads and mem_mb become --cpus-per-task and
# --mem; --sbatch adds options to every job (e.g. "--partition=batch --account=proj --time=60");
# the jobs' logs go to OUT_DIR/slurm/<rule>/. Snakemake checks its jobs every 10 s, or every second
# with --fast-poll (for short jobs; a run of many jobs is rate-limited to 10 checks per second anyway).
# The same Snakefile, settings, outputs and resume as the local run. The cluster must share OUT_DIR,
# the pong binary and this checkout with the submitting machine (tools/eval/slurm/localhost.sh starts
# a one-node cluster on this machine).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
[ $# -ge 2 ] || { echo "usage: $0 MANIFEST OUT_DIR [--settings FILE] [--pong BINARY] [--cores N] [--retry-failed] [--slurm [--jobs N] [--sbatch ARGS] [--fast-poll]] [-- snakemake args]" >&2; exit 2; }
manifest=$(realpath "$1"); out=$2; shift 2
settings="$here/settings/default.json"; pong="$root/build/release/pong"; cores=2; retry=0
slurm=0; jobs=16; sbatch_args=""; fast_poll=0
while [ $# -gt 0 ]; do
  case "$1" in
    --settings) settings=$(realpath "$2"); shift 2 ;;
    --pong) pong=$(realpath "$2"); shift 2 ;;
    --cores) cores=$2; shift 2 ;;
    --retry-failed) retry=1; shift ;;
    --slurm) slurm=1; shift ;;
    --jobs) jobs=$2; shift 2 ;;
    --sbatch) sbatch_args=$2; shift 2 ;;
    --fast-poll) fast_poll=1; shift ;;
    --) shift; break ;;
    *) echo "$0: unknown option $1" >&2; exit 2 ;;
  esac
done
[ -f "$manifest" ] || { echo "$0: $manifest: no such manifest" >&2; exit 2; }
[ -x "$pong" ] || { echo "$0: $pong: no pong binary (build it: tools/setup.sh)" >&2; exit 2; }
if [ "$slurm" = 1 ]; then
  command -v sbatch >/dev/null && command -v scontrol >/dev/null \
    || { echo "$0: --slurm: sbatch/scontrol not found (Debian: slurm-client)" >&2; exit 2; }
  case "$jobs" in ''|*[!0-9]*|0) echo "$0: --jobs $jobs: expected a positive integer" >&2; exit 2 ;; esac
fi
mkdir -p "$out"
if [ "$retry" = 1 ] && [ -d "$out/objects" ]; then
  # A stage that failed (or was skipped after a failure) is run again, and so is everything after it.
  for f in "$out"/objects/*/status/*.json; do
    [ -f "$f" ] || continue
    if /usr/bin/python3 -c 'import json,sys; sys.exit(json.load(open(sys.argv[1])).get("status") in ("done", "disabled"))' "$f"; then
      rm -f "$f"
    fi
  done
  # Snakemake does not rebuild missing intermediate files behind up-to-date final ones: the tables go too.
  rm -f "$out/table.csv" "$out/table.json" "$out/trials.csv" "$out/summary.json" "$out/summary.md" "$out/plots/index.json"
fi
# The reconstruct rule declares 2 threads (it runs alone); the other stages run --cores at a time.
# --rerun-triggers mtime: a stage whose status file exists is not re-run when the settings change
# (remove its status file, or use --retry-failed, to re-run it).
if [ "$slurm" = 1 ]; then
  # Snakemake 7.21 polls cluster jobs every 10 s, every 1 s when CI=true (its only switch for this).
  [ "$fast_poll" = 0 ] || export CI=true
  # --latency-wait: a cluster's shared file system may show a job's outputs to this machine late.
  set -- --cluster "'$here/slurm/submit.py' $sbatch_args" --cluster-status "'$here/slurm/status.py'" \
    --cluster-cancel scancel --jobs "$jobs" --latency-wait 30 "$@"
fi
exec snakemake --snakefile "$here/Snakefile" --directory "$out" --cores "$cores" --resources mem_gb=16 \
  --config manifest="$manifest" pong="$pong" settings="$settings" --rerun-triggers mtime --quiet --keep-going "$@"
