"""The raw NASA-TLX questionnaire: its six scales, a submission's checks, and the CSV file
that ``analyze --tlx`` reads (one line per participant and controller).

Definitions are those of the NASA Task Load Index (Hart and Staveland, 1988), as on the
official rating sheet. Ratings are 0-100 in steps of 5, as the sheet's 21 marks.
"""
import csv
import fcntl
import io
import os
from collections import OrderedDict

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
CONTROLLERS = ("mi", "caa_mi", "baseline")
STEP = 5


class TlxError(ValueError):
    """A submission that cannot be stored, with the reason for the person filling it in."""


class DuplicateRating(TlxError):
    """This participant already rated this controller."""


def parse_submission(fields):
    """A CSV row (dict of COLUMNS) from form ``fields`` (name -> text); TlxError naming the
    first field that is missing or wrong."""
    participant = (fields.get("participant") or "").strip()
    if not participant or any(c in participant for c in ",\n\r\""):
        raise TlxError("participant: give an id without commas or quotes, e.g. P01")
    controller = (fields.get("controller") or "").strip().lower().replace("-", "_")
    if controller not in CONTROLLERS:
        raise TlxError("controller: choose one of %s" % ", ".join(CONTROLLERS))
    row = {"participant": participant, "controller": controller}
    for scale, (title, _, _, _) in SCALES.items():
        text = (fields.get(scale) or "").strip()
        if not text:
            raise TlxError("%s: every scale needs a rating" % title)
        try:
            value = int(text)
        except ValueError:
            raise TlxError("%s: %r is not a rating" % (title, text)) from None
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
    with open(path, "a+", newline="") as stream:
        fcntl.flock(stream, fcntl.LOCK_EX)
        try:
            stream.seek(0)
            text = stream.read()
            reader = csv.DictReader(io.StringIO(text))
            header = reader.fieldnames or list(COLUMNS)
            missing = [c for c in COLUMNS if c not in header]
            if missing:
                raise TlxError("%s has no column %s: it is not a TLX file" % (
                    path, ", ".join(missing)))
            for existing in reader:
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
            writer.writerow(row)
            stream.write(out.getvalue())
            stream.flush()
            os.fsync(stream.fileno())
        finally:
            fcntl.flock(stream, fcntl.LOCK_UN)
