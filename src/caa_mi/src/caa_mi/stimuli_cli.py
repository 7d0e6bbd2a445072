"""make_stimuli: write a mental-rotation stimulus set (PNG pairs and their answer key)."""
import argparse
import sys

from caa_mi.stimuli import AXES, draw_set, write_set


def _angles(text):
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError("%r: comma-separated degrees, e.g. 0,45,90" % text)
    if not values or any(not 0 <= v <= 360 for v in values):
        raise argparse.ArgumentTypeError("%r: degrees in [0, 360]" % text)
    return values


def main(argv=None):
    """Parse the command line, draw the set and write it; return the exit status."""
    parser = argparse.ArgumentParser(
        prog="make_stimuli", description=
        "Write a set of Shepard-Metzler mental-rotation pairs (10-cube figures with three "
        "or four bends; the second figure the same or mirrored, rotated) as PNGs named by "
        "stimulus id, with answers.csv, the answer key the secondary task and its presenter "
        "read. The same --seed gives the same set.")
    parser.add_argument("--n", type=int, default=40, help="pairs in the set (default 40)")
    parser.add_argument("--seed", type=int, default=1, help="draws figures and pairs (default 1)")
    parser.add_argument("--figures", type=int, default=16,
                        help="distinct figures the pairs use (default 16)")
    parser.add_argument("--rotations", type=_angles, default=[0, 45, 90, 135, 180],
                        help="degrees between the two figures (default 0,45,90,135,180)")
    parser.add_argument("--axes", default="vertical,picture",
                        help="rotation axes drawn from: vertical, picture (default both)")
    parser.add_argument("--out", required=True, help="folder for the set (created)")
    args = parser.parse_args(argv)
    axes = [a.strip() for a in args.axes.split(",") if a.strip()]
    if not axes or any(a not in AXES for a in axes):
        parser.error("--axes %r: use vertical, picture or both" % args.axes)
    if args.figures < 1:
        parser.error("--figures must be at least 1")
    try:
        pairs = draw_set(args.n, args.seed, args.figures, args.rotations, axes)
    except ValueError as error:
        parser.error(str(error))
    key = write_set(pairs, args.out)
    mirrored = sum(p.mirrored for p in pairs)
    print("%d pairs (%d same, %d mirrored) from %d figures in %s; answer key %s"
          % (len(pairs), len(pairs) - mirrored, mirrored, args.figures, args.out, key))
    return 0


if __name__ == "__main__":
    sys.exit(main())
