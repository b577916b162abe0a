"""The report's figures and animation on a small synthetic run (no bag, no ROS): the files a paper
needs (PNG >= 200 dpi, SVG, a GIF), the run on every title, legends, colours, a large team as a
band, the estimates over the raw measurements, and a consensus axis that cuts nothing off."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.collections import PolyCollection
from PIL import Image

from roboat_bringup import animation, figure_style, figures
from roboat_bringup.figure_style import (BAND_PERCENTILES, COM_COLOUR, DPI, LARGE_TEAM, RAW_ALPHA, RunLabel,
                                         follower_colour)
from roboat_bringup.metrics import consensus_errors
from roboat_bringup.report import ANIMATION, write_figures
from roboat_bringup.run_data import RunData
from roboat_model.trajectory import Trajectory

DT_S = 0.1
DURATION_S = 16.0
SIZE = (0.9, 0.45)
POOL = [np.array([[0.0, 0.0], [12.0, 0.0], [12.0, 6.0], [0.0, 6.0], [0.0, 0.0]])]
MANIFEST = {"scenario": "parallel3", "seed": 7, "git": {"sha": "0123456789abcdef", "dirty": True}}
LABEL = RunLabel.from_manifest(MANIFEST)
FIGURES = ("trajectory", "orientation", "velocities", "forces", "consensus")


def synthetic_run(robots: int, seed: int = 3, spike: float = 0.0) -> RunData:
    """A structure moving east at 0.2 m/s with its robots side by side; wrenches that agree up to
    seeded noise (``spike``: one follower's force is off by that much, N, once)."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, DURATION_S, DT_S)
    eta = np.stack([1.0 + 0.2 * t, 3.0 + 0.0 * t, 0.01 * t], axis=1)
    nu = np.tile([0.2, 0.0, 0.01], (t.size, 1))
    offsets = 0.45 * (np.arange(robots) - (robots - 1) / 2.0)
    modules = np.stack([eta + np.array([0.0, dy, 0.0]) for dy in offsets], axis=1)
    wrench, estimated, measured = {}, {}, {}
    for k in range(1, robots + 1):
        w = np.stack([2.0 + 0.1 * k + rng.normal(0, 0.05, t.size), rng.normal(0, 0.05, t.size),
                      0.2 + rng.normal(0, 0.02, t.size)], axis=1)
        if spike and k == 2:
            w[t.size // 2 + 40, 0] += spike
        wrench[k] = (t, w)
        estimated[k] = (t, nu + 0.01 * k)
        measured[k] = (t, nu + rng.normal(0, 0.1, nu.shape))
    ref = Trajectory(t, eta, nu)
    return RunData(truth_t=t, truth_eta=eta, truth_nu=nu, modules_t=t, modules_eta=modules, wrench=wrench,
                   measured_nu=measured, reference=ref, message_count=0, messages_by_topic={}, diagnostics=[],
                   estimated_nu=estimated)


class Drawn:
    """One report drawn: its data, where it went, the files and every figure by name."""

    def __init__(self, data: RunData, out, from_s: float = 10.0) -> None:
        self.data, self.out, self.figs = data, out, {}
        original = figures.save

        def keep(fig, stem):
            self.figs[stem.name] = fig
            return original(fig, stem)

        out.mkdir()
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(figures, "save", keep)
            self.written = write_figures(out, data, MANIFEST, POOL, SIZE, None, from_s)


# drawn once per module: each report costs seconds (five figures twice, an animation)
SPIKE_FROM_S = 4.0


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """Three robots; one period where a follower's force is some 25 times the leader's off."""
    return Drawn(synthetic_run(3, spike=60.0), tmp_path_factory.mktemp("small") / "report", SPIKE_FROM_S)


@pytest.fixture(scope="module")
def large(tmp_path_factory):
    return Drawn(synthetic_run(LARGE_TEAM + 3), tmp_path_factory.mktemp("large") / "report")


def unsaved(monkeypatch) -> dict:
    """The figures the figures module would save, by stem name, none written (quicker)."""
    figs: dict = {}
    monkeypatch.setattr(figures, "save", lambda fig, stem: figs.setdefault(stem.name, fig) and [])
    return figs


def test_the_report_holds_each_figure_as_png_at_200_dpi_and_svg_and_an_animation(small):
    tmp_path = small.out.parent
    names = {p.name for p in small.written}
    assert names == {f"{f}.{ext}" for f in FIGURES for ext in ("png", "svg")} | {ANIMATION}
    for name in FIGURES:
        with Image.open(tmp_path / "report" / f"{name}.png") as png:
            assert min(png.info["dpi"]) >= DPI - 0.5 >= 199.5
        svg = (tmp_path / "report" / f"{name}.svg").read_text()
        assert svg.lstrip().startswith("<?xml") and "<svg" in svg
        assert "parallel3, seed 7, commit 012345678+dirty" in svg  # text kept as text
    with Image.open(tmp_path / "report" / ANIMATION) as gif:
        assert gif.format == "GIF" and 2 <= gif.n_frames <= animation.MAX_FRAMES


@pytest.mark.parametrize("team", ["small", "large"])
def test_every_figure_is_titled_with_the_run_and_has_a_legend(request, team):
    drawn = request.getfixturevalue(team)
    assert set(drawn.figs) == set(FIGURES)
    for name, fig in drawn.figs.items():
        assert "parallel3, seed 7, commit 012345678+dirty" in fig._suptitle.get_text(), name
        legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
        assert legends and all(len(lg.get_texts()) > 0 for lg in legends), name


@pytest.mark.parametrize("team", ["small", "large"])
def test_a_legend_covers_no_data(request, team):
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    for name, fig in request.getfixturevalue(team).figs.items():
        canvas = FigureCanvasAgg(fig)  # saved figures are closed: a canvas of their own to measure them
        canvas.draw()
        renderer = canvas.get_renderer()
        legends = list(fig.legends) + [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
        for legend in legends:
            box = legend.get_window_extent(renderer)
            for ax in fig.axes:
                overlap = box.intersection(box, ax.get_window_extent(renderer))
                assert overlap is None or overlap.width * overlap.height < 1.0, name


def line_colours(fig, prefix: str) -> dict[str, tuple]:
    from matplotlib.colors import to_rgb

    return {line.get_label(): to_rgb(line.get_color()) for ax in fig.axes for line in ax.get_lines()
            if line.get_label().startswith(prefix)}


def test_followers_have_their_own_colours_never_the_centre_of_mass_s(tmp_path, monkeypatch):
    from matplotlib.colors import to_rgb

    captured = unsaved(monkeypatch)
    data = synthetic_run(LARGE_TEAM)  # the largest team still drawn one line per robot
    figures.trajectory(data, POOL, SIZE, LABEL, tmp_path / "trajectory")
    figures.forces(data, LABEL, tmp_path / "forces")
    followers = line_colours(captured["trajectory"], "follower R")
    assert len(followers) == LARGE_TEAM - 1
    assert to_rgb(COM_COLOUR) not in followers.values()
    assert len(set(followers.values())) == LARGE_TEAM - 1  # each its own
    assert line_colours(captured["trajectory"], "centre of mass") == {"centre of mass": to_rgb(COM_COLOUR)}
    forces = line_colours(captured["forces"], "tau, R")
    assert len(forces) == LARGE_TEAM - 1 and to_rgb(COM_COLOUR) not in forces.values()
    assert forces["tau, R2"] == follower_colour(2) == followers["follower R2"]


def test_a_large_team_is_its_leader_and_its_followers_mean_in_a_band(large):
    robots, data, captured = LARGE_TEAM + 3, large.data, large.figs
    ax_x = captured["forces"].axes[0]
    lines = {line.get_label(): line for line in ax_x.get_lines()}
    assert set(lines) == {"tau, followers' mean", "tau, leader R1"}  # not one line per robot
    followers = np.stack([data.wrench[k][1][:, 0] for k in range(2, robots + 1)])
    np.testing.assert_allclose(lines["tau, followers' mean"].get_ydata(), followers.mean(axis=0))
    np.testing.assert_allclose(lines["tau, leader R1"].get_ydata(), data.wrench[1][1][:, 0])
    bands = [c for c in ax_x.collections if isinstance(c, PolyCollection)]
    assert len(bands) == 1
    low, high = np.percentile(followers, BAND_PERCENTILES, axis=0)
    y = bands[0].get_paths()[0].vertices[:, 1]
    assert np.isclose(y.min(), low.min()) and np.isclose(y.max(), high.max())
    # the trajectory: the followers' paths as one collection, not a legend entry each
    assert not line_colours(captured["trajectory"], "follower R")
    assert any(c.get_label() == f"followers' paths ({robots - 1})" for c in captured["trajectory"].axes[0].collections)


def test_velocities_are_the_estimates_over_the_raw_lidar_values_faint(small):
    data, captured = small.data, small.figs
    u_axis = captured["velocities"].axes[0]
    bold = [line for line in u_axis.get_lines() if line.get_label() == "estimate, leader R1"]
    assert len(bold) == 1
    np.testing.assert_allclose(bold[0].get_ydata(), data.estimated_nu[1][1][:, 0])
    raw = [line for line in u_axis.get_lines() if line.get_alpha() == RAW_ALPHA]
    assert len(raw) == 3  # each robot's raw LiDAR odometry, behind
    assert any(np.allclose(line.get_ydata(), data.measured_nu[1][1][:, 0]) for line in raw)
    estimates = [line for line in u_axis.get_lines() if line.get_label().startswith("estimate")]
    assert estimates and all(line.get_alpha() in (None, 1.0) for line in estimates)


def test_the_consensus_axis_shows_its_largest_error_and_the_metrics_median(small, tmp_path, monkeypatch):
    data, from_s = small.data, SPIKE_FROM_S
    ax_force = small.figs["consensus"].axes[0]
    run = next(line for line in ax_force.get_lines() if line.get_label() == "run")
    assert ax_force.get_ylim()[1] > run.get_ydata().max() > 5.0  # nothing cut off at 2.0
    assert ax_force.get_yscale() == "symlog" and "symlog" in ax_force.get_ylabel()
    median = next(line for line in ax_force.get_lines() if line.get_label().startswith("run's median"))
    expected = consensus_errors(data.wrench, from_s)["consensus_force_rel_error"]
    assert median.get_ydata()[0] == pytest.approx(expected)  # the median metrics.json reports
    # without a spike: a linear axis up to just above the largest value
    captured = unsaved(monkeypatch)
    figures.consensus(synthetic_run(3), LABEL, tmp_path / "consensus")
    ax_force = captured["consensus"].axes[0]
    run = next(line for line in ax_force.get_lines() if line.get_label() == "run")
    assert ax_force.get_yscale() == "linear"
    assert run.get_ydata().max() < ax_force.get_ylim()[1] <= 1.1 * run.get_ydata().max()


def test_consensus_scale_is_linear_unless_a_spike_would_squash_the_rest():
    rng = np.random.default_rng(0)
    bulk = rng.uniform(0.1, 0.4, 500)
    assert figures.consensus_scale(bulk) == ("linear", pytest.approx(1.08 * bulk.max()))
    scale, top = figures.consensus_scale(np.append(bulk, 5.0))
    assert scale == "symlog" and top > 5.0
    assert figures.consensus_scale(np.zeros(10)) == ("linear", 1.0)
    assert figures.consensus_scale(np.array([np.nan, 0.2])) == ("linear", pytest.approx(0.216))


def test_run_label_names_scenario_seed_and_commit():
    assert RunLabel.from_manifest(MANIFEST).text == "parallel3, seed 7, commit 012345678+dirty"
    clean = {"scenario": "canal65", "seed": 1, "git": {"sha": "abc", "dirty": False}}
    assert RunLabel.from_manifest(clean).text == "canal65, seed 1, commit abc"
    assert RunLabel.from_manifest({"scenario": "x", "seed": 2}).commit == "unknown"


def test_the_band_leaves_out_a_robot_where_it_has_no_sample():
    t = np.arange(5.0)
    series = {2: (t, np.ones((5, 3))), 3: (t[2:], 3.0 * np.ones((3, 3)))}
    grid, values = figure_style.common_grid(series)
    np.testing.assert_array_equal(grid, t)
    assert np.isnan(values[1, :2, 0]).all()  # never extrapolated
    mask, mean, low, high = figure_style.band(values[:, :, 0])
    assert mask.all()
    np.testing.assert_allclose(mean, [1, 1, 2, 2, 2])


def test_animation_frames_are_bounded_and_spread_over_the_whole_run():
    idx = animation.frame_indices(1651)
    assert len(idx) == animation.MAX_FRAMES and idx[0] == 0 and idx[-1] == 1650
    assert np.all(np.diff(idx) > 0)
    np.testing.assert_array_equal(animation.frame_indices(4), [0, 1, 2, 3])
    assert animation.frame_indices(0).size == 0


def test_animation_view_holds_the_structure_and_the_walls_beside_it_not_far_ones():
    hulls = np.array([[[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]]])
    near = np.array([[-5.0, 3.0], [6.0, 3.0]])  # a bank 2 m beside it, longer than the view
    far = np.array([[0.0, 40.0], [1.0, 40.0]])
    (x0, x1), (y0, y1) = animation.view_limits(hulls, None, [near, far])
    m = animation.MARGIN_M
    assert (x0, y0) == pytest.approx((-animation.WALL_VIEW_M - m, -m))
    assert x1 == pytest.approx(1.0 + animation.WALL_VIEW_M + m) and y1 == pytest.approx(3.0 + m)


def test_a_large_team_s_animation_moves_in_bounded_frames_and_a_run_without_truth_has_none(tmp_path):
    data = synthetic_run(65)
    out = animation.animate(data, POOL, SIZE, LABEL, tmp_path / ANIMATION)
    with Image.open(out) as gif:
        assert gif.n_frames == min(len(data.modules_t), animation.MAX_FRAMES)
        first = np.asarray(gif.convert("RGB"))
        gif.seek(gif.n_frames - 1)
        last = np.asarray(gif.convert("RGB"))
    assert not np.array_equal(first, last)  # the structure moved
    empty = RunData(np.zeros(0), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0), np.zeros((0, 0, 3)), {}, {}, None,
                    0, {}, [])
    assert animation.animate(empty, POOL, SIZE, LABEL, tmp_path / "none.gif") is None
    assert not (tmp_path / "none.gif").exists()


def test_a_run_without_reference_or_followers_still_gets_every_figure(tmp_path, monkeypatch):
    full = synthetic_run(1)
    bare = RunData(full.truth_t, full.truth_eta, full.truth_nu, full.modules_t, full.modules_eta,
                   {1: full.wrench[1]}, {}, None, 0, {}, [])  # one robot, no reference, no estimates
    captured = unsaved(monkeypatch)
    written = write_figures(tmp_path, bare, MANIFEST, [], SIZE, None, 10.0)
    assert set(captured) == set(FIGURES) and [p.name for p in written] == [ANIMATION]
    for name, fig in captured.items():
        assert "parallel3, seed 7" in fig._suptitle.get_text(), name
    consensus = captured["consensus"].axes[0]
    assert [t.get_text() for t in consensus.texts] == ["no followers' wrenches recorded"]
