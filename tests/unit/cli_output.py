"""What the unit tests check of a command's output."""


def one_error_line(capsys):
    """The one line a command printed on stderr; fails on more lines or a traceback."""
    printed = capsys.readouterr()
    lines = printed.err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in printed.err, printed.err
    return lines[0]
