#!/bin/bash
# One ipmpi run on a plain mpirun machine (workstation, a node without a scheduler), with the same
# checkpoint / resume workflow as jobs/slurm_run.sh.
#
#   jobs/mpirun_run.sh [-n RANKS] [-d DECOMP] [-w HH:MM:SS] [-o OUT_DIR] [-t TAG] [-r RETRIES] DECK_OR_SCENE [ipmpi options]
#
#   -n  ranks (default 2)             -d  grid.decomposition: auto | slab | block | [pz,pr] (default auto)
#   -w  --walltime for this run: stop cleanly, checkpoint, exit 0 before it (default: none)
#   -o  output directory (default ./runs)   -t  extra word in the file names
#   -r  after a clean stop before the end, or a crash, continue from the newest checkpoint up to RETRIES times
# Environment: MPIRUN (default mpirun), MPIRUN_ARGS (e.g. "--oversubscribe" or a hostfile), IPMPI (the console
# script; default: the repository's .venv/bin/ipmpi), NUMBA_NUM_THREADS / OMP_NUM_THREADS (default 1).
# Files: OUT_DIR/<deck>_n<ranks>_<decomposition>[_<tag>].h5 (+ .xdmf, .chk<step>.h5) and the same stem + .log.
# Started again with the same arguments, it resumes from the newest checkpoint (or the unfinished output's last
# snapshot) and leaves a finished output alone.  SIGTERM / SIGINT / SIGUSR1 to this script are forwarded to
# mpirun as SIGUSR1, which Open MPI passes on to the ranks: they checkpoint and exit 0 (mpirun itself exits 1
# on SIGTERM, hence the translation).
set -uo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=jobs/lib.sh
source "$ROOT/jobs/lib.sh"

RANKS=2 DECOMP=auto WALLTIME="" OUT_DIR="$PWD/runs" TAG="" RETRIES=0
while getopts "n:d:w:o:t:r:h" opt; do
    case "$opt" in
        n) RANKS="$OPTARG" ;; d) DECOMP="$OPTARG" ;; w) WALLTIME="$OPTARG" ;;
        o) OUT_DIR="$OPTARG" ;; t) TAG="$OPTARG" ;; r) RETRIES="$OPTARG" ;;
        *) sed -n '2,20p' "$0"; exit 2 ;;
    esac
done
shift $((OPTIND - 1))
[ $# -ge 1 ] || { echo "usage: jobs/mpirun_run.sh [options] DECK_OR_SCENE [ipmpi options]" >&2; exit 2; }
DECK="$1"; shift
mkdir -p "$OUT_DIR"
OUT_DIR="$(cd "$OUT_DIR" && pwd)"
STEM="$(run_stem "$DECK" "$RANKS" "$DECOMP" "$TAG")"
LOG="$STEM.log"
MPIRUN="${MPIRUN:-mpirun}"

stop=0
pid=""
forward() { stop=1; [ -n "$pid" ] && kill -USR1 "$pid" 2>/dev/null; }
trap forward TERM INT USR1

"$IPMPI" warm 2>&1 | tee -a "$LOG"          # compile once, before the ranks start
attempt=0
while :; do
    RESTART="$(restart_args "$STEM")"
    if [ "$RESTART" = done ]; then
        echo "== $(date -Is) $STEM.h5 is finished (status done); nothing to do" | tee -a "$LOG"
        exit 0
    fi
    WALL=()
    [ -n "$WALLTIME" ] && WALL=(--walltime "$WALLTIME")
    echo "== $(date -Is) $RANKS ranks, decomposition $DECOMP: ${RESTART:-fresh start} ${WALL[*]:-}" | tee -a "$LOG"
    # shellcheck disable=SC2086  # MPIRUN_ARGS and RESTART split into words on purpose
    $MPIRUN ${MPIRUN_ARGS:-} -n "$RANKS" "$IPMPI" "$DECK" "$@" --set "grid.decomposition=$DECOMP" \
        --out "$STEM.h5" $RESTART ${WALL[@]+"${WALL[@]}"} > >(tee -a "$LOG") 2>&1 &
    pid=$!
    wait "$pid"; rc=$?
    while kill -0 "$pid" 2>/dev/null; do wait "$pid"; rc=$?; done   # wait again after a forwarded signal
    pid=""
    status="$(output_status "$STEM.h5")"
    echo "== $(date -Is) exit $rc, output status $status" | tee -a "$LOG"
    [ "$status" = done ] && exit 0
    if [ "$rc" -eq 2 ] || [ "$rc" -eq 3 ] || [ "$stop" -eq 1 ] || [ "$attempt" -ge "$RETRIES" ]; then
        exit "$rc"
    fi
    chk="$(newest_checkpoint "$STEM")"
    if [ "$rc" -eq 0 ] && { [ -z "$chk" ] || [ "--restart $chk" = "$RESTART" ]; }; then
        echo "== stopped without a new checkpoint (run.max_steps?); not continuing" | tee -a "$LOG"
        exit 0
    fi
    attempt=$((attempt + 1))
    echo "== continuing (attempt $attempt of $RETRIES)" | tee -a "$LOG"
done
