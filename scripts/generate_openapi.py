#!/usr/bin/env python3
"""Write the app's OpenAPI document to openapi/openapi.json, or check it is current.

The committed document is the API contract that reviewers and clients read;
tests/service/test_openapi.py fails when it drifts from the code.

Usage:
    python scripts/generate_openapi.py          # rewrite openapi/openapi.json
    python scripts/generate_openapi.py --check  # exit 1 if it is out of date
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent
OPENAPI_PATH = REPO_ROOT / "openapi" / "openapi.json"


def render() -> str:
    """The OpenAPI document of ``create_app()``: sorted keys, two-space indent, trailing newline."""
    if str(REPO_ROOT) not in sys.path:
        sys.path.insert(0, str(REPO_ROOT))
    from service.app import create_app

    return json.dumps(create_app().openapi(), indent=2, sort_keys=True, ensure_ascii=False) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if the committed document is out of date")
    args = parser.parse_args(argv)

    document = render()
    relative = OPENAPI_PATH.relative_to(REPO_ROOT)
    if args.check:
        current = OPENAPI_PATH.read_text(encoding="utf-8") if OPENAPI_PATH.exists() else ""
        if current != document:
            print(f"{relative} is out of date; run: python scripts/generate_openapi.py", file=sys.stderr)
            return 1
        print(f"{relative} is up to date")
        return 0
    OPENAPI_PATH.parent.mkdir(parents=True, exist_ok=True)
    OPENAPI_PATH.write_text(document, encoding="utf-8")
    print(f"wrote {relative}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
