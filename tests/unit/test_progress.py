"""The progress line and the phases of a run (pure: a fake clock, a string stream)."""

from __future__ import annotations

import io

from roboat_bringup.progress import Progress, clock_text, gap_text
from roboat_bringup.team import ProcessSpec, node_names


class Clock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def progress(duration_s: float = 60.0, period_s: float = 5.0) -> tuple[Progress, Clock, io.StringIO]:
    clock, out = Clock(), io.StringIO()
    return Progress(duration_s, stream=out, period_s=period_s, clock=clock), clock, out


def test_the_start_up_says_how_much_of_the_graph_is_ready_and_what_it_waits_for():
    line = gap_text(["/r12/imu: 0/1 publishers", "/r13/imu: 0/1 publishers"], 130)
    assert line == "128/130 ready; e.g. /r12/imu: 0/1 publishers and 1 more"
    assert gap_text(["/clock: 0/1 publishers"], 5).endswith("4/5 ready; e.g. /clock: 0/1 publishers")
    assert gap_text([], 8, "up") == "8/8 up"


def test_a_new_phase_is_said_at_once_and_a_long_one_again_every_period():
    p, clock, out = progress()
    p.phase("starting nodes", "0/8 up")
    clock.t += 1.0
    p.phase("starting nodes", "3/8 up")  # the same phase within the period: quiet
    clock.t += 4.5
    p.phase("starting nodes", "6/8 up")
    p.phase("waiting for the graph", "21/25 topics ready")  # a new one: at once
    assert out.getvalue().splitlines() == ["roboat run: starting nodes: 0/8 up",
                                           "roboat run: starting nodes: 6/8 up (6 s)",
                                           "roboat run: waiting for the graph: 21/25 topics ready"]


def test_the_rtf_is_the_run_time_over_the_wall_time_of_the_same_span():
    # a realtime --plant none run: its run time counted from the first estimate, 40 s before the start
    p, clock, out = progress(duration_s=100.0)
    p.restart()
    clock.t += 0.0006
    p.update(40.0, None)  # the first sample: the base, no rate yet (it was 'rtf 65095')
    assert "rtf   --" in out.getvalue() and "ETA   --" in out.getvalue()
    for _ in range(20):
        clock.t += 0.5
        p.update(40.0 + (clock.t - 100.0006), 0.05)
    last = out.getvalue().splitlines()[-1]
    assert "rtf   1.0" in last and "t =    50.0 / 100 s ( 50 %)" in last
    assert "ETA 0:50" in last and "position error 0.050 m" in last  # 50 s left at 1x


def test_a_lockstep_run_at_five_times_real_time_and_its_last_line():
    p, clock, out = progress(duration_s=65.0)
    p.restart()
    sim = 0.0
    for _ in range(52):  # 13 s of wall clock at 5x
        p.update(sim, 0.03)
        clock.t += 0.25
        sim += 1.25
    p.update(sim, 0.03, force=True)
    lines = out.getvalue().splitlines()
    assert len(lines) == 3 + 1  # a line every 5 s (at 0, 5, 10 s) and the forced last one
    assert lines[1].startswith("t =    25.0 / 65 s ( 38 %)   rtf   5.0   ETA 0:08")
    assert lines[-1].startswith("t =    65.0 / 65 s (100 %)   rtf   5.0   ETA 0:00")


def test_a_terminal_gets_one_line_rewritten_and_ended_before_the_next_phase():
    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    clock, out = Clock(), Tty()
    p = Progress(10.0, stream=out, clock=clock)
    p.restart()
    for _ in range(3):
        p.update(1.0, None)
        clock.t += 0.3
    p.phase("finalising the bag")
    text = out.getvalue()
    assert text.count("\r") == 3 and text.endswith("\nroboat run: finalising the bag\n")


def test_clock_text_and_the_full_names_of_a_teams_nodes():
    assert clock_text(65.4) == "1:05" and clock_text(3725) == "1:02:05" and clock_text(-3) == "0:00"
    specs = [ProcessSpec("recorder", ("recorder@=/p/recorder.yaml",), "events"),
             ProcessSpec("r1", ("ekf@r1=/p/ekf.yaml", "leader@r1=/p/leader.yaml"), "events"),
             ProcessSpec("plant", ("plant@sim=/p/plant.yaml",), "events")]
    assert node_names(specs) == ["/recorder", "/r1/ekf", "/r1/leader", "/sim/plant"]
