"""The NASA-TLX form's checks and its CSV file, read back by analyze's reader."""
import threading

import pytest

from caa_mi_experiment import tlx
from caa_mi_experiment.analysis.rows import read_tlx_csv

GOOD = {"participant": "P01", "controller": "caa_mi", "mental": "55", "physical": "10",
        "temporal": "40", "performance": "30", "effort": "50", "frustration": "35"}


def test_a_submission_becomes_a_row_analyze_reads(tmp_path):
    path = str(tmp_path / "tlx" / "tlx.csv")
    tlx.append_rating(path, tlx.parse_submission(GOOD))
    tlx.append_rating(path, tlx.parse_submission(dict(GOOD, controller="MI", mental="80")))
    rows = read_tlx_csv(path)
    assert [(r["controller"], r["mental"]) for r in rows] == [("caa_mi", 55.0), ("mi", 80.0)]
    assert rows[0]["tlx_raw"] == pytest.approx((55 + 10 + 40 + 30 + 50 + 35) / 6)


@pytest.mark.parametrize("change, message", [
    ({"frustration": ""}, "Frustration: every scale needs a rating"),
    ({"effort": "52"}, "not one of 0, 5"),
    ({"mental": "120"}, "not one of 0, 5"),
    ({"mental": "high"}, "not a rating"),
    ({"participant": ""}, "participant"),
    ({"participant": "P,1"}, "participant"),
    ({"controller": "joystick"}, "controller"),
])
def test_bad_submissions_are_refused_with_the_field(change, message):
    with pytest.raises(tlx.TlxError, match=message):
        tlx.parse_submission(dict(GOOD, **change))


def test_a_second_rating_of_the_same_participant_and_controller_is_refused(tmp_path):
    path = str(tmp_path / "tlx.csv")
    tlx.append_rating(path, tlx.parse_submission(GOOD))
    with pytest.raises(tlx.DuplicateRating, match="P01 already rated caa_mi"):
        tlx.append_rating(path, tlx.parse_submission(dict(GOOD, mental="0")))
    assert len(read_tlx_csv(path)) == 1


def test_concurrent_submissions_leave_one_line_each(tmp_path):
    path = str(tmp_path / "tlx.csv")
    rows = [tlx.parse_submission(dict(GOOD, participant="P%02d" % i)) for i in range(20)]
    threads = [threading.Thread(target=tlx.append_rating, args=(path, r)) for r in rows]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert sorted(r["participant"] for r in read_tlx_csv(path)) == \
        sorted(r["participant"] for r in rows)


def test_a_hand_made_file_keeps_its_column_order(tmp_path):
    path = tmp_path / "tlx.csv"
    path.write_text("notes,participant,controller,mental,physical,temporal,performance,"
                    "effort,frustration\nfirst,P02,mi,5,5,5,5,5,5")
    tlx.append_rating(str(path), tlx.parse_submission(GOOD))
    assert [r["participant"] for r in read_tlx_csv(str(path))] == ["P02", "P01"]
    (tmp_path / "other.csv").write_text("a,b\n1,2\n")
    with pytest.raises(tlx.TlxError, match="not a TLX file"):
        tlx.append_rating(str(tmp_path / "other.csv"), tlx.parse_submission(GOOD))


HOSTILE_IDS = ["=1+1", "+SUM(1+1)", "@SUM(A1)", "-2+3", "\t=1+1", "P\x0001", "P\x0b1",
               "P\x0c1", "P\u20281", "P" * 60000, "P 01", "P01;", "ｐ01", "_P01"]


@pytest.mark.parametrize("participant", HOSTILE_IDS,
                         ids=["%r" % p[:12] for p in HOSTILE_IDS])
def test_participant_ids_outside_the_rule_are_refused(participant):
    with pytest.raises(tlx.TlxError, match="letters, digits"):
        tlx.parse_submission(dict(GOOD, participant=participant))


@pytest.mark.parametrize("value", ["5_0", "\uff15\uff10", "+50", "50.0", " 5 0", "0x32"])
def test_ratings_are_ascii_integers_only(value):
    with pytest.raises(tlx.TlxError, match="not a rating"):
        tlx.parse_submission(dict(GOOD, mental=value))


def test_a_spreadsheets_bom_and_crlf_file_is_appended_to_and_read(tmp_path):
    path = tmp_path / "tlx.csv"
    header = ",".join(tlx.COLUMNS)
    path.write_bytes(("\ufeff" + header + "\r\nP02,mi,5,5,5,5,5,5\r\n").encode("utf-8"))
    tlx.check_file(str(path))
    tlx.append_rating(str(path), tlx.parse_submission(GOOD))
    with pytest.raises(tlx.DuplicateRating):
        tlx.append_rating(str(path), tlx.parse_submission(dict(GOOD, participant="P02",
                                                               controller="mi")))
    assert [(r["participant"], r["controller"]) for r in read_tlx_csv(str(path))] == \
        [("P02", "mi"), ("P01", "caa_mi")]


def test_the_file_is_checked_at_start(tmp_path):
    with pytest.raises(tlx.TlxError, match="is a directory"):
        tlx.check_file(str(tmp_path))
    other = tmp_path / "notes.csv"
    other.write_text("name,remark\nx,y\n")
    with pytest.raises(tlx.TlxError, match="not a TLX file"):
        tlx.check_file(str(other))
    with pytest.raises(tlx.TlxError, match="folder"):
        tlx.check_file(str(other / "tlx.csv"))  # its folder would be a file
    fresh = tmp_path / "new" / "tlx.csv"
    tlx.check_file(str(fresh))
    assert not fresh.exists()  # the first rating makes it


def test_cells_are_written_escaped_and_read_back_as_they_were(tmp_path):
    """A hand-made notes column with a formula is stored as text and read back unchanged."""
    path = tmp_path / "tlx.csv"
    path.write_text(",".join(tlx.COLUMNS) + ",notes\nP02,mi,5,5,5,5,5,5,'=HYPERLINK(x)\n")
    tlx.append_rating(str(path), tlx.parse_submission(GOOD))
    from caa_mi.csv_io import read_csv
    notes = [cells["notes"] for _, cells in read_csv(str(path), tlx.COLUMNS, "TLX file")]
    assert notes == ["=HYPERLINK(x)", ""]
