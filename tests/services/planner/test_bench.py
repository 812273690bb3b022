"""The planner benchmark's quick run: its structure, and plan lengths equal everywhere."""

from __future__ import annotations

import pytest

from services.planner import bench
from services.planner.domain import Domain
from services.planner.search import plan

pytest.importorskip("pyperplan")


def test_quick_run_lengths_agree() -> None:
    result = bench.run(quick=True)
    assert set(result["library"]) == {"open_door", "move_cylinder", "push_cylinder"}
    assert [r["objects"] for r in result["generated"]] == list(bench.QUICK_SIZES)
    assert result["lengths_agree"]
    for row in [*result["library"].values(), *result["generated"]]:
        assert row["lengths_agree"], row
        for config in bench.OPTIMAL:
            assert row[config]["length"] == row["length"]
            assert row[config]["ms"] > 0 and row[config]["search_ms"] > 0
        for config in bench.ANCHORS:
            assert row[config]["valid"]
        assert set(row["ratios"]) == {
            "ours_astar/pyperplan_bfs",
            "ours_astar/pyperplan_astar_lmcut",
            "ours_astar/pyperplan_astar_hmax",
            "ours_bfs/pyperplan_bfs",
        }
    assert result["library"]["open_door"]["length"] == 6
    assert set(result["growth"]["ours_astar_ms"]) == {"1", "2", "3"}


def test_generated_problems_grow_and_mix() -> None:
    domain, lengths = Domain.load(), []
    for n in bench.SIZES:
        state, goal, objects = bench.generated(n)
        assert len(objects) == n
        assert {name.split(".")[0] for name in goal} == set(objects)
        found = plan(domain.task(state, goal, objects)[0])
        assert found is not None
        lengths.append(len(found))
    assert set(bench.generated(8)[2].values()) == {"fridge_handle", "cylinder"}
    steps = [b - a for a, b in zip([0, *lengths], lengths, strict=False)]
    assert all(4 <= s <= 6 for s in steps), lengths
