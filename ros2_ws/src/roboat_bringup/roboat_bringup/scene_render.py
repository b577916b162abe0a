"""A still of what a 3D viewer shows of a run's bag, drawn with matplotlib (not a Foxglove screenshot).

``python -m roboat_bringup.scene_render RUN_DIR OUT.png [--t SECONDS]`` reads the bag with rosbags'
reader (not this project's writer) and draws, at the bag time ``t`` after its start: the markers
of ``/roboat/scene`` placed by the ``/tf`` transforms of their frames (the newest at or before
``t``; the frame-locked hulls and labels in ``r<k>/base_link``), each ``r<k>/ekf/base_link`` and
the ``structure`` frame as axes, and the newest ``/r1/nmpc/path``. Only what the bag holds is
drawn, so the still shows what a viewer would place; the look (camera, colours of the axes) is
matplotlib's. The README's image of the 3D view is made this way.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402

NS_PER_S = 1_000_000_000
AXIS_M = 0.6  # the drawn length of a frame's x and y axes


def rotation(q: Any) -> np.ndarray:
    """The rotation matrix of a geometry_msgs Quaternion."""
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def read_bag(bag: Path, t_s: float) -> tuple[dict[str, tuple[np.ndarray, np.ndarray]], list[Any], Any, float]:
    """(frame -> (R, p) in map, the scene's markers, the newest NMPC path, the instant [s from the
    bag's start]) at ``t_s`` from the start."""
    frames: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    markers: list[Any] = []
    path = None
    with AnyReader([bag]) as reader:
        until = reader.start_time + int(t_s * NS_PER_S)
        wanted = [c for c in reader.connections if c.topic in ("/tf", "/roboat/scene", "/r1/nmpc/path")]
        for conn, log_ns, raw in reader.messages(connections=wanted, stop=until + 1):
            msg = reader.deserialize(raw, conn.msgtype)
            if conn.topic == "/tf":
                for t in msg.transforms:
                    tr = t.transform.translation
                    frames[t.child_frame_id] = (rotation(t.transform.rotation), np.array([tr.x, tr.y, tr.z]))
            elif conn.topic == "/roboat/scene":
                markers = list(msg.markers)
            else:
                path = msg
        start = reader.start_time
    return frames, markers, path, (until - start) / NS_PER_S


def _box(rot: np.ndarray, p: np.ndarray, size: tuple[float, float, float]) -> list[np.ndarray]:
    a, b, h = (s / 2 for s in size)
    c = np.array([[sx * a, sy * b, sz * h] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) @ rot.T + p
    faces = ((0, 1, 3, 2), (4, 5, 7, 6), (0, 1, 5, 4), (2, 3, 7, 6), (0, 2, 6, 4), (1, 3, 7, 5))
    return [c[list(f)] for f in faces]


def _run_name(run_dir: Path) -> str:
    """scenario, seed and commit from the run's manifest, else the directory's name."""
    try:
        m = json.loads((run_dir / "manifest.json").read_text())
        return f"{m['scenario']}, seed {m['seed']}, {m['git']['sha'][:7]}{'+' if m['git'].get('dirty') else ''}"
    except (OSError, ValueError, KeyError, TypeError):
        return run_dir.name


def render(run_dir: Path, out: Path, t_s: float) -> Path:
    frames, markers, path, at_s = read_bag(Path(run_dir) / "bag", t_s)
    fig = plt.figure(figsize=(10, 6.5))
    ax = fig.add_subplot(projection="3d", computed_zorder=False)  # drawn in order: walls, hulls, axes, text
    identity = (np.eye(3), np.zeros(3))
    for m in markers:
        rot, p = frames.get(m.header.frame_id, identity) if m.header.frame_id != "map" else identity
        colour = (m.color.r, m.color.g, m.color.b, m.color.a)
        offset = np.array([m.pose.position.x, m.pose.position.y, m.pose.position.z])
        if m.type == 1:  # CUBE
            ax.add_collection3d(Poly3DCollection(_box(rot, p + rot @ offset, (m.scale.x, m.scale.y, m.scale.z)),
                                                 facecolor=colour, edgecolor="0.15", linewidth=0.5, zorder=2))
        elif m.type == 4:  # LINE_STRIP
            xyz = np.array([[q.x, q.y, q.z] for q in m.points]) @ rot.T + p
            ax.plot(*xyz.T, color=colour, linewidth=3.0 if m.ns == "walls" else 1.4,
                    label={"walls": "walls (/roboat/scene)", "reference": "reference path"}.get(m.ns))
        elif m.type == 9:  # TEXT_VIEW_FACING
            ax.text(*(p + rot @ offset), m.text, fontsize=8, ha="center", zorder=5)
    drawn = False
    for name, (rot, p) in frames.items():
        if name.endswith("/ekf/base_link") or name == "structure":
            for axis, colour in ((0, "tab:red"), (1, "tab:cyan")):
                ax.plot(*np.stack([p, p + AXIS_M * rot[:, axis]]).T, color=colour, linewidth=1.2, zorder=4,
                        label=None if drawn else ("frame axes x, y: r<k>/ekf/base_link, structure" if axis == 0
                                                  else None))
            drawn = True
    if path is not None and path.poses:
        xyz = np.array([[s.pose.position.x, s.pose.position.y, 0.02] for s in path.poses])
        ax.plot(*xyz.T, color="tab:orange", linewidth=1.8, label="/r1/nmpc/path", zorder=3)
    walls = [np.array([[q.x, q.y] for q in m.points]) for m in markers if m.ns == "walls"]
    everything = np.concatenate(walls) if walls else np.array([p[:2] for _r, p in frames.values()])
    lo, hi = everything.min(axis=0) - 0.5, everything.max(axis=0) + 0.5
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(-0.5, 1.0)
    ax.set_box_aspect((hi[0] - lo[0], hi[1] - lo[1], 1.5))
    ax.view_init(elev=42, azim=-75)
    ax.set_xlabel("x [m] (map)")
    ax.set_ylabel("y [m]")
    ax.set_zticks([])
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(f"{_run_name(Path(run_dir))}: the bag's /tf and /roboat/scene at t = {at_s:.1f} s\n"
                 "(drawn with matplotlib from the bag; hulls placed by r<k>/base_link, axes: r<k>/ekf/base_link, "
                 "structure)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=150)
    plt.close(fig)
    return Path(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--t", type=float, default=40.0, help="seconds after the bag's start")
    args = parser.parse_args(argv)
    render(args.run_dir, args.out, args.t)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
