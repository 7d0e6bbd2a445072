"""Shepard-Metzler stimuli: figures, pairs checked geometrically, the set on disk."""
import csv
import os
import random

import numpy as np
import pytest

from caa_mi import stimuli
from caa_mi.stimuli_cli import main as make_stimuli
from caa_mi_sim.secondary_task import SecondaryTask, SecondaryTaskParameters

#: RMS distance (cube edges) that separates a rotation (0) from a mirror image: every
#: generated mirrored pair stays at least this far from the best proper rotation.
MIRROR_GAP = 0.2


def test_figures_are_chains_of_ten_cubes_with_three_or_four_bends_in_3d():
    rng = random.Random(3)
    for _ in range(50):
        cells = stimuli.draw_figure(rng)
        steps = np.diff(cells, axis=0)
        assert len(cells) == 10 and len(set(map(tuple, cells))) == 10
        assert np.all(np.abs(steps).sum(axis=1) == 1)  # face to face
        bends = sum(not np.array_equal(a, b) for a, b in zip(steps, steps[1:]))
        assert bends in (3, 4)
        assert np.linalg.matrix_rank(cells - cells.mean(axis=0)) == 3  # not flat


def test_no_rotation_maps_a_figure_onto_its_mirror_image():
    rng = random.Random(5)
    for _ in range(50):
        cells = stimuli.draw_figure(rng)
        assert not stimuli.is_rotation_of(stimuli.mirror(cells), cells)
        assert stimuli.is_rotation_of(cells @ stimuli.LATTICE_ROTATIONS[7].T, cells)


def test_a_flat_figure_is_its_own_mirror_image_and_the_check_sees_it():
    flat = np.array([(0, 0, 0), (1, 0, 0), (2, 0, 0), (2, 1, 0), (2, 2, 0), (3, 2, 0)])
    assert stimuli.is_rotation_of(stimuli.mirror(flat), flat)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_every_same_pair_is_a_rotation_and_no_mirrored_pair_is(seed):
    pairs = stimuli.draw_set(60, seed)
    assert sum(p.mirrored for p in pairs) == 30
    for pair in pairs:
        error = stimuli.best_fit_error(pair.left, pair.right)
        if pair.mirrored:
            assert error > MIRROR_GAP, pair.id
        else:
            assert error < 1e-9, pair.id


def test_rotations_turn_about_the_vertical_and_the_picture_axis():
    up = stimuli.rotation_matrix("vertical", 90.0)
    assert np.allclose(up @ [0, 0, 1], [0, 0, 1]) and np.allclose(up @ [1, 0, 0], [0, 1, 0])
    picture = stimuli.rotation_matrix("picture", 135.0)
    e, a = np.radians(stimuli.VIEW_ELEVATION), np.radians(stimuli.VIEW_AZIMUTH)
    view = [np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)]
    assert np.allclose(picture @ view, view)
    with pytest.raises(ValueError):
        stimuli.rotation_matrix("sideways", 45.0)


def test_make_stimuli_writes_pictures_and_an_answer_key_the_task_draws_from(tmp_path, capsys):
    out = tmp_path / "set"
    assert make_stimuli(["--n", "6", "--seed", "4", "--out", str(out)]) == 0
    assert "6 pairs (3 same, 3 mirrored)" in capsys.readouterr().out
    key = stimuli.read_answer_key(str(out))
    assert len(key) == 6
    for entry in key:
        figure, rotation, mirrored = stimuli.parse_stimulus_id(entry.stimulus_id)
        assert (entry.figure, entry.rotation, entry.mirrored) == (figure, rotation, mirrored)
        picture = os.path.join(str(out), entry.file)
        with open(picture, "rb") as stream:
            assert stream.read(8) == b"\x89PNG\r\n\x1a\n"
    # The same seed gives the same set.
    again = tmp_path / "again"
    make_stimuli(["--n", "6", "--seed", "4", "--out", str(again)])
    assert [e.stimulus_id for e in stimuli.read_answer_key(str(again))] == \
        [e.stimulus_id for e in key]
    task = SecondaryTask(SecondaryTaskParameters(seed=1),
                         [(e.figure, e.rotation, e.mirrored) for e in key])
    task.start(0.0)
    assert task.current.stimulus_id in {e.stimulus_id for e in key}


def test_a_rendered_pair_shows_two_figures(tmp_path):
    import matplotlib.image
    pair = stimuli.draw_set(1, 9)[0]
    path = str(tmp_path / "pair.png")
    stimuli.render_pair(pair, path)
    image = matplotlib.image.imread(path)[..., :3]
    dark = image.mean(axis=2) < 0.9
    half = image.shape[1] // 2
    assert dark[:, :half].mean() > 0.02 and dark[:, half:].mean() > 0.02


def test_bad_sets_and_arguments_are_refused_with_the_reason(tmp_path, capsys):
    with pytest.raises(ValueError, match="make_stimuli"):
        stimuli.read_answer_key(str(tmp_path))
    make_stimuli(["--n", "2", "--out", str(tmp_path)])
    rows = list(csv.reader(open(tmp_path / "answers.csv")))
    rows[1][1] = "same" if rows[1][1] == "mirrored" else "mirrored"
    with open(tmp_path / "answers.csv", "w", newline="") as stream:
        csv.writer(stream).writerows(rows)
    with pytest.raises(ValueError, match="line 2: answer .* disagrees"):
        stimuli.read_answer_key(str(tmp_path))
    for bad_row, message in ((["sm-0-45-same", "same", "0", "45", "vertical", "x.png"],
                              "standard form"),
                             (rows[1][:3], "missing|must be named"),
                             (rows[1][:5] + ["other.png"], "must be named")):
        with open(tmp_path / "answers.csv", "w", newline="") as stream:
            csv.writer(stream).writerows([rows[0], bad_row])
        with pytest.raises(ValueError, match=message):
            stimuli.read_answer_key(str(tmp_path))
    with pytest.raises(SystemExit):
        make_stimuli(["--n", "500", "--out", str(tmp_path / "x")])
    assert "between 1 and 160" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        make_stimuli(["--rotations", "0,400", "--out", str(tmp_path / "y")])
