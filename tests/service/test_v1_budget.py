"""The per-worker budget of batch items in flight: big requests beyond it get 503, small ones never do."""

from __future__ import annotations

import asyncio
import threading

import pytest

from service.problems import ProblemError
from service.routes.v1 import INLINE_LIMIT, WorkBudget

BIG = INLINE_LIMIT + 1


def test_a_big_request_beyond_the_budget_gets_503_while_another_is_in_flight() -> None:
    async def scenario() -> None:
        budget = WorkBudget(limit=BIG + BIG // 2)
        release = threading.Event()
        first = asyncio.create_task(budget.run(BIG, lambda: release.wait(10) and "first"))
        while budget.in_flight == 0:
            await asyncio.sleep(0.01)
        with pytest.raises(ProblemError) as refused:
            await budget.run(BIG, lambda: "second")
        assert refused.value.status == 503
        assert refused.value.headers == {"Retry-After": "1"}
        assert "MAX_INFLIGHT_ITEMS" in refused.value.detail
        assert await budget.run(INLINE_LIMIT, lambda: "small") == "small"  # small requests are not counted
        release.set()
        assert await first == "first"
        assert budget.in_flight == 0
        assert await budget.run(BIG, lambda: "third") == "third"

    asyncio.run(scenario())


def test_one_request_alone_may_use_more_than_the_budget() -> None:
    budget = WorkBudget(limit=10)
    assert asyncio.run(budget.run(BIG, lambda: "alone")) == "alone"
    assert budget.in_flight == 0


def test_the_budget_is_released_when_the_work_fails() -> None:
    budget = WorkBudget(limit=BIG)

    def fail() -> None:
        raise ValueError("boom")

    with pytest.raises(ValueError):
        asyncio.run(budget.run(BIG, fail))
    assert budget.in_flight == 0
