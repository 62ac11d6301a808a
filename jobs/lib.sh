# Shared helpers of the job scripts (sourced, not run).  Needs ROOT (the ipmpi repository) set.
# shellcheck shell=bash

: "${IPMPI:=$ROOT/.venv/bin/ipmpi}"          # the console script (or set IPMPI to your installation's)
: "${PYTHON:=$(dirname "$IPMPI")/python}"    # the Python beside it (has h5py)
export NUMBA_NUM_THREADS="${NUMBA_NUM_THREADS:-1}" OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"

# decomp_tag SPEC: "auto" | "slab" | "block" | "[2,2]" -> a file-name-safe tag (auto, slab, block, 2x2)
decomp_tag() {
    local t="${1//[\[\] ]/}"
    echo "${t//,/x}"
}

# run_stem DECK RANKS DECOMP [TAG]: OUT_DIR/<deck>_n<ranks>_<decomposition>[_<tag>]
run_stem() {
    local name
    name="$(basename "$1")"
    name="${name%.toml}"
    echo "${OUT_DIR}/${name}_n${2}_$(decomp_tag "$3")${4:+_$4}"
}

# newest_checkpoint STEM: the newest complete checkpoint <stem>.chk<9 digits>.h5, or nothing
newest_checkpoint() {
    local f last=""
    for f in "$1".chk[0-9][0-9][0-9][0-9][0-9][0-9][0-9][0-9][0-9].h5; do
        [ -e "$f" ] && last="$f"     # the glob sorts by step (fixed width)
    done
    echo "$last"
}

# output_status FILE: the run status written into the output (running, done, stopped, breakdown), or "none"
output_status() {
    [ -e "$1" ] || { echo none; return; }
    "$PYTHON" -c 'import h5py, sys
try:
    with h5py.File(sys.argv[1], "r") as f:
        print(f.attrs.get("status", "unknown"))
except OSError:
    print("unreadable")' "$1"
}

# restart_args STEM: "--restart FILE" to continue a run (newest checkpoint, else the output's last
# complete snapshot); nothing for a fresh start; "done" if the output is finished.
restart_args() {
    local out="$1.h5" status chk
    status="$(output_status "$out")"
    if [ "$status" = done ]; then
        echo done
        return
    fi
    chk="$(newest_checkpoint "$1")"
    if [ -n "$chk" ]; then
        echo "--restart $chk"
    elif [ "$status" != none ] && [ "$status" != unreadable ]; then
        echo "--restart $out"          # no checkpoint yet: the last complete snapshot
    fi
}

# hms SECONDS -> HH:MM:SS
hms() {
    local s="$1"
    printf '%02d:%02d:%02d\n' $((s / 3600)) $((s % 3600 / 60)) $((s % 60))
}

# seconds SLURM_TIME ("[D-]HH:MM:SS", "MM:SS", "MM") -> seconds; nothing for UNLIMITED / INVALID
seconds() {
    local t="$1" d=0 h=0 m=0 s=0
    case "$t" in ''|UNLIMITED|INVALID|NOT_SET) return ;; esac
    if [[ "$t" == *-* ]]; then d="${t%%-*}"; t="${t#*-}"; fi
    IFS=: read -r -a p <<< "$t"
    case "${#p[@]}" in
        1) m="${p[0]}" ;;
        2) m="${p[0]}"; s="${p[1]}" ;;
        3) h="${p[0]}"; m="${p[1]}"; s="${p[2]}" ;;
    esac
    echo $(( 10#$d * 86400 + 10#$h * 3600 + 10#$m * 60 + 10#$s ))
}


# A strong or weak scaling series inside one SLURM allocation (slurm_strong.sh, slurm_weak.sh):
#   scaling_series STUDY DEFAULT_PARTICLES
scaling_series() {
    local study="$1" nt="${SLURM_NTASKS:-2}" n=1
    if [ -z "${RANKS:-}" ]; then
        RANKS=""
        while [ "$n" -le "$nt" ]; do RANKS="$RANKS $n"; n=$((n * 2)); done
    fi
    PARTICLES="${PARTICLES:-$2}"
    DECOMP="${DECOMP:-auto}"
    OUT_DIR="${OUT_DIR:-${SLURM_SUBMIT_DIR:-$PWD}/scaling_runs/${study}_${DECOMP}_${PARTICLES}_j${SLURM_JOB_ID:-local}}"
    "$IPMPI" warm                                  # compile once, before any rank starts
    # shellcheck disable=SC2086  # RANKS is a list
    "$PYTHON" "$ROOT/scaling/$study.py" --launcher "${LAUNCHER:-srun --cpu-bind=cores --exclusive}" \
        --ranks $RANKS --particles "$PARTICLES" --steps "${STEPS:-100}" --decomposition "$DECOMP" \
        --repeat "${REPEAT:-1}" --cores "$nt" --out-dir "$OUT_DIR"
}
