"""The project's one CSV reader, its number cells and its formula-injection escaping."""
import pytest

from caa_mi.csv_io import (check_participant_id, escape_cell, escaped, finite_number, read_csv,
                           unescape_cell)


@pytest.mark.parametrize("text", ["=1+1", "+SUM(1+1)", "@SUM(A1)", "-2+3", "\t=1+1",
                                  "\r=1", "=", "-", "+x"])
def test_formulas_are_escaped_and_read_back(text):
    cell = escape_cell(text)
    assert cell == "'" + text
    assert unescape_cell(cell) == text


@pytest.mark.parametrize("value", ["-2.5", "+3", "-1e-3", "-inf", "nan", "P01", "", "'x",
                                   "a=b", 12, -3.5, None, True])
def test_numbers_and_plain_text_pass_unchanged(value):
    assert escape_cell(value) == value
    if isinstance(value, str):
        assert unescape_cell(value) == value


def test_rows_and_dicts():
    assert escaped(["=1", 2, "x"]) == ["'=1", 2, "x"]
    assert escaped({"a": "@x", "b": 1.5}) == {"a": "'@x", "b": 1.5}


def test_written_file_reads_back(tmp_path):
    import csv
    path = tmp_path / "t.csv"
    rows = [["a", "b"], ["=1+1", "-2"], ["\t@x", "P01"]]
    with open(path, "w", newline="", encoding="utf-8") as stream:
        csv.writer(stream).writerows(escaped(r) for r in rows)
    assert [c for _, c in read_csv(str(path), ("a", "b"), "test file")] == [
        {"a": "=1+1", "b": "-2"}, {"a": "\t@x", "b": "P01"}]  # the escape keeps the tab


def test_bom_and_crlf_are_accepted(tmp_path):
    path = tmp_path / "t.csv"
    path.write_bytes(b"\xef\xbb\xbfa,b\r\n1,2\r\n\r\n3,4\r\n")
    assert [(line, c) for line, c in read_csv(str(path), ("a",), "test file")] == [
        (2, {"a": "1", "b": "2"}), (4, {"a": "3", "b": "4"})]


@pytest.mark.parametrize("content, message", [
    (b"", "the file is empty"),
    (b"b,c\n1,2\n", "line 1: the header lacks column 'a'"),
    (b"a,a\n1,2\n", "names column 'a' twice"),
    (b"a,b\n1,2,3\n", "line 2, column 3: an extra field"),
    (b"a,b\n1\n", "line 2, column 'b': missing"),
    (b"a,b\n\xff\xfe\n", "line 2 is not UTF-8 text"),
])
def test_malformed_files_name_the_line(tmp_path, content, message):
    path = tmp_path / "t.csv"
    path.write_bytes(content)
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        list(read_csv(str(path), ("a",), "test file"))


class Refused(ValueError):
    """A caller's own exception class."""


def test_need_rows_refuses_a_header_without_data(tmp_path):
    path = tmp_path / "t.csv"
    path.write_text("a,b\n\n")
    assert list(read_csv(str(path), ("a",), "test file")) == []
    with pytest.raises(Refused, match="^%s: no data rows after the header$" % path):
        list(read_csv(str(path), ("a",), "test file", Refused, need_rows=True))
    path.write_text("a,b\n1,2\n")
    assert len(list(read_csv(str(path), ("a",), "test file", Refused, need_rows=True))) == 1
    path.write_text("")  # no header at all: that is said first
    with pytest.raises(Refused, match="the file is empty"):
        list(read_csv(str(path), ("a",), "test file", Refused, need_rows=True))


@pytest.mark.parametrize("text, value", [("1", 1.0), ("-2.5", -2.5), ("1e3", 1000.0),
                                         (".5", 0.5), ("+7", 7.0)])
def test_finite_numbers(text, value):
    assert finite_number(text) == value


@pytest.mark.parametrize("text, message", [
    ("ten", "'ten' is not a number"), ("", "'' is not a number"),
    ("1,5", "'1,5' is not a number"), ("nan", "'nan' is not a finite number"),
    ("inf", "'inf' is not a finite number"), ("-Infinity", "'-Infinity' is not a finite number"),
    ("1e999", "'1e999' is not a finite number"),
])
def test_a_cell_that_is_no_finite_number_says_so(text, message):
    with pytest.raises(ValueError) as error:
        finite_number(text)
    assert str(error.value) == message


def test_a_missing_file_is_one_error(tmp_path):
    with pytest.raises(ValueError, match="cannot read the test file"):
        list(read_csv(str(tmp_path / "none.csv"), ("a",), "test file"))


@pytest.mark.parametrize("text", ["P01", "p-1", "7", "A_b-9", "x" * 32])
def test_valid_participant_ids(text):
    assert check_participant_id(text) == text


@pytest.mark.parametrize("text", ["", "x" * 33, "-P", "_P", "P 1", "P/1", "=1", "Ｐ1", 7])
def test_invalid_participant_ids(text):
    with pytest.raises(ValueError, match="letters, digits"):
        check_participant_id(text)


def test_read_yaml_file_names_the_file_and_the_problem(tmp_path):
    from caa_mi.yaml_file import read_yaml_file

    class Refused(Exception):
        pass
    good = tmp_path / "good.yaml"
    good.write_text("a: [1, 2]\n")
    assert read_yaml_file(str(good), Refused) == {"a": [1, 2]}
    bad = tmp_path / "bad.yaml"
    bad.write_text("a: [1, 2\n")
    with pytest.raises(Refused, match="bad.yaml: not valid YAML"):
        read_yaml_file(str(bad), Refused)
    with pytest.raises(Refused, match="none.yaml: cannot read: No such file"):
        read_yaml_file(str(tmp_path / "none.yaml"), Refused)
