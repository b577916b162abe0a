"""The terminal's echo of the nodes' output: a team's identical start-up lines fold per node type."""

import io
import threading

from roboat_bringup.echo import NodeEcho, fold_key

FOLLOWER = "[INFO] [1797571005.41988] [r{k}.follower]: paper law, paper_corrected model, N = 65\n"


def test_identical_start_up_lines_of_a_node_type_become_one_line_with_the_count():
    out = io.StringIO()
    echo = NodeEcho(out)
    for k in range(2, 66):
        echo.write(f"robots-{(k - 1) // 9 * 9 + 1}", FOLLOWER.format(k=k))
    echo.write("robots-1-9", "[INFO] [1797571005.3] [r1.leader]: leader: N = 65, solver sqp\n")
    assert out.getvalue() == ""  # held until the start-up ends
    echo.end_startup()
    assert out.getvalue().splitlines() == [
        "[follower x64] [INFO] paper law, paper_corrected model, N = 65",
        # a line that came once is echoed as it came, with its process
        "[robots-1-9] [INFO] [1797571005.3] [r1.leader]: leader: N = 65, solver sqp",
    ]


def test_warnings_errors_and_other_output_are_never_folded_nor_held():
    out = io.StringIO()
    echo = NodeEcho(out)
    warning = "[WARN] [1797571005.5] [r{k}.follower]: model_scale 1.1 >= N/(N-1): the consensus law diverges\n"
    for k in (2, 3):
        echo.write(f"r{k}", warning.format(k=k))
        echo.write(f"r{k}", "[ERROR] [1797571005.6] [r{k}.ekf]: boom\n".replace("{k}", str(k)))
        echo.write(f"r{k}", "Traceback (most recent call last):\n")
    lines = out.getvalue().splitlines()
    assert len(lines) == 6 and lines[0] == "[r2] " + warning.format(k=2).rstrip("\n")
    assert lines[2] == "[r2] Traceback (most recent call last):" == lines[5].replace("[r3]", "[r2]")


def test_different_messages_or_node_types_stay_apart_and_nothing_folds_after_the_start_up():
    out = io.StringIO()
    echo = NodeEcho(out)
    echo.write("r2", FOLLOWER.format(k=2))
    echo.write("r3", FOLLOWER.format(k=3).replace("N = 65", "N = 3"))
    echo.write("r3", FOLLOWER.format(k=3).replace("follower]", "ekf]"))
    echo.end_startup()
    assert len(out.getvalue().splitlines()) == 3 and "x" not in out.getvalue().split("]")[0]
    echo.write("r4", FOLLOWER.format(k=4))
    echo.write("r5", FOLLOWER.format(k=5))
    echo.end_startup()  # safe twice: nothing held is printed again
    assert out.getvalue().splitlines()[3:] == ["[r4] " + FOLLOWER.format(k=4).rstrip("\n"),
                                               "[r5] " + FOLLOWER.format(k=5).rstrip("\n")]


def test_the_fold_key_is_level_node_type_and_message():
    assert fold_key(FOLLOWER.format(k=7)) == ("INFO", "follower", "paper law, paper_corrected model, N = 65")
    assert fold_key("[INFO] [1.5] [sim.plant]: plant: started (lockstep)") == ("INFO", "plant", "plant: started (lockstep)")
    assert fold_key("[WARN] [1.5] [r2.follower]: late") is None
    assert fold_key("plain output") is None


def test_many_processes_echo_at_once_and_every_line_is_counted():
    out = io.StringIO()
    echo = NodeEcho(out)
    threads = [threading.Thread(target=lambda k=k: [echo.write(f"p{k}", FOLLOWER.format(k=k)) for _ in range(50)])
               for k in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    echo.end_startup()
    assert out.getvalue() == "[follower x400] [INFO] paper law, paper_corrected model, N = 65\n"
