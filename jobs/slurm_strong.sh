#!/bin/bash
# Strong-scaling series as ONE SLURM job: the driver runs every rank count inside this allocation with
# `srun -n N` (so all points share the same nodes and the same queue wait).
#
#   sbatch --nodes=2 --ntasks=64 --time=02:00:00 jobs/slurm_strong.sh
#
# Submit from the repository root (or set IPMPI_ROOT).  Environment (sbatch --export=ALL,NAME=VALUE):
#   RANKS      rank counts (default: 1 2 4 ... up to SLURM_NTASKS)
#   PARTICLES  global particles (default 4000000)     STEPS  steps per run (default 100)
#   DECOMP     slab | block | auto (default auto)     REPEAT runs per point, the fastest kept (default 1)
#   LAUNCHER   default "srun --cpu-bind=cores --exclusive" (any command taking -n N)
#   OUT_DIR    default $SLURM_SUBMIT_DIR/scaling_runs/strong_<decomp>_<particles>_j<jobid>
# Writes strong.csv / .md / .json, strong_scaling.png, strong_stages.png and logs/ into OUT_DIR.
#SBATCH --job-name=ipmpi-strong
#SBATCH --nodes=1
#SBATCH --ntasks=32
#SBATCH --cpus-per-task=1
#SBATCH --time=01:00:00
#SBATCH --output=ipmpi-strong-%j.out
set -euo pipefail
ROOT="${IPMPI_ROOT:-${SLURM_SUBMIT_DIR:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}}"
# shellcheck source=jobs/lib.sh
source "$ROOT/jobs/lib.sh"

scaling_series strong 4000000
