"""``bench simulate``'s note column: why a speed target is met or missed, from the run's own numbers."""

from workbench.bench.simulate import _note

LOAD = "load average 3.00 2.00 1.00"


def test_a_met_target_says_by_how_much():
    assert _note(8.0, 4.0, 10.0, 2, 8.0, 8.0, "", LOAD) == "met with 2.0 s to spare"


def test_a_target_missed_only_on_the_wall_clock_blames_the_shared_cores():
    # 18 s CPU on 2 cores = 9 s ≤ 10 s, but 11.6 s of wall: it got 18 / (2 × 11.6) = 78 % of the cores
    note = _note(11.6, 9.0, 10.0, 2, 11.6, 18.0, "1.40 µs CPU per step and trajectory", LOAD)
    assert note.startswith("1.40 µs CPU per step and trajectory; missed on the wall clock only")
    assert "9.0 s ≤ 10 s" in note and "78% of 2 cores" in note and LOAD in note


def test_a_target_missed_on_cpu_says_by_how_much_and_whether_the_cores_were_shared_too():
    note = _note(40.0, 35.0, 30.0, 2, 40.0, 70.0, "", LOAD)  # 70 s CPU in 40 s on 2 cores: 88 % of them
    assert note.startswith("missed on CPU") and "35.0 s" in note and "1.17× the target" in note
    assert "88% of 2 cores" in note
    assert "of 2 cores" not in _note(36.0, 35.0, 30.0, 2, 36.0, 70.0, "", LOAD)  # 97 %: the cores were its own
