"""benchmarks.perf: interleaved timings, medians, per-repeat ratios; and `drivebench perf racing`."""

import json
import statistics

import pytest

from benchmarks.cli import main
from benchmarks.errors import ConfigError
from benchmarks.perf import PerfResult, Row, timed_repeats


class FakeClock:
    """A clock that each work advances by the seconds it is given, in call order."""

    def __init__(self):
        self.now = 0.0
        self.calls = []

    def __call__(self):
        return self.now

    def work(self, name, steps, seconds):
        durations = iter(seconds)

        def run():
            self.calls.append(name)
            self.now += next(durations)
            return steps

        return run


def test_timed_repeats_interleaves_and_divides_steps_by_seconds():
    clock = FakeClock()
    works = {"a": clock.work("a", 100, [2.0, 4.0, 1.0]), "b": clock.work("b", 30, [0.5, 0.5, 3.0])}
    rates = timed_repeats(works, 3, clock=clock)
    assert clock.calls == ["a", "b", "a", "b", "a", "b"]
    assert rates == {"a": [50.0, 25.0, 100.0], "b": [60.0, 60.0, 10.0]}


def test_a_ratio_is_the_median_of_the_per_repeat_ratios_not_the_ratio_of_medians():
    rows = (Row("x", "x", "env-steps/s", (1.0, 2.0, 3.0)), Row("y", "y", "env-steps/s", (1.0, 1.0, 6.0)))
    result = PerfResult.build(("t",), rows, ratios=(("x_over_y", "x / y", "x", "y"),))
    (ratio,) = result.ratios
    assert ratio.per_repeat == (1.0, 2.0, 0.5)
    assert ratio.median == 1.0  # the ratio of the medians would be 2.0 / 1.0
    assert [r.steps_per_s for r in result.rows] == [2.0, 1.0]
    doc = result.to_json("s", "drivebench perf s")
    assert doc["ratios"][0]["median"] == 1.0 and doc["rows"][1]["samples"] == [1.0, 1.0, 6.0]


@pytest.mark.parametrize(
    "build, match",
    [
        (lambda: timed_repeats({"a": lambda: 1}, 0), "repeats"),
        (lambda: timed_repeats({"a": lambda: 0}, 1), "steps"),
        (lambda: Row("a", "a", "steps/s", (1.0,)), "unit"),
        (lambda: PerfResult.build(("t",), (Row("a", "a", "env-steps/s", (1.0,)),), (("r", "r", "a", "b"),)), "'b'"),
        (
            lambda: PerfResult.build(
                ("t",), (Row("a", "a", "env-steps/s", (1.0,)), Row("b", "b", "env-steps/s", (1.0, 2.0)))
            ),
            "repeats",
        ),
    ],
)
def test_bad_perf_input_is_a_typed_error(build, match):
    with pytest.raises(ConfigError, match=match):
        build()


def test_perf_racing_writes_every_variant_and_every_ratio(tmp_path, capsys):
    path = tmp_path / "racing.json"
    assert main(["perf", "racing", "--steps", "40", "--repeats", "2", "--out", str(path)]) == 0
    printed = capsys.readouterr().out
    doc = json.loads(path.read_text())
    rows = {r["name"]: r for r in doc["rows"]}
    assert set(rows) == {
        "race_pymunk",
        "chipmunk",
        "physics",
        "race_numba",
        "vec8",
        "vec8_at_ends",
        "rays_numba",
        "rays_pymunk",
        "floor_numba",
        "floor_pymunk",
        "selfplay_gym",
        "selfplay_protocol",
        "predict_batch",
        "predict_each",
    }
    assert all(r["unit"] == "agent-steps/s" and len(r["samples"]) == 2 for r in rows.values())
    assert {(q["numerator"], q["denominator"]) for q in doc["ratios"]} == {
        ("race_numba", "race_pymunk"),
        ("chipmunk", "race_numba"),
        ("vec8", "race_numba"),
        ("vec8_at_ends", "race_numba"),
        ("rays_numba", "rays_pymunk"),
        ("floor_numba", "floor_pymunk"),
        ("chipmunk", "floor_numba"),
        ("selfplay_protocol", "selfplay_gym"),
        ("predict_batch", "predict_each"),
    }
    for q in doc["ratios"]:
        per_repeat = [
            a / b for a, b in zip(rows[q["numerator"]]["samples"], rows[q["denominator"]]["samples"], strict=True)
        ]
        assert q["median"] == pytest.approx(statistics.median(per_repeat), rel=1e-12)
        assert f"{q['median']:.1f}x" in printed
    assert "'oval'" in printed


def test_perf_racing_without_a_selfplay_model_leaves_those_rows_out(tmp_path):
    path = tmp_path / "racing.json"
    assert main(["perf", "racing", "--steps", "40", "--repeats", "1", "--selfplay-model", "", "--out", str(path)]) == 0
    names = {r["name"] for r in json.loads(path.read_text())["rows"]}
    assert "race_numba" in names and not any(n.startswith(("selfplay", "predict")) for n in names)
