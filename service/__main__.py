"""``python -m service``: serve the app with uvicorn, configured from the settings.

uvicorn stops gracefully on SIGTERM or SIGINT: it stops accepting
connections, lets requests in flight finish for up to
``GRACEFUL_SHUTDOWN_SECONDS``, then re-raises the signal, so the process ends
with that signal's status (-15, or 143 in a shell). Connections that never finish a
request are closed by the deadlines in ``service.server`` and
``service.middleware``.
"""

from __future__ import annotations

import uvicorn

from service.log import level_number, logging_config
from service.server import MAX_HEAD_BYTES, GuardedHttpToolsProtocol
from service.settings import get_settings

#: Below Kubernetes' default 30 s grace period, so uvicorn finishes before a SIGKILL.
GRACEFUL_SHUTDOWN_SECONDS = 25
#: An idle connection, new or between requests, is closed after this long.
KEEP_ALIVE_SECONDS = 5
#: Largest incomplete request head h11 buffers; service.server caps it for httptools.
MAX_HEADER_BYTES = MAX_HEAD_BYTES


def main() -> None:
    settings = get_settings()
    uvicorn.run(
        # An import string, which uvicorn needs to start more than one worker.
        "service.app:app",
        http=GuardedHttpToolsProtocol,
        host=settings.host,
        port=settings.port,
        workers=settings.workers,
        log_config=logging_config(settings.log_level),
        log_level=level_number(settings.log_level),
        access_log=False,  # the gateway (service.gateway) writes the access log, with request ids.
        server_header=False,
        timeout_keep_alive=KEEP_ALIVE_SECONDS,
        timeout_graceful_shutdown=GRACEFUL_SHUTDOWN_SECONDS,
        h11_max_incomplete_event_size=MAX_HEADER_BYTES,
    )


if __name__ == "__main__":
    main()
