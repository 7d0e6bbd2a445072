"""The raw NASA-TLX questionnaire: its six scales, a submission's checks, and the CSV file
that ``analyze --tlx`` reads (one line per participant and controller).

Definitions are those of the NASA Task Load Index (Hart and Staveland, 1988), as on the
official rating sheet. Ratings are 0-100 in steps of 5, as the sheet's 21 marks.
"""
import csv
import fcntl
import io
import os
import re
import tempfile
from collections import OrderedDict

from caa_mi.csv_io import PARTICIPANT_ID_RULE, check_participant_id, escaped, read_csv_text
from caa_mi_experiment.trial import CONDITIONS

#: scale -> (title, question, low end, high end)
SCALES = OrderedDict([
    ("mental", ("Mental Demand", "How mentally demanding was the task? How much mental and "
                "perceptual activity was required (thinking, deciding, calculating, "
                "remembering, looking, searching)?", "Very low", "Very high")),
    ("physical", ("Physical Demand", "How physically demanding was the task? How much "
                  "physical activity was required (pushing, pulling, turning, controlling)?",
                  "Very low", "Very high")),
    ("temporal", ("Temporal Demand", "How hurried or rushed was the pace of the task? How "
                  "much time pressure did you feel due to the rate at which the task "
                  "elements occurred?", "Very low", "Very high")),
    ("performance", ("Performance", "How successful were you in accomplishing what you were "
                     "asked to do? How satisfied were you with your performance?",
                     "Perfect", "Failure")),
    ("effort", ("Effort", "How hard did you have to work (mentally and physically) to "
                "accomplish your level of performance?", "Very low", "Very high")),
    ("frustration", ("Frustration", "How insecure, discouraged, irritated, stressed and "
                     "annoyed were you during the task?", "Very low", "Very high")),
])
COLUMNS = ("participant", "controller") + tuple(SCALES)
STEP = 5
# A rating as the form sends it: ASCII digits only (int() would also take "+50", "5_0", "５０").
_RATING = re.compile(r"[0-9]{1,3}\Z", re.ASCII)


class TlxError(ValueError):
    """A submission that cannot be stored, with the reason for the person filling it in."""


class DuplicateRating(TlxError):
    """This participant already rated this controller."""


def parse_submission(fields):
    """A CSV row (dict of COLUMNS) from form ``fields`` (name -> text); TlxError naming the
    first field that is missing or wrong."""
    participant = (fields.get("participant") or "").strip(" ")
    try:
        check_participant_id(participant)
    except ValueError:
        raise TlxError("participant: give an id of %s" % PARTICIPANT_ID_RULE) from None
    controller = (fields.get("controller") or "").strip().lower().replace("-", "_")
    if controller not in CONDITIONS:
        raise TlxError("controller: choose one of %s" % ", ".join(CONDITIONS))
    row = {"participant": participant, "controller": controller}
    for scale, (title, _, _, _) in SCALES.items():
        text = (fields.get(scale) or "").strip(" ")
        if not text:
            raise TlxError("%s: every scale needs a rating" % title)
        if not _RATING.match(text):
            raise TlxError("%s: %r is not a rating" % (title, text[:20]))
        value = int(text)
        if not 0 <= value <= 100 or value % STEP:
            raise TlxError("%s: %d is not one of 0, 5, ... 100" % (title, value))
        row[scale] = value
    return row


def append_rating(path, row):
    """Append ``row`` to the TLX file at ``path`` (with a header line when new), refusing
    a second rating of the same participant and controller with DuplicateRating.

    An exclusive lock on the file makes check and append one step for concurrent writers,
    and the line is written with one call and flushed to disk: a crash leaves the file
    with the line or without it.
    """
    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    with open(path, "a+", encoding="utf-8", newline="") as stream:
        fcntl.flock(stream, fcntl.LOCK_EX)
        try:
            stream.seek(0)
            text = stream.read()
            header, rows = _parse(text, path)
            for existing in rows:
                if (existing.get("participant"), existing.get("controller")) == \
                        (row["participant"], row["controller"]):
                    raise DuplicateRating(
                        "participant %s already rated %s: the file keeps the first rating "
                        "(edit %s by hand to replace it)" % (row["participant"],
                                                             row["controller"], path))
            out = io.StringIO()
            # The file's own column order (a hand-made file may add a notes column).
            writer = csv.DictWriter(out, fieldnames=header, lineterminator="\n", restval="")
            if not text.strip():
                writer.writeheader()
            elif not text.endswith("\n"):
                out.write("\n")
            writer.writerow(escaped(row))
            stream.write(out.getvalue())
            stream.flush()
            os.fsync(stream.fileno())
        finally:
            fcntl.flock(stream, fcntl.LOCK_UN)


def _parse(text, path):
    """(header, rows) of a TLX file's ``text`` (a spreadsheet's BOM and CRLF accepted); the
    header is COLUMNS for an empty file. TlxError when it is not a TLX file."""
    if not text.strip():
        return list(COLUMNS), []
    try:
        rows = [cells for _, cells in read_csv_text(text, path, COLUMNS, "TLX file")]
    except ValueError as error:
        raise TlxError("%s: it is not a TLX file" % error) from None
    first = next(csv.reader(io.StringIO(text.lstrip("\ufeff"))))
    return [c.strip() for c in first], rows


def check_file(path):
    """Check at start that ratings can be appended to the TLX file ``path``: TlxError with
    the reason when it is a directory, cannot be created or written, or is not a TLX
    file, so that nobody learns it only when a participant submits."""
    if os.path.isdir(path):
        raise TlxError("%s is a directory: name a file, e.g. %s" % (
            path, os.path.join(path, "tlx.csv")))
    directory = os.path.dirname(os.path.abspath(path))
    try:
        os.makedirs(directory, exist_ok=True)
    except OSError as error:
        raise TlxError("cannot create the folder of %s: %s" % (path, error.strerror)) from None
    # Tried for real (access() says yes to root on a read-only file system); nothing is
    # left behind: a new TLX file is made by the first rating.
    try:
        if os.path.exists(path):
            with open(path, "a", encoding="utf-8"):
                pass
        else:
            tempfile.TemporaryFile(dir=directory).close()
    except OSError as error:
        raise TlxError("%s is not writable: %s" % (path, error.strerror)) from None
    if not os.path.exists(path):
        return
    try:
        with open(path, encoding="utf-8", newline="") as stream:
            text = stream.read()
    except (OSError, UnicodeDecodeError) as error:
        raise TlxError("%s cannot be read as a TLX file: %s" % (path, error)) from None
    _parse(text, path)
