"""Shepard-Metzler stimuli: figures, pairs checked geometrically, the set on disk."""
import csv
import os
import random

import numpy as np
import pytest
from cli_output import one_error_line

from caa_mi_experiment import stimuli
from caa_mi_experiment.secondary_task import SecondaryTask, SecondaryTaskParameters
from caa_mi_experiment.stimuli_cli import main as make_stimuli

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
    assert make_stimuli(["--n", "500", "--out", str(tmp_path / "x")]) == 2
    assert "between 1 and 160" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        make_stimuli(["--rotations", "0,400", "--out", str(tmp_path / "y")])


def test_the_set_size_is_capped_and_the_caps_are_in_the_help(tmp_path, capsys):
    import time
    for argv, message in ((["--n", "100000", "--figures", "100000"],
                           "make_stimuli: error: --figures 100000: between 1 and 100"),
                          (["--n", "100000"], "make_stimuli: error: --n 100000: between 1 and "
                                              "1000 pairs"),
                          (["--figures", "0"], "make_stimuli: error: --figures 0: between 1 "
                                               "and 100")):
        assert make_stimuli(argv + ["--out", str(tmp_path / "x")]) == 2
        assert one_error_line(capsys) == message
    assert not (tmp_path / "x").exists()
    with pytest.raises(SystemExit):
        make_stimuli(["--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    assert "at most %d" % stimuli.MAX_PAIRS in help_text
    assert "at most %d" % stimuli.MAX_FIGURES in help_text
    # The largest set draws at once: the search for chiral figures is bounded by the cap.
    started = time.monotonic()
    pairs = stimuli.draw_set(stimuli.MAX_PAIRS, 3, stimuli.MAX_FIGURES)
    assert len(pairs) == stimuli.MAX_PAIRS and time.monotonic() - started < 5


def test_an_out_that_is_a_file_or_read_only_is_one_line(tmp_path, capsys):
    from mounts import tmpfs
    path = tmp_path / "set.txt"
    path.write_text("a file")
    assert make_stimuli(["--n", "2", "--out", str(path)]) == 2
    assert one_error_line(capsys) == ("make_stimuli: error: --out %s is a file, not a "
                                       "folder: name a folder (it is created if missing)"
                                       % path)
    with tmpfs(tmp_path / "ro", "1m", read_only=True) as folder:
        assert make_stimuli(["--n", "2", "--out", str(folder)]) == 2
        assert one_error_line(capsys) == (
            "make_stimuli: error: --out %s: cannot write there (Read-only file system): "
            "choose a writable folder" % folder)


def test_writing_a_set_reports_progress_and_replaces_an_earlier_key(tmp_path):
    old = stimuli.draw_set(2, 1)
    stimuli.write_set(old, str(tmp_path))
    pairs = stimuli.draw_set(3, 2)
    done = []

    def progress(count):
        done.append(count)
        # While the pictures are replaced, no key vouches for the folder.
        assert not (tmp_path / stimuli.ANSWER_KEY).exists()
    stimuli.write_set(pairs, str(tmp_path), progress=progress)
    assert done == [1, 1, 1]
    assert [e.stimulus_id for e in stimuli.read_answer_key(str(tmp_path))] == \
        [p.id for p in pairs]


def test_ctrl_c_stops_at_once_and_leaves_no_answer_key(tmp_path):
    # Started with SIGINT ignored, as a shell starts a background job; progress on a
    # terminal (tqdm shows itself there only).
    import pty
    import re
    import signal
    import subprocess
    import sys
    import threading
    import time
    out = tmp_path / "set"
    make_stimuli(["--n", "2", "--out", str(out)])  # an earlier set, replaced below
    root = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [os.path.join(root, "src", "caa_mi", "src"), os.environ.get("PYTHONPATH", "")]))
    master, slave = pty.openpty()
    proc = subprocess.Popen(
        [sys.executable, "-c", "import sys; from caa_mi_experiment.stimuli_cli import main; "
         "sys.exit(main(sys.argv[1:]))", "--n", "1000", "--figures", "100", "--out",
         str(out)], stdout=subprocess.PIPE, stderr=slave, env=env,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN))
    os.close(slave)
    shown = []

    def read():
        try:
            while True:
                shown.append(os.read(master, 4096).decode("utf-8", "replace"))
        except OSError:  # the child closed the terminal
            pass
    threading.Thread(target=read, daemon=True).start()
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            counts = [int(n) for n in re.findall(r"(\d+)/1000", "".join(shown))]
            if counts and max(counts) >= 3:
                break
            time.sleep(0.1)
        assert counts and max(counts) >= 3, "no progress shown: %r" % "".join(shown)[-500:]
        proc.send_signal(signal.SIGINT)
        stopped = time.monotonic()
        assert proc.wait(10) == 130
        assert time.monotonic() - stopped < 5
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()
    time.sleep(0.2)
    text = "".join(shown)
    assert "make_stimuli: interrupted: %s holds some of the pictures and no answer key" % out \
        in text and "Traceback" not in text
    assert not (out / "answers.csv").exists() and not (out / "answers.csv.tmp").exists()
    with pytest.raises(ValueError, match="make_stimuli"):
        stimuli.read_answer_key(str(out))
