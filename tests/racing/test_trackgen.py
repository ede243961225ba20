"""The track generator: every generated track is a complete, valid, raceable track."""

import json
import math
from dataclasses import fields
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import racing
from benchmarks.errors import ConfigError
from racing.heuristic import HeuristicDriver
from racing.protocol import run_race
from racing.track import build_track, load_track, rebuild, turtle_centreline
from racing.trackgen import (
    HAIRPIN_RADIUS,
    HELDOUT_TRACK_SEEDS,
    LARGE_HELDOUT_TRACK_SEEDS,
    PIECE,
    SHAPES,
    STRAIGHT_AFTER_LINE,
    STRAIGHT_BEFORE_LINE,
    TRAIN_TRACK_SEEDS,
    TrackGenerationError,
    TrackParams,
    border_crossings,
    check_heldout,
    generate_track,
    main,
    track_data,
)
from racing.trackgen_env import ProceduralRacingEnv

SEEDS = [0, 7, 19, 123, 4242]
VALIDATION = "docs/results/racing/tracks/validation.json"


@pytest.fixture(scope="module", params=SEEDS)
def generated(request):
    return request.param, track_data(request.param), generate_track(request.param)


def _min_radius(track, window=3.0):
    """Tightest turn [m]: the least window / heading change over ``window`` m of the smoothed centreline heading."""
    s = np.arange(0.0, track.length, 0.5)
    return window / np.abs(track.smooth_heading(s + window / 2) - track.smooth_heading(s - window / 2)).max()


def test_generate_track_is_public_and_deterministic():
    assert racing.generate_track is not generate_track  # the lazy wrapper: `import racing` stays quick
    a, b = racing.generate_track(7), generate_track(7)
    assert a.name == "gen-7" and np.array_equal(a.centreline, b.centreline)
    assert track_data(7) == track_data(7)
    assert not np.array_equal(generate_track(8).centreline[:5], a.centreline[:5])


def test_closed_loop_counter_clockwise(generated):
    _, data, t = generated
    turns = [c[2] for c in data["recipe"] if c[0] == "A"]
    assert sum(turns) == pytest.approx(360.0, abs=1e-9)  # one counter-clockwise lap
    raw = turtle_centreline(data["recipe"] + [["S", 1e-3]])  # keep the closing point: the turtle returns to the start
    assert np.linalg.norm(raw[-2] - raw[0]) < 1e-6
    closing = np.linalg.norm(t.centreline[-1] - t.centreline[0])
    assert 0.0 < closing <= PIECE + 1e-6
    area = 0.5 * np.sum(
        t.centreline[:, 0] * np.roll(t.centreline[:, 1], -1) - np.roll(t.centreline[:, 0], -1) * t.centreline[:, 1]
    )
    assert area > 0  # counter-clockwise: the infield is on the left


def test_no_border_crosses_itself_or_another(generated):
    _, _, t = generated
    assert border_crossings(t) == 0


def test_border_check_finds_a_crossing():
    # A figure-of-eight centreline crosses itself; a track squeezed so its parts overlap crosses its walls.
    figure8 = [["S", 60, 20], ["A", 30, 270], ["S", 60, 20], ["A", 30, -270]]
    data = track_data(0)
    data["recipe"] = figure8
    data["centreline"] = np.round(turtle_centreline(figure8), 4).tolist()
    data["inner_border"], data["buildings"] = [], []
    assert border_crossings(build_track(data)) > 0
    squeezed = dict(track_data(0), centreline=(np.asarray(track_data(0)["centreline"]) * [1.0, 0.05]).tolist())
    assert border_crossings(build_track(squeezed)) > 0


def test_curvature_bound_and_length_range(generated):
    _, data, t = generated
    p = TrackParams()
    assert all(p.min_radius - 1e-9 <= c[1] <= p.max_radius + 1e-9 for c in data["recipe"] if c[0] == "A")
    assert all(abs(c[2]) <= p.max_turn_deg + 1e-9 for c in data["recipe"] if c[0] == "A")
    assert _min_radius(t) >= 0.99 * p.min_radius  # as discretised (6-degree arc pieces)
    assert p.min_length <= t.length <= p.max_length
    assert np.all(t.half_width == 7.0) and t.half_width[0] == load_track("oval").half_width[0]


def test_parameters_are_respected_and_checked():
    t = generate_track(3, min_length=700, max_length=760, min_radius=30, buildings=0)
    assert 700 <= t.length <= 760 and len(t.buildings) == 0
    assert all(c[1] >= 30 for c in track_data(3, min_radius=30)["recipe"] if c[0] == "A")
    with pytest.raises(ConfigError, match="allowed.*min_radius"):
        generate_track(0, min_radus=30)
    with pytest.raises(ConfigError, match="min_radius"):
        generate_track(0, min_radius=5)
    with pytest.raises(ConfigError, match="seed"):
        generate_track(-1)
    with pytest.raises(TrackGenerationError, match="no valid track"):
        generate_track(0, min_length=235, max_length=240, max_turn_deg=30)


def test_checkpoints_in_order_across_the_track(generated):
    _, _, t = generated
    cps = t.checkpoints
    assert cps[0].s == 0.0 and [c.index for c in cps] == list(range(len(cps)))
    assert all(a.s < b.s for a, b in zip(cps, cps[1:], strict=False))
    assert np.allclose(np.diff([c.s for c in cps] + [t.length]), t.length / len(cps))
    assert 25.0 <= t.length / len(cps) <= 35.0
    proj = t.project(np.array([c.centre for c in cps]))
    assert np.allclose(proj[:, 0], [c.s for c in cps], atol=1e-6)


def test_start_straight_grid_and_pits_are_reachable(generated):
    _, data, t = generated
    assert data["recipe"][0][0] == "S" and data["recipe"][0][1] >= STRAIGHT_AFTER_LINE
    assert data["recipe"][-1][0] == "S" and data["recipe"][-1][1] >= STRAIGHT_BEFORE_LINE
    assert len(t.grid_slots) == 5 and len(t.pit_slots) == 5
    grid = t.project(t.grid_slots[:, :2])
    assert np.all(grid[:, 0] > t.length - STRAIGHT_BEFORE_LINE) and np.all(np.abs(grid[:, 1]) < t.half_width[0])
    pit = t.project(t.pit_slots[:, :2])
    w = data["pit"]["width"]
    assert np.all((pit[:, 1] < -t.half_width[0]) & (pit[:, 1] > -t.half_width[0] - w))  # in the pit lane
    segs = t.static_segments()[0]
    for slot, (s, *_) in zip(t.pit_slots, pit, strict=True):  # a straight drive from each slot to the centreline
        x, y, _ = t.pose_at(s)
        assert not _crosses(slot[:2], np.array([x, y]), segs)
    entry, exit_ = data["pit"]["from_s"] - data["pit"]["ramp"], data["pit"]["to_s"] + data["pit"]["ramp"]
    assert -STRAIGHT_BEFORE_LINE <= entry < exit_ < 0  # entry and exit on the start straight


def _crosses(p, q, segs):
    a, b = segs[:, :2], segs[:, 2:]

    def orient(u, v, w):
        return np.sign(
            (v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1]) - (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0])
        )

    return bool(np.any((orient(p, q, a) * orient(p, q, b) < 0) & (orient(a, b, p) * orient(a, b, q) < 0)))


def test_infield_inner_walls_and_buildings(generated):
    _, data, t = generated
    left = [c for c in data["recipe"] if c[0] == "A" and c[2] > 0]
    assert len(t.inner_borders) == len(left) > 0  # an inner wall along every left-hand bend
    proj = t.project(np.vstack(t.inner_borders))
    assert np.allclose(proj[:, 1], t.half_width[0] + data["inner_margin"], atol=0.5)
    assert 1 <= len(t.buildings) <= 3
    for b in t.buildings:
        corners = b.corners()
        lat = t.project(corners)[:, 1]
        assert np.all(lat > t.half_width[0] + data["inner_margin"]), "a building on the track or its inner wall"


def test_races_directly_and_exports_to_a_track_file(tmp_path, capsys):
    env = racing.parallel_env(track=generate_track(7), laps=1)
    obs, _ = env.reset(seed=0)
    assert env.track.name == "gen-7" and obs["car_0"].shape == (44,)
    path = tmp_path / "t.json"
    assert main(["--seed", "7", "--out", str(path)]) == 0
    assert "gen-7" in capsys.readouterr().out
    data = json.loads(path.read_text())
    assert data == json.loads(json.dumps(track_data(7)))
    assert rebuild(path, check=True)  # the file is exactly what the track tool writes, centreline = recipe
    loaded = load_track(str(path))
    assert np.allclose(loaded.centreline, generate_track(7).centreline, atol=1e-4)
    env = racing.parallel_env(track=str(path), render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.ndim == 3 and frame.std() > 10  # a real picture of the track
    env.close()
    with pytest.raises(SystemExit):
        main(["--seed", "7", "--out", str(tmp_path / "t.txt")])


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 123])
def test_heuristic_finishes_five_laps_on_generated_tracks(seed):
    t = generate_track(seed)
    row = run_race(HeuristicDriver.for_track(t), t, seed=seed, laps=5)
    assert row["cars_finished"] == 5 and row["resets"] == 0


def test_train_and_heldout_seeds_are_disjoint_and_evaluation_refuses_a_training_seed():
    assert set(TRAIN_TRACK_SEEDS).isdisjoint(HELDOUT_TRACK_SEEDS)
    assert check_heldout(5) == 5
    with pytest.raises(ConfigError, match="training seed"):
        check_heldout(TRAIN_TRACK_SEEDS[0])
    with pytest.raises(ConfigError, match="not a held-out"):
        check_heldout(-3)


def test_procedural_env_draws_a_track_per_reset_from_its_range():
    env = ProceduralRacingEnv(laps=1, track_seeds=range(5, 9))
    seen = set()
    for k in range(6):
        obs, infos = env.reset(seed=k)
        seen.add(infos["car_0"]["track_seed"])
        assert env.track.name == f"gen-{infos['car_0']['track_seed']}"
        assert env.observation_space("car_0").contains(obs["car_0"])
    assert seen <= set(range(5, 9)) and len(seen) > 1
    space = env.observation_space("car_0")
    first = env.reset(seed=3)[1]["car_0"]["track_seed"]
    assert env.reset(seed=3)[1]["car_0"]["track_seed"] == first  # the seed fixes the track
    assert env.reset(options={"track_seed": 8})[1]["car_0"]["track_seed"] == 8
    assert env.observation_space("car_0") is space
    fixed = ProceduralRacingEnv(track_seeds="heldout", track_seed=11)
    assert {fixed.reset(seed=k)[1]["car_0"]["track_seed"] for k in range(3)} == {11}
    with pytest.raises(ConfigError, match="track_seeds"):
        ProceduralRacingEnv(track_seeds="test")
    # Evaluation never races a training track, training never a held-out one.
    with pytest.raises(ConfigError, match=r"track seed 1500 is not in this env's track_seeds='heldout'"):
        ProceduralRacingEnv(track_seeds="heldout", track_seed=TRAIN_TRACK_SEEDS[500])
    with pytest.raises(ConfigError, match=r"track seed 1500 is not in this env's track_seeds='heldout'"):
        fixed.reset(options={"track_seed": 1500})
    with pytest.raises(ConfigError, match=r"track seed 3 is not in this env's track_seeds='train'"):
        ProceduralRacingEnv(track_seed=3)
    with pytest.raises(ConfigError, match="track_seed=N"):
        ProceduralRacingEnv(track="oval")


def test_procedural_gym_id():
    env = gym.make("racing/Procedural-v1", track_seeds="heldout", laps=1)
    obs, info = env.reset(seed=0)
    assert info["track_seed"] in HELDOUT_TRACK_SEEDS and env.unwrapped.race.config.observation == "v1"
    train = gym.make("racing/Procedural-v1")
    assert train.reset(seed=0)[1]["track_seed"] in TRAIN_TRACK_SEEDS
    for _ in range(5):
        obs, *_ = env.step(env.action_space.sample())
    assert env.observation_space.contains(obs)
    assert math.isfinite(float(obs.sum()))


def test_an_episode_on_a_generated_track_records_the_track_seed_that_replays_it():
    from benchmarks.evaluation import evaluate
    from racing.heuristic import HeuristicDriver

    driver = HeuristicDriver()
    rows = evaluate("racing/Procedural-v2", driver, 3, 10000, env_kwargs={"track_seeds": "heldout-100", "max_steps": 5})
    env = gym.make("racing/Procedural-v2", track_seeds="heldout-100", max_steps=5)
    for row in rows:
        assert row["track_seed"] == env.reset(seed=row["episode_seed"])[1]["track_seed"]  # the same race again
    assert len({r["track_seed"] for r in rows}) > 1
    (oval,) = evaluate("racing/Oval-v1", driver, 1, 10000, env_kwargs={"max_steps": 5})
    assert "track_seed" not in oval  # a shipped track has no seed


def _defaults_in(text):
    """``{parameter: default}`` read off a parameter table (rows ``| a, b | 1, 2 | ... |``)."""
    out = {}
    for line in text.splitlines():
        cells = [c.strip().strip("`") for c in line.split("|")[1:-1]]
        if len(cells) == 3:
            names = [n.strip().strip("`") for n in cells[0].split(",")]
            values = [v.strip() for v in cells[1].split(",")]
            if len(names) == len(values):
                out.update(zip(names, values, strict=True))
    return out


def test_parameter_tables_state_the_defaults():
    import racing.trackgen as trackgen

    doc = (Path(__file__).resolve().parents[2] / "docs" / "racing.md").read_text()
    for text in (trackgen.__doc__, doc[doc.index("## Procedural tracks") :]):
        table = _defaults_in(text)
        for f in fields(TrackParams):
            assert float(table[f.name]) == f.default, f.name


def test_committed_validation_shows_every_car_finishing_on_200_tracks():
    import json

    rows = json.loads((Path(__file__).resolve().parents[2] / VALIDATION).read_text())["rows"]
    assert [int(r["seed"]) for r in rows] == list(range(200))
    assert all(float(r["cars_finished"]) == 5 and float(r["laps"]) == 5 for r in rows)
    assert all(int(r["border_crossings"]) == 0 for r in rows)
    assert max(float(r["gen_cpu_ms"]) for r in rows) <= 50.0  # CPU time: the wall clock counts other jobs too
    assert min(float(r["min_radius_m"]) for r in rows) >= 0.99 * TrackParams().min_radius
    t = generate_track(int(rows[42]["seed"]))  # the rows are of today's generator
    assert float(rows[42]["length_m"]) == round(t.length, 1)


def test_generated_track_is_what_its_file_loads_to(tmp_path):
    for seed in (0, 94):
        path = tmp_path / f"{seed}.json"
        path.write_text(json.dumps(track_data(seed)))
        a, b = generate_track(seed), load_track(str(path))
        for f in fields(a):
            x, y = getattr(a, f.name), getattr(b, f.name)
            if f.name in ("buildings", "checkpoints"):
                assert [vars(u).keys() for u in x] == [vars(v).keys() for v in y]
                assert all(
                    np.array_equal(getattr(u, k), getattr(v, k)) for u, v in zip(x, y, strict=True) for k in vars(u)
                )
            elif f.name in ("inner_borders", "pit_zone"):
                assert len(x) == len(y) and all(np.array_equal(u, v) for u, v in zip(x, y, strict=True))
            elif f.name != "_cache":
                assert np.array_equal(x, y), f.name


def test_a_loaded_track_has_no_file():
    from racing.track import track_file

    with pytest.raises(ConfigError, match="'gen-1' is a loaded Track, not a file"):
        track_file(generate_track(1))


def test_procedural_env_renders_each_new_track():
    env = ProceduralRacingEnv(track_seeds=range(1000, 1010), render_mode="rgb_array")
    frames = []
    for seed in (0, 1):
        env.reset(options={"track_seed": 1003 + seed})
        frames.append(env.render())
        assert frames[-1].std() > 10.0
    assert frames[0].shape != frames[1].shape or not np.array_equal(frames[0], frames[1])  # the camera follows
    env.close()


# ----------------------------------------------------------------- shapes="full" (racing/Procedural-v2)
BASIC_DIGESTS = Path(__file__).parent / "data" / "trackgen_basic_sha256.json"
"""sha256 of the track file text of 204 seeds, written by the generator before the ``shapes`` setting existed."""
FULL_SEEDS = range(0, 40)


def test_basic_shapes_are_the_tracks_of_before_the_setting():
    import hashlib

    from racing.track import dumps_track

    digests = json.loads(BASIC_DIGESTS.read_text())
    assert len(digests) == 204 and {"0", "149", "1000", "999999"} <= set(digests)
    for seed, digest in digests.items():
        assert hashlib.sha256(dumps_track(track_data(int(seed))).encode()).hexdigest() == digest, seed
    assert track_data(7, "basic") == track_data(7) and track_data(7, shapes="basic") == track_data(7)


def test_shapes_is_checked():
    assert SHAPES == ("basic", "full")
    with pytest.raises(ConfigError, match=r"shapes must be one of \['basic', 'full'\], got 'hard'"):
        generate_track(0, "hard")
    with pytest.raises(ConfigError, match="shapes must be one of"):
        ProceduralRacingEnv(shapes="Full")


def _arcs(recipe):
    return [(i, c[1], c[2]) for i, c in enumerate(recipe) if c[0] == "A"]


def _features(recipe):
    """Which of the circuit's shapes a recipe has, read off its commands."""
    found = set()
    for i, r, turn in _arcs(recipe):
        if abs(turn) >= 175.0 and r <= 17.0:
            found.add("hairpin 180 at <= 17 m")
        if abs(turn) >= 120.0 and r <= HAIRPIN_RADIUS[1] and recipe[i - 1][0] == "S" and recipe[i - 1][1] >= 100.0:
            found.add("straight >= 100 m into a hairpin")
        nxt = recipe[i + 1 : i + 3]
        if abs(turn) >= 175.0 and len(nxt) == 2 and nxt[0][0] == "S" and nxt[0][1] <= 100.0 and nxt[1][0] == "A":
            if nxt[1][2] == -turn:
                found.add("back-to-back hairpins")
        chicane = [c for c in recipe[i : i + 5] if c[0] == "A"][:3]
        if len(chicane) == 3 and chicane[0][2] == chicane[2][2] == -chicane[1][2] / 2 and abs(chicane[0][2]) <= 45:
            found.add("chicane")
    return found


def test_full_shapes_contain_the_circuits_shapes():
    circuit = json.loads((Path(racing.__file__).parent / "tracks" / "circuit.json").read_text())["recipe"]
    assert {"hairpin 180 at <= 17 m", "back-to-back hairpins"} <= _features(circuit)  # what the test reads
    assert "back-to-back hairpins" not in set().union(*(_features(track_data(s)["recipe"]) for s in FULL_SEEDS))
    found = [_features(track_data(s, "full")["recipe"]) for s in FULL_SEEDS]
    assert set().union(*found) == {
        "hairpin 180 at <= 17 m",
        "straight >= 100 m into a hairpin",
        "back-to-back hairpins",
        "chicane",
    }
    assert sum("back-to-back hairpins" in f for f in found) >= 8  # not a rarity: a fifth of the tracks at least
    assert all(any(abs(t) >= 120.0 for _, _, t in _arcs(track_data(s, "full")["recipe"])) for s in FULL_SEEDS)


@pytest.mark.parametrize("seed", [0, 7, 19, 123, 4242, 999_999])
def test_full_tracks_are_valid_closed_tracks(seed):
    data, t = track_data(seed, "full"), generate_track(seed, "full")
    assert np.array_equal(t.centreline, generate_track(seed, "full").centreline)  # deterministic
    assert not np.array_equal(t.centreline[:50], generate_track(seed).centreline[:50])
    turns = [c[2] for c in data["recipe"] if c[0] == "A"]
    assert sum(turns) == pytest.approx(360.0, abs=1e-6)
    raw = turtle_centreline(data["recipe"] + [["S", 1e-3]])
    assert np.linalg.norm(raw[-2] - raw[0]) < 1e-6  # closes exactly
    assert border_crossings(t) == 0
    p = TrackParams()
    assert all(HAIRPIN_RADIUS[0] - 1e-9 <= c[1] for c in data["recipe"] if c[0] == "A")
    assert all(abs(c[2]) <= 180.0 + 1e-9 for c in data["recipe"] if c[0] == "A")
    assert _min_radius(t) >= 0.99 * HAIRPIN_RADIUS[0]
    assert p.min_length <= t.length <= p.max_length
    assert data["recipe"][0][1] >= STRAIGHT_AFTER_LINE and data["recipe"][-1][1] >= STRAIGHT_BEFORE_LINE
    assert "Shapes: full" in t.description and len(t.grid_slots) == 5 and len(t.pit_slots) == 5


def test_procedural_v2_races_full_tracks_and_v1_is_unchanged():
    assert gym.spec("racing/Procedural-v1").kwargs == {}
    assert gym.spec("racing/Procedural-v2").kwargs == {"shapes": "full", "observation": "v1"}
    v2 = gym.make("racing/Procedural-v2", track_seeds="heldout-100", laps=1)
    obs, info = v2.reset(seed=3)
    seed = info["track_seed"]
    assert seed in LARGE_HELDOUT_TRACK_SEEDS and v2.unwrapped.env_id == "racing/Procedural-v2"
    assert np.array_equal(v2.unwrapped.race.track.centreline, generate_track(seed, "full").centreline)
    assert v2.unwrapped.race.config.observation == "v1" and obs.shape == (44,)
    v1 = gym.make("racing/Procedural-v1", track_seeds="heldout", track_seed=seed)
    v1.reset(seed=3)
    assert v1.unwrapped.env_id == "racing/Procedural-v1"
    assert np.array_equal(v1.unwrapped.race.track.centreline, generate_track(seed).centreline)
    assert set(LARGE_HELDOUT_TRACK_SEEDS) <= set(HELDOUT_TRACK_SEEDS) and len(LARGE_HELDOUT_TRACK_SEEDS) == 100


@pytest.mark.slow
def test_heuristic_finishes_every_car_on_200_full_validation_tracks():
    """5 cars, one lap on each of the 200 held-out tracks 0-199 of ``shapes="full"`` (~2 min of one core).

    One lap, not the protocol's five, keeps it to a test's cost; every shape of a track is
    met in its first lap. The five-lap run is in docs/racing.md.
    """
    failed = []
    for seed in range(200):
        t = generate_track(seed, "full")
        row = run_race(HeuristicDriver.for_track(t), t, seed=seed, laps=1, max_steps=4000)
        if row["cars_finished"] != 5 or row["resets"] != 0:
            failed.append((seed, row["cars_finished"], row["resets"]))
    assert failed == []


def test_the_shared_space_races_the_full_shape_set():
    venv = racing.vec_env(num_races=2, track_seeds="train", shapes="full", laps=1, max_steps=50)
    venv.seed(0)
    venv.reset()
    assert all("Shapes: full" in race.track.description for race in venv.shared.races)
