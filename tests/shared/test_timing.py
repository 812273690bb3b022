"""Interleaved repeats and per-repeat ratios, with a fake clock (no real timing)."""

from __future__ import annotations

import pytest

from shared.timing import interleaved, ratio_over_repeats


class FakeClock:
    """A clock that each loop moves on by its own cost, so seconds are known exactly."""

    def __init__(self) -> None:
        self.now = 0.0
        self.order: list[str] = []

    def __call__(self) -> float:
        return self.now

    def loop(self, name: str, costs: list[float]):
        def run() -> str:
            self.now += costs[len([n for n in self.order if n == name])]
            self.order.append(name)
            return name

        return run


def test_loops_alternate_repeat_by_repeat_and_the_order_turns():
    clock = FakeClock()
    loops = {
        "ours": clock.loop("ours", [1.0, 2.0, 3.0, 4.0]),
        "anchor": clock.loop("anchor", [10.0] * 4),
    }
    runs = interleaved(loops, repeats=4, clock=clock)
    assert clock.order == ["ours", "anchor", "anchor", "ours", "ours", "anchor", "anchor", "ours"]
    assert runs["ours"].secs == [1.0, 2.0, 3.0, 4.0]
    assert runs["anchor"].secs == [10.0] * 4 and runs["anchor"].results == ["anchor"] * 4
    with pytest.raises(ValueError):
        interleaved(loops, repeats=0, clock=clock)


def test_the_ratio_is_taken_per_repeat_and_its_median_reported():
    # A burst of load on the anchor's third repeat moves one ratio, not the median.
    out = ratio_over_repeats([1.0, 2.0, 3.0, 4.0, 5.0], [10.0, 10.0, 100.0, 10.0, 10.0])
    assert out == {"median": 0.2, "min": 0.03, "max": 0.5, "repeats": 5}
    with pytest.raises(ValueError):
        ratio_over_repeats([1.0], [1.0, 2.0])
    with pytest.raises(ValueError):
        ratio_over_repeats([1.0], [0.0])
