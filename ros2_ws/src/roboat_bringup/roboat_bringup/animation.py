"""``report/run.gif``: the run seen from above, from the plant's ground truth: every module's hull
(the leader's dark), the walls or canal banks, the reference path and where on it the structure
should be, the centre of mass's track so far.

Its cost is bounded whatever the run's length or team: at most MAX_FRAMES frames,
FRAME_WIDTH_IN wide at FRAME_DPI; the still parts (axes, walls, reference, legend) are drawn once
and each frame redraws only the moving artists over them (matplotlib's blitting: a FuncAnimation
saved through PillowWriter lays out and draws the whole figure several times per frame, which took
70 s instead of 2 for parallel3); all hulls are one PolyCollection whose vertices change per frame. A GIF written
with Pillow (a dependency of matplotlib; ffmpeg, for an MP4, is not on every machine), every frame
on the GIF_COLOURS-colour palette of the first (eight times quicker than a palette per frame).
Entry point: :func:`animate`.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402
from PIL import Image  # noqa: E402

from roboat_bringup.figure_style import COM_COLOUR, REFERENCE, RunLabel, legend_below, new_figure  # noqa: E402
from roboat_bringup.geometry import module_corners  # noqa: E402
from roboat_bringup.run_data import RunData  # noqa: E402

MAX_FRAMES = 150
FPS = 10  # a 150-frame animation plays in 15 s
FRAME_WIDTH_IN = 6.4
FRAME_HEIGHT_IN = (3.2, 6.4)  # the least and the most
FRAME_DPI = 80  # 512 pixels wide
MARGIN_M = 0.5  # around what the view holds
WALL_VIEW_M = 4.0  # walls this near the structure's path are in the view
LEADER_FACE = "0.15"
FOLLOWER_FACE = "tab:orange"
GIF_COLOURS = 64


def frame_indices(samples: int, max_frames: int = MAX_FRAMES) -> np.ndarray:
    """Indices of the samples shown: evenly spread, the first and the last included, at most ``max_frames``."""
    if samples <= 0:
        return np.zeros(0, dtype=int)
    return np.unique(np.linspace(0, samples - 1, min(samples, max_frames)).round().astype(int))


def view_limits(hulls: np.ndarray, reference_xy: np.ndarray | None,
                walls: list[np.ndarray]) -> tuple[tuple[float, float], tuple[float, float]]:
    """(x, y) limits that hold every hull corner of the run, the stretch of the reference it
    covered and the walls within WALL_VIEW_M of those, with MARGIN_M around: the structure is never
    cut off, the banks beside it are shown, the rest of a long canal is not."""
    pts = hulls.reshape(-1, 2)
    if reference_xy is not None and len(reference_xy):
        pts = np.concatenate([pts, reference_xy])
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    near = [w for w in (_densified(w) for w in walls) if len(w)]
    if near:
        w = np.concatenate(near)
        w = w[np.all((w >= lo - WALL_VIEW_M) & (w <= hi + WALL_VIEW_M), axis=1)]
        if len(w):
            lo, hi = np.minimum(lo, w.min(axis=0)), np.maximum(hi, w.max(axis=0))
    lo, hi = lo - MARGIN_M, hi + MARGIN_M
    return (float(lo[0]), float(hi[0])), (float(lo[1]), float(hi[1]))


def _densified(polyline: np.ndarray, step_m: float = 0.25) -> np.ndarray:
    """The points of ``polyline`` (K x 2) with points added every ``step_m`` along each segment."""
    w = np.asarray(polyline, dtype=float)
    if len(w) < 2:
        return w
    out = [w[:1]]
    for a, b in zip(w[:-1], w[1:]):
        k = max(1, int(np.ceil(np.linalg.norm(b - a) / step_m)))
        out.append(a + (b - a) * (np.arange(1, k + 1)[:, None] / k))
    return np.concatenate(out)


def frame_size_in(xlim: tuple[float, float], ylim: tuple[float, float]) -> tuple[float, float]:
    """The figure's size for the view's aspect: FRAME_WIDTH_IN wide, as tall as the map needs
    (within FRAME_HEIGHT_IN), plus room for the title, the labels and the legend below."""
    aspect = (ylim[1] - ylim[0]) / max(xlim[1] - xlim[0], 1e-9)
    return FRAME_WIDTH_IN, float(np.clip(0.85 * FRAME_WIDTH_IN * aspect + 1.9, *FRAME_HEIGHT_IN))


def animate(data: RunData, walls: list[np.ndarray], module_size: tuple[float, float], label: RunLabel,
            path: Path) -> Path | None:
    """Write the animation to ``path`` (a .gif); None (nothing written) for a run without truth poses."""
    if data.modules_eta.size == 0 or len(data.modules_t) == 0:
        return None
    frames = frame_indices(len(data.modules_t))
    t = data.modules_t
    hulls = module_corners(data.modules_eta[frames], *module_size)  # F x N x 4 x 2
    ref_xy = None
    if data.reference is not None:
        ref_eta, _, _ = data.reference.sample_many(t[frames])
        ref_xy = ref_eta[:, :2]
    xlim, ylim = view_limits(hulls, ref_xy, walls)
    fig, ax = new_figure(label, "Run from above (ground truth)", figsize=frame_size_in(xlim, ylim))
    fig.set_dpi(FRAME_DPI)
    for i, w in enumerate(walls):
        ax.plot(w[:, 0], w[:, 1], color="0.2", linewidth=2.0, label="walls" if i == 0 else None)
    if data.reference is not None:
        ax.plot(data.reference.eta[:, 0], data.reference.eta[:, 1], **REFERENCE, label="reference")
    n = hulls.shape[1]
    faces = [LEADER_FACE] + [FOLLOWER_FACE] * (n - 1)
    structure = PolyCollection(hulls[0], facecolors=faces, edgecolors="black", linewidths=0.3, alpha=0.85)
    ax.add_collection(structure)
    ax.plot([], [], "s", color=LEADER_FACE, label="leader R1")
    if n > 1:
        ax.plot([], [], "s", color=FOLLOWER_FACE, label=f"followers ({n - 1})")
    track, = ax.plot([], [], color=COM_COLOUR, linewidth=1.2, label="centre of mass (so far)")
    target, = ax.plot([], [], "x", color="tab:red", markersize=7, label="reference now")
    clock = ax.text(0.01, 0.98, "", transform=ax.transAxes, va="top", fontsize=8, family="monospace",
                    bbox=dict(facecolor="white", alpha=0.8, edgecolor="none", pad=1.0))
    ax.set_xlim(*xlim)
    ax.set_ylim(*ylim)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("x [m] (map, east)")
    ax.set_ylabel("y [m] (map, north)")
    legend_below(fig, ax, ncol=3)
    com = _com_track(data, t[frames])
    speedup = (t[frames[-1]] - t[frames[0]]) / max(len(frames) / FPS, 1e-9)
    ax.set_title(f"played at x{speedup:.1f}", fontsize=7, loc="right")

    dynamic = (structure, track, target, clock)
    for artist in dynamic:
        artist.set_animated(True)  # left out of the background
    canvas = fig.canvas
    canvas.draw()
    fig.set_layout_engine("none")  # the layout of the first draw, for every frame
    background = canvas.copy_from_bbox(fig.bbox)
    images, palette = [], None
    for j in range(len(frames)):
        structure.set_verts(hulls[j])
        if com is not None:
            track.set_data(com[: j + 1, 0], com[: j + 1, 1])
        if ref_xy is not None:
            target.set_data([ref_xy[j, 0]], [ref_xy[j, 1]])
        clock.set_text(f"t = {t[frames[j]]:5.1f} s")  # the only text drawn per frame: glyphs cost
        canvas.restore_region(background)
        for artist in dynamic:
            fig.draw_artist(artist)
        rgb = Image.frombuffer("RGBA", canvas.get_width_height(), bytes(canvas.buffer_rgba()), "raw", "RGBA", 0,
                               1).convert("RGB")
        if palette is None:  # the first frame has every colour (the legend shows the moving ones too)
            palette = rgb.quantize(GIF_COLOURS, method=Image.Quantize.FASTOCTREE)
        images.append(rgb.quantize(palette=palette, dither=Image.Dither.NONE))
    plt.close(fig)
    images[0].save(path, save_all=True, append_images=images[1:], duration=round(1000 / FPS), loop=0)
    return path


def _com_track(data: RunData, times: np.ndarray) -> np.ndarray | None:
    """The centre of mass's position at ``times`` (interpolated in its truth), None without truth."""
    if len(data.truth_t) == 0:
        return None
    return np.stack([np.interp(times, data.truth_t, data.truth_eta[:, i]) for i in (0, 1)], axis=1)
