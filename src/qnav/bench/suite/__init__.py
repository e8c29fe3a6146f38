"""Benchmark suites: maps x training regimes x planners x seeds, described in TOML, run resumably.

The format of a suite file, the job keys and the files a run writes are described in
``docs/suites.md``. The package is split by job:

- :mod:`~qnav.bench.suite.schema`: :class:`Suite`, :class:`Regime`, :class:`MapSpec`,
  :func:`parse_suite`, :func:`load_suite` (the file's schema and its validation);
- :mod:`~qnav.bench.suite.rows`: :class:`Row`, the one schema of a result row, and its CSV;
- :mod:`~qnav.bench.suite.store`: job keys, job files, resuming, collecting results;
- :mod:`~qnav.bench.suite.job`: running one job (train, evaluate, rows);
- :mod:`~qnav.bench.suite.backends`: serial, a local process pool, Ray;
- :mod:`~qnav.bench.suite.run`: :func:`run_suite`, which ties them together.

The figures of a run are drawn above this floor, by :func:`qnav.report.suite.draw_suite_figures`.
"""

from qnav.bench.suite.backends import BACKENDS, error_record, run_jobs
from qnav.bench.suite.job import job_map, job_pairs, run_job
from qnav.bench.suite.rows import DYNAMIC_FIELDS, ROW_FIELDS, MovingColumns, Row, csv_text, read_rows
from qnav.bench.suite.run import SuiteRun, run_suite
from qnav.bench.suite.schema import SHIPPED, MapSpec, Regime, Suite, load_suite, parse_size, parse_suite
from qnav.bench.suite.store import collect_rows, job_key, load_records, suite_keys

__all__ = [
    "BACKENDS",
    "DYNAMIC_FIELDS",
    "ROW_FIELDS",
    "SHIPPED",
    "MapSpec",
    "MovingColumns",
    "Regime",
    "Row",
    "Suite",
    "SuiteRun",
    "collect_rows",
    "csv_text",
    "error_record",
    "job_key",
    "job_map",
    "job_pairs",
    "load_records",
    "load_suite",
    "parse_size",
    "parse_suite",
    "read_rows",
    "run_job",
    "run_jobs",
    "run_suite",
    "suite_keys",
]
