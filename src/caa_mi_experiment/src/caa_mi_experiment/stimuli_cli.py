"""make_stimuli: write a mental-rotation stimulus set (PNG pairs and their answer key)."""
import argparse
import signal
import sys

from caa_mi.folders import writable_folder
from caa_mi_experiment.stimuli import AXES, MAX_FIGURES, MAX_PAIRS, draw_set, write_set


def _angles(text):
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError("%r: comma-separated degrees, e.g. 0,45,90" % text)
    if not values or any(not 0 <= v <= 360 for v in values):
        raise argparse.ArgumentTypeError("%r: degrees in [0, 360]" % text)
    return values


def _interrupt(_signum, _frame):
    raise KeyboardInterrupt


def _error(message):
    print("make_stimuli: error: %s" % message, file=sys.stderr)
    return 2


def main(argv=None):
    """Parse the command line, draw the set and write it; return the exit status."""
    parser = argparse.ArgumentParser(
        prog="make_stimuli", description=
        "Write a set of Shepard-Metzler mental-rotation pairs (10-cube figures with three "
        "or four bends; the second figure the same or mirrored, rotated) as PNGs named by "
        "stimulus id, with answers.csv, the answer key the secondary task and its presenter "
        "read. The same --seed gives the same set.",
        epilog="Exit status: 0 written, 1 the set could not be written, 2 bad arguments, "
               "130 interrupted (Ctrl-C: the pictures so far stay, with no answer key).")
    parser.add_argument("--n", type=int, default=40,
                        help="pairs in the set, at most %d (default 40)" % MAX_PAIRS)
    parser.add_argument("--seed", type=int, default=1, help="draws figures and pairs (default 1)")
    parser.add_argument("--figures", type=int, default=16,
                        help="distinct figures the pairs use, at most %d (default 16)"
                             % MAX_FIGURES)
    parser.add_argument("--rotations", type=_angles, default=[0, 45, 90, 135, 180],
                        help="degrees between the two figures (default 0,45,90,135,180)")
    parser.add_argument("--axes", default="vertical,picture",
                        help="rotation axes drawn from: vertical, picture (default both)")
    parser.add_argument("--out", required=True, help="folder for the set (created)")
    args = parser.parse_args(argv)
    axes = [a.strip() for a in args.axes.split(",") if a.strip()]
    if not axes or any(a not in AXES for a in axes):
        parser.error("--axes %r: use vertical, picture or both" % args.axes)
    if not 1 <= args.figures <= MAX_FIGURES:
        return _error("--figures %d: between 1 and %d" % (args.figures, MAX_FIGURES))
    if not 1 <= args.n <= MAX_PAIRS:
        return _error("--n %d: between 1 and %d pairs" % (args.n, MAX_PAIRS))
    try:
        pairs = draw_set(args.n, args.seed, args.figures, args.rotations, axes)
        writable_folder(args.out)
    except ValueError as error:
        return _error(error)
    from tqdm import tqdm
    # Ctrl-C and kill end it at once, even where it was started with SIGINT ignored (as a
    # shell starts a background job).
    previous = {sig: signal.signal(sig, handler) for sig, handler in (
        (signal.SIGINT, signal.default_int_handler), (signal.SIGTERM, _interrupt))}
    try:
        with tqdm(total=len(pairs), unit="pair", file=sys.stderr, disable=None,
                  desc="make_stimuli") as bar:
            key = write_set(pairs, args.out, progress=bar.update)
    except KeyboardInterrupt:
        print("make_stimuli: interrupted: %s holds some of the pictures and no answer key "
              "(answers.csv), so no task reads it: run it again" % args.out, file=sys.stderr)
        return 130
    except OSError as error:
        print("make_stimuli: error: cannot write the set in %s: %s"
              % (args.out, error.strerror or error), file=sys.stderr)
        return 1
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    mirrored = sum(p.mirrored for p in pairs)
    print("%d pairs (%d same, %d mirrored) from %d figures in %s; answer key %s"
          % (len(pairs), len(pairs) - mirrored, mirrored, args.figures, args.out, key))
    return 0


if __name__ == "__main__":
    sys.exit(main())
