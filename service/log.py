"""Logging configuration: one JSON object per line, for the app and uvicorn alike.

JSON lines can be parsed by any log collector without a custom pattern, and
the access log fields (method, path, status, duration_ms, request_id) stay
machine-readable. ``logging_config`` is the single place the service
configures logging; ``python -m service`` hands it to uvicorn, which applies
it in every worker process. Importing ``service.app`` configures nothing, so
tests and other hosts keep their own logging.
"""

from __future__ import annotations

import atexit
import logging
import queue
import sys
import time
from logging.handlers import QueueHandler, QueueListener
from typing import Any, TextIO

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


class JsonLineHandler(logging.StreamHandler[TextIO]):
    """JSON lines to stderr. Python's warnings (numpy's RuntimeWarnings, say) are captured into the
    ``py.warnings`` logger, so that they too come out as JSON lines rather than stray text."""

    def __init__(self) -> None:
        super().__init__(sys.stderr)
        self.setFormatter(JsonLineFormatter())
        logging.captureWarnings(True)


class QueuedLineHandler(QueueHandler):
    """Hand each record to a thread that formats it as a JSON line and writes it to stderr.

    For the access log: the request path then only enqueues a record, and
    formatting and the write happen off the event loop. ``drain()`` writes
    what is queued; the app calls it when it shuts down, because uvicorn ends
    the process by re-raising the signal, which skips ``atexit``.
    """

    def __init__(self) -> None:
        super().__init__(queue.SimpleQueue())
        self.listener = QueueListener(self.queue, JsonLineHandler())
        self.listener.start()
        atexit.register(self.drain)

    def prepare(self, record: logging.LogRecord) -> logging.LogRecord:
        return record  # formatted in the listener's thread, not here

    def drain(self) -> None:
        """Write every queued record, then carry on listening."""
        if self.listener._thread is not None:  # noqa: SLF001 - QueueListener has no public "running"
            self.listener.stop()
            self.listener.start()


def drain_access_log() -> None:
    """Write the access-log lines still queued (at shutdown)."""
    for handler in logging.getLogger(ACCESS_LOGGER_NAME).handlers:
        if isinstance(handler, QueuedLineHandler):
            handler.drain()


def level_number(level: str) -> int:
    """Return the numeric level for a ``LOG_LEVEL`` name such as ``"info"``."""
    try:
        return _LEVELS[level.lower()]
    except KeyError:
        raise ValueError(f"Expected a log level in {sorted(_LEVELS)}, got {level!r}") from None


def logging_config(level: str) -> dict[str, Any]:
    """Return a ``logging.config.dictConfig`` dict that writes JSON lines to stderr at ``level``.

    The access log goes through a queue to a thread of its own (``QueuedLineHandler``).
    """
    number = level_number(level)
    return {
        "version": 1,
        "disable_existing_loggers": False,
        "handlers": {
            "stderr": {"()": f"{__name__}.JsonLineHandler"},
            "access": {"()": f"{__name__}.QueuedLineHandler"},
        },
        "loggers": {
            LOGGER_NAME: {"handlers": ["stderr"], "level": number, "propagate": False},
            ACCESS_LOGGER_NAME: {"handlers": ["access"], "level": number, "propagate": False},
            "py.warnings": {"handlers": ["stderr"], "level": logging.WARNING, "propagate": False},
            "uvicorn": {"handlers": ["stderr"], "level": number, "propagate": False},
            "uvicorn.error": {"level": number},
            # The service writes its own access log, with the request id.
            "uvicorn.access": {"handlers": [], "level": logging.WARNING, "propagate": False},
        },
    }
