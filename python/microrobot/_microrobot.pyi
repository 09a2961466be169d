"""Type hints of the extension module (python/src/lib.rs); use the `microrobot` package."""

from typing import Any, Dict, List, Mapping, Optional, Tuple, Union

__version__: str
#: whether this build has the master's Model Exchange method (Rust feature `model-exchange`)
MODEL_EXCHANGE: bool

class Scenario:
    """An opened .ssp or scenario folder (unpacked once)."""

    def __init__(self, path: str, fmus: Optional[str] = None) -> None: ...
    @property
    def path(self) -> str: ...
    @property
    def fmus(self) -> Optional[str]: ...
    @property
    def name(self) -> str: ...
    @property
    def components(self) -> List[str]: ...
    @property
    def outputs(self) -> List[str]: ...
    @property
    def parameters(self) -> Dict[str, Union[float, int, bool, str]]: ...
    @property
    def experiment(self) -> Tuple[float, Optional[float], Optional[float], Optional[float], Optional[str]]: ...
    def _run(
        self,
        parameters: Optional[Mapping[str, Union[float, int, bool, str]]] = None,
        stop: Optional[float] = None,
        step: Optional[float] = None,
        method: Optional[str] = None,
        signals: Optional[List[str]] = None,
        output_interval: Optional[float] = None,
        set_at: Optional[List[Tuple[float, str, float]]] = None,
        interpolation: Optional[int] = None,
        rtol: Optional[float] = None,
        atol: Optional[float] = None,
    ) -> Dict[str, Any]:
        """Runs with the GIL released. Returns the raw result: names, columns (bytearrays of
        native float64), steps, step, method, interpolation, order, end_time, load_time, wall_time, warnings, solver."""
        ...
