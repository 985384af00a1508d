"""Tables 1-3 and the figures quoted in Secs. 4.5-7.1, recomputed through the general assembler."""

import math

import pytest

from huygens_sync.report.paper_values import ERRATA, TABLES
from huygens_sync.report.tables import all_comparisons, quote_comparisons, table_comparisons

COMPARISONS = all_comparisons()


def _id(c):
    return f"{c.source}|{c.case}|{c.item}"


@pytest.mark.parametrize("comparison", [c for c in COMPARISONS if c.erratum is None], ids=_id)
def test_entry_recomputes_to_printed_precision(comparison):
    assert abs(comparison.computed - float(comparison.printed)) <= comparison.tolerance


@pytest.mark.parametrize("comparison", [c for c in COMPARISONS if c.erratum is not None], ids=_id)
def test_erratum_is_a_real_miss(comparison):
    """An erratum that recomputes after all would be stale."""
    assert not comparison.matches


def test_every_recoverable_entry_is_compared():
    printed = 0
    for spec in TABLES.values():
        for groups in spec["columns"].values():
            for kind, values in groups.items():
                printed += _count(values)
    assert len(table_comparisons()) == printed
    assert len({_id(c) for c in COMPARISONS}) == len(COMPARISONS)
    assert len(quote_comparisons()) >= 30


def _count(values):
    if isinstance(values, str):
        return 1
    if values is None:
        return 0
    return sum(_count(v) for v in (values.values() if isinstance(values, dict) else values))


def test_sign_errata_have_the_printed_magnitude():
    for c in COMPARISONS:
        if c.erratum and c.erratum.startswith("sign"):
            assert abs(abs(c.computed) - abs(float(c.printed))) <= c.tolerance, _id(c)


def test_notes_erratum_table1_mode3_support_component():
    """NOTES.md: Table 1's -0.05385 recomputes as -0.05432."""
    (entry,) = [c for c in COMPARISONS
                if (c.case, c.item) == ("table1-sluggish", "vector mode 3 [y]")]
    assert round(entry.computed, 5) == -0.05432


def test_sums_of_rounded_rows_explain_the_same_direction_errata():
    """Where 'same direction' misses, the printed value is the sum of the printed single rows."""
    for (case, kind, item, mode), _ in ERRATA.items():
        if item != "same direction":
            continue
        table = next(t for t in TABLES.values() if case in t["columns"])
        rows = table["columns"][case][kind]
        k = int(mode.split()[1]) - 1
        total = float(rows["clock 1 only"][k]) + float(rows["clock 2 only"][k])
        assert math.isclose(total, float(rows["same direction"][k]), abs_tol=1e-12)
