"""Type stubs of `stewart` (SPEC §14). Units: m, rad, s, N, kg throughout."""

import os
from typing import Any, Dict, List, Mapping, Optional, Protocol, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt

__version__: str

PathLike = Union[str, "os.PathLike[str]"]
Array = npt.NDArray[np.float64]

class ConfigError(ValueError):
    """A config is invalid; ``str(e)`` is the command line's ``key.path: message``."""

class FisError(ValueError):
    """A fuzzy system (.fis text) is invalid or cannot be evaluated."""

class SimulationError(RuntimeError):
    """A run could not be set up or written (a failure inside a run is ``Run.reason``)."""

class Config:
    """A validated run config (SPEC §8). Pickles as its TOML text and ``base_dir``."""

    @staticmethod
    def load(path: PathLike) -> Config:
        """Read and validate a config file; relative ``.fis`` paths resolve against its folder."""
    @staticmethod
    def from_toml(text: str, base_dir: Optional[PathLike] = None) -> Config:
        """Parse and validate config text; relative paths resolve against ``base_dir`` (default ``.``)."""
    def with_values(self, values: Mapping[str, float]) -> Config:
        """A new config with numbers replaced by Monte Carlo key path, e.g.
        ``{"plant.mass": 1.2, "plant.inertia[2]": 0.0045, "disturbance[*].amplitude": 0.05}``
        (absolute values in the key's unit). Raises ConfigError."""
    def to_toml(self) -> str:
        """The config as TOML text."""
    @property
    def base_dir(self) -> str: ...
    @property
    def duration(self) -> float:
        """Run length, s."""
    @property
    def dt(self) -> float:
        """Control period, s."""
    @property
    def steps(self) -> int:
        """Control steps of a run."""

class Controller(Protocol):
    """What ``simulate(controller=...)`` calls every control step (any object with compute).

    ``compute(t, q, qd, q_ref, qd_ref, qdd_ref)``: t in s, the others float64 arrays of 6
    (q = [x, y, z (m), phi, theta, psi (rad)], rates per s); returns 6 leg forces (N), or
    ``(forces, diagnostic_values)`` when ``diagnostics`` (≤ 18 column names) is declared.
    Optional ``reset()`` is called once before the run.
    """

    def compute(
        self, t: float, q: Array, qd: Array, q_ref: Array, qd_ref: Array, qdd_ref: Array
    ) -> Union[Sequence[float], Array, Tuple[Union[Sequence[float], Array], Sequence[float]]]: ...

class Run:
    """The result of ``simulate``. Pickles as its arrays."""

    @property
    def log(self) -> Dict[str, Array]:
        """Column (SPEC §5 names, as in trajectory.csv) → 1-D float64 array, one value per kept row."""
    @property
    def columns(self) -> List[str]:
        """The log's column names in trajectory.csv order."""
    def log_array(self) -> Array:
        """The log as one (rows, columns) float64 array."""
    @property
    def metrics(self) -> Dict[str, Any]:
        """The metrics.csv columns after scenario/controller (SI units; None for an empty cell)."""
    @property
    def complete(self) -> bool:
        """True when every step ran."""
    @property
    def reason(self) -> Optional[str]:
        """Why the run stopped early (``controller failed at t = … s: …``), or None."""
    @property
    def status(self) -> str:
        """``"complete"`` or ``"failed: <reason>"``."""
    @property
    def steps(self) -> int:
        """Steps the config asked for."""
    @property
    def steps_taken(self) -> int:
        """Steps that ran."""
    @property
    def config(self) -> Config: ...
    def to_pandas(self) -> Any:
        """The log as a pandas DataFrame (ImportError without pandas)."""
    def save(self, dir: PathLike, name: str = "controller") -> None:
        """Write the folder ``stewart simulate --out dir`` writes (trajectory.csv and
        metrics.csv byte-identical; metrics.md, config.toml, PARTIAL if failed; no figures)."""

def simulate(
    config: Union[Config, PathLike],
    duration: Optional[float] = None,
    controller: Optional[Controller] = None,
    *,
    log: bool = True,
) -> Run:
    """Run a config in process with the GIL released (``duration`` in s overrides
    ``[simulation] duration``). ``controller`` replaces ``[controller]``; the sensor and
    estimator of the config still apply and its forces are clamped to the force limit. An
    exception raised by the controller propagates as raised (traceback kept) with the failed
    run as its attribute ``run``; so does a KeyboardInterrupt (Ctrl-C, checked every 2048
    steps). ``log=False`` keeps no rows (metrics and status only; such a
    run cannot be saved)."""

class ExperimentResult(Dict[str, Union[Array, List[str]]]):
    """The columns of montecarlo.csv (or metrics.csv), with ``summary`` (montecarlo.md / metrics.md)."""

    summary: str
    def to_pandas(self) -> Any: ...

def experiment(
    config: PathLike,
    runs: Optional[int] = None,
    seed: Optional[int] = None,
    threads: Optional[int] = None,
    out: Optional[PathLike] = None,
    duration: Optional[float] = None,
    scenarios: Optional[Sequence[str]] = None,
    controllers: Optional[Sequence[str]] = None,
) -> ExperimentResult:
    """Run an experiment file as ``stewart experiment`` does (GIL released, rayon-parallel)."""

def draw(config: PathLike, i: int, scenario: Optional[str] = None, controller: Optional[str] = None) -> Config:
    """The run config of Monte Carlo draw ``i`` (what ``stewart simulate`` repeats it with)."""

class Fis:
    """A fuzzy inference system (MATLAB .fis semantics). Pickles as its .fis text."""

    @staticmethod
    def read(path: PathLike) -> Fis: ...
    @staticmethod
    def from_fis(text: str) -> Fis: ...
    @staticmethod
    def paper(name: str) -> Fis:
        """``"alpha"`` (α ∈ [1, 9], Table 2) or ``"gamma"`` (Γ ∈ [10, 90], Table 1)."""
    def write(self, path: PathLike) -> None: ...
    def to_fis(self) -> str: ...
    @property
    def name(self) -> str: ...
    @property
    def inputs(self) -> List[str]: ...
    @property
    def outputs(self) -> List[str]: ...
    def evaluate(self, x: npt.ArrayLike) -> Array:
        """x float64 (n, k) → (n, m), or (k,) → (m,); GIL released, parallel above 4096 rows;
        equal bit for bit to ``stewart fis eval``."""

class Model:
    """The rigid-body model of a config's [plant] (SPEC §2), for controllers in Python."""

    def __init__(self, config: Config) -> None: ...
    def terms(self, q: npt.ArrayLike, qd: npt.ArrayLike) -> Dict[str, Array]:
        """``mass`` (6×6), ``coriolis`` (C q̇, 6), ``gravity`` (6), ``jacobian`` (6×6) at (q, q̇)."""
    def leg_forces(self, q: npt.ArrayLike, qd: npt.ArrayLike, qdd: npt.ArrayLike) -> Array:
        """τ = J⁻ᵀ(M q̈ + C q̇ + G), N, solved as the built-in sliding mode controller solves it."""
    @property
    def force_limit(self) -> float:
        """|τᵢ| limit, N."""

def ik(
    pose: npt.ArrayLike,
    config: Union[Config, PathLike, None] = None,
    stroke_min: float = 0.15,
    stroke_max: float = 0.45,
) -> Dict[str, Any]:
    """``stewart ik --json`` on a pose (6,) or batch (n, 6): ``legs`` (m), ``condition``,
    ``stroke`` {ok, min, max, within}."""

def fk(
    legs: npt.ArrayLike,
    guess: Optional[npt.ArrayLike] = None,
    config: Union[Config, PathLike, None] = None,
    tolerance: Optional[float] = None,
    max_iterations: Optional[int] = None,
    info: bool = False,
) -> Any:
    """Pose (6,) or (n, 6) with leg lengths ``legs`` (m) by Newton–Raphson from ``guess``
    (default [0, 0, 0.25, 0, 0, 0]); ``info=True``: the dict of ``stewart fk --json``."""

def tune(
    config: Optional[PathLike] = None,
    out: Optional[PathLike] = None,
    *,
    controller: Optional[str] = None,
    system: Optional[str] = None,
    scenario: str = "first",
    start: str = "config",
    ranges: bool = False,
    montecarlo: Optional[int] = None,
    statistic: Optional[str] = None,
    failure_cost: Optional[float] = None,
    max_evaluations: Optional[int] = None,
    max_time: Optional[float] = None,
    duration: Optional[float] = None,
    w_du: Optional[float] = None,
    polling: str = "opportunistic",
    early_abort: bool = True,
) -> Dict[str, Any]:
    """``stewart tune`` with the same options (``system``: alpha|gamma|both; ``scenario``: a
    name, first or all; ``start``: config|paper|all-m|all-vb; ``statistic``: mean|p95|max with
    ``montecarlo=N`` draws; ``max_time`` in s). Returns start_cost, best_cost (J),
    evaluations, iterations, seconds, stop, scenarios, per_scenario, alpha/gamma (tuned Fis
    or None), tables, and with ``out`` the files written (as the CLI's, without figures)."""
