"""Shepard-Metzler mental-rotation stimuli, generated from a seed.

A figure is a chain of 10 unit cubes in three or four straight arms joined at right angles
(three or four bends), in 3-D: it is chiral, so its mirror image is never a rotation of it
(checked for every figure: the 24 rotations of the cube lattice are all a rotation mapping
one lattice chain onto another can be, since it must map arm directions onto arm
directions). A pair shows the figure and either the same figure or its mirror image, the
second rotated by an angle from a set about the vertical or the picture axis.

A stimulus set is a folder: one PNG per pair, named by its stimulus id, and answers.csv
(the answer key). Ids are ``sm-<figure>-<rotation>-<same|mirrored>``, as the secondary
task's questions carry them.
"""
import csv
import itertools
import math
import os
import random
import re
from dataclasses import dataclass

import numpy as np

CUBES = 10
#: The view both figures are drawn in (matplotlib's elevation and azimuth, degrees).
VIEW_ELEVATION, VIEW_AZIMUTH = 25.0, -55.0
AXES = ("vertical", "picture")
ANSWER_KEY = "answers.csv"
KEY_COLUMNS = ("stimulus_id", "answer", "figure", "rotation", "axis", "file")
#: The largest set make_stimuli writes: a 60 s session asks at most about 20 questions, a
#: participant sits three, so 1000 pairs keep every pair fresh for over 15 participants; it
#: renders in about 2 minutes and takes about 35 MB.
MAX_PAIRS = 1000
#: The most figures a set draws from: 100 keep the ids' two-digit figure numbers, and give
#: 1000 distinct pairs with the five default rotations. draw_figure's rejection keeps about
#: four draws in five, so 100 figures take milliseconds.
MAX_FIGURES = 100

_STIMULUS_RE = re.compile(r"^sm-(\d+)-(\d+(?:\.\d+)?)-(same|mirrored)$")


def stimulus_id(figure, rotation, mirrored):
    """The id of a stimulus: ``sm-<figure, 2 digits>-<rotation, 3 digits>-<same|mirrored>``.

    Whole-degree rotations are written as integers (``045``), others with their decimals
    (``022.5``).
    """
    whole, _, decimals = ("%.6f" % rotation).rstrip("0").partition(".")
    angle = "%03d" % int(whole) + ("." + decimals if decimals else "")
    return "sm-%02d-%s-%s" % (figure, angle, "mirrored" if mirrored else "same")


def parse_stimulus_id(text):
    """Return (figure, rotation in deg, mirrored) from a stimulus id; ValueError if malformed."""
    match = _STIMULUS_RE.match(text)
    if match is None:
        raise ValueError("%r is not a stimulus id like sm-07-135-mirrored" % (text,))
    return int(match.group(1)), float(match.group(2)), match.group(3) == "mirrored"


def _lattice_rotations():
    """The 24 proper rotations of the cube: signed permutation matrices of determinant 1."""
    rotations = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            m = np.zeros((3, 3), dtype=int)
            for row, (col, sign) in enumerate(zip(perm, signs)):
                m[row, col] = sign
            if round(np.linalg.det(m)) == 1:
                rotations.append(m)
    return rotations


LATTICE_ROTATIONS = _lattice_rotations()


def _canonical(cells):
    cells = np.asarray(cells, dtype=int)
    return tuple(sorted(map(tuple, cells - cells.min(axis=0))))


def is_rotation_of(cells, other):
    """Whether some proper rotation (and translation) maps lattice cube set ``cells`` onto
    ``other``."""
    target = _canonical(other)
    return any(_canonical(np.asarray(cells) @ r.T) == target for r in LATTICE_ROTATIONS)


def mirror(cells):
    """The mirror image (x -> -x) of a cube set."""
    return np.asarray(cells) * np.array([-1, 1, 1])


_UNIT_STEPS = [np.array(v) for v in ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0),
                                     (0, 0, 1), (0, 0, -1))]


def draw_figure(rng, cubes=CUBES):
    """A chiral chain of ``cubes`` lattice cubes (rows of integer centres, in chain order)
    with three or four right-angle bends, drawn with ``rng`` (random.Random)."""
    while True:
        bends = rng.choice((3, 4))
        lengths = _arm_lengths(rng, cubes - 1, bends + 1)
        direction = np.array([1, 0, 0])
        cells = [np.zeros(3, dtype=int)]
        for arm, length in enumerate(lengths):
            if arm:
                choices = [d for d in _UNIT_STEPS if abs(int(d @ direction)) == 0]
                direction = rng.choice(choices)
            for _ in range(length):
                cells.append(cells[-1] + direction)
        cells = np.array(cells)
        if len(set(map(tuple, cells))) == cubes and not is_rotation_of(mirror(cells), cells):
            return cells


def _arm_lengths(rng, steps, arms):
    """``steps`` split into ``arms`` lengths, each at least 2 where there is room (1 else)."""
    least = 2 if 2 * arms <= steps else 1
    cuts = sorted(rng.sample(range(1, steps - arms * (least - 1)), arms - 1))
    parts = [b - a for a, b in zip([0] + cuts, cuts + [steps - arms * (least - 1)])]
    return [p + least - 1 for p in parts]


def rotation_matrix(axis, degrees):
    """The rotation by ``degrees`` about ``axis``: "vertical" (the world's z, up in the
    picture) or "picture" (the viewing direction: the figure turns in the image plane)."""
    if axis == "vertical":
        u = np.array([0.0, 0.0, 1.0])
    elif axis == "picture":
        e, a = math.radians(VIEW_ELEVATION), math.radians(VIEW_AZIMUTH)
        u = np.array([math.cos(e) * math.cos(a), math.cos(e) * math.sin(a), math.sin(e)])
    else:
        raise ValueError("axis %r: use vertical or picture" % (axis,))
    t = math.radians(degrees)
    k = np.array([[0, -u[2], u[1]], [u[2], 0, -u[0]], [-u[1], u[0], 0]])
    return np.eye(3) + math.sin(t) * k + (1 - math.cos(t)) * (k @ k)


@dataclass
class StimulusPair:
    """One question's picture: the figure (left) and the rotated same or mirrored figure."""

    id: str
    figure: int
    rotation: float     # deg
    axis: str           # vertical or picture
    mirrored: bool
    cells: np.ndarray   # the figure's lattice cubes (integer centres, chain order)
    left: np.ndarray    # cube centres as drawn on the left: centred on the centroid
    right: np.ndarray   # as drawn on the right: mirrored or not, then rotated

    @property
    def answer(self):
        """The correct answer: "same" or "mirrored"."""
        return "mirrored" if self.mirrored else "same"


def make_pair(cells, figure, rotation, axis, mirrored):
    """The :class:`StimulusPair` of figure ``cells`` (lattice, chain order)."""
    left = np.asarray(cells, dtype=float)
    left = left - left.mean(axis=0)
    right = mirror(left) if mirrored else left
    right = right @ rotation_matrix(axis, rotation).T
    return StimulusPair(stimulus_id(figure, rotation, mirrored), figure, rotation, axis,
                        mirrored, np.asarray(cells, dtype=int), left, right)


def draw_set(n, seed, figures=16, rotations=(0, 45, 90, 135, 180), axes=AXES):
    """``n`` distinct pairs from ``figures`` figures drawn from ``seed``: half same, half
    mirrored (one more same when n is odd), each with a rotation and an axis drawn from
    the given sets. ValueError when there are fewer than ``n`` distinct pairs."""
    combos = [(f, r) for f in range(figures) for r in rotations]
    if n < 1 or n > 2 * len(combos):
        raise ValueError("--n %d: between 1 and %d pairs for %d figures and %d rotations"
                         % (n, 2 * len(combos), figures, len(rotations)))
    rng = random.Random(seed)
    shapes = [draw_figure(rng) for _ in range(figures)]
    same = rng.sample(combos, (n + 1) // 2)
    mirrored = rng.sample(combos, n // 2)
    pairs = [make_pair(shapes[f], f, r, rng.choice(axes), False) for f, r in same]
    pairs += [make_pair(shapes[f], f, r, rng.choice(axes), True) for f, r in mirrored]
    rng.shuffle(pairs)
    return pairs


def best_fit_error(a, b):
    """The least RMS distance between cube centres ``b`` and a proper rotation of ``a``
    (both centred), over the two orders in which a chain's cubes can correspond (a
    rotation maps a chain's ends onto the other's ends). Zero for a rotation; a mirror image
    of a chiral chain stays far from every rotation."""
    best = math.inf
    for target in (b, b[::-1]):
        h = a.T @ target
        u, _, vt = np.linalg.svd(h)
        d = np.sign(np.linalg.det(vt.T @ u.T))
        r = vt.T @ np.diag([1.0, 1.0, d]) @ u.T  # Kabsch, proper rotations only
        best = min(best, float(np.sqrt(np.mean(np.sum((a @ r.T - target) ** 2, axis=1)))))
    return best


# --- drawing -------------------------------------------------------------------------------

_FACES = [((0, 1, 3, 2), (-1, 0, 0)), ((4, 5, 7, 6), (1, 0, 0)), ((0, 1, 5, 4), (0, -1, 0)),
          ((2, 3, 7, 6), (0, 1, 0)), ((0, 2, 6, 4), (0, 0, -1)), ((1, 3, 7, 5), (0, 0, 1))]
_CORNERS = np.array([(x, y, z) for x in (-0.5, 0.5) for y in (-0.5, 0.5) for z in (-0.5, 0.5)])
_LIGHT = np.array([0.3, -0.8, 0.6]) / np.linalg.norm([0.3, -0.8, 0.6])


def _figure_polygons(cells, rotation):
    """The visible faces (none between two cubes) of lattice cubes ``cells``, centred and
    turned by ``rotation`` (3x3), with a shade each from the one light."""
    cells = np.asarray(cells, dtype=int)
    occupied = set(map(tuple, cells))
    centre = cells.mean(axis=0)
    polygons, shades = [], []
    for cell in cells:
        for corners, normal in _FACES:
            if tuple(cell + np.array(normal)) in occupied:
                continue
            polygons.append((cell + _CORNERS[list(corners)] - centre) @ rotation.T)
            turned = np.asarray(normal, dtype=float) @ rotation.T
            shades.append(0.2 + 0.8 * max(0.0, float(turned @ _LIGHT)))
    return polygons, shades


def render_pair(pair, path, size=(900, 450)):
    """Draw ``pair`` side by side (orthographic, shaded grey cubes on white) as a PNG."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    dpi = 100
    fig = plt.figure(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)
    right = mirror(pair.cells) if pair.mirrored else pair.cells
    turn = rotation_matrix(pair.axis, pair.rotation)
    for k, (cells, rotation) in enumerate(((pair.cells, np.eye(3)), (right, turn))):
        ax = fig.add_subplot(1, 2, k + 1, projection="3d", proj_type="ortho")
        polygons, shades = _figure_polygons(cells, rotation)
        colours = [(0.1 + 0.85 * s, 0.1 + 0.85 * s, 0.15 + 0.85 * s) for s in shades]
        ax.add_collection3d(Poly3DCollection(polygons, facecolors=colours,
                                             edgecolors=(0.1, 0.1, 0.1), linewidths=0.8))
        for set_limits in (ax.set_xlim, ax.set_ylim, ax.set_zlim):
            set_limits(-3.5, 3.5)
        ax.set_box_aspect((1, 1, 1), zoom=1.25)
        ax.view_init(elev=VIEW_ELEVATION, azim=VIEW_AZIMUTH)
        ax.set_axis_off()
    fig.subplots_adjust(0, 0, 1, 1, 0, 0)
    fig.savefig(path, dpi=dpi, facecolor="white")
    plt.close(fig)


def write_set(pairs, out_dir, progress=None):
    """Render every pair into ``out_dir`` and write its answer key; return the key's path.

    The key comes last, whole or not at all: a run that stops part-way (Ctrl-C, a full
    disk) leaves pictures and no key, which :func:`read_answer_key` refuses. An earlier
    set's key goes first, since its pictures are being replaced. ``progress`` (if given)
    is called with 1 after each picture.
    """
    os.makedirs(out_dir, exist_ok=True)
    key = os.path.join(out_dir, ANSWER_KEY)
    if os.path.exists(key):
        os.remove(key)
    rows = []
    for pair in pairs:
        name = pair.id + ".png"
        render_pair(pair, os.path.join(out_dir, name))
        rows.append((pair.id, pair.answer, pair.figure, "%g" % pair.rotation, pair.axis, name))
        if progress is not None:
            progress(1)
    tmp = key + ".tmp"
    try:
        with open(tmp, "w", newline="") as stream:
            writer = csv.writer(stream)
            writer.writerow(KEY_COLUMNS)
            writer.writerows(rows)
        os.replace(tmp, key)
    finally:
        if os.path.exists(tmp):  # stopped while writing it
            os.remove(tmp)
    return key


@dataclass(frozen=True)
class KeyEntry:
    """One stimulus of a set's answer key."""

    stimulus_id: str
    mirrored: bool
    figure: int
    rotation: float
    axis: str
    file: str


def read_answer_key(directory):
    """The entries of ``directory``/answers.csv; ValueError naming the file and line of
    anything malformed (a missing column or value, an unknown answer, an id that is not in
    its standard form or disagrees with its answer, a picture that is not <id>.png or is
    not there: the presenter serves each question's picture by its id)."""
    path = os.path.join(directory, ANSWER_KEY)
    try:
        stream = open(path, newline="")
    except OSError as error:
        raise ValueError("stimulus set %s: %s (make one with rosrun caa_mi_experiment make_stimuli)"
                         % (directory, error.strerror)) from None
    entries = []
    with stream:
        reader = csv.DictReader(stream, restval="")  # a short row: its missing values ""
        missing = [c for c in KEY_COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise ValueError("%s: missing column(s) %s" % (path, ", ".join(missing)))
        for line, row in enumerate(reader, start=2):
            row = {k: v.strip() for k, v in row.items() if k is not None}  # None: extras
            try:
                figure, rotation, mirrored = parse_stimulus_id(row["stimulus_id"])
                if stimulus_id(figure, rotation, mirrored) != row["stimulus_id"]:
                    raise ValueError("stimulus id %r is not in its standard form %r" % (
                        row["stimulus_id"], stimulus_id(figure, rotation, mirrored)))
                if row["file"] != row["stimulus_id"] + ".png":
                    raise ValueError("picture %r must be named %s.png" % (row["file"],
                                                                          row["stimulus_id"]))
                if row["answer"] not in ("same", "mirrored"):
                    raise ValueError("answer %r: use same or mirrored" % row["answer"])
                if (row["answer"] == "mirrored") != mirrored:
                    raise ValueError("answer %s disagrees with the id" % row["answer"])
                if not os.path.isfile(os.path.join(directory, row["file"])):
                    raise ValueError("picture %s is missing" % row["file"])
            except ValueError as error:
                raise ValueError("%s line %d: %s" % (path, line, error)) from None
            entries.append(KeyEntry(row["stimulus_id"], mirrored, figure, rotation,
                                    row["axis"], row["file"]))
    if not entries:
        raise ValueError("%s: no stimuli" % path)
    return entries
