#!/bin/bash
# One ipmpi run as a SLURM batch job that survives its time limit: checkpoints, resumes, resubmits.
#
#   sbatch [--ntasks=N --time=HH:MM:SS ...] jobs/slurm_run.sh DECK_OR_SCENE [ipmpi options, e.g. --set grid.h=0.001]
#
# Submit from the repository root (or set IPMPI_ROOT).  Environment (sbatch --export=ALL,NAME=VALUE,...):
#   DECOMP    grid.decomposition: auto (default) | slab | block | [pz,pr]
#   OUT_DIR   where output, checkpoints and the log go (default: $SLURM_SUBMIT_DIR/runs)
#   TAG       extra word in the file names (e.g. the --set you varied)
#   RESUBMIT  how many times the job may resubmit itself when it stopped before the end (default 0)
#   MARGIN    seconds left for the checkpoint: --walltime = the job's remaining time - MARGIN (default 60)
#   IPMPI     the ipmpi console script (default: $IPMPI_ROOT/.venv/bin/ipmpi)
#   NUMBA_CACHE_DIR  numba's cache; on several nodes put it on a shared file system
# Files: $OUT_DIR/<deck>_n<ranks>_<decomposition>[_<tag>].h5 (+ .xdmf, .chk<step>.h5) and the same stem + .log.
# Resume: if a checkpoint of that stem exists, the run continues from the newest one (--restart), else from
# the output's last snapshot if the output exists but is unfinished; a finished output is left alone.
# 120 s before the limit SLURM sends SIGUSR1 to the ranks (no "B:": srun's tasks get it), they agree on a
# step, write a checkpoint and exit 0; --walltime does the same from inside if the signal is not delivered.
#SBATCH --job-name=ipmpi
#SBATCH --nodes=1
#SBATCH --ntasks=4
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
#SBATCH --signal=USR1@120
#SBATCH --output=ipmpi-%x-%j.out
set -euo pipefail

ROOT="${IPMPI_ROOT:-${SLURM_SUBMIT_DIR:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}}"
# shellcheck source=jobs/lib.sh
source "$ROOT/jobs/lib.sh"

[ $# -ge 1 ] || { echo "usage: sbatch jobs/slurm_run.sh DECK_OR_SCENE [ipmpi options]" >&2; exit 2; }
DECK="$1"; shift
RANKS="${SLURM_NTASKS:-1}"
DECOMP="${DECOMP:-auto}"
OUT_DIR="${OUT_DIR:-${SLURM_SUBMIT_DIR:-$PWD}/runs}"
RESUBMIT="${RESUBMIT:-0}"
MARGIN="${MARGIN:-60}"
mkdir -p "$OUT_DIR"
STEM="$(run_stem "$DECK" "$RANKS" "$DECOMP" "${TAG:-}")"
LOG="$STEM.log"

RESTART="$(restart_args "$STEM")"
if [ "$RESTART" = done ]; then
    echo "== $(date -Is) $STEM.h5 is finished (status done); nothing to do" | tee -a "$LOG"
    exit 0
fi
WALL=()
if [ -n "${SLURM_JOB_ID:-}" ]; then
    left="$(seconds "$(squeue -h -j "$SLURM_JOB_ID" -o %L 2>/dev/null || true)")"
    if [ -n "$left" ] && [ "$left" -gt $((MARGIN + 10)) ]; then
        WALL=(--walltime "$(hms $((left - MARGIN)))")
    fi
fi

{
    echo "== $(date -Is) job ${SLURM_JOB_ID:-local} on ${SLURM_JOB_NODELIST:-$(hostname)}: $RANKS ranks, decomposition $DECOMP"
    echo "== ${RESTART:-fresh start} ${WALL[*]:-}"
} | tee -a "$LOG"

"$IPMPI" warm 2>&1 | tee -a "$LOG"          # compile once, before the ranks start
# shellcheck disable=SC2086  # RESTART is "--restart FILE" or empty
set +e
srun --ntasks="$RANKS" --kill-on-bad-exit=1 "$IPMPI" "$DECK" "$@" --set "grid.decomposition=$DECOMP" \
    --out "$STEM.h5" $RESTART ${WALL[@]+"${WALL[@]}"} 2>&1 | tee -a "$LOG"
rc=$?
set -e
status="$(output_status "$STEM.h5")"
echo "== $(date -Is) exit $rc, output status $status" | tee -a "$LOG"

# a clean stop before the end (time limit, signal) with a new checkpoint: continue in a new job
if [ "$rc" -eq 0 ] && [ "$status" != done ] && [ "$RESUBMIT" -gt 0 ] && [ -n "${SLURM_JOB_ID:-}" ]; then
    chk="$(newest_checkpoint "$STEM")"
    if [ -n "$chk" ] && [ "--restart $chk" != "$RESTART" ]; then
        script="$(scontrol show job -o "$SLURM_JOB_ID" | sed -n 's/.*Command=\([^ ]*\).*/\1/p')"
        limit="$(squeue -h -j "$SLURM_JOB_ID" -o %l)"
        sbatch --dependency="afterany:$SLURM_JOB_ID" --ntasks="$RANKS" --nodes="${SLURM_JOB_NUM_NODES:-1}" \
            --time="$limit" --job-name="${SLURM_JOB_NAME:-ipmpi}" \
            --export="ALL,RESUBMIT=$((RESUBMIT - 1)),DECOMP=$DECOMP,OUT_DIR=$OUT_DIR,TAG=${TAG:-},IPMPI_ROOT=$ROOT" \
            "${script:-$ROOT/jobs/slurm_run.sh}" "$DECK" "$@" 2>&1 | tee -a "$LOG"
    fi
fi
exit "$rc"
