"""Fuzzy sliding-mode control of a 6-DoF Stewart–Gough platform, from Python.

The names of SPEC §14: ``Config``, ``ConfigError``, ``simulate`` → ``Run``, ``experiment``,
``draw``, ``Fis``, ``ik``, ``fk``. Units are SI throughout: m, rad, s, N, kg.
Every Rust computation runs with the GIL released.
"""

from ._stewart import (  # noqa: F401
    Config,
    ConfigError,
    Fis,
    FisError,
    Model,
    Run,
    SimulationError,
    __version__,
    draw,
    fk,
    ik,
    simulate,
    tune,
)
from ._stewart import _experiment

__all__ = [
    "Config",
    "ConfigError",
    "ExperimentResult",
    "Fis",
    "FisError",
    "Model",
    "Run",
    "SimulationError",
    "draw",
    "experiment",
    "fk",
    "ik",
    "simulate",
    "tune",
]


class ExperimentResult(dict):
    """The rows of ``montecarlo.csv`` (or of a plain experiment's ``metrics.csv``).

    A dict of column → float64 ndarray (empty cells are NaN) or list of str, with
    ``summary`` (the text of ``montecarlo.md`` / ``metrics.md``) and ``to_pandas()``.
    """

    summary: str

    def __init__(self, columns, summary):
        super().__init__(columns)
        self.summary = summary

    def __reduce__(self):
        return (ExperimentResult, (dict(self), self.summary))

    def to_pandas(self):
        """The rows as a pandas DataFrame (needs pandas)."""
        try:
            import pandas
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("ExperimentResult.to_pandas needs pandas: pip install pandas") from e
        return pandas.DataFrame(dict(self))


def experiment(config, runs=None, seed=None, threads=None, out=None, duration=None, scenarios=None, controllers=None):
    """Run an experiment file as ``stewart experiment --config F`` does.

    ``config``: the path of an experiment file (``[[scenario]]``, ``[[controllers]]``, an
    optional ``[montecarlo]``). ``runs``/``seed`` override ``[montecarlo]`` (``--runs``,
    ``--seed``); ``threads``: worker threads (default: all cores; results do not depend on
    it); ``out``: also keep the folder ``stewart experiment --out`` writes (figures aside);
    ``duration`` (s), ``scenarios`` and ``controllers`` (lists of names) as ``--duration``,
    ``--scenario`` and ``--controller``.

    Returns an :class:`ExperimentResult`: the columns of ``montecarlo.csv`` (scenario,
    controller, draw, every varied value, every metric, status), or for an experiment
    without ``[montecarlo]`` the per-run rows of ``metrics.csv``, plus ``.summary``.
    """
    columns, summary = _experiment(
        config,
        runs=runs,
        seed=seed,
        threads=threads,
        out=out,
        duration=duration,
        scenarios=scenarios,
        controllers=controllers,
    )
    return ExperimentResult(columns, summary)
