"""nbar: planar linkages from Python.

Load a mechanism (a sketch or loop-form file, its JSON text or a dict), run it into numpy arrays,
sweep thousands of variants across the cores, and search for four-bars through target points::

    import nbar
    m = nbar.load("assets/examples/jansen.json")
    run = m.simulate(steps=720)
    run.p.shape                      # (721, joints, 2): every joint's position at every step
    run.joint("H")                   # (721, 2)
    run.to_pandas()                  # one column per quantity (needs pandas)
    run.plot("H")                    # the path of joint H (needs matplotlib)

Every error is an `NbarError` (`ModelError`, `PlanError`, `SolveError`, `ScheduleError`,
`SpecError`) whose message names the item that is wrong; wrong argument types and shapes raise
`TypeError` and `ValueError` naming the argument. The studies of `nbar.dask` run the same calls on
a Dask cluster.
"""

from __future__ import annotations

import json
import os
import warnings
from pathlib import Path
from typing import Any, Mapping, Sequence, Union

import numpy as np

from . import _nbar
from ._nbar import ForceError, ModelError, NbarError, PlanError, ScheduleError, SolveError, SpecError
from ._run import Run

__version__ = _nbar.__version__
__all__ = [
    "Mechanism",
    "Run",
    "Sweep",
    "Candidate",
    "ToleranceBands",
    "load",
    "sweep",
    "synthesize",
    "NbarError",
    "ModelError",
    "PlanError",
    "SolveError",
    "ScheduleError",
    "SpecError",
    "ForceError",
]

PathLike = Union[str, "os.PathLike[str]"]


def _text_of(source: Any, what: str) -> str:
    """The JSON text of a path, a JSON string or a dict."""
    if isinstance(source, Mapping):
        return json.dumps(source)
    if isinstance(source, (str, os.PathLike)):
        text = os.fspath(source)
        if text.lstrip().startswith("{"):
            return text
        path = Path(text)
        if not path.exists():
            raise FileNotFoundError(f"{what}: no file {text}")
        return path.read_text(encoding="utf-8")
    raise TypeError(f"{what}: expected a path, a JSON string or a dict, got {type(source).__name__}")


class Mechanism:
    """A mechanism: its joints, vectors and drivers by name, its checks, variants and runs.

    Made by `nbar.load`. Mechanisms pickle (through their JSON), so they travel to other processes
    and Dask workers unchanged.
    """

    __slots__ = ("_m",)

    def __init__(self, native: "_nbar.Mechanism"):
        if not isinstance(native, _nbar.Mechanism):
            raise TypeError("use nbar.load(path_or_dict) to make a Mechanism")
        self._m = native

    # -- names --------------------------------------------------------------------------------
    @property
    def name(self) -> str | None:
        """The file's name for the mechanism."""
        return self._m.name

    @property
    def joints(self) -> list[str]:
        """The joints' names, in the order of a run's joint axis."""
        return self._m.joints

    @property
    def vectors(self) -> list[str]:
        """The vectors' names, in the order of a run's vector axis."""
        return self._m.vectors

    @property
    def drivers(self) -> list[str]:
        """The drivers' names, in the order of a run's driver axis."""
        return self._m.drivers

    @property
    def ground(self) -> str | None:
        """The link reported as the frame (None: the ground)."""
        return self._m.ground

    @property
    def configurations(self) -> int:
        """How many assembly configurations the mechanism has at its initial input."""
        return self._m.configurations

    # -- checks and variants ------------------------------------------------------------------
    def check(self) -> dict:
        """`nbar check`'s figures: mobility, drivers, loops, joints, configurations and the loop
        closure residuals (position, velocity, acceleration) at the initial state."""
        return dict(self._m.check())

    def inversion(self, link: str) -> "Mechanism":
        """The same mechanism with `link` reported as the frame (a kinematic inversion)."""
        if not isinstance(link, str):
            raise TypeError(f"link: expected a link's name, got {type(link).__name__}")
        return Mechanism(self._m.inversion(link))

    def with_dimensions(self, values: Mapping[str, float]) -> "Mechanism":
        """A variant with named values set, as a sweep names them: ``"A.x"``, ``"A.y"`` (a sketch's
        joint, and so its links' lengths) and ``"driver.NAME.FIELD"`` (a driver's ``theta0_deg``,
        ``omega``, ``alpha``, or ``s0``, ``v``, ``a``)."""
        if not isinstance(values, Mapping):
            raise TypeError(f"values: expected a dict of name -> number, got {type(values).__name__}")
        names, numbers = [], []
        for k, v in values.items():
            if not isinstance(k, str):
                raise TypeError(f"values: names are strings, got {type(k).__name__}")
            x = _opt_float(v, f"values[{k!r}]")
            names.append(k)
            numbers.append(x)
        return Mechanism(self._m.with_values(names, numbers))

    def with_joints(self, positions: Mapping[str, Sequence[float]]) -> "Mechanism":
        """A variant with a sketch's joints moved: ``{"A": (x, y), ...}``."""
        if not isinstance(positions, Mapping):
            raise TypeError(f"positions: expected a dict of joint -> (x, y), got {type(positions).__name__}")
        values = {}
        for k, v in positions.items():
            xy = np.asarray(v, dtype=float)
            if xy.shape != (2,):
                raise ValueError(f"positions[{k!r}]: expected (x, y), got shape {xy.shape}")
            values[f"{k}.x"], values[f"{k}.y"] = float(xy[0]), float(xy[1])
        return self.with_dimensions(values)

    def to_json(self) -> str:
        """The mechanism's file, as JSON."""
        return self._m.to_json()

    def to_dict(self) -> dict:
        """The mechanism's file, as a dict."""
        return json.loads(self._m.to_json())

    def tolerance_bands(self, holes: float, lengths: float | None = None, steps: int | None = None):
        """Every joint's first-order tolerance band over one turn, with every hole (joint and
        point coordinate) within ±`holes` and every link length within ±`lengths` (default
        `holes`; 0 leaves a kind out): an `nbar.ToleranceBands` (``.worst``, ``.rss``,
        ``.widest(joint)``, ``.to_frame()``, ``.plot(joint)``)."""
        from ._tolerance import ToleranceBands

        steps = _opt_int(steps, "steps")
        return ToleranceBands(_nbar.tolerance_bands(self._m, float(holes), None if lengths is None else float(lengths), steps))

    def interference(self, steps: int | None = None):
        """Interference over one turn (as `nbar check --interference`): a pandas DataFrame with a
        row per pair of shapes that must keep clear — links on one layer that share no pin, and
        each pin against the links of the layers it passes through (the file's ``shapes``, or as
        drawn) — tightest first: ``a``, ``b``, ``layer``, ``least`` (the least clearance, negative
        where they overlap), ``step``/``between``/``driver`` (where), the closest points ``x_a``,
        ``y_a``, ``x_b``, ``y_b``, and ``contact`` with ``contact_step``, ``contact_between``,
        ``contact_driver`` (the first contact, located between steps)."""
        import pandas as pd

        steps = _opt_int(steps, "steps")
        frame = pd.DataFrame(_nbar.interference(self._m, steps))
        return frame.sort_values("least", kind="stable").reset_index(drop=True)

    def suggest_layers(self, steps: int | None = None) -> tuple[dict[str, int], int]:
        """Layers for the links under which the fewest pairs touch over one turn (then the fewest
        layers), and how many still touch (those no layers can keep apart): ``({link: layer}, n)``;
        put them in the file's ``shapes.links`` to build it so."""
        steps = _opt_int(steps, "steps")
        layers, remaining = _nbar.suggest(self._m, steps)
        return dict(layers), int(remaining)

    # -- runs ---------------------------------------------------------------------------------
    def simulate(
        self,
        steps: int | None = None,
        dt: float | None = None,
        sweep: tuple[float, float] | None = None,
        times: Sequence[float] | np.ndarray | None = None,
        on_limit: str = "stop",
        at_change_point: str = "continue",
        configuration: int | None = None,
        forces: bool = False,
        statics: bool = False,
        centres: bool | str | None = None,
    ) -> Run:
        """Runs the mechanism, as `nbar simulate` does with the same flags.

        steps: steps after the first (default 360); 0 records the initial state alone.
        dt: the time step in seconds (default: a 360th of a turn of the first driver).
        sweep: (from, to) of the first driver (degrees for an angle) instead of time.
        times: explicit increasing times (s).
        on_limit: "stop" or "reverse" at a limit position.
        at_change_point: "continue" (the smooth branch) or "switch".
        configuration: the index of the assembly configuration to start in.
        forces: also solve every step's forces from the file's ``dynamics`` (kinetostatics; with
            ``statics``, without the inertial terms), each checked by the power balance.
        centres: also find the instant centres of pairs of bodies: True (every pair) or the CLI's
            list (``"1:3,2:4"``, bodies by number with the ground 1, or by name).
        """
        steps = _opt_int(steps, "steps")
        configuration = _opt_int(configuration, "configuration")
        dt = _opt_float(dt, "dt")
        if sweep is not None:
            pair = np.asarray(sweep, dtype=float)
            if pair.shape != (2,):
                raise ValueError(f"sweep: expected (from, to), got shape {pair.shape}")
            sweep = (float(pair[0]), float(pair[1]))
        if times is not None:
            arr = np.asarray(times, dtype=float)
            if arr.ndim != 1:
                raise ValueError(f"times: expected a 1-D sequence, got shape {arr.shape}")
            times = arr.tolist()
        for name, value in (("on_limit", on_limit), ("at_change_point", at_change_point)):
            if not isinstance(value, str):
                raise TypeError(f"{name}: expected a string, got {type(value).__name__}")
        for name, value in (("forces", forces), ("statics", statics)):
            if not isinstance(value, bool):
                raise TypeError(f"{name}: expected True or False, got {type(value).__name__}")
        if centres is True:
            centres = "all"
        elif centres is False:
            centres = None
        elif centres is not None and not isinstance(centres, str):
            raise TypeError(f"centres: expected True or a list of pairs as a string, got {type(centres).__name__}")
        raw = self._m.simulate(steps, dt, sweep, times, on_limit, at_change_point, configuration, forces, statics, centres)
        run = Run(raw, self.joints, self.vectors, self.drivers)
        if run.error is not None:
            warnings.warn(f"the run ended early at step {len(run.t) - 1}: {run.error}", RuntimeWarning, stacklevel=2)
        return run

    # -- drawings -----------------------------------------------------------------------------
    def render(
        self,
        svg: "PathLike | bool | None" = None,
        png: "PathLike | bool | None" = None,
        gif: "PathLike | bool | None" = None,
        apng: "PathLike | bool | None" = None,
        dxf: "PathLike | bool | None" = None,
        *,
        size: tuple[int, int] = (800, 600),
        step: int | None = None,
        angle: float | None = None,
        trace: Sequence[str] = (),
        theme: str = "light",
        contour: str | None = None,
        gradient: bool = False,
        turns: float = 1.0,
        fps: float = 30.0,
        joint_labels: bool = True,
        dimensions: bool = False,
    ) -> dict[str, bytes]:
        """Draws the mechanism with nbar's renderer, as `nbar render` does: SVG and DXF on the CPU,
        PNG and the animated GIF and APNG of a run off-screen on the GPU (Mesa's lavapipe where
        there is none). Each format is a path to write (all files are written or none) or True to
        have its bytes only; returns ``{format: bytes}`` for every format asked for.

        step/angle: draw step k of a turn in 360 steps, or the first driver at this angle (deg).
        trace: joints whose paths are drawn. contour: colour the links by "omega", "alpha", "v",
        "a" or "force" (``gradient`` along each link for v and a). turns/fps: an animation's
        length and rate.
        """
        from types import SimpleNamespace

        wanted = {k: v for k, v in (("svg", svg), ("png", png), ("gif", gif), ("apng", apng), ("dxf", dxf))
                  if v is not None and v is not False}
        if not wanted:
            raise ValueError("render: give at least one of svg, png, gif, apng, dxf (a path, or True for the bytes)")
        for k, v in wanted.items():
            if v is not True and not isinstance(v, (str, os.PathLike)):
                raise TypeError(f"{k}: expected a path or True, got {type(v).__name__}")
        px = np.asarray(size)
        if px.shape != (2,) or not np.issubdtype(px.dtype, np.integer):
            raise ValueError(f"size: expected (width, height) in pixels, got {size!r}")
        if isinstance(trace, str):
            trace = [trace]
        settings = SimpleNamespace(
            size=(int(px[0]), int(px[1])), step=_opt_int(step, "step"), angle=_opt_float(angle, "angle"),
            trace=[str(t) for t in trace], theme=str(theme), contour=contour, gradient=bool(gradient),
            turns=float(turns), fps=float(fps), joint_labels=bool(joint_labels), dimensions=bool(dimensions),
        )
        out = dict(_nbar.render(self._m, list(wanted), settings))
        _write_all({Path(os.fspath(v)): out[k] for k, v in wanted.items() if v is not True})
        return out

    # -- notebook and pickling ------------------------------------------------------------------
    def _repr_svg_(self) -> str:
        """The mechanism drawn by nbar's renderer at its initial state (a notebook shows it)."""
        return self.render(svg=True, size=(480, 360))["svg"].decode("utf-8")

    def __repr__(self) -> str:
        return repr(self._m)

    def __reduce__(self):
        return (Mechanism, (self._m,))

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Mechanism) and self.to_json() == other.to_json() and self.ground == other.ground

    def __hash__(self) -> int:
        return hash((self.to_json(), self.ground))


def _write_all(files: dict) -> None:
    """Writes every file or none: each to a temporary beside it, then all renamed into place."""
    temps = []
    try:
        for path, data in files.items():
            if path.is_dir():
                raise IsADirectoryError(f"{path}: is a folder; give a file name")
            tmp = path.with_name(f".{path.name}.nbar-tmp")
            tmp.write_bytes(data)
            temps.append((tmp, path))
        for tmp, path in temps:
            os.replace(tmp, path)
    finally:
        for tmp, _ in temps:
            if tmp.exists():
                tmp.unlink()


def load(source: Any) -> Mechanism:
    """A mechanism from a file path, its JSON text, its bytes or a dict (either file form)."""
    if isinstance(source, (bytes, bytearray)):
        return Mechanism(_nbar.Mechanism.from_bytes(bytes(source)))
    if isinstance(source, os.PathLike) or (isinstance(source, str) and not source.lstrip().startswith("{")):
        path = Path(os.fspath(source))
        if not path.exists():
            raise FileNotFoundError(f"source: no file {path}")
        return Mechanism(_nbar.Mechanism.from_bytes(path.read_bytes()))
    return Mechanism(_nbar.Mechanism.from_json(_text_of(source, "source")))


def _opt_int(v: Any, name: str) -> int | None:
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise TypeError(f"{name}: expected an integer, got {type(v).__name__}")
    if v < 0:
        raise ValueError(f"{name}: must be >= 0, got {v}")
    return int(v)


def _opt_float(v: Any, name: str) -> float | None:
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name}: expected a number, got {type(v).__name__}")
    return float(v)


from ._study import Candidate, Sweep, sweep, synthesize  # noqa: E402  (they use Mechanism)
from ._tolerance import ToleranceBands  # noqa: E402
