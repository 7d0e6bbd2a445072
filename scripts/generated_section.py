"""A generated section of a docs page: the text between two marker lines, which a script
writes and a unit test checks (scripts/performance_table.py, scripts/metrics_table.py)."""


def _split(text, begin, end, path):
    if begin not in text or end not in text:
        raise SystemExit("%s lacks the generated section's markers:\n%s\n%s" % (path, begin, end))
    head, rest = text.split(begin, 1)
    _, tail = rest.split(end, 1)
    return head, tail


def replace_section(path, begin, end, body):
    """Put ``body`` between the lines ``begin`` and ``end`` of the file ``path``; return
    whether the file changed. SystemExit when the markers are missing."""
    with open(path, encoding="utf-8") as stream:
        text = stream.read()
    head, tail = _split(text, begin, end, path)
    new = head + begin + "\n" + body + end + tail
    if new != text:
        with open(path, "w", encoding="utf-8") as stream:
            stream.write(new)
    return new != text


def section_matches(path, begin, end, body):
    """Whether the file ``path`` holds ``body`` between ``begin`` and ``end``."""
    with open(path, encoding="utf-8") as stream:
        return (begin + "\n" + body + end) in stream.read()
