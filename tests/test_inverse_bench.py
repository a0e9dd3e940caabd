"""The ``inverse`` bench suite: every timed answer is checked (no timing is asserted)."""

from eyecontrol.bench.core import ROW_FIELDS
from eyecontrol.bench.inverse import run


def test_quick_suite_rows_are_all_correct():
    suite = run(quick=True, solvers=["closed-form", "exact", "daqp", "osqp-reused", "nosuchsolver"])
    cases = {(r.case, r.solver) for r in suite.rows}
    assert {("closed-form/batch", "closed-form"), ("qp/batch", "exact"), ("qp/loop", "daqp"),
            ("osqp/latency", "osqp-fresh"), ("osqp/latency", "osqp-reused")} <= cases
    for r in suite.rows:
        assert r.found == r.n, r
        assert set(r.as_dict()) == set(ROW_FIELDS)
    assert any("nosuchsolver: skipped, not installed" in n for n in suite.notes)
    names = {ratio.name for ratio in suite.ratios}
    assert "per-solve time, looped daqp / exact batched" in names
    assert all(ratio.value > 0 for ratio in suite.ratios)
