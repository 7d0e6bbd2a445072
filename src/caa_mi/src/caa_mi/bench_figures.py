"""The figures a benchmark prints, also as JSON: every ``bench_*`` command's ``--json FILE``.

scripts/performance_table.py runs the benchmarks with it and writes docs/performance.md's
table from what they wrote, so that no figure there is copied by hand.
"""
import json
import os
import tempfile


def add_json_option(parser):
    """Give the benchmark's argument parser its ``--json FILE`` option."""
    parser.add_argument("--json", metavar="FILE", default=None,
                        help="also write the figures printed to FILE as one JSON object "
                             "(scripts/performance_table.py reads it)")


def write_figures(path, figures):
    """Write ``figures`` (a JSON-ready dict) to ``path``, whole or not at all; nothing
    when ``path`` is None."""
    if path is None:
        return
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    handle, temporary = tempfile.mkstemp(prefix=".figures.", dir=directory)
    try:
        with os.fdopen(handle, "w", encoding="utf-8") as stream:
            json.dump(figures, stream, indent=2, sort_keys=True)
            stream.write("\n")
        os.replace(temporary, path)
    except BaseException:
        os.unlink(temporary)
        raise
