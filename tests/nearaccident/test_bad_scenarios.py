"""A malformed scenario file is refused in one line naming the file and the key; the committed ones load as before."""

import copy
import math
import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from benchmarks.errors import ConfigError, DataFileError
from nearaccident import family
from nearaccident.family import config as fc

FILES = family.scenario_files()
DATA = {path.name: yaml.safe_load(path.read_text()) for path in FILES}
SETTINGS = settings(max_examples=40, deadline=None)
PER_KIND = settings(max_examples=12, deadline=None)

NON_FINITE = st.sampled_from([math.nan, math.inf, -math.inf])
NOT_A_NUMBER = st.one_of(st.text(max_size=3), st.none(), st.booleans(), st.lists(st.integers(), max_size=2))
NEGATIVE = st.one_of(st.floats(max_value=-1e-6, allow_nan=False, allow_infinity=False), NON_FINITE, NOT_A_NUMBER)
NON_POSITIVE = st.one_of(st.floats(max_value=0.0, allow_nan=False, allow_infinity=False), NON_FINITE, NOT_A_NUMBER)


@st.composite
def bad_range(draw):
    low = draw(st.floats(-50, 50))
    return draw(
        st.one_of(
            st.just([low + draw(st.floats(0.1, 10)), low]),  # low > high
            st.lists(st.floats(-5, 5), max_size=1),  # not a pair
            st.lists(st.floats(-5, 5), min_size=3, max_size=4),
            st.tuples(NON_FINITE, st.floats(0, 5)).map(list),
            st.tuples(st.floats(0, 5), NOT_A_NUMBER).map(list),
            NOT_A_NUMBER.filter(lambda v: not isinstance(v, list)),
        )
    )


CONFIG_KINDS = ["range", "wait", "int", "nonneg", "positive", "approach", "bool", "behaviours", "occluders", "render"]
FILE_KINDS = ["unknown_key", "unknown_top", "id", "config_type", "top"]


@st.composite
def bad_config(draw, kind):
    """``(key, value)``: one config key and a value of kind ``kind`` it must refuse."""
    if kind == "range":
        return draw(st.sampled_from(fc._RANGE_KEYS)), draw(bad_range())
    if kind == "wait":
        key = draw(st.sampled_from(["ado_halt_wait_s", "ado_start_gap"]))
        return key, [draw(st.floats(-20, -0.01)), draw(st.floats(0, 5))]
    if kind == "int":
        value = st.one_of(st.integers(max_value=0), st.floats(1.5, 9.5), st.text(max_size=2), st.booleans())
        return draw(st.sampled_from(fc._INT_KEYS)), draw(value)
    if kind == "nonneg":
        return draw(st.sampled_from(fc._NONNEG_KEYS)), draw(NEGATIVE)
    if kind == "positive":
        return draw(st.sampled_from(fc._POSITIVE_KEYS)), draw(NON_POSITIVE)
    if kind == "approach":
        key = draw(st.sampled_from([*fc._STRING_KEYS, "ego_turn"]))
        return key, draw(
            st.one_of(
                st.text(max_size=6).filter(
                    lambda t: t not in ("north", "south", "east", "west", "straight", "left", "right")
                ),
                st.integers(),
                st.none(),
            )
        )
    if kind == "bool":
        return "ado_turn_pocket", draw(st.one_of(st.integers(), st.text(max_size=3), st.none()))
    if kind == "behaviours":
        return "ado_behaviours", draw(
            st.one_of(
                st.just({}),
                st.dictionaries(
                    st.text(min_size=1, max_size=5).filter(lambda b: b not in fc.BEHAVIOURS),
                    st.just(1.0),
                    min_size=1,
                    max_size=2,
                ),
                st.just({"run": 0.5}),  # does not sum to 1
                st.tuples(NON_FINITE).map(lambda p: {"run": p[0]}),
                st.tuples(st.floats(-1.0, -0.01)).map(lambda p: {"run": 1.0 - p[0], "yield": p[0]}),
                st.lists(st.text(max_size=3), max_size=2),
            )
        )
    if kind == "occluders":
        return "occluders", draw(
            st.one_of(
                st.text(min_size=1, max_size=3),
                st.lists(
                    st.lists(st.lists(st.floats(-9, 9), min_size=2, max_size=2), max_size=2), min_size=1, max_size=2
                ),
                st.just([[[0.0, 0.0], [1.0, 0.0], [math.nan, 1.0]]]),
            )
        )
    key = draw(st.sampled_from(sorted(fc._RENDER_TYPES)))
    return key, draw(st.one_of(st.text(min_size=1, max_size=3), st.lists(st.integers(), max_size=2)))


@st.composite
def corrupted(draw, kind):
    """``(data, must_name)``: a committed scenario's data with one corruption of kind ``kind``, and what the error must name."""
    name = draw(st.sampled_from(sorted(DATA)))
    data = copy.deepcopy(DATA[name])
    if kind in CONFIG_KINDS:
        key, value = draw(bad_config(kind))
        data["config"][key] = value
        return data, key
    if kind == "unknown_key":
        key = draw(st.text(min_size=1, max_size=10).filter(lambda k: k not in fc.allowed_keys()))
        data["config"][key] = 1.0
        return data, repr(key)
    if kind == "unknown_top":
        key = draw(st.text(min_size=1, max_size=10).filter(lambda k: k not in fc._FILE_KEYS))
        data[key] = "x"
        return data, repr(key)
    if kind == "id":
        data["id"] = draw(st.one_of(st.none(), st.integers(), st.text(max_size=8).filter(lambda t: "/" not in t)))
        return data, "id"
    if kind == "config_type":
        data["config"] = draw(
            st.one_of(st.lists(st.integers(), min_size=1, max_size=2), st.text(min_size=1, max_size=3))
        )
        return data, "config"
    top = st.one_of(st.lists(st.integers(), min_size=1, max_size=2), st.integers(), st.sampled_from(["text", "a b"]))
    return draw(top), "expected a mapping"


def _assert_one_line(exc: BaseException, where: str, must_name: str) -> None:
    message = str(exc)
    assert isinstance(exc, DataFileError) and isinstance(exc, ConfigError)
    assert "\n" not in message, message
    assert message.startswith(where), message
    assert must_name in message, (must_name, message)


@pytest.mark.parametrize("kind", CONFIG_KINDS + FILE_KINDS)
@PER_KIND
@given(data=st.data())
def test_a_corrupted_scenario_file_is_refused_naming_the_file_and_key(kind, data):
    data, must_name = data.draw(corrupted(kind))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bad.yaml"
        path.write_text(yaml.safe_dump(data))
        with pytest.raises(DataFileError) as info:
            fc.load_scenario(path)
    _assert_one_line(info.value, f"scenario file {path}", must_name)


@SETTINGS
@given(text=st.sampled_from(["id: [unclosed", "config: {a: 1", "a: b: c", "\tid: x", "id: x\n  - y\n: z"]))
def test_a_scenario_file_that_is_not_yaml_is_refused_in_one_line(text):
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bad.yaml"
        path.write_text(text)
        with pytest.raises(DataFileError) as info:
            fc.load_scenario(path)
        _assert_one_line(info.value, f"scenario file {path}", "not valid YAML")
        with pytest.raises(DataFileError) as info:
            family.register_scenarios(Path(tmp))
        _assert_one_line(info.value, f"scenario file {path}", "not valid YAML")


def test_a_missing_scenario_file_says_where_scenarios_live(tmp_path):
    with pytest.raises(DataFileError, match="does not exist; scenarios live in"):
        fc.load_scenario(tmp_path / "nope.yaml")


def test_two_files_with_one_id_are_refused(tmp_path):
    text = FILES[0].read_text().replace(DATA[FILES[0].name]["id"], "test/Twice-v0")
    (tmp_path / "a.yaml").write_text(text)
    (tmp_path / "b.yaml").write_text(text)
    with pytest.raises(DataFileError, match=r"b\.yaml: id 'test/Twice-v0' is already the id of another file"):
        family.register_scenarios(tmp_path)


def test_a_near_miss_key_is_suggested():
    with pytest.raises(ConfigError, match="did you mean 'ado_halt_wait_s' for 'ado_halt_wait'"):
        fc.check_keys({"ado_halt_wait": [1, 2]}, "here")


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_the_committed_scenarios_load_as_before(path):
    scenario = fc.load_scenario(path)
    assert scenario.env_id == DATA[path.name]["id"] and scenario.config == DATA[path.name]["config"]
    fc.env_config(scenario.env_id)  # the complete config passes validate


@SETTINGS
@given(
    name=st.sampled_from(sorted(DATA)),
    noise=st.floats(0.0, 2.0),
    cost=st.floats(0.0, 100.0),
    steps=st.integers(1, 1000),
    history=st.integers(1, 10),
    sensor=st.floats(1.0, 500.0),
)
def test_valid_variations_of_a_committed_scenario_still_load(name, noise, cost, steps, history, sensor):
    data = copy.deepcopy(DATA[name])
    data["config"].update(
        noise_position_m=noise, collision_cost_s=cost, max_steps=steps, history=history, sensor_range=sensor
    )
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / name
        path.write_text(yaml.safe_dump(data))
        assert fc.load_scenario(path).config["max_steps"] == steps
