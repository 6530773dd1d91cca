"""The imitation-learning page's source comparison (issue 10, deliverable 3)."""

from __future__ import annotations

import pytest
from scipy.stats import binomtest

from benchmarks.il.table import SOURCE_RECIPE, _mcnemar_p, source_table


@pytest.mark.parametrize(("b", "c"), [(0, 0), (14, 0), (3, 7), (5, 5), (1, 9)])
def test_exact_mcnemar_equals_the_two_sided_binomial_test(b, c):
    """Independent reference: the exact McNemar test is a two-sided binomial test of b
    successes in b + c discordant pairs at p = 1/2."""
    want = 1.0 if b + c == 0 else binomtest(b, b + c, 0.5).pvalue
    assert _mcnemar_p(b, c) == pytest.approx(want, rel=1e-12)


def _run(source, successes, **over):
    r = dict(
        SOURCE_RECIPE, source=source, successes=successes, eval_seeds=list(range(100000, 100050))
    )
    r.update(pc_success=100.0 * sum(successes) / len(successes), train_wall_s=600.0, final_loss=0.2)
    r["policy_args"] = {"chunk_size": 80, "n_action_steps": 40}
    r.update(over)
    return r


def test_source_table_compares_only_runs_of_the_recipe_on_the_same_seeds():
    syn = [True] * 30 + [False] * 20
    exp = [True] * 45 + [False] * 5  # 15 seeds only the expert's policy solves, 0 the other way
    runs = [
        _run("synthetic", syn),
        _run("expert", exp),
        _run("keyboard", [True] * 50, train_steps=6000),  # another recipe: left out
        _run("spacemouse", [True] * 50, eval_seeds=list(range(200000, 200050))),  # other seeds
    ]
    text = source_table(runs)
    rows = {
        line.split(" | ")[0].strip("| "): line
        for line in text.splitlines()
        if line.startswith("| ")
    }
    assert "**90 %**" in rows["expert"] and "15 / 0" in rows["expert"]
    assert f"{binomtest(15, 15, 0.5).pvalue:.2g}" in rows["expert"]
    assert "**60 %**" in rows["synthetic"]
    assert "not run" in rows["keyboard"] and "not run" in rows["spacemouse"]
    assert source_table(runs[:1]) == ""  # one source: nothing to compare
