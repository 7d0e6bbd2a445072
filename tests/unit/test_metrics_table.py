"""docs/reference/metrics.md's tables are generated (scripts/metrics_table.py) from the
metric registry, so the docs name every metric the code computes and no other."""
from script_module import load_script

from caa_mi_experiment.analysis.rows import TRIAL_COLUMNS
from caa_mi_experiment.metric_registry import TLX_METRICS, TRIAL_METRICS

metrics_table = load_script("metrics_table")


def test_the_docs_page_is_what_the_registry_gives():
    assert metrics_table.main(["--check"]) == 0


def test_every_metric_has_a_meaning_and_a_row():
    body = metrics_table.render()
    for m in TRIAL_METRICS + TLX_METRICS:
        assert m.meaning and not m.meaning.endswith("."), m.name  # a phrase in a table cell
        assert "| `%s` | %s |" % (m.name, m.meaning) in body
    assert all("`%s`" % c in body.split("**trials.csv**")[1] for c in TRIAL_COLUMNS)


def test_a_stale_page_is_found_and_rewritten(tmp_path, monkeypatch):
    page = tmp_path / "metrics.md"
    page.write_text("# Metrics\n\n%s\nstale\n%s\n" % (metrics_table.BEGIN, metrics_table.END))
    monkeypatch.setattr(metrics_table, "PAGE", str(page))
    assert metrics_table.main(["--check"]) == 1
    assert metrics_table.main([]) == 0
    assert metrics_table.main(["--check"]) == 0
    assert "stale" not in page.read_text()
