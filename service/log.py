"""Logging configuration: one JSON object per line, for the app and uvicorn alike.

JSON lines can be parsed by any log collector without a custom pattern, and
the access log fields (method, path, status, duration_ms, request_id) stay
machine-readable. ``logging_config`` is the single place the service
configures logging; ``python -m service`` hands it to uvicorn, which applies
it in every worker process. Importing ``service.app`` configures nothing, so
tests and other hosts keep their own logging.
"""

from __future__ import annotations

import logging
import time
from typing import Any

import orjson

LOGGER_NAME = "rotation_service"
ACCESS_LOGGER_NAME = "rotation_service.access"

# uvicorn registers TRACE (5) when it configures logging; map the name here too.
_LEVELS = {"trace": 5, "debug": 10, "info": 20, "warning": 30, "error": 40, "critical": 50}


class JsonLineFormatter(logging.Formatter):
    """Format a record as one JSON object; ``extra={"fields": {...}}`` adds members."""

    def format(self, record: logging.LogRecord) -> str:
        created = time.gmtime(record.created)
        entry: dict[str, Any] = {
            "time": time.strftime("%Y-%m-%dT%H:%M:%S", created) + f".{int(record.msecs):03d}Z",
            "level": record.levelname.lower(),
            "logger": record.name,
            "message": record.getMessage(),
        }
        fields = getattr(record, "fields", None)
        if fields:
            entry.update(fields)
        if record.exc_info:
            entry["exception"] = self.formatException(record.exc_info)
        return orjson.dumps(entry, default=str).decode()


def level_number(level: str) -> int:
    """Return the numeric level for a ``LOG_LEVEL`` name such as ``"info"``."""
    try:
        return _LEVELS[level.lower()]
    except KeyError:
        raise ValueError(f"Expected a log level in {sorted(_LEVELS)}, got {level!r}") from None


def logging_config(level: str) -> dict[str, Any]:
    """Return a ``logging.config.dictConfig`` dict that writes JSON lines to stderr at ``level``."""
    number = level_number(level)
    handler = {"class": "logging.StreamHandler", "formatter": "json", "stream": "ext://sys.stderr"}
    return {
        "version": 1,
        "disable_existing_loggers": False,
        "formatters": {"json": {"()": f"{__name__}.JsonLineFormatter"}},
        "handlers": {"stderr": handler},
        "loggers": {
            LOGGER_NAME: {"handlers": ["stderr"], "level": number, "propagate": False},
            "uvicorn": {"handlers": ["stderr"], "level": number, "propagate": False},
            "uvicorn.error": {"level": number},
            # The service writes its own access log, with the request id.
            "uvicorn.access": {"handlers": [], "level": logging.WARNING, "propagate": False},
        },
    }
