"""Gate 1: schemathesis fuzzes every operation of the committed OpenAPI document against the app.

The schema is ``openapi/openapi.json`` as committed (not the app's live ``/openapi.json``), so a route the
document does not describe is not fuzzed, and the drift test keeps the two equal. Requests go to an app
built by ``create_app`` in-process (ASGI). Each operation gets at least ``MAX_EXAMPLES`` generated
examples (100; 2,000 with ``RELIABILITY_LONG=1``), positive and negative, plus the schema's own examples
and schemathesis' coverage cases (in the short form, not on the transform routes: see ``SHORT_FORM_SKIPS``).
An operation with no parameters and no body (``GET /healthz``) has one possible request, so hypothesis sends
it once. Checks: not_a_server_error, response_schema_conformance, status_code_conformance,
content_type_conformance.

The number of cases sent per operation and the statuses seen are written to
``$ROTATION_SERVICE_ARTIFACTS/schemathesis-cases.json`` for docs/reliability.md.
"""

from __future__ import annotations

import json
import os
from collections import Counter, defaultdict
from collections.abc import Iterator
from pathlib import Path

import pytest
import schemathesis
from hypothesis import HealthCheck, settings
from schemathesis.checks import (
    content_type_conformance,
    not_a_server_error,
    response_schema_conformance,
    status_code_conformance,
)

from reliability_support import OPENAPI_PATH, load_openapi, operations
from service.app import create_app
from service.settings import Settings

from .conftest import LONG

# numpy's overflow warnings would become exceptions (filterwarnings = error) and so 500s that production,
# where warnings are only logged, does not answer: ignore exactly those, to see what a client sees.
# schemathesis's items of one parametrized test share one node id, which pytest-xdist cannot hand out (it ran one
# operation of 24): scripts/run_checks.sh runs this file in a pytest process of its own, beside the parallel pass
pytestmark = [
    pytest.mark.reliability,
    pytest.mark.filterwarnings(
        "ignore:overflow encountered:RuntimeWarning",
        "ignore:invalid value encountered:RuntimeWarning",
        "ignore:divide by zero encountered:RuntimeWarning",
    ),
]

MAX_EXAMPLES = int(os.environ.get("RELIABILITY_FUZZ_EXAMPLES", 2000 if LONG else 100))
CHECKS = [not_a_server_error, response_schema_conformance, status_code_conformance, content_type_conformance]

# The short form skips the coverage phase on the transform routes: their rotation objects are the schemas the
# rotation routes' coverage cases already walk, and a pose holding any of them multiplies those cases (up to 4,000
# per route, three quarters of all). They still get their examples and generated cases; the long form adds it back.
NO_COVERAGE = {"coverage": {"enabled": False}}
SHORT_FORM_SKIPS = [] if LONG else [{"include-path-regex": "^/v1/transforms/", "phases": NO_COVERAGE}]
schema = schemathesis.openapi.from_path(
    OPENAPI_PATH, config=schemathesis.config.SchemathesisConfig.from_dict({"operations": SHORT_FORM_SKIPS})
)
schema.app = create_app(Settings())

_CASES: Counter[str] = Counter()
_STATUSES: defaultdict[str, Counter[int]] = defaultdict(Counter)


@pytest.fixture(scope="module", autouse=True)
def _record_cases(artifacts_dir: Path) -> Iterator[None]:
    yield
    report = {
        "max_examples": MAX_EXAMPLES,
        "operations": {
            label: {"cases": _CASES[label], "statuses": dict(sorted(_STATUSES[label].items()))}
            for label in sorted(_CASES)
        },
        "total_cases": sum(_CASES.values()),
    }
    (artifacts_dir / "schemathesis-cases.json").write_text(json.dumps(report, indent=2) + "\n", encoding="utf-8")


@schema.parametrize()
@settings(
    max_examples=MAX_EXAMPLES,
    deadline=None,
    derandomize=not LONG,
    database=None,
    suppress_health_check=list(HealthCheck),
)
def test_operation_conforms(case: schemathesis.Case) -> None:
    label = f"{case.operation.method.upper()} {case.operation.path}"
    response = case.call()
    _CASES[label] += 1
    _STATUSES[label][response.status_code] += 1
    case.validate_response(response, checks=CHECKS)


def test_every_operation_was_fuzzed() -> None:
    """Runs after the fuzzing above (file order): each operation of the document got its cases."""
    if not _CASES:
        pytest.skip("the fuzzing test did not run in this session")
    labels = {f"{op.method} {op.path}": op for op in operations(load_openapi())}
    missing = sorted(set(labels) - set(_CASES))
    assert not missing, f"not fuzzed: {missing}"
    few = {
        label: _CASES[label]
        for label, op in labels.items()
        if op.body_schema is not None and _CASES[label] < MAX_EXAMPLES
    }
    assert not few, f"fewer than {MAX_EXAMPLES} cases: {few}"
