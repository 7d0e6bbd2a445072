"""docs/performance.md's table is generated (scripts/performance_table.py) from the figures
the benchmarks wrote with --json, recorded in docs/performance.json."""
import json
import os

import pytest
from script_module import load_script

from caa_mi import bench
from caa_mi.bench_figures import write_figures
from caa_mi.replay import read_series_csv

table = load_script("performance_table")


def _rows_of(name):
    return [row for row in table.ROWS if row[1] == name]


def test_the_docs_table_is_what_the_recorded_figures_give():
    recorded = table.read_recorded()
    assert recorded, "docs/performance.json is missing: scripts/performance_table.py --run all"
    assert table.check(recorded), ("docs/performance.md's table differs from what "
                                   "docs/performance.json gives: run scripts/performance_table.py")


def test_every_row_has_a_benchmark_and_every_benchmark_a_row():
    assert {row[1] for row in table.ROWS} == set(table.BENCHMARKS)


def test_every_recorded_benchmark_names_where_and_when():
    for name, record in table.read_recorded().items():
        assert name in table.BENCHMARKS, name
        assert record["machine"] and record["date"] and record["commit"], name


def test_an_unmeasured_benchmark_says_how_to_measure_it():
    text = table.render_table({})
    assert text.count("not measured yet") == len(table.ROWS)
    assert "`scripts/performance_table.py --run trial`" in text


def test_the_table_is_replaced_between_its_markers_only(tmp_path):
    page = tmp_path / "performance.md"
    page.write_text("# Title\n\n%s\nold table\n%s\n\nProse after.\n" % (table.BEGIN, table.END))
    recorded = {"nav": {"machine": "m", "date": "d", "commit": "c", "figures": {
        "plan_ms": 31.2, "plan_whole_grid_ms": 61.0, "leg_plan_ms": 8.5, "local_cycle_ms": 3.5,
        "costmap_update_ms": 1.7, "costmap_update_unchanged_ms": 1.2,
        "drive": {"scan_ms": 2.0, "navigator_ms": 3.0, "plan_ms": 1.0, "simulation_ms": 5.0}}}}
    assert table.write_table(recorded, str(page))
    text = page.read_text()
    assert text.startswith("# Title\n\n") and text.endswith("\n\nProse after.\n")
    assert "old table" not in text and "| 31 ms (coarse" in text and "| m, d, c |" in text
    assert table.check(recorded, str(page)) and not table.check({}, str(page))
    assert not table.write_table(recorded, str(page))  # unchanged the second time


def test_a_page_without_the_markers_is_refused(tmp_path):
    page = tmp_path / "performance.md"
    page.write_text("no markers\n")
    with pytest.raises(SystemExit) as refused:
        table.write_table({}, str(page))
    assert "markers" in str(refused.value)


def test_bench_replay_writes_the_figures_its_rows_use(tmp_path):
    out = tmp_path / "replay.json"
    assert bench.main(["--ticks", "300", "--baseline-ticks", "50", "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    assert figures["identical"] is True and figures["ticks"] == 300
    for _, _, template, _ in _rows_of("replay"):
        assert table.render_result(template, figures)


def test_the_hour_csv_is_an_hour_that_mi_replay_reads(tmp_path):
    path = tmp_path / "hour.csv"
    table._write_hour_csv(str(path))
    ticks = list(read_series_csv(str(path)))
    assert len(ticks) == table.HOUR_TICKS
    assert ticks[-1].t == pytest.approx((table.HOUR_TICKS - 1) / 5.0)
    assert any(t.availability is None for t in ticks) and any(t.goal_active for t in ticks)


def test_the_experiment_row_shows_minutes_and_seconds():
    (template,) = [row[2] for row in _rows_of("experiment")]
    assert table.render_result(template, {"command_wall_s": 863.4}) == "14 min 23 s"


def test_figures_are_written_whole_or_not_at_all(tmp_path):
    path = tmp_path / "deep" / "figures.json"
    write_figures(str(path), {"a": 1.5})
    assert json.loads(path.read_text()) == {"a": 1.5}
    with pytest.raises(TypeError):
        write_figures(str(path), {"a": object()})  # not JSON: the old file stays
    assert json.loads(path.read_text()) == {"a": 1.5}
    assert os.listdir(str(path.parent)) == ["figures.json"]
    write_figures(None, {"a": 2})  # no --json: nothing written


@pytest.mark.slow
def test_bench_nav_writes_the_figures_its_rows_use(tmp_path):
    from caa_mi_sim.navigation import bench as nav_bench
    out = tmp_path / "nav.json"
    assert nav_bench.main(["--runs", "1", "--json", str(out)]) == 0
    figures = json.loads(out.read_text())
    for _, _, template, _ in _rows_of("nav"):
        assert table.render_result(template, figures)
