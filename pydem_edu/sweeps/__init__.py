"""Parameter studies: a sweep file -> many runs on a local pool or a Dask cluster, one SQLite index.

``spec`` reads and validates a sweep file; ``index`` is the SQLite record of every run and of the
claims by which coordinators on one sweep directory share its runs; ``runner`` executes the
missing runs (``pydem-edu sweep``); ``processes`` ties local pool workers to their coordinator;
``report`` tabulates and plots any metric against any swept parameter (``pydem-edu sweep-report``).
"""

from pydem_edu.sweeps.report import sweep_report
from pydem_edu.sweeps.runner import run_sweep
from pydem_edu.sweeps.spec import SweepSpec, load_sweep

__all__ = ["SweepSpec", "load_sweep", "run_sweep", "sweep_report"]
