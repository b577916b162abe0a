"""Structure layouts: which grid cells hold a module, and which module leads.

A cell ``(ix, iy)`` is a module whose centre sits at ``(ix * a, iy * b)`` in the structure's body
axes (x forward, y left). Robots are numbered R1 = the leader, then the followers front to rear and
port to starboard; robot ``k`` lives in the ROS namespace ``r<k>``.

What the robots know of a layout is only :class:`StructureDims` (paper Assumption 1: N, the length
l*a and the width w*b); the cells and offsets are the plant's (and the leader's own offset, which
the leader needs to refer its estimate to the structure's centre of mass).

Layout text: rows from the front (top line) to the rear, columns from port (left) to starboard;
``L`` the leader, ``F`` a follower, ``.`` no module. ``"LxW"`` strings give an l-by-w rectangle with
the leader in the middle (rounded to the front and to port); ``"squareN"`` the most nearly square
structure of N modules (:func:`square_layout`: canal65's shape for N = 65).
"""

from __future__ import annotations

import math
import re
from collections import deque
from dataclasses import dataclass
from functools import cached_property
from typing import Iterable, Sequence

import numpy as np

from roboat_model.errors import ConfigError
from roboat_model.params import ModuleParams

Cell = tuple[int, int]


@dataclass(frozen=True)
class StructureDims:
    """What every robot knows of the structure (paper Assumption 1), and optionally its second
    moments: (sum rx^2, sum ry^2) of the module offsets about the centre of mass [m^2]. None means
    those of a full l x w rectangle, which Assumption 1 implies; a structure that is not one (the
    paper's 65 = 8 x 8 + 1) can be described better by the two numbers. They are one pair for the
    whole structure, the same for every robot, and say nothing about where any robot sits."""

    robots: int  # N
    length_m: float  # l * a
    width_m: float  # w * b
    second_moments_m2: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if self.second_moments_m2 is not None:
            object.__setattr__(self, "second_moments_m2", second_moments_param(self.second_moments_m2, "team"))
        if isinstance(self.robots, bool) or not isinstance(self.robots, int) or self.robots < 1:
            raise ConfigError("team.robots", f"must be an integer >= 1, got {self.robots!r}")
        if not (self.length_m > 0.0):
            raise ConfigError("team.length_m", f"must be > 0, got {self.length_m!r}")
        if not (self.width_m > 0.0):
            raise ConfigError("team.width_m", f"must be > 0, got {self.width_m!r}")


SECOND_MOMENTS_DOC = ("the structure's (sum rx^2, sum ry^2) of the module offsets about its centre of mass, "
                      "one pair for the whole structure (the orchestrator sets it from the layout); "
                      "empty = a full l x w rectangle's, from Assumption 1")


def second_moments_param(value: Sequence[float], owner: str) -> tuple[float, float] | None:
    """The ``structure_second_moments_m2`` parameter: [] -> None, else two values >= 0."""
    values = tuple(float(v) for v in value)
    if not values:
        return None
    if len(values) != 2 or not all(math.isfinite(v) and v >= 0.0 for v in values):
        raise ConfigError(f"{owner}.structure_second_moments_m2",
                          f"must be empty or two finite values >= 0 (sum rx^2, sum ry^2), got {list(value)!r}")
    return values  # type: ignore[return-value]


@dataclass(frozen=True)
class Layout:
    name: str
    cells: tuple[Cell, ...]  # cells[0] is the leader, R1; cells[k-1] is robot R<k>

    def __post_init__(self) -> None:
        _validate_cells(self.cells)

    @property
    def robots(self) -> int:
        return len(self.cells)

    @property
    def l(self) -> int:  # noqa: E743 - the paper's symbol
        """Modules along the structure's longitudinal (x) direction."""
        xs = [c[0] for c in self.cells]
        return max(xs) - min(xs) + 1

    @property
    def w(self) -> int:
        """Modules along the lateral (y) direction."""
        ys = [c[1] for c in self.cells]
        return max(ys) - min(ys) + 1

    def dims(self, module: ModuleParams) -> StructureDims:
        """Assumption 1. For a non-rectangular layout (the paper's 65 = 8 x 8 + 1) l*w > N and the
        robots know the bounding box: l = 9 rows, w = 8 columns, N = 65."""
        return StructureDims(self.robots, self.l * module.length_a_m, self.w * module.width_b_m)

    def second_moments(self, module: ModuleParams) -> tuple[float, float]:
        """(sum rx^2, sum ry^2) of the offsets [m^2]: what StructureDims.second_moments_m2 holds."""
        r = self.offsets(module)
        return float(np.sum(r[:, 0] ** 2)), float(np.sum(r[:, 1] ** 2))

    def offsets(self, module: ModuleParams) -> np.ndarray:
        """r_i (N x 2, metres, body axes): module centre minus the structure's centre of mass.
        Homogeneous modules: the centre of mass is the centroid of the module centres."""
        return _offsets(self.cells, module.length_a_m, module.width_b_m)

    def robot_names(self) -> list[str]:
        return [robot_namespace(k) for k in range(1, self.robots + 1)]

    def to_text(self) -> list[str]:
        xs = [c[0] for c in self.cells]
        ys = [c[1] for c in self.cells]
        rows = []
        for ix in range(max(xs), min(xs) - 1, -1):
            row = ""
            for iy in range(max(ys), min(ys) - 1, -1):
                if (ix, iy) == self.cells[0]:
                    row += "L"
                elif (ix, iy) in self._cell_set:
                    row += "F"
                else:
                    row += "."
            rows.append(row)
        return rows

    @cached_property
    def _cell_set(self) -> frozenset[Cell]:
        return frozenset(self.cells)


def robot_namespace(index: int) -> str:
    """ROS namespace of robot R<index> (1-based; R1 is the leader)."""
    return f"r{index}"


def _offsets(cells: Sequence[Cell], a: float, b: float) -> np.ndarray:
    centres = np.array([[ix * a, iy * b] for ix, iy in cells], dtype=float)
    return centres - centres.mean(axis=0)


def _validate_cells(cells: Sequence[Cell]) -> None:
    if len(cells) == 0:
        raise ConfigError("layout.cells", "empty: a structure needs at least the leader")
    seen: set[Cell] = set()
    for cell in cells:
        if cell in seen:
            raise ConfigError("layout.cells", f"duplicate cell {cell}")
        seen.add(cell)
    # Rigidly connected: modules join edge to edge, so every cell reaches the leader through
    # 4-neighbours.
    reached = {cells[0]}
    queue = deque([cells[0]])
    while queue:
        ix, iy = queue.popleft()
        for nb in ((ix + 1, iy), (ix - 1, iy), (ix, iy + 1), (ix, iy - 1)):
            if nb in seen and nb not in reached:
                reached.add(nb)
                queue.append(nb)
    if len(reached) != len(seen):
        lost = sorted(seen - reached)[0]
        raise ConfigError("layout.cells", f"not connected: cell {lost} has no edge-to-edge path to the leader")


def _order_followers(cells: Iterable[Cell]) -> list[Cell]:
    """Front to rear (x descending), then port to starboard (y descending)."""
    return sorted(cells, key=lambda c: (-c[0], -c[1]))


def layout_from_text(rows: Sequence[str], name: str = "custom") -> Layout:
    if isinstance(rows, str) or not isinstance(rows, Sequence) or not rows:
        raise ConfigError("layout.rows", "expected a non-empty list of strings such as ['FLF']")
    width = max(len(r) for r in rows)
    leaders: list[Cell] = []
    followers: list[Cell] = []
    for k, row in enumerate(rows):
        if not isinstance(row, str):
            raise ConfigError(f"layout.rows[{k}]", f"expected a string, got {row!r}")
        for j, ch in enumerate(row):
            cell = (len(rows) - 1 - k, width - 1 - j)
            if ch == "L":
                leaders.append(cell)
            elif ch == "F":
                followers.append(cell)
            elif ch != ".":
                raise ConfigError(f"layout.rows[{k}]", f"unknown character {ch!r} (use L, F or .)")
    if not leaders:
        raise ConfigError("layout.leader", "no leader: mark exactly one cell with L")
    if len(leaders) > 1:
        raise ConfigError("layout.leader", f"{len(leaders)} leaders: mark exactly one cell with L")
    return Layout(name, (leaders[0], *_order_followers(followers)))


def rectangle_layout(l: int, w: int, name: str | None = None) -> Layout:  # noqa: E741
    """An l x w rectangle (l along x), the leader in the middle (front/port when even)."""
    if l < 1 or w < 1:
        raise ConfigError("layout", f"an LxW layout needs L >= 1 and W >= 1, got {l}x{w}")
    leader = (l // 2, w // 2)
    followers = [(ix, iy) for ix in range(l) for iy in range(w) if (ix, iy) != leader]
    return Layout(name or f"{l}x{w}", (leader, *_order_followers(followers)))


def square_layout(n: int, name: str | None = None) -> Layout:
    """The most nearly square structure of ``n`` modules, for any n (a rectangle needs n = l * w, and
    ``--robots N`` gives a 17 x 1 line for 17): full rows of ``w`` modules, the last ``n mod w``
    as a partial row at the front, centred (rounded to port), with the leader in its middle; with
    no partial row the leader sits as in :func:`rectangle_layout`. ``w`` makes the bounding box
    closest to square, then smallest, then longer along x: N = 65 gives canal65's 8 x 8 array with
    the leader in front, N = 9 the 3 x 3 rectangle, N = 3 a 2 x 2 square less one corner."""
    if isinstance(n, bool) or not isinstance(n, int) or n < 1:
        raise ConfigError("layout", f"a squareN layout needs N >= 1, got {n!r}")

    def shape(w: int) -> tuple[int, int, int]:
        rows = -(-n // w)  # ceil
        return abs(rows - w), rows * w, w

    w = min(range(1, n + 1), key=shape)
    full, rest = divmod(n, w)
    if rest == 0:
        return rectangle_layout(full, w, name or f"square{n}")
    start = (w - rest + 1) // 2
    leader = (full, start + rest // 2)
    front = [(full, iy) for iy in range(start, start + rest) if (full, iy) != leader]
    followers = [(ix, iy) for ix in range(full) for iy in range(w)] + front
    return Layout(name or f"square{n}", (leader, *_order_followers(followers)))


def canal65_layout() -> Layout:
    """The paper's simulation: 64 followers in an 8 x 8 array, the leader attached at the front.
    With 8 columns the leader sits on column 4 from port (there is no middle column)."""
    rows = ["...L...."] + ["FFFFFFFF"] * 8
    return layout_from_text(rows, name="canal65")


PRESETS = {
    "series3": lambda: rectangle_layout(3, 1, "series3"),
    "parallel3": lambda: rectangle_layout(1, 3, "parallel3"),
    "canal65": canal65_layout,
    "single": lambda: rectangle_layout(1, 1, "single"),
}

_LXW = re.compile(r"^\s*(\d+)\s*[xX]\s*(\d+)\s*$")
_SQUARE = re.compile(r"^\s*square(\d+)\s*$")


def parse_layout(spec: str | Sequence[str]) -> Layout:
    """A preset name, an ``"LxW"`` or ``"squareN"`` string, or layout text rows."""
    if isinstance(spec, str):
        if spec in PRESETS:
            return PRESETS[spec]()
        match = _LXW.match(spec)
        if match:
            return rectangle_layout(int(match.group(1)), int(match.group(2)))
        match = _SQUARE.match(spec)
        if match:
            return square_layout(int(match.group(1)))
        raise ConfigError(
            "layout", f"unknown layout {spec!r}: use a preset ({', '.join(PRESETS)}), 'LxW', 'squareN' or rows of L/F/."
        )
    return layout_from_text(spec)
