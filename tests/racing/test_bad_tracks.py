"""A malformed track file is refused in one line naming the file and the field; valid ones load as before."""

import copy
import json
import math
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from benchmarks.errors import ConfigError, DataFileError
from racing.catalogue import TRACKS
from racing.track import build_track, check_track_data, load_track, track_file
from racing.trackgen import track_data

OVAL = json.loads(track_file("oval").read_text())
POINTS = np.asarray(OVAL["centreline"])
SETTINGS = settings(max_examples=40, deadline=None)
PER_KIND = settings(max_examples=10, deadline=None)

NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])
NOT_A_NUMBER = st.one_of(st.text(max_size=3), st.none(), st.booleans(), st.lists(st.integers(), max_size=2))
NON_POSITIVE = st.one_of(st.floats(max_value=0.0, allow_nan=False, allow_infinity=False), NON_FINITE, NOT_A_NUMBER)
NEGATIVE = st.one_of(st.floats(max_value=-1e-9, allow_nan=False, allow_infinity=False), NON_FINITE, NOT_A_NUMBER)


def _strictly_convex_at(i: int) -> bool:
    """Points i-1 .. i+2 turn strictly left: swapping points i and i+1 makes two edges cross."""
    p = POINTS[[i - 1, i, i + 1, i + 2]]
    d = np.diff(p, axis=0)
    return bool(np.all(d[:-1, 0] * d[1:, 1] - d[:-1, 1] * d[1:, 0] > 1e-6))


CONVEX = [i for i in range(1, len(POINTS) - 2) if _strictly_convex_at(i)]


KINDS = [
    "short",
    "point",
    "point_type",
    "duplicate",
    "reversed",
    "crossing",
    "centreline_type",
    "half_width",
    "margin",
    "reference",
    "checkpoints",
    "missing",
    "unknown",
    "pit",
    "grid",
    "building",
    "inner_border",
    "top",
]


@st.composite
def corrupted(draw, kind):
    """``(data, field)``: the oval's data with one corruption of kind ``kind``, and the field the error must name."""
    data = copy.deepcopy(OVAL)
    pts = data["centreline"]
    if kind == "short":
        data["centreline"] = pts[: draw(st.integers(0, 2))]
        return data, "centreline"
    if kind in ("point", "point_type"):
        k, axis = draw(st.integers(0, len(pts) - 1)), draw(st.integers(0, 1))
        pts[k][axis] = draw(NON_FINITE if kind == "point" else NOT_A_NUMBER)
        return data, f"centreline[{k}]"
    if kind == "duplicate":
        k = draw(st.integers(0, len(pts) - 1))
        pts.insert(k + 1, list(pts[k]))
        return data, f"centreline[{k}]"
    if kind == "reversed":
        data["centreline"] = pts[::-1]
        return data, "counter-clockwise"
    if kind == "crossing":
        i = draw(st.sampled_from(CONVEX))
        pts[i], pts[i + 1] = pts[i + 1], pts[i]
        return data, "crosses edge"
    if kind == "centreline_type":
        data["centreline"] = draw(
            st.one_of(st.text(max_size=3), st.none(), st.integers(), st.dictionaries(st.text(), st.integers()))
        )
        return data, "centreline"
    if kind == "half_width":
        data["half_width"] = draw(st.one_of(NON_POSITIVE, st.lists(st.floats(1, 5), min_size=1, max_size=3)))
        return data, "half_width"
    if kind == "margin":
        key = draw(st.sampled_from(["outer_margin", "inner_margin"]))
        data[key] = draw(NEGATIVE)
        return data, key
    if kind == "reference":
        key = draw(st.sampled_from(["lap_time_ref", "speed_ref"]))
        data[key] = draw(NON_POSITIVE)
        return data, key
    if kind == "checkpoints":
        data["checkpoints"] = draw(st.one_of(st.integers(max_value=1), st.floats(2.5, 30), NOT_A_NUMBER))
        return data, "checkpoints"
    if kind == "missing":
        key = draw(st.sampled_from(sorted(set(OVAL) - {"description", "recipe"})))
        del data[key]
        return data, key
    if kind == "unknown":
        key = draw(st.text(min_size=1, max_size=8).filter(lambda k: k not in OVAL))
        data[key] = 1
        return data, repr(key)
    if kind == "pit":
        key = draw(st.sampled_from(["width", "ramp", "slot_spacing", "from_s", "to_s", "first_slot_s", "slots"]))
        if key in ("from_s", "to_s", "first_slot_s"):
            data["pit"][key] = draw(st.one_of(NON_FINITE, NOT_A_NUMBER))
        elif key == "slots":
            data["pit"][key] = draw(st.one_of(st.integers(max_value=0), st.floats(1.5, 4), NOT_A_NUMBER))
        else:
            data["pit"][key] = draw(NON_POSITIVE)
        return data, f"pit.{key}"
    if kind == "grid":
        key = draw(st.sampled_from(["slots", "first_s", "spacing", "lateral"]))
        data["grid"][key] = draw(st.one_of(NON_FINITE, NOT_A_NUMBER))
        return data, f"grid.{key}"
    if kind == "building":
        k = draw(st.integers(0, len(data["buildings"]) - 1))
        key = draw(st.sampled_from(["centre", "size", "angle"]))
        if key == "angle":
            bad = st.one_of(NON_FINITE, NOT_A_NUMBER)
        elif key == "size":
            bad = st.one_of(st.lists(NON_POSITIVE, min_size=2, max_size=2), st.lists(st.floats(1, 5), max_size=1))
        else:
            bad = st.one_of(
                st.lists(st.one_of(NON_FINITE, NOT_A_NUMBER), min_size=2, max_size=2),
                st.lists(st.floats(-5, 5), max_size=1),
            )
        data["buildings"][k][key] = draw(bad)
        return data, f"buildings[{k}].{key}"
    if kind == "inner_border":
        hi = draw(st.floats(-50, 50))
        data["inner_border"].append([hi + draw(st.floats(0.1, 10)), hi])
        return data, f"inner_border[{len(data['inner_border']) - 1}]"
    value = draw(st.one_of(st.lists(st.integers(), max_size=2), st.text(max_size=3), st.integers()))
    return value, "top level"


def _assert_one_line_naming(exc: BaseException, where: str, field: str) -> None:
    message = str(exc)
    assert isinstance(exc, DataFileError) and isinstance(exc, ConfigError)
    assert "\n" not in message and len(message) < 600, message
    assert message.startswith(where), message
    assert field in message, (field, message)


@pytest.mark.parametrize("kind", KINDS)
@PER_KIND
@given(data=st.data())
def test_a_corrupted_track_is_refused_naming_the_field(kind, data):
    data, field = data.draw(corrupted(kind))
    with pytest.raises(DataFileError) as info:
        check_track_data(data, "track file bad.json")
    _assert_one_line_naming(info.value, "track file bad.json", field)


@SETTINGS
@given(data=st.data())
def test_loading_a_corrupted_track_file_names_the_file(data):
    data, field = data.draw(corrupted(data.draw(st.sampled_from(KINDS))))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bad.json"
        path.write_text(json.dumps(data))  # NaN and inf are written as the NaN / Infinity literals json reads back
        with pytest.raises(DataFileError) as info:
            load_track(path)
    _assert_one_line_naming(info.value, f"track file {path}", field)


@SETTINGS
@given(text=st.text(max_size=30).filter(lambda t: _not_json(t)))
def test_a_track_file_that_is_not_json_is_refused(text, tmp_path_factory):
    path = tmp_path_factory.mktemp("t") / "bad.json"
    path.write_text(text)
    with pytest.raises(DataFileError) as info:
        load_track(path)
    _assert_one_line_naming(info.value, f"track file {path}", "not valid JSON")


def _not_json(text: str) -> bool:
    try:
        json.loads(text)
    except ValueError:
        return True
    return False


def test_a_missing_track_file_says_what_to_pass(tmp_path):
    with pytest.raises(DataFileError, match=r"does not exist; pass a shipped track.s name \(circuit, oval"):
        load_track(tmp_path / "nope.json")


@SETTINGS
@given(
    half_width=st.floats(0.5, 12.0),
    margins=st.tuples(st.floats(0.0, 5.0), st.floats(0.0, 5.0)),
    checkpoints=st.integers(2, 60),
    shift=st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)),
)
def test_valid_variations_of_a_shipped_track_still_load(half_width, margins, checkpoints, shift):
    data = copy.deepcopy(OVAL)
    data.update(half_width=half_width, outer_margin=margins[0], inner_margin=margins[1], checkpoints=checkpoints)
    data["centreline"] = (POINTS + np.asarray(shift)).tolist()
    check_track_data(data, "track")
    assert len(build_track(data).checkpoints) == checkpoints


@pytest.mark.parametrize("name", list(TRACKS))
def test_shipped_tracks_load_as_before(name):
    data = json.loads(track_file(name).read_text())
    check_track_data(data, name)
    loaded, built = load_track(name), build_track(data)
    assert np.array_equal(loaded.outer_border, built.outer_border)
    assert loaded.length == built.length and len(loaded.checkpoints) == data["checkpoints"]


@pytest.mark.parametrize("shapes", ["basic", "full"])
def test_generated_tracks_pass_the_check(shapes):
    for seed in range(5):
        check_track_data(track_data(seed, shapes), f"gen-{seed}")
