"""The client's one exception: a non-2xx reply, read from its RFC 9457 problem+json body."""

from __future__ import annotations

import json
from typing import Any

import httpx


class RotationServiceError(Exception):
    """A reply with a status outside 2xx.

    ``type``, ``title``, ``detail``, ``errors`` (each ``{"loc": [...], "message": ...}``, naming a field of the
    request) and ``request_id`` come from the problem+json body, which ``problem`` holds whole. A reply that is
    no problem (a proxy's HTML page) gets a synthesized one: ``about:blank``, the reason phrase, the body's start.
    """

    def __init__(self, problem: dict[str, Any]) -> None:
        self.problem = problem
        self.status = int(problem.get("status", 0))
        self.type = str(problem.get("type", "about:blank"))
        self.title = str(problem.get("title", ""))
        self.detail = str(problem.get("detail", ""))
        errors = problem.get("errors")
        self.errors: list[dict[str, Any]] = list(errors) if isinstance(errors, list) else []
        request_id = problem.get("request_id")
        self.request_id: str | None = request_id if isinstance(request_id, str) else None
        super().__init__(f"{self.status} {self.title}: {self.detail}")

    def __repr__(self) -> str:
        return f"RotationServiceError({self.status}, {self.type!r}, {self.detail!r})"

    @classmethod
    def of(cls, response: httpx.Response) -> RotationServiceError:
        """The error of a non-2xx ``response`` (its body read)."""
        problem = _problem_body(response)
        if problem is None:
            problem = {
                "type": "about:blank",
                "title": response.reason_phrase,
                "status": response.status_code,
                "detail": response.text[:200],
            }
        problem.setdefault("status", response.status_code)
        problem.setdefault("request_id", response.headers.get("x-request-id"))
        return cls(problem)


def _problem_body(response: httpx.Response) -> dict[str, Any] | None:
    if "json" not in response.headers.get("content-type", ""):
        return None
    try:
        body = json.loads(response.content)
    except ValueError:
        return None
    return body if isinstance(body, dict) else None
