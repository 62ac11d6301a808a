"""Studies that run scaling/verify.py --quick once per setting and tabulate the settings side by side
(scaling/sensor_shocks.py, scaling/defaults_table.py): one verify.py run per column, its rows read back, the
table written."""
import csv
import subprocess
import sys
from pathlib import Path

VERIFY = Path(__file__).resolve().parents[1] / "verify.py"


def run_column(outdir, args, check=True):
    """verify.py --quick --no-peers into `outdir` with `args`; only its CSVs are kept (the study's table is the
    summary).  check=False: a breakdown of a run is a result, not a failure of the study."""
    subprocess.run([sys.executable, str(VERIFY), "--quick", "--no-peers", "--outdir", str(outdir), *args],
                   check=check)
    for stray in Path(outdir).glob("*.png"):
        stray.unlink()
    (Path(outdir) / "summary.md").unlink(missing_ok=True)


def rows_of(path, ranks="1"):
    """The rows of one case's CSV on `ranks` ranks, in the file's order (by size); [] if there is no file."""
    if not Path(path).exists():
        return []
    with open(path) as fh:
        return [r for r in csv.DictReader(fh) if r["ranks"] == ranks]


def write_table(path, lines):
    Path(path).write_text("\n".join(lines) + "\n")
    print(Path(path).read_text())
