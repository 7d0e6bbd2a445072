"""The CSV files the project writes and reads.

One reader for every CSV input: a spreadsheet's UTF-8 byte-order mark and CRLF line ends are
accepted, and a malformed file is a ValueError naming the file and line; a cell that must
hold a number is read with :func:`finite_number`. Every cell written
is escaped against formula injection (a participant id ``=1+1`` must not run in the
spreadsheet that opens trials.csv), and read back as it was. And the one rule for
participant ids.
"""
import csv
import io
import math
import re

PARTICIPANT_ID_RULE = ("1 to 32 letters, digits, '-' or '_', starting with a letter or digit "
                       "(e.g. P01)")
_PARTICIPANT_ID = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]{0,31}\Z", re.ASCII)
# What a spreadsheet takes as the start of a formula (OWASP's list).
_FORMULA_START = ("=", "+", "-", "@", "\t", "\r")
_NUMBER = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?\Z|[+-]?(inf|nan)\Z", re.ASCII)


def check_participant_id(text):
    """``text`` when it is a valid participant id; ValueError saying the rule otherwise."""
    if not isinstance(text, str) or not _PARTICIPANT_ID.match(text):
        shown = repr(text) if len(repr(text)) <= 40 else repr(text)[:37] + "..."
        raise ValueError("participant id %s: use %s" % (shown, PARTICIPANT_ID_RULE))
    return text


def escape_cell(value):
    """``value`` as a CSV cell that a spreadsheet shows as text: a string that starts like
    a formula and is not a number gets a leading apostrophe. Other values pass unchanged."""
    if isinstance(value, str) and value.startswith(_FORMULA_START) and not _NUMBER.match(value):
        return "'" + value
    return value


def unescape_cell(text):
    """The inverse of :func:`escape_cell` on a cell's text."""
    if text.startswith("'") and escape_cell(text[1:]) == text:
        return text[1:]
    return text


def escaped(cells):
    """A row (a list, or a dict of column -> value) with every cell escaped."""
    if isinstance(cells, dict):
        return {k: escape_cell(v) for k, v in cells.items()}
    return [escape_cell(c) for c in cells]


def read_csv(path, required, what, error=ValueError, need_rows=False):
    """Yield (line number, {column: text}) of each non-blank line of the CSV file ``path``.

    The header must name every column of ``required`` (other columns are kept); cells are
    stripped and unescaped. A file that cannot be read, is not UTF-8, has a row with more or
    fewer fields than the header or, with need_rows, no data line after the header raises
    ``error`` naming the file and line; ``what`` (e.g. "TLX file") says what the file should
    have been.
    """
    try:
        stream = open(path, encoding="utf-8-sig", newline="")
    except OSError as problem:
        raise error("%s: cannot read the %s: %s" % (path, what, problem.strerror)) from None
    with stream:
        try:
            yield from _rows(stream, path, required, what, error, need_rows)
        except UnicodeDecodeError:
            raise error("%s: line %d is not UTF-8 text (is it a binary file?), so not a %s"
                        % (path, _first_undecodable_line(path), what)) from None


def read_csv_text(text, source, required, what, error=ValueError):
    """:func:`read_csv` of CSV ``text`` already read from ``source`` (a name for messages)."""
    yield from _rows(io.StringIO(text[1:] if text.startswith("\ufeff") else text), source,
                     required, what, error, False)


def finite_number(text):
    """The float a cell's ``text`` holds; ValueError saying "'TEXT' is not a number" or, for
    NaN and infinities (which float() accepts), "'TEXT' is not a finite number"."""
    try:
        value = float(text)
    except ValueError:
        raise ValueError("%r is not a number" % text) from None
    if not math.isfinite(value):
        raise ValueError("%r is not a finite number" % text)
    return value


def _rows(stream, source, required, what, error, need_rows):
    reader = csv.reader(stream)
    header = None
    rows = 0
    try:
        for fields in reader:
            if not any(f.strip() for f in fields):
                continue
            if header is None:
                header = [f.strip() for f in fields]
                _check_header(header, source, reader.line_num, required, what, error)
                continue
            if len(fields) > len(header):
                raise error("%s: line %d, column %d: an extra field (the header has %d "
                            "columns)" % (source, reader.line_num, len(header) + 1,
                                          len(header)))
            if len(fields) < len(header):
                raise error("%s: line %d, column %r: missing (the line has %d fields, the "
                            "header %d)" % (source, reader.line_num, header[len(fields)],
                                            len(fields), len(header)))
            rows += 1
            yield reader.line_num, dict(zip(header, (unescape_cell(f.strip())
                                                     for f in fields)))
    except csv.Error as problem:
        raise error("%s: line %d: not valid CSV: %s" % (source, reader.line_num,
                                                        problem)) from None
    if header is None:
        raise error("%s: the file is empty; a %s starts with a header naming the columns %s"
                    % (source, what, ", ".join(required)))
    if need_rows and rows == 0:
        raise error("%s: no data rows after the header" % source)


def _first_undecodable_line(path):
    """The line of the first byte that is not UTF-8 (text is decoded in chunks, so the csv
    reader's own line count lags behind)."""
    with open(path, "rb") as stream:
        data = stream.read()
    try:
        data.decode("utf-8")
    except UnicodeDecodeError as problem:
        return data.count(b"\n", 0, problem.start) + 1
    return 1


def _check_header(header, source, line, required, what, error):
    missing = [c for c in required if c not in header]
    if missing:
        raise error("%s: line %d: the header lacks column%s %s (a %s needs the columns %s)"
                    % (source, line, "s" if len(missing) > 1 else "",
                       ", ".join(repr(c) for c in missing), what, ", ".join(required)))
    duplicated = sorted({c for c in header if header.count(c) > 1 and c})
    if duplicated:
        raise error("%s: line %d: the header names column %r twice"
                    % (source, line, duplicated[0]))
