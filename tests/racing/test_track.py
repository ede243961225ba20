import json
import shutil

import gymnasium as gym
import numpy as np
import pytest

import racing
from benchmarks.errors import ConfigError
from racing.catalogue import TRACKS, TRACKS_DIR
from racing.track import Wall, centreline_from_recipe, load_track, rebuild


@pytest.mark.parametrize("name", TRACKS)
def test_track_is_complete(name):
    t = load_track(name)
    assert len(t.grid_slots) == 5 and len(t.pit_slots) == 5
    assert len(t.checkpoints) >= 10 and t.checkpoints[0].s == 0.0
    assert all(a.s < b.s for a, b in zip(t.checkpoints, t.checkpoints[1:], strict=False))
    segs, kinds = t.static_segments()
    assert set(kinds) == set(Wall)
    assert len(segs) < 300  # arcs every 6 degrees, straights in 25 m pieces: the lidar stays cheap
    # Every checkpoint spans the asphalt at its arc length: its centre projects onto the centreline near s.
    proj = t.project(np.array([cp.centre for cp in t.checkpoints]))
    assert np.allclose(proj[:, 0], [cp.s for cp in t.checkpoints], atol=1e-6)


def test_grid_and_pit_are_behind_the_line_and_off_the_racing_line():
    t = load_track("oval")
    grid = t.project(t.grid_slots[:, :2])
    assert np.all(grid[:, 0] > t.length / 2)  # behind the line (s wraps around)
    pit = t.project(t.pit_slots[:, :2])
    assert np.all(pit[:, 1] < -t.half_width[0])  # outside the asphalt, towards the outer wall


def test_oval_has_the_papers_parts():
    t = load_track("oval")
    assert len(t.buildings) >= 3 and len(t.inner_borders) == 2  # inner walls on both bends
    assert t.length == pytest.approx(2 * 140 + 2 * np.pi * 45, rel=1e-3)


def test_circuit_has_varied_curvature():
    t = load_track("circuit")
    seg = np.diff(np.vstack([t.centreline, t.centreline[:1]]), axis=0)
    lengths = np.linalg.norm(seg, axis=1)
    turn = np.abs(np.diff(np.unwrap(np.arctan2(seg[:, 1], seg[:, 0]))))
    radius = lengths[1:] / np.maximum(turn, 1e-9)
    assert radius.min() < 20  # hairpins
    assert np.any(
        np.diff(np.sign(np.diff(np.unwrap(np.arctan2(seg[:, 1], seg[:, 0]))))) != 0
    )  # turns both ways (chicane)
    best = run = 0.0
    for k in range(2 * len(turn)):  # longest straight, wrapping round the start line
        run = run + lengths[k % len(turn) + 1] if turn[k % len(turn)] < 1e-6 else 0.0
        best = max(best, run)
    assert best >= 200.0  # the long straight


def test_unknown_track_is_a_config_error():
    with pytest.raises(ConfigError, match="oval"):
        load_track("monza")


def test_shipped_tracks_are_the_files_and_each_has_an_env_id():
    assert TRACKS == tuple(sorted(p.stem for p in TRACKS_DIR.glob("*.json"))) and {"oval", "circuit"} <= set(TRACKS)
    assert racing.ENV_IDS == {racing.env_id(t): t for t in TRACKS}
    assert racing.env_id("oval") == "racing/Oval-v0" and racing.env_id("circuit") == "racing/Circuit-v0"
    for env_id, track in racing.ENV_IDS.items():
        assert gym.spec(env_id).kwargs["track"] == track
        assert load_track(track).name == track  # the file's name is the track's name


@pytest.mark.parametrize("name", TRACKS)
def test_committed_centreline_is_its_recipe(name):
    data = json.loads((TRACKS_DIR / f"{name}.json").read_text())
    assert centreline_from_recipe(data["recipe"]) == data["centreline"]
    assert rebuild(name, check=True)  # and the file is exactly what the tool writes


def test_rebuild_tool_rewrites_a_stale_centreline(tmp_path):
    from racing.track import main

    path = tmp_path / "oval.json"
    shutil.copy(TRACKS_DIR / "oval.json", path)
    data = json.loads(path.read_text())
    data["centreline"][3][0] += 0.5
    path.write_text(json.dumps(data))
    assert main(["--rebuild", str(path), "--check"]) == 1  # stale: reported, not written
    assert main(["--rebuild", str(path)]) == 0
    assert path.read_text() == (TRACKS_DIR / "oval.json").read_text()
    assert main(["--rebuild", str(path), "--check"]) == 0
