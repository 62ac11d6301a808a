#!/bin/bash
# Strong and weak scaling series (and the communication model) on a plain mpirun machine, one command.
#
#   jobs/mpirun_scaling.sh                         # ranks 1 2, results into scaling/results/scaling/
#   RANKS="1 2 4 8" OUT_DIR=my_study jobs/mpirun_scaling.sh
#
# Environment:
#   RANKS             rank counts (default "1 2"); more than the cores here are marked oversubscribed
#   STRONG_PARTICLES  global particles of the strong series (default 200000)
#   WEAK_PARTICLES    particles per rank of the weak series (default 100000)
#   STEPS             steps per run (default 100)      DECOMP  slab | block | auto (default auto)
#   REPEAT            runs per point, the least disturbed kept (default 1)
#   LAUNCHER          "mpirun" (default; adds --oversubscribe) or a command taking -n N, e.g. "mpirun -hostfile h"
#   OUT_DIR           default: the repository's scaling/results/scaling
#   COMM_MODEL        1 (default) also measures and projects the halo / migration bytes (scaling/comm_model.py)
#   COMM_SIZES        grids of the communication model (default "64x64 128x128 128x256")
#   STUDIES           which series (default "strong weak")
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=jobs/lib.sh
source "$ROOT/jobs/lib.sh"

RANKS="${RANKS:-1 2}"
STEPS="${STEPS:-100}"
DECOMP="${DECOMP:-auto}"
LAUNCHER="${LAUNCHER:-mpirun}"
OUT_DIR="${OUT_DIR:-$ROOT/scaling/results/scaling}"
mkdir -p "$OUT_DIR"

"$IPMPI" warm                                  # compile once, before any rank starts
for study in ${STUDIES:-strong weak}; do
    if [ "$study" = strong ]; then n="${STRONG_PARTICLES:-200000}"; else n="${WEAK_PARTICLES:-100000}"; fi
    # shellcheck disable=SC2086  # RANKS is a list
    "$PYTHON" "$ROOT/scaling/$study.py" --launcher "$LAUNCHER" --ranks $RANKS --particles "$n" \
        --steps "$STEPS" --decomposition "$DECOMP" --repeat "${REPEAT:-1}" --out-dir "$OUT_DIR"
done
if [ "${COMM_MODEL:-1}" = 1 ]; then
    # shellcheck disable=SC2086  # COMM_SIZES is a list
    "$PYTHON" "$ROOT/scaling/comm_model.py" --launcher "$LAUNCHER" --sizes ${COMM_SIZES:-64x64 128x128 128x256} \
        --out-dir "$OUT_DIR"
fi
echo "== scaling results in $OUT_DIR" >&2
