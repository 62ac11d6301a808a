"""Batch-job scripts and the scaling workflow (issue 4, items 3 and 4): syntax of every script in jobs/,
a local dry run of the scaling workflow with mpirun at tiny sizes, and the mpirun job script end to end
(fresh run, resume from a checkpoint, a signal forwarded to the ranks, a finished run left alone).
No timing is asserted."""
import csv
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import pytest

from conftest import MPI_ENV, ROOT

JOBS = ROOT / "jobs"
SCRIPTS = sorted(JOBS.glob("*.sh"))


def _env(**extra):
    env = dict(os.environ, **MPI_ENV)
    env.update(IPMPI=str(Path(sys.executable).parent / "ipmpi"), PYTHON=sys.executable)
    env.update({k: str(v) for k, v in extra.items()})
    return env


def test_there_are_job_scripts():
    names = {p.name for p in SCRIPTS}
    assert {"slurm_run.sh", "slurm_strong.sh", "slurm_weak.sh", "mpirun_run.sh", "mpirun_scaling.sh"} <= names


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_bash_syntax(script):
    proc = subprocess.run(["bash", "-n", str(script)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr


@pytest.mark.parametrize("script", [p for p in SCRIPTS if p.name.startswith("slurm_")], ids=lambda p: p.name)
def test_slurm_scripts_have_the_directives(script):
    text = script.read_text()
    assert "#SBATCH --ntasks" in text and "#SBATCH --time" in text
    if "scaling_series" in text:           # the series scripts share their body in lib.sh
        lib = (JOBS / "lib.sh").read_text()
        text += lib[lib.index("scaling_series() {"):]
    assert "ipmpi\" warm" in text.replace("$IPMPI", "ipmpi")
    if script.name == "slurm_run.sh":
        assert "#SBATCH --signal=USR1@120" in text and "srun" in text and "--walltime" in text


def _slurm_lib(cmd):
    """Run a snippet with jobs/lib.sh sourced."""
    return subprocess.run(["bash", "-c", f"ROOT={ROOT}; source {JOBS}/lib.sh; {cmd}"], capture_output=True,
                          text=True, env=_env()).stdout.strip()


def test_lib_helpers(tmp_path):
    assert _slurm_lib("seconds 1-02:03:04") == str(86400 + 2 * 3600 + 3 * 60 + 4)
    assert _slurm_lib("seconds 59:30") == "3570"
    assert _slurm_lib("seconds UNLIMITED") == ""
    assert _slurm_lib("hms 3725") == "01:02:05"
    assert _slurm_lib("decomp_tag '[2, 2]'") == "2x2"
    assert _slurm_lib(f"OUT_DIR={tmp_path}; run_stem decks/sod.toml 4 block big") == f"{tmp_path}/sod_n4_block_big"
    for step in (5, 40, 120):
        (tmp_path / f"x.chk{step:09d}.h5").write_text("")
    assert _slurm_lib(f"newest_checkpoint {tmp_path}/x") == f"{tmp_path}/x.chk000000120.h5"
    assert _slurm_lib(f"restart_args {tmp_path}/none") == ""


def _read_csv(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


def test_scaling_workflow_dry_run(tmp_path, warm_cache):
    """jobs/mpirun_scaling.sh at tiny sizes: both drivers and the communication model, end to end."""
    out = tmp_path / "study"
    proc = subprocess.run([str(JOBS / "mpirun_scaling.sh")], capture_output=True, text=True, timeout=600,
                          env=_env(RANKS="1 2", STRONG_PARTICLES=900, WEAK_PARTICLES=600, STEPS=4,
                                   OUT_DIR=out, COMM_SIZES="24x24"))
    assert proc.returncode == 0, proc.stderr[-3000:]
    for study in ("strong", "weak"):
        rows = _read_csv(out / f"{study}.csv")
        assert [int(r["ranks"]) for r in rows] == [1, 2]
        for col in ("time_per_step_s", "speedup", "efficiency", "halo_bytes_per_rank_step", "oversubscribed",
                    "stage_p2g_s", "stage_halo_s", "stage_migration_s"):
            assert col in rows[0], col
        for r in rows:
            assert math.isfinite(float(r["efficiency"])) and float(r["efficiency"]) > 0
        assert float(rows[0]["halo_bytes_per_rank_step"]) == 0 and float(rows[1]["halo_bytes_per_rank_step"]) > 0
        for png in (f"{study}_scaling.png", f"{study}_stages.png"):
            assert (out / png).stat().st_size > 1000
        assert "noisy" in (out / f"{study}.md").read_text()
    proj = _read_csv(out / "comm_projection.csv")
    assert {int(r["ranks"]) for r in proj} == {64, 256, 1024} and {r["split"] for r in proj} == {"slab", "block"}
    assert "PROJECTION" in (out / "comm_model.md").read_text()
    measured = _read_csv(out / "comm_measured.csv")
    assert {r["split"] for r in measured} == {"slab", "block"}


@pytest.mark.parametrize("study", ["strong", "weak"])
def test_slurm_series_scripts_run_with_mpirun_as_the_launcher(tmp_path, warm_cache, study):
    """The SLURM series scripts outside SLURM, with mpirun standing in for srun."""
    out = tmp_path / study
    proc = subprocess.run(["bash", str(JOBS / f"slurm_{study}.sh")], capture_output=True, text=True, timeout=600,
                          env=_env(LAUNCHER="mpirun --oversubscribe", RANKS="1 2", PARTICLES=900, STEPS=4,
                                   SLURM_NTASKS=2, OUT_DIR=out))
    assert proc.returncode == 0, proc.stderr[-3000:]
    rows = _read_csv(out / f"{study}.csv")
    assert [int(r["ranks"]) for r in rows] == [1, 2]
    assert all(math.isfinite(float(r["efficiency"])) for r in rows)


def test_oversubscribed_runs_are_marked(tmp_path, warm_cache):
    """A driver run with more ranks than --cores says so in the table."""
    proc = subprocess.run([sys.executable, str(ROOT / "scaling" / "strong.py"), "--ranks", "1", "2", "--cores", "1",
                           "--particles", "900", "--steps", "3", "--out-dir", str(tmp_path)],
                          capture_output=True, text=True, timeout=300, env=_env())
    assert proc.returncode == 0, proc.stderr[-3000:]
    rows = _read_csv(tmp_path / "strong.csv")
    assert [r["oversubscribed"] for r in rows] == ["False", "True"]
    assert "oversubscribed" in (tmp_path / "strong.md").read_text()


def _status(path):
    with h5py.File(path, "r") as f:
        return str(f.attrs["status"]), int(f["ledger"]["step"][-1])


def test_mpirun_job_script_runs_and_resumes(tmp_path, warm_cache):
    """Fresh run (stopped by run.max_steps, checkpoints on the way), then the same command resumes from the
    newest checkpoint and finishes, then a third call leaves the finished output alone."""
    script = str(JOBS / "mpirun_run.sh")
    base = ["-n", "2", "-d", "slab", "-o", str(tmp_path), "sod", "--set", "grid.h=0.02",
            "--set", "run.checkpoint_every_steps=4", "--quiet"]
    stem = tmp_path / "sod_n2_slab"
    p1 = subprocess.run([script] + base + ["--set", "run.max_steps=8"], capture_output=True, text=True,
                        timeout=300, env=_env())
    assert p1.returncode == 0, p1.stderr[-3000:]
    assert _status(f"{stem}.h5") == ("stopped", 8)
    assert (tmp_path / "sod_n2_slab.chk000000008.h5").exists()
    p2 = subprocess.run([script] + base, capture_output=True, text=True, timeout=300, env=_env())
    assert p2.returncode == 0, p2.stderr[-3000:]
    assert "restarted from checkpoint" in p2.stdout + p2.stderr
    assert _status(f"{stem}.h5")[0] == "done"
    log = Path(f"{stem}.log").read_text()
    assert "fresh start" in log and "--restart" in log
    p3 = subprocess.run([script] + base, capture_output=True, text=True, timeout=300, env=_env())
    assert p3.returncode == 0 and "nothing to do" in p3.stdout + p3.stderr


def test_mpirun_job_script_forwards_a_signal(tmp_path, warm_cache):
    """SIGTERM to the job script reaches the ranks as SIGUSR1: checkpoint, exit 0; a rerun resumes from it."""
    script = str(JOBS / "mpirun_run.sh")
    base = ["-n", "2", "-o", str(tmp_path), "sedov_cylindrical", "--set", "grid.h=0.005", "--quiet"]
    out = tmp_path / "sedov_cylindrical_n2_auto.h5"
    proc = subprocess.Popen([script] + base, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            env=_env())
    deadline = time.time() + 120
    while not out.exists() and time.time() < deadline:     # the first snapshot: the ranks are in the loop
        time.sleep(0.2)
    time.sleep(1.0)
    proc.send_signal(signal.SIGTERM)
    text, _ = proc.communicate(timeout=120)
    assert proc.returncode == 0, text[-3000:]
    assert "resume with:" in text
    chk = sorted(tmp_path.glob("sedov_cylindrical_n2_auto.chk*.h5"))
    assert chk, text[-3000:]
    step = int(chk[-1].name[-12:-3])
    p2 = subprocess.run([script] + base + ["--set", f"run.max_steps={step + 3}"], capture_output=True, text=True,
                        timeout=300, env=_env())
    assert p2.returncode == 0, p2.stderr[-3000:]
    assert "restarted from checkpoint" in p2.stdout + p2.stderr
    assert _status(out) == ("stopped", step + 3)


FAKE_SLURM = {
    # srun --ntasks=N [options] CMD...: run CMD on N ranks with mpirun
    "srun": '#!/bin/bash\nn=1\nwhile [ $# -gt 0 ]; do case "$1" in --ntasks=*) n="${1#*=}" ;; -n) n="$2"; shift ;;'
            ' --*) ;; *) break ;; esac; shift; done\nexec mpirun --oversubscribe -n "$n" "$@"\n',
    "squeue": '#!/bin/bash\necho 10:00\n',
    "scontrol": '#!/bin/bash\necho "JobId=7 JobName=ipmpi Command=$IPMPI_ROOT/jobs/slurm_run.sh WorkDir=/tmp"\n',
    "sbatch": '#!/bin/bash\necho "$@" >> "$SBATCH_LOG"\necho "Submitted batch job 8"\n',
}


def test_slurm_job_script_with_stand_in_slurm_commands(tmp_path, warm_cache):
    """jobs/slurm_run.sh with stand-ins for srun (-> mpirun), squeue, scontrol and sbatch: the walltime comes
    from the job's remaining time, a clean stop with a new checkpoint resubmits, the next job resumes."""
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for name, text in FAKE_SLURM.items():
        (bin_dir / name).write_text(text)
        (bin_dir / name).chmod(0o755)
    sub = tmp_path / "submit"
    sub.mkdir()
    env = _env(PATH=f"{bin_dir}:{os.environ['PATH']}", SLURM_JOB_ID=7, SLURM_NTASKS=2, SLURM_SUBMIT_DIR=sub,
               IPMPI_ROOT=ROOT, SBATCH_LOG=tmp_path / "sbatch.log", RESUBMIT=1, DECOMP="slab")
    args = [str(JOBS / "slurm_run.sh"), "sod", "--set", "grid.h=0.02", "--set", "run.checkpoint_every_steps=4",
            "--quiet"]
    p1 = subprocess.run(args + ["--set", "run.max_steps=8"], capture_output=True, text=True, timeout=300, env=env,
                        cwd=sub)
    assert p1.returncode == 0, p1.stderr[-3000:] + p1.stdout[-3000:]
    log = (sub / "runs" / "sod_n2_slab.log").read_text()
    assert "--walltime 00:09:00" in log           # 10:00 left - 60 s margin
    submitted = (tmp_path / "sbatch.log").read_text()
    assert "--dependency=afterany:7" in submitted and "RESUBMIT=0" in submitted and "slurm_run.sh sod" in submitted
    env["RESUBMIT"] = "0"
    p2 = subprocess.run(args, capture_output=True, text=True, timeout=300, env=env, cwd=sub)
    assert p2.returncode == 0, p2.stderr[-3000:]
    assert "restarted from checkpoint" in p2.stdout
    assert _status(sub / "runs" / "sod_n2_slab.h5")[0] == "done"
