"""The parts of the verification driver scaling/verify.py (its command line, and verify() and resummarize(),
which tie these parts together; its docstring defines every case and measure):

- cases.py: the Case table (decks, sizes, measures) and the deck overrides that set a resolution,
- measures.py: the measure_* functions, one per kind of case, and the Woodward-Colella reference profile,
- runs.py: running one case at one size and rank count, and collecting its row; the reference run,
- tables.py: the rows as CSV and markdown tables, the convergence order, the stability criterion,
- pictures.py: the work-precision pictures and the peers' curves in them,
- report.py: summary.md: the targets of issue 3, their verdicts and the notes on what limits them.

The paths every part shares are here.
"""
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CASES_DIR = ROOT / "scaling" / "cases"
RESULTS = ROOT / "scaling" / "results" / "verification"
WC_REFERENCE = CASES_DIR / "woodward_colella_reference.csv"
