"""Suite tables state what they measure."""

from navlearn.evaluation import global_planners
from navlearn.evaluation.report import METRIC_DEFINITIONS, TABLE_ROWS


def test_every_table_row_and_column_has_a_definition():
    assert list(METRIC_DEFINITIONS) == [label for label, _, _ in TABLE_ROWS]
    header = global_planners.results_table("t", {}).splitlines()[2]
    assert list(global_planners.METRIC_DEFINITIONS) == [c.strip() for c in header.strip("|").split("|")][1:]
