"""The micro-robot's co-simulation master (Rust) from Python.

Runs an SSP system (an ``.ssp`` archive, or a scenario folder plus a folder of FMUs) with the
same master, the same checks and the same error messages as ``cargo microrobot run``, and
returns the recorded signals as NumPy arrays::

    import microrobot
    r = microrobot.run("fig10_closed_loop", parameters={"Platform.M": 0.15})
    r["Platform.x"]          # numpy array, one value per output point
    r.summary()              # max |e_x|, e_x at the end, max |theta|, hop fraction
    r.to_pandas()            # DataFrame (needs pandas)

Nothing is printed and no file is written; the GIL is released while the FMUs are loaded,
initialized and stepped, so runs in several threads of one process proceed in parallel.
Errors are exceptions: :class:`ConfigError` (bad description, option or parameter, raised
before any FMU is instantiated), :class:`FmuError` (an FMU failed; it carries the rows
recorded up to the failure), ``OSError`` (files). See docs/python.md in the repository.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, Iterable, Iterator, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from ._errors import ConfigError, FmuError, MicrorobotError
from ._microrobot import Scenario as _NativeScenario
from ._microrobot import MODEL_EXCHANGE, __version__

__all__ = [
    "run", "Scenario", "Result", "Summary", "bundled_scenarios", "bundled_fmus",
    "MicrorobotError", "ConfigError", "FmuError", "SUMMARY_SIGNALS", "MODEL_EXCHANGE", "__version__",
]

PathLike = Union[str, "os.PathLike[str]"]
ParameterValue = Union[float, int, bool, str]

#: The data the wheel carries: the FMUs (``data/fmus/*.fmu``) and the repository's scenarios
#: packaged as ``.ssp`` (``data/scenarios/<name>.ssp``), put there by scripts/python-package.sh.
DATA = Path(__file__).resolve().parent / "data"

#: The signals :meth:`Result.summary` reads, recorded by default in the closed-loop scenario.
SUMMARY_SIGNALS = ("PositionController.e_x", "Platform.theta", "Platform.hopping")


def bundled_scenarios() -> Dict[str, Path]:
    """The scenarios shipped in the wheel, name -> ``.ssp`` path (e.g. ``fig10_closed_loop``)."""
    folder = DATA / "scenarios"
    return {p.stem: p for p in sorted(folder.glob("*.ssp"))} if folder.is_dir() else {}


def bundled_fmus() -> Optional[Path]:
    """The folder of the FMUs shipped in the wheel (None if the wheel has none)."""
    folder = DATA / "fmus"
    return folder if folder.is_dir() else None


def _default_fmus() -> Optional[Path]:
    # As the CLI: ./out/fmus when it exists (a repository checkout after `cargo fmus`);
    # $MICROROBOT_FMUS overrides; else the FMUs in the wheel.
    env = os.environ.get("MICROROBOT_FMUS")
    if env:
        return Path(env)
    local = Path("out") / "fmus"
    if local.is_dir():
        return local.resolve()
    return bundled_fmus()


def _resolve(ssp: PathLike) -> Path:
    path = Path(ssp)
    if path.exists():
        return path
    bundled = bundled_scenarios()
    if str(ssp) in bundled:
        return bundled[str(ssp)]
    return path  # the master reports "no such .ssp file or scenario folder"


@dataclass(frozen=True)
class Summary:
    """The figures of a closed-loop run (scenario (c), paper Fig. 10)."""

    #: max |PositionController.e_x| over the recorded rows, m
    max_abs_e_x: float
    #: PositionController.e_x at the last recorded row (the stop time), m
    e_x_end: float
    #: max |Platform.theta| over the recorded rows, rad
    max_abs_theta: float
    #: fraction of the recorded rows at which Platform.hopping is set (0..1)
    hop_fraction: float
    #: the time of the last recorded row, s
    end_time: float


class Result:
    """The signals recorded by one run, one NumPy array (float64) per signal.

    ``result["Platform.x"]`` is a signal, ``result.time`` the output points; ``names`` lists
    ``time`` and the recorded signals in CSV column order (Booleans are 0.0/1.0, as in the
    CLI's results.csv, whose columns hold exactly these numbers)."""

    def __init__(self, raw: dict):
        self.names: Tuple[str, ...] = tuple(raw["names"])
        self._columns: Dict[str, np.ndarray] = {
            name: np.frombuffer(col, dtype=np.float64) for name, col in zip(self.names, raw["columns"])
        }
        #: communication steps taken (Co-Simulation)
        self.steps: int = raw["steps"]
        #: communication step size, s (Co-Simulation)
        self.step: float = raw["step"]
        #: "gauss-seidel", "jacobi" or "model-exchange"
        self.method: str = raw["method"]
        #: method "model-exchange": the solver's steps, evaluations and events (as printed by
        #: ``microrobot run``); None for Co-Simulation
        self.solver: Optional[str] = raw.get("solver")
        #: the input interpolation order (0: inputs held)
        self.interpolation: int = raw["interpolation"]
        #: the execution order of the instances
        self.order: List[str] = list(raw["order"])
        #: simulation time reached, s
        self.end_time: float = raw["end_time"]
        #: wall time of loading, checking and instantiating the FMUs, s
        self.load_time: float = raw["load_time"]
        #: wall time of initialization and the step loop, s
        self.wall_time: float = raw["wall_time"]
        #: per instance that logged warnings: (instance, count, first messages)
        self.warnings: List[Tuple[str, int, List[str]]] = [tuple(w) for w in raw["warnings"]]

    @property
    def time(self) -> np.ndarray:
        """The output points, s."""
        return self._columns["time"]

    @property
    def signals(self) -> Dict[str, np.ndarray]:
        """Every recorded signal (without ``time``), name -> array."""
        return {k: v for k, v in self._columns.items() if k != "time"}

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self._columns[name]
        except KeyError:
            raise KeyError(f"{name} is not recorded (recorded: {', '.join(self.names)})") from None

    def __contains__(self, name: object) -> bool:
        return name in self._columns

    def __iter__(self) -> Iterator[str]:
        return iter(self.names)

    def __len__(self) -> int:
        """The number of recorded rows."""
        return len(self.time)

    def __repr__(self) -> str:
        return (f"<microrobot.Result {len(self)} rows x {len(self.names)} columns, "
                f"{self.steps} steps of {self.step} s ({self.method}) to t = {self.end_time} s>")

    def to_pandas(self):
        """The recording as a pandas DataFrame, one column per name (``time`` first), as the
        CLI's results.csv. Raises ImportError when pandas is not installed."""
        try:
            import pandas as pd
        except ImportError as e:
            raise ImportError("Result.to_pandas() needs pandas: pip install pandas") from e
        return pd.DataFrame({name: self._columns[name] for name in self.names})

    def summary(self, e_x: str = SUMMARY_SIGNALS[0], theta: str = SUMMARY_SIGNALS[1],
                hopping: str = SUMMARY_SIGNALS[2]) -> Summary:
        """max |e_x|, e_x at the end, max |theta| and the hop fraction of a closed-loop run.
        The three signals must be recorded (they are by default in fig10_closed_loop)."""
        ex, th, hop = self[e_x], self[theta], self[hopping]
        if len(ex) == 0:
            raise ValueError("no rows recorded")
        return Summary(max_abs_e_x=float(np.max(np.abs(ex))), e_x_end=float(ex[-1]),
                       max_abs_theta=float(np.max(np.abs(th))),
                       hop_fraction=float(np.mean(hop != 0.0)), end_time=float(self.time[-1]))


class Scenario:
    """An opened system description, unpacked once and run as often as wanted.

    ``ssp``: an ``.ssp`` file, a scenario folder holding ``SystemStructure.ssd``, or the name
    of a scenario bundled in the wheel (:func:`bundled_scenarios`). ``fmus``: where a scenario
    folder's ``resources/<Id>.fmu`` are found by file name (an ``.ssp`` carries its own);
    default ``$MICROROBOT_FMUS``, else ``./out/fmus`` if it exists (as the CLI), else the FMUs
    bundled in the wheel. Raises :class:`ConfigError` for a missing or unreadable description.
    """

    def __init__(self, ssp: PathLike, fmus: Optional[PathLike] = None):
        fmu_dir = Path(fmus) if fmus is not None else _default_fmus()
        self._native = _NativeScenario(str(_resolve(ssp)), None if fmu_dir is None else str(fmu_dir))

    @property
    def path(self) -> Path:
        """The description opened."""
        return Path(self._native.path)

    @property
    def name(self) -> str:
        """The ssd's system structure name."""
        return self._native.name

    @property
    def components(self) -> List[str]:
        """The component (FMU instance) names, in ssd order."""
        return self._native.components

    @property
    def outputs(self) -> List[str]:
        """The signals recorded by default: every output connector of the ssd."""
        return self._native.outputs

    @property
    def parameters(self) -> Dict[str, ParameterValue]:
        """The parameter values the ssd binds, ``Component.variable`` -> value."""
        return self._native.parameters

    @property
    def experiment(self) -> Dict[str, object]:
        """The ssd's start, stop, step, output_interval and method (None where unset)."""
        start, stop, step, interval, method = self._native.experiment
        return {"start": start, "stop": stop, "step": step, "output_interval": interval, "method": method}

    def __repr__(self) -> str:
        return f"<microrobot.Scenario {self.name} from {self.path}>"

    def run(self, parameters: Optional[Mapping[str, ParameterValue]] = None, *,
            stop: Optional[float] = None, step: Optional[float] = None,
            method: Optional[str] = None, signals: Optional[Sequence[str]] = None,
            output_interval: Optional[float] = None,
            set_at: Optional[Iterable[Tuple[float, str, float]]] = None,
            interpolation: Optional[int] = None, rtol: Optional[float] = None,
            atol: Optional[float] = None) -> Result:
        """Runs the scenario; the arguments are those of :func:`run`."""
        try:
            raw = self._native._run(
                None if parameters is None else dict(parameters), stop=stop, step=step, method=method,
                signals=None if signals is None else list(signals), output_interval=output_interval,
                set_at=None if set_at is None else [(float(t), str(s), float(v)) for t, s, v in set_at],
                interpolation=interpolation, rtol=rtol, atol=atol)
        except FmuError as e:
            if e._partial is not None:
                e.result = Result(e._partial)
            raise
        return Result(raw)


def run(ssp: Union[PathLike, Scenario], parameters: Optional[Mapping[str, ParameterValue]] = None, *,
        stop: Optional[float] = None, step: Optional[float] = None, method: Optional[str] = None,
        signals: Optional[Sequence[str]] = None, output_interval: Optional[float] = None,
        set_at: Optional[Iterable[Tuple[float, str, float]]] = None,
        fmus: Optional[PathLike] = None, interpolation: Optional[int] = None,
        rtol: Optional[float] = None, atol: Optional[float] = None) -> Result:
    """Runs a scenario with the co-simulation master and returns the recorded signals.

    ssp
        an ``.ssp`` file, a scenario folder, a bundled scenario name, or a :class:`Scenario`.
    parameters
        ``{"Component.variable": value}`` applied after the ssd's own bindings, with the checks
        of an ssd binding (the variable exists in the FMU, is a parameter or an input, has the
        value's type; an int is taken as Real for a Real variable): ``ConfigError`` otherwise.
    stop, step, method, output_interval
        as ``--stop``, ``--step``, ``--method`` (``"gauss-seidel"``, ``"jacobi"`` or
        ``"model-exchange"``) and ``--interval`` of ``microrobot run``; default: the ssd's
        settings. ``"model-exchange"`` integrates every FMU's states with one CVODE solver
        (docs/model-exchange-master.md); it needs a wheel built with the feature
        (:data:`MODEL_EXCHANGE` is True), else ``ConfigError`` says how to get one.
    rtol, atol
        the model-exchange method's tolerances, as ``--rtol`` and ``--atol`` (default 1e-6, 1e-11).
    interpolation
        as ``--interpolation``: the derivative order the master passes from outputs to inputs
        (0 holds inputs; 1, 2 interpolate where the FMUs can); default: the ssd's setting.
    signals
        the signals to record (``Component.variable``, any variable of an FMU); default: every
        output connector of the ssd.
    set_at
        ``[(t, "Component.variable", value), ...]``: at the first communication point >= t set
        that Real (an unconnected input or a tunable parameter), as ``--set-at t:name=value``.
    fmus
        the FMU folder for a scenario folder (see :class:`Scenario`).

    Raises :class:`ConfigError` before anything runs when something is invalid, and
    :class:`FmuError` when an FMU fails (``e.result`` holds the rows up to the failure).
    """
    scenario = ssp if isinstance(ssp, Scenario) else Scenario(ssp, fmus)
    return scenario.run(parameters, stop=stop, step=step, method=method, signals=signals,
                        output_interval=output_interval, set_at=set_at, interpolation=interpolation,
                        rtol=rtol, atol=atol)
