"""Type stubs of nbar's native module (the `nbar` package wraps it; use that)."""

from typing import Any, Optional, Sequence

import numpy as np
import numpy.typing as npt

__version__: str

class NbarError(Exception):
    """Every error nbar raises: the message names the item that is wrong."""

class ModelError(NbarError):
    """The mechanism's description is wrong (its JSON, ids, numbers or topology)."""

class PlanError(NbarError):
    """The mechanism's structure cannot be planned."""

class SolveError(NbarError):
    """The mechanism cannot be solved at an input."""

class ScheduleError(NbarError):
    """A run's schedule is wrong (its times, time step or sweep)."""

class SpecError(NbarError):
    """A synthesis spec is wrong."""

class ForceError(NbarError):
    """The forces cannot be planned or fail their power-balance check."""

class Mechanism:
    """A mechanism, from either file form."""

    @staticmethod
    def from_json(text: str) -> "Mechanism": ...
    @staticmethod
    def from_bytes(data: bytes) -> "Mechanism": ...
    def to_json(self) -> str: ...
    @property
    def name(self) -> Optional[str]: ...
    @property
    def joints(self) -> list[str]: ...
    @property
    def vectors(self) -> list[str]: ...
    @property
    def drivers(self) -> list[str]: ...
    @property
    def ground(self) -> Optional[str]: ...
    @property
    def configurations(self) -> int: ...
    def check(self) -> dict[str, Any]: ...
    def inversion(self, link: str) -> "Mechanism": ...
    def with_values(self, names: Sequence[str], values: Sequence[float]) -> "Mechanism": ...
    def simulate(
        self,
        steps: Optional[int] = None,
        dt: Optional[float] = None,
        sweep: Optional[tuple[float, float]] = None,
        times: Optional[Sequence[float]] = None,
        on_limit: str = "stop",
        at_change_point: str = "continue",
        configuration: Optional[int] = None,
        forces: bool = False,
        statics: bool = False,
        centres: Optional[str] = None,
    ) -> dict[str, Any]: ...

def sweep_joints(
    mechanism: Mechanism,
    columns: Sequence[str],
    values: npt.NDArray[np.float64],
    steps: Optional[int] = None,
    dt: Optional[float] = None,
    sweep: Optional[tuple[float, float]] = None,
    times: Optional[Sequence[float]] = None,
    on_limit: str = "stop",
    at_change_point: str = "continue",
    keep: Optional[Sequence[str]] = None,
) -> dict[str, Any]: ...
def bench_steps(mechanism: Mechanism, steps: int, collect: bool) -> int: ...
def synthesize(
    spec: str, seed: int = 1, candidates: int = 5, time_limit: Optional[float] = None
) -> tuple[int, bool, list[dict[str, Any]]]: ...
def render(mechanism: Mechanism, formats: Sequence[str], settings: Any) -> dict[str, bytes]: ...
def precision(spec: str, candidates: int = 5) -> list[dict[str, Any]]: ...
def synthesize_template(
    spec: str, template: str, seed: int = 1, candidates: int = 5, time_limit: Optional[float] = None
) -> tuple[int, bool, list[dict[str, Any]]]: ...
def tolerance_bands(
    mechanism: Mechanism, holes: float, lengths: Optional[float] = None, steps: Optional[int] = None
) -> dict[str, Any]: ...
def interference(mechanism: Mechanism, steps: Optional[int] = None) -> dict[str, Any]: ...
def suggest(mechanism: Mechanism, steps: Optional[int] = None) -> tuple[dict[str, int], int]: ...
