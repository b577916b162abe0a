"""What every figure of a run's report shares: its label (scenario, seed, commit), the colours
that name a role (centre of mass, reference, leader, followers), how a team's series are drawn
(one line per robot, or for a large team the followers' mean in a percentile band) and how a
figure is saved (PNG at ``DPI`` and SVG). Entry points: :class:`RunLabel`, :func:`new_figure`,
:func:`draw_team`, :func:`save`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

DPI = 200  # a paper's figures: 200 dpi or more for the PNG; the SVG is vector
FORMATS = ("png", "svg")
# a team with more robots than this draws its followers as a mean in a band, not one line each
LARGE_TEAM = 12
BAND_PERCENTILES = (5.0, 95.0)

COM_COLOUR = "tab:blue"  # the structure's centre of mass (ground truth)
LEADER = dict(color="black", linewidth=1.6)
REFERENCE = dict(color="tab:red", linestyle="--", linewidth=1.2)
FOLLOWERS_MEAN_COLOUR = "tab:orange"
RAW_ALPHA = 0.25  # raw measurements: a faint background under the estimates
# tab20 without its blues, reds and greys (the centre of mass's, the reference's and the faint
# leader's colours), its dark shades first: distinct hues for the first 7 followers, 14 in all
_TAB20 = plt.get_cmap("tab20").colors
FOLLOWER_COLOURS = tuple(_TAB20[i] for i in (2, 4, 8, 10, 12, 16, 18, 3, 5, 9, 11, 13, 17, 19))


@dataclass(frozen=True)
class RunLabel:
    """Which run a figure shows: its scenario, seed and commit (``+dirty``: uncommitted changes)."""

    scenario: str
    seed: int | None
    commit: str

    @classmethod
    def from_manifest(cls, manifest: dict[str, Any]) -> "RunLabel":
        git = manifest.get("git") or {}
        sha = str(git.get("sha") or "unknown")[:9]
        dirty = "+dirty" if git.get("dirty") else ""
        return cls(str(manifest.get("scenario", "?")), manifest.get("seed"), sha + dirty)

    @property
    def text(self) -> str:
        return f"{self.scenario}, seed {self.seed}, commit {self.commit}"


def follower_colour(robot: int) -> tuple[float, float, float]:
    """Robot ``robot``'s (>= 2) colour: never the centre of mass's, the reference's or the leader's."""
    return FOLLOWER_COLOURS[(robot - 2) % len(FOLLOWER_COLOURS)]


def new_figure(label: RunLabel, subject: str, rows: int = 1, figsize: tuple[float, float] = (8.0, 5.0),
               **kwargs: Any) -> tuple[plt.Figure, Any]:
    """A figure titled with its subject and the run (constrained layout: an outside legend gets room)."""
    fig, axes = plt.subplots(rows, 1, figsize=figsize, layout="constrained", **kwargs)
    fig.suptitle(f"{subject}\n{label.text}", fontsize=10)
    return fig, axes


def fit_height(fig: plt.Figure, ax: Any, extra_in: float = 2.0, limits_in: tuple[float, float] = (4.0, 9.0)) -> None:
    """Resize ``fig`` (keeping its width) so that the equal-aspect map in ``ax`` fills its width:
    no band of white above and below a wide map. ``extra_in``: the title, labels and legend."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    width = fig.get_size_inches()[0]
    fig.set_size_inches(width, float(np.clip(0.85 * width * (y1 - y0) / max(x1 - x0, 1e-9) + extra_in, *limits_in)))


def legend_below(fig: plt.Figure, ax: Any, ncol: int = 4) -> None:
    """The figure's legend under its axes, where it covers no data (entries of ``ax``)."""
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncol=min(ncol, len(handles)), fontsize=7,
                   frameon=False)


def save(fig: plt.Figure, stem: Path) -> list[Path]:
    """``stem``.png (DPI) and ``stem``.svg; the figure is closed. The SVG keeps its text as text
    (``svg.fonttype`` none): editable in a paper's figure, searchable, and smaller than glyph paths."""
    paths = []
    with plt.rc_context({"svg.fonttype": "none"}):
        for ext in FORMATS:
            path = Path(stem).with_suffix("." + ext)
            fig.savefig(path, dpi=DPI)
            paths.append(path)
    plt.close(fig)
    return paths


def common_grid(series: dict[int, tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """Every robot's series on the times of the longest one: (t [T], values [R x T x C]), NaN where a
    robot has no sample around a time (before its first, after its last): its values are never
    extrapolated, only interpolated between its own samples."""
    robots = sorted(series)
    grid = max((series[k][0] for k in robots), key=len)
    channels = series[robots[0]][1].shape[1]
    out = np.full((len(robots), len(grid), channels), np.nan)
    for row, k in enumerate(robots):
        t, v = series[k]
        if len(t) == 0:
            continue
        inside = (grid >= t[0]) & (grid <= t[-1])
        for c in range(channels):
            out[row, inside, c] = np.interp(grid[inside], t, v[:, c])
    return grid, out


def band(values: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(mask, mean, low, high) over robots (axis 0) of ``values`` [R x T]: at the times where at
    least one robot has a value; low/high are the BAND_PERCENTILES."""
    mask = np.any(np.isfinite(values), axis=0)
    v = values[:, mask]
    low, high = np.nanpercentile(v, BAND_PERCENTILES, axis=0)
    return mask, np.nanmean(v, axis=0), low, high


def draw_team(axes: list[Any], series: dict[int, tuple[np.ndarray, np.ndarray]], what: str, raw: bool = False) -> None:
    """Each column of ``series`` (robot -> (t, [T x C])) on its axis: the leader (robot 1) bold,
    the followers one line each, or, for a team larger than LARGE_TEAM, their mean in the
    BAND_PERCENTILES band. ``raw``: the same, faint and thin, as a background for the raw
    measurements under their estimates (one legend entry). ``what`` names the series in the legend."""
    if not series:
        return
    followers = {k: s for k, s in series.items() if k != 1}
    faint = dict(alpha=RAW_ALPHA, linewidth=0.5) if raw else {}
    labels = iter([f"{what}, each robot (faint)"]) if raw else None

    def label(text: str) -> str | None:
        return next(labels, None) if labels is not None else text

    if len(series) > LARGE_TEAM and followers:
        grid, values = common_grid(followers)
        lo, hi = BAND_PERCENTILES
        for c, ax in enumerate(axes):
            mask, mean, low, high = band(values[:, :, c])
            text = f"{what}, followers {lo:g}-{hi:g} % ({len(followers)})"
            ax.fill_between(grid[mask], low, high, color="0.5" if raw else FOLLOWERS_MEAN_COLOUR,
                            alpha=0.15 if raw else 0.3, linewidth=0, label=text if c == 0 else None)
            if not raw:
                ax.plot(grid[mask], mean, color=FOLLOWERS_MEAN_COLOUR, linewidth=1.0,
                        label=f"{what}, followers' mean" if c == 0 else None)
        if raw:
            labels = iter([f"{what}, leader R1 (faint)"])  # the band carries the followers' entry
    else:
        for k, (t, v) in sorted(followers.items()):
            text = label(f"{what}, R{k}")
            for c, ax in enumerate(axes):
                ax.plot(t, v[:, c], color=follower_colour(k), **(faint or dict(linewidth=0.9)),
                        label=text if c == 0 else None)
    if 1 in series:
        t, v = series[1]
        text = label(f"{what}, leader R1")
        for c, ax in enumerate(axes):
            ax.plot(t, v[:, c], **dict(LEADER, **faint), label=text if c == 0 else None)
