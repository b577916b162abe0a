import numpy as np
import pytest

from roboat_model.errors import ConfigError
from roboat_model.layout import Layout, layout_from_text, parse_layout


def test_presets_have_the_papers_shapes(module):
    series, parallel, canal = (parse_layout(n) for n in ("series3", "parallel3", "canal65"))
    assert (series.l, series.w, series.robots) == (3, 1, 3)
    assert (parallel.l, parallel.w, parallel.robots) == (1, 3, 3)
    assert (canal.robots, canal.l, canal.w) == (65, 9, 8)
    # the leader is attached at the front of the 8 x 8 follower array
    assert canal.cells[0][0] == max(c[0] for c in canal.cells)
    assert sum(1 for c in canal.cells if c[0] == canal.cells[0][0]) == 1
    dims = canal.dims(module)
    assert dims.length_m == pytest.approx(9 * 0.90) and dims.width_m == pytest.approx(8 * 0.45)


def test_three_module_presets_put_the_leader_at_the_centre(module):
    for name in ("series3", "parallel3"):
        np.testing.assert_allclose(parse_layout(name).offsets(module)[0], [0.0, 0.0], atol=1e-12)


@pytest.mark.parametrize("spec", ["series3", "parallel3", "4x4", "3x5", "2x1", "1x1"])
def test_symmetric_layouts_have_centrosymmetric_offsets(module, spec):
    """Assumption 2: for every r_i there is a module at -r_i."""
    r = parse_layout(spec).offsets(module)
    np.testing.assert_allclose(r.sum(axis=0), 0.0, atol=1e-12)
    mirrored = {tuple(np.round(-x, 9)) for x in r}
    assert mirrored == {tuple(np.round(x, 9)) for x in r}


def test_offsets_are_in_body_axes_front_and_port_positive(module):
    lay = layout_from_text(["F", "L"])  # follower in front of the leader
    r = lay.offsets(module)
    assert r[1, 0] - r[0, 0] == pytest.approx(module.length_a_m)
    lay = layout_from_text(["FL"])  # follower to port (left) of the leader
    r = lay.offsets(module)
    assert r[1, 1] - r[0, 1] == pytest.approx(module.width_b_m)


def test_robots_are_numbered_leader_first(module):
    lay = parse_layout("canal65")
    assert lay.robot_names()[:2] == ["r1", "r2"]
    assert lay.to_text()[0] == "...L...."
    assert len(lay.to_text()) == 9


@pytest.mark.parametrize(
    "build, message",
    [
        (lambda: Layout("x", ()), r"^layout\.cells: empty"),
        (lambda: Layout("x", ((0, 0), (1, 0), (0, 0))), r"^layout\.cells: duplicate cell \(0, 0\)$"),
        (lambda: Layout("x", ((0, 0), (2, 0))), r"^layout\.cells: not connected: cell \(2, 0\)"),
        (lambda: layout_from_text(["FFF"]), r"^layout\.leader: no leader"),
        (lambda: layout_from_text(["LFL"]), r"^layout\.leader: 2 leaders"),
        (lambda: layout_from_text(["L.F"]), r"^layout\.cells: not connected"),
        (lambda: layout_from_text(["LX"]), r"^layout\.rows\[0\]: unknown character 'X'"),
        (lambda: parse_layout("octagon"), r"^layout: unknown layout 'octagon'"),
        (lambda: parse_layout("0x3"), r"^layout: an LxW layout needs"),
    ],
)
def test_invalid_layouts_are_rejected_with_the_field(build, message):
    with pytest.raises(ConfigError, match=message) as err:
        build()
    assert "\n" not in str(err.value)


def test_square_layouts_are_the_most_nearly_square_structure_of_any_n():
    """``squareN`` (the scaling bench's teams): N modules whatever N, in a bounding box at most one
    row from square and with at most one partial row, which sits at the front with the leader in
    its middle; without one it is the rectangle (the leader in the middle)."""
    for n in range(1, 140):
        lay = parse_layout(f"square{n}")
        assert lay.robots == n and lay.name == f"square{n}"
        assert abs(lay.l - lay.w) <= 1, (n, lay.l, lay.w)
        assert lay.l * lay.w - n < lay.w  # full rows of w, one partial row at most
        if lay.l * lay.w == n:
            assert lay.cells == parse_layout(f"{lay.l}x{lay.w}").cells
            continue
        front = max(c[0] for c in lay.cells)
        assert lay.cells[0][0] == front  # the leader is in the front row ...
        row = sorted(c[1] for c in lay.cells if c[0] == front)
        assert row == list(range(row[0], row[0] + len(row)))  # ... which is contiguous
        assert abs((row[0] + row[-1]) / 2 - (lay.w - 1) / 2) <= 0.5  # and centred
        assert abs(lay.cells[0][1] - (row[0] + row[-1]) / 2) <= 0.5  # the leader in its middle
    # N = 65 is the paper's 8 x 8 array with the leader in front; a full square is the rectangle
    assert parse_layout("square65").cells == parse_layout("canal65").cells
    assert parse_layout("square9").cells == parse_layout("3x3").cells
    assert parse_layout("square17").to_text() == [".L..", "FFFF", "FFFF", "FFFF", "FFFF"]
    assert parse_layout("square3").to_text() == ["L.", "FF"]


def test_a_square_layout_of_no_modules_is_refused():
    with pytest.raises(ConfigError, match=r"^layout: a squareN layout needs N >= 1, got 0$"):
        parse_layout("square0")
