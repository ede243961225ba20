"""Progress bars belong to terminals: in a log file each training phase is one line."""

import io

from benchmarks.progress import TqdmProgress


class Terminal(io.StringIO):
    def isatty(self):
        return True


def drive(progress):
    with progress:
        for phase, total in (("expert data", 200), ("ppo", 6000)):
            for done in range(0, total + 1, total // 50):
                progress(done, total, phase)


def test_a_log_file_gets_one_line_per_phase_and_no_carriage_returns():
    log = io.StringIO()
    drive(TqdmProgress(log))
    lines = log.getvalue().splitlines()
    assert "\r" not in log.getvalue() and len(lines) == 2
    assert lines[0].startswith("expert data: 200/200 in ") and lines[1].startswith("ppo: 6,000/6,000 in ")


def test_a_terminal_gets_a_live_bar():
    tty = Terminal()
    drive(TqdmProgress(tty))
    assert tty.getvalue().count("\r") > 10 and "ppo" in tty.getvalue()
