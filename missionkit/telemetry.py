"""The run directory (REFERENCE §5): written as the run goes, so a crash loses one step at most.

``telemetry.csv`` has one row per behavior step with a fixed set of columns decided before
the first row (columnar: a figure or a benchmark reads one column without parsing the rest);
``events.jsonl`` one JSON object per line; ``summary.json`` is replaced atomically.
"""

from __future__ import annotations

import csv
import errno
import json
import math
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import IO, Any

from missionkit.atomic import write_atomic
from missionkit.mission.profile import CAMERA_VARIABLES

#: Characters that make csv.writer (the excel dialect) quote a cell.
_NEEDS_QUOTES = re.compile(r'["\r\n]')


def _cell(v: object) -> str:
    """A value as written to the CSV: a float rounded to 6 decimals in its shortest repr
    (``repr(round(v, 6))``), NaN and None empty, a bool 0/1.

    For the floats of a run, the same text comes cheaper from ``f"{v:.6f}"``: both round
    correctly to 6 decimals, so that is the decimal ``round(v, 6)`` holds, and where
    doubles are closer than 1e-6 (``|v| < 2**33``) no shorter decimal rounds to the same
    double, so its shortest repr is that decimal without trailing zeros; repr writes it
    positionally from 1e-4 up (``0.0001`` but ``1e-05``). Zeros are written directly; other
    floats (tiny, huge, inf, NaN) and float subclasses take the plain expression.
    """
    if type(v) is float:
        if 0.0001 <= v < 8e9 or -8e9 < v <= -0.0001:
            s = f"{v:.6f}".rstrip("0")
            return s + "0" if s[-1] == "." else s
        if v == 0.0:  # over a quarter of the cells (inactive behaviors); round() is slow
            return "-0.0" if math.copysign(1.0, v) < 0.0 else "0.0"
        return "" if math.isnan(v) else repr(round(v, 6))
    if v is None:
        return ""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return "" if math.isnan(v) else repr(round(v, 6))
    return str(v)


class Layout:
    """The columns of ``telemetry.csv`` and where each part of a row goes (a row is a list
    in column order, filled by slices): time and task, the vehicle's pose and velocity,
    the target, the camera's readings (with a camera), the wall, then per responder (each
    behavior, each coordination node, the coordinated action) its activation and action
    per DOF, then per learned DOF its state, reward, whether the action explored, the mean
    of its last 20 rewards and its mode."""

    POSE = ("x", "y", "z", "yaw", "u", "v", "w", "r")

    def __init__(
        self,
        dofs: Sequence[str],
        camera: bool,
        responders: Sequence[str],
        learned: Mapping[str, int],
    ) -> None:
        cols = ["t", "task", *self.POSE, "target_x", "target_y", "target_z"]
        if camera:
            cols += CAMERA_VARIABLES
        cols += ["wall_distance", "collisions"]
        for name in responders:
            cols += [f"{name}.activation", *(f"{name}.{d}" for d in dofs)]
        for ref, states in learned.items():
            cols += [f"{ref}.s{i}" for i in range(states)]
            cols += [f"{ref}.{k}" for k in ("reward", "explore", "mean20", "mode")]
        self.columns: list[str] = cols
        at = {c: i for i, c in enumerate(cols)}
        #: where the pose, the velocity and the target's position start
        self.pose = (at["x"], at["u"], at["target_x"])
        self.camera = [(at[k], k) for k in CAMERA_VARIABLES if k in at]
        self.wall = at["wall_distance"]  # then the collisions
        #: responder -> its activation's column (its action's follow)
        self.responses = {name: at[f"{name}.activation"] for name in responders}
        #: (ref, its first state column, the state's size): reward, explore, mean20 and
        #: mode follow the state
        self.learned = [(ref, at[f"{ref}.s0"], n) for ref, n in learned.items()]


class RunDirectory:
    """Owns the files of one run. ``create`` refuses to reuse an existing directory."""

    def __init__(self, root: Path, columns: Sequence[str]) -> None:
        self.root = root
        self.columns = list(columns)
        (root / "weights").mkdir(parents=True, exist_ok=True)
        self._csv_file: IO[str] = open(root / "telemetry.csv", "w", newline="", encoding="utf-8")  # noqa: SIM115
        self._csv = csv.writer(self._csv_file)
        self._csv.writerow(self.columns)
        self._csv_file.flush()
        self._events: IO[str] = open(root / "events.jsonl", "w", encoding="utf-8")  # noqa: SIM115

    @classmethod
    def create(
        cls,
        root: Path,
        columns: Sequence[str],
        inputs: Mapping[str, str],
        claimed: bool = False,
    ) -> RunDirectory:
        """A new run directory with its input files (name -> text: the resolved
        ``mission.yaml``, the mission's own profile file): made here, never one that exists
        (FileExistsError), unless ``claimed``: made empty by the caller to claim its name."""
        if not claimed:
            root.mkdir(parents=True, exist_ok=False)
        elif any(root.iterdir()):
            raise FileExistsError(errno.EEXIST, "it holds files already", str(root))
        for name, text in inputs.items():
            write_atomic(root / name, text)
        return cls(root, columns)

    @property
    def weights_dir(self) -> Path:
        return self.root / "weights"

    def row(self, values: Sequence[object]) -> None:
        """Append one row: a value per column, in :attr:`columns` order (None: empty)."""
        if len(values) != len(self.columns):
            raise ValueError(f"expected {len(self.columns)} values, got {len(values)}")
        cells = [_cell(v) for v in values]
        line = ",".join(cells)
        # What csv.writer writes, unless a cell needs quoting (then csv.writer does it).
        if line.count(",") == len(cells) - 1 and not _NEEDS_QUOTES.search(line):
            self._csv_file.write(line + "\r\n")
        else:
            self._csv.writerow(cells)
        self._csv_file.flush()

    def event(self, t: float, kind: str, **fields: Any) -> None:
        self._events.write(json.dumps({"t": round(t, 6), "event": kind, **fields}) + "\n")
        self._events.flush()

    def summary(self, summary: Mapping[str, Any]) -> None:
        write_atomic(self.root / "summary.json", json.dumps(summary, indent=2) + "\n")

    def close(self) -> None:
        for f in (self._csv_file, self._events):
            if not f.closed:
                f.flush()
                os.fsync(f.fileno())
                f.close()


def regular(path: str | Path) -> Path:
    """``path``, or OSError if it is there but no regular file: a device or a pipe (a link
    to /dev/zero for a run's file) would be read without end."""
    path = Path(path)
    if path.exists() and not path.is_file():
        raise OSError(errno.EINVAL, "not a regular file", str(path))
    return path


def read_text(path: str | Path) -> str:
    """A run's or a sweep's file as text (OSError as :func:`regular` says, or unreadable)."""
    return regular(path).read_text(encoding="utf-8")


def read_telemetry(path: str | Path) -> dict[str, list[str]]:
    """Columns of a ``telemetry.csv`` as lists of strings (tests and figures convert)."""
    with open(regular(path), newline="", encoding="utf-8") as f:
        reader = csv.reader(f)
        header = next(reader)
        cols: dict[str, list[str]] = {h: [] for h in header}
        for row in reader:
            if len(row) != len(header):
                break  # a row cut by a crash: everything before it is good
            for h, v in zip(header, row, strict=True):
                cols[h].append(v)
    return cols


def read_json_lines(path: Path) -> list[Any]:
    """A JSON-lines file written as a run or sweep went (``events.jsonl``,
    ``summaries.jsonl``), up to a line cut short by the crash or signal that stopped it."""
    values = []
    for line in read_text(path).splitlines():
        try:
            values.append(json.loads(line))
        except ValueError:
            break  # the line being written when it stopped
    return values


def read_mission_data(path: Path) -> dict[str, Any]:
    """A run's resolved ``mission.yaml`` as plain data, {} if missing or unreadable: what
    reads it (names of state variables, the tank of a figure) then goes without."""
    import yaml

    try:
        data = yaml.safe_load(read_text(path))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        return {}
    return data if isinstance(data, dict) else {}


def lookup(data: Any, *keys: str) -> Any:
    """``data[k1][k2]...`` of plain data read from a file, None where a key or a mapping is
    missing."""
    for key in keys:
        data = data.get(key) if isinstance(data, Mapping) else None
    return data


def dof_spec(mission: Mapping[str, Any], ref: str) -> dict[str, Any]:
    """The declaration of the learned DOF ``ref`` (``behavior.dof``) in mission data, {} if
    it is not there."""
    behavior, _, dof = ref.rpartition(".")
    spec = lookup(mission, "behaviors", behavior, "dofs", dof)
    return spec if isinstance(spec, dict) else {}


def state_names(mission: Mapping[str, Any], ref: str, size: int) -> list[str]:
    """The names of the ``size`` state variables of ``ref`` as the mission declares them,
    or ``s0``, ``s1``, ... (the telemetry's names) when it does not."""
    state = dof_spec(mission, ref).get("state")
    names = [str(v) for v in state] if isinstance(state, list) else []
    return names[:size] if len(names) >= size else [f"s{i}" for i in range(size)]
