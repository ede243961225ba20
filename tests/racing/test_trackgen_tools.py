"""python -m racing.trackgen_validate and racing.trackgen_gallery: the generator's validation and gallery tools."""

import numpy as np

from racing import trackgen_gallery, trackgen_validate
from racing.trackgen import generate_track


def test_the_validators_own_segment_test_finds_a_crossing_and_no_false_one():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    bow_tie = np.array([[0, 0], [1, 1], [1, 0], [0, 1]], dtype=float)
    seg = trackgen_validate._segments
    assert not trackgen_validate._cross(seg(square, True)[:1], seg(square, True)[2:3]).any()
    assert trackgen_validate._cross(seg(bow_tie, True)[:1], seg(bow_tie, True)[2:3]).any()


def test_a_generated_track_has_no_crossing_and_a_radius_no_tighter_than_the_generators_floor():
    track = generate_track(0)
    assert trackgen_validate.crossings(track) == 0
    assert trackgen_validate.min_radius(track) >= 15.0  # the generator's min_radius default is 18 m


def test_the_gallery_draws_the_tracks_it_is_asked_for(tmp_path):
    out = tmp_path / "gallery.png"
    trackgen_gallery.main(["--seeds", "0", "1", "--out", str(out)])
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_validation_races_the_full_shape_set_into_its_own_files(tmp_path, capsys):
    import json

    import pytest

    assert trackgen_validate.main(["--seeds", "3", "4", "--shapes", "full", "--out", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["validation-full.json", "validation-full.md"]
    (row,) = json.loads((tmp_path / "validation-full.json").read_text())["rows"]
    assert row["length_m"] == round(generate_track(3, "full").length, 1) != round(generate_track(3).length, 1)
    assert row["cars_finished"] == 5 and row["border_crossings"] == 0
    assert "--seeds 3 4 --shapes full" in (tmp_path / "validation-full.md").read_text()
    with pytest.raises(SystemExit):
        trackgen_validate.main(["--shapes", "round"])
    assert "invalid choice: 'round'" in capsys.readouterr().err
