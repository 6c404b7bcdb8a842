"""Worker processes for big requests, so that the event loop only moves bytes.

pydantic-core and orjson hold the GIL while they parse and validate, so a
thread would not free the event loop; a process does. A big request's body
is written, as it arrives, to an anonymous file (``memfd_create``: memory,
no file system), whose descriptor goes to a pool process over a pipe; the
process maps it (a binary batch's arrays are views on it), parses,
validates, computes and serializes it (``service.pipeline``) into another
anonymous file, whose descriptor comes back; the event loop sends it on to
the client a piece at a time. No byte of a body or a reply goes through the
pipe itself, which costs more than the work for a million rotations.

Admission is by a budget of bytes, reserved before a body is read. A
request costs its Content-Length, or, for a small body with a lot of work
(``samples: 1000000``, or bezier's slerps: ``Operation.work``), ``ITEM_BYTES``
per work item if that is more. The
requests running or waiting in the pool may cost ``POOL_BUDGET_MIB`` in all;
one alone is always admitted (``MAX_BODY_BYTES`` and ``MAX_BATCH`` bound
it). A request beyond the budget gets 503 with ``Retry-After`` before its
body is read, so a refused request costs nothing but its headers.
``POOL_WORKERS`` processes run the admitted requests; the others wait.

Memory is capped, not estimated. Each pool process runs under an
address-space limit (``RLIMIT_AS``): its share of ``MEMORY_LIMIT_MIB`` less
``LOOP_RESERVE_MIB``, which is kept for the event-loop process. Work that
would pass it fails inside the pool process (Python raises ``MemoryError``;
the Rust inside pydantic-core aborts the process) and answers 413, never an
OOM kill of the pod. orjson crashes instead (a segmentation fault), so a JSON
body is weighed before it is parsed (``service.pipeline.parsed_weight``), and
such a crash during a request is a 413 as well. After each request the pool process
trims its heap; when its resident memory stays more than
``RECYCLE_ABOVE_MIB`` above its idle size, it is replaced, so idle memory
comes back after big requests.
"""

from __future__ import annotations

import asyncio
import gc
import logging
import mmap
import multiprocessing
import os
import signal
import tempfile
import threading
from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from multiprocessing import reduction
from multiprocessing.connection import Connection

from service import binary
from service.fastjson import dumps_chunks
from service.pipeline import Reply, execute_document, problem_reply, statm_bytes
from service.problems import BATCH_TOO_LARGE, BUSY, ProblemError
from service.settings import Settings

MIB = 1024 * 1024
#: Kept for the event-loop process: its own ~70 MiB, plus bodies waiting and replies on their way out.
LOOP_RESERVE_MIB = 448
#: Least address space a pool process starts in: Python, numpy and the service take about 190 MiB.
MIN_POOL_PROCESS_MIB = 256
#: A pool process whose resident memory stays this far above its idle size after a request is replaced.
RECYCLE_ABOVE_MIB = 64
#: What a work item costs in the budget: about its JSON size at full precision (a quaternion is 4 x 20 bytes).
ITEM_BYTES = 32
#: Seconds a client is asked to wait before retrying a 503.
RETRY_AFTER_SECONDS = 1
#: Seconds a new pool process may take to import the service and say it is ready.
START_TIMEOUT_SECONDS = 60

#: The exit status of a pool process that ran out of memory: the Rust in pydantic-core aborts when an allocation
#: fails (orjson's segmentation fault is answered alike, in its own words). Any other end (a SIGKILL from outside,
#: say) is the server's trouble, not the request's: 503.
_OUT_OF_MEMORY = frozenset({-signal.SIGABRT})


def resident_bytes() -> int | None:
    """This process's resident memory now (Linux), or None where /proc is missing."""
    return statm_bytes(1)


def trim_heap(collect: bool = True) -> None:
    """Give freed memory back to the OS: Python frees arenas, glibc keeps its heap until trimmed.

    ``collect`` first runs the garbage collector (cheap in a pool process, whose imports are frozen).
    """
    if collect:
        gc.collect()
    try:
        import ctypes

        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):  # not glibc
        pass


def _memory_reply(path: str, request_id: str | None, settings: Settings, *, crashed: bool = False) -> Reply:
    """413: the request's work passed the pool process's memory ceiling. ``crashed``: the process ended by a
    segmentation fault instead, as orjson's does when an allocation fails; the same request would end it again,
    so it is not one to retry."""
    got = (
        "one whose pool process crashed (a segmentation fault, as orjson's when an allocation fails)"
        if crashed
        else "one that needs more"
    )
    message = (
        f"Expected a request whose work fits this worker's memory ceiling (MEMORY_LIMIT_MIB = "
        f"{settings.memory_limit_mib}), got {got}: send a smaller batch"
    )
    problem = ProblemError.of(BATCH_TOO_LARGE, message, errors=[{"loc": ["body"], "message": message}])
    return problem_reply(problem, instance=path, request_id=request_id)


#: Bytes of a reply sent to the client at once.
SEND_PIECE_BYTES = 4 * 1024 * 1024


def _anonymous_file() -> int:
    """A new file in memory, by descriptor: a memfd on Linux (no file system needed), else an unlinked temporary."""
    if hasattr(os, "memfd_create"):
        return os.memfd_create("rotation-service", os.MFD_CLOEXEC)
    with tempfile.TemporaryFile() as handle:
        return os.dup(handle.fileno())


def _write_all(fd: int, pieces: Iterable[bytes | memoryview]) -> int:
    """Write every piece to ``fd``; returns the bytes written."""
    total = 0
    for piece in pieces:
        view = memoryview(piece).cast("B")
        while view:
            written = os.write(fd, view)
            view = view[written:]
            total += written
    return total


def _map(fd: int, size: int) -> mmap.mmap | bytes:
    """The first ``size`` bytes of ``fd``, mapped read-only; the descriptor is closed."""
    try:
        return mmap.mmap(fd, size, prot=mmap.PROT_READ) if size else b""
    finally:
        os.close(fd)


def _release(mapped: mmap.mmap | bytes) -> None:
    """Unmap now, unless a view still holds it (then it goes with the view)."""
    if isinstance(mapped, mmap.mmap):
        try:
            mapped.close()
        except BufferError:
            pass


class Body:
    """A request body in an anonymous file, written as it arrives (``write``), to hand to a pool process."""

    def __init__(self, content: bytes = b"") -> None:
        self.fd = _anonymous_file()
        self.size = 0
        if content:
            self.write(content)

    def write(self, chunk: bytes) -> None:
        self.size += _write_all(self.fd, (chunk,))

    def close(self) -> None:
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1


class ReplyBody:
    """A reply's body: its size, and its bytes a piece at a time (from a pool process's file, or in memory)."""

    def __init__(self, size: int, pieces: Iterator[bytes | memoryview]) -> None:
        self.size = size
        self.pieces = pieces

    @classmethod
    def of(cls, content: bytes) -> ReplyBody:
        return cls(len(content), iter((content,)))

    @classmethod
    def mapped(cls, fd: int, size: int) -> ReplyBody:
        mapped = _map(fd, size)

        def pieces() -> Iterator[bytes | memoryview]:
            view = memoryview(mapped)
            try:  # views, not copies: the server's transport copies what it cannot send at once
                for start in range(0, size, SEND_PIECE_BYTES):
                    yield view[start : start + SEND_PIECE_BYTES]
            finally:
                view.release()
                _release(mapped)

        return cls(size, pieces())


@dataclass(frozen=True)
class _Head:
    """What a pool process sends before its reply's file."""

    status: int
    media_type: str
    headers: tuple[tuple[str, str], ...]
    size: int


def _serve_requests(conn: Connection, address_space_bytes: int | None) -> None:
    """A pool process: answer requests (their details, then their body file's descriptor) until the pipe closes."""
    # A signal to the whole process group (Ctrl-C, or kill -TERM -PGID) is the server's to handle: the
    # pool process finishes its request, and ends when the server closes the pipe, or exits.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    if address_space_bytes is not None:
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (address_space_bytes, address_space_bytes))
    import service.routes.transforms  # noqa: F401  (fills the operation table, with service.routes.v1)
    from service.log import JsonLineHandler

    # Python's warnings (numpy's, say) as JSON lines on the server's stderr, as in the server itself.
    warnings_logger = logging.getLogger("py.warnings")
    warnings_logger.addHandler(JsonLineHandler())
    warnings_logger.propagate = False

    # What the imports made lives as long as the process: out of the collector's sight, a
    # collection after each request takes a millisecond rather than 30.
    gc.freeze()
    idle = resident_bytes()
    conn.send(idle)
    while True:
        try:
            request = conn.recv()
        except EOFError:
            return
        if request is None:
            return
        path, settings, request_id, content_type, multipart, size = request
        head, written = _answer(path, reduction.recv_handle(conn), size, settings, request_id, content_type, multipart)
        conn.send(head)
        reduction.send_handle(conn, written, os.getppid())
        os.close(written)
        trim_heap()
        # Then how far the process stays above its idle size, for the parent to replace it if too far.
        now = resident_bytes()
        conn.send(None if now is None or idle is None else now - idle)


def _answer(
    path: str,
    fd: int,
    size: int,
    settings: Settings,
    request_id: str | None,
    content_type: bytes | None,
    multipart: bool,
) -> tuple[_Head, int]:
    """Run one request, whose body is the file ``fd``, in a pool process: the reply's head, and the anonymous
    file that holds the reply's body."""
    head: Reply | None = None
    pieces: Iterable[bytes | memoryview] = ()
    body: mmap.mmap | bytes = b""
    try:
        try:
            body = _map(fd, size)
        except OSError as error:  # no room to map the body under the address-space ceiling
            raise MemoryError(str(error)) from None
        head, pieces = _serialized(path, body, settings, request_id, content_type, multipart)
    except MemoryError:
        head = None  # and what the work held goes with the traceback, at the end of this block
    _release(body)
    written = _anonymous_file()
    size = 0
    if head is not None:
        try:
            size = _write_all(written, pieces)
        except MemoryError:  # a file in memory counts against the ceiling as well
            head = None
    if head is None:
        pieces = ()
        gc.collect()
        os.ftruncate(written, 0)
        os.lseek(written, 0, os.SEEK_SET)
        head = _memory_reply(path, request_id, settings)
        size = _write_all(written, [head.body])
    return _Head(head.status, head.media_type, head.headers, size), written


def _serialized(
    path: str,
    body: mmap.mmap | bytes,
    settings: Settings,
    request_id: str | None,
    content_type: bytes | None,
    multipart: bool,
) -> tuple[Reply, Iterable[bytes | memoryview]]:
    """The reply's head and its body's pieces: JSON, multipart, or a problem."""
    outcome = execute_document(path, body, settings, request_id, content_type)
    _release(body)  # a binary request's arrays were views on it, and went with its model
    if isinstance(outcome, Reply):
        return outcome, [outcome.body]
    if multipart:
        media_type, pieces = binary.reply(outcome)
        return Reply(200, b"", media_type), pieces
    return Reply(200, b""), dumps_chunks(outcome)


class _Worker:
    """One pool process and the parent's end of its pipe."""

    def __init__(self, address_space_bytes: int | None) -> None:
        context = multiprocessing.get_context("spawn")
        self.conn, child = context.Pipe(duplex=True)
        # spawn, not fork: the event loop's process has threads. Unlike forkserver it needs no
        # socket file, so a read-only root file system is enough.
        self.process = context.Process(
            target=_serve_requests, args=(child, address_space_bytes), name="rotation-service-pool", daemon=True
        )
        self.process.start()
        child.close()

    def wait_ready(self) -> None:
        if not self.conn.poll(START_TIMEOUT_SECONDS):
            raise RuntimeError(f"Expected a pool process to start within {START_TIMEOUT_SECONDS} s, got none")
        self.conn.recv()

    def exchange(
        self,
        path: str,
        body: Body,
        settings: Settings,
        request_id: str | None,
        content_type: bytes | None,
        multipart: bool,
    ) -> tuple[Reply, ReplyBody, int | None]:
        """Send one request and receive its reply (blocking: run in a thread)."""
        self.conn.send((path, settings, request_id, content_type, multipart, body.size))
        reduction.send_handle(self.conn, body.fd, self.process.pid)
        head: _Head = self.conn.recv()
        reply_body = ReplyBody.mapped(reduction.recv_handle(self.conn), head.size)
        grown = self.conn.recv()
        return Reply(head.status, b"", head.media_type, head.headers), reply_body, grown

    def stop(self) -> None:
        try:
            self.conn.send(None)
        except OSError:
            pass
        self.conn.close()

    def kill(self) -> int | None:
        """Wait briefly for the process to end (it died, or was asked to), and return its exit status."""
        self.process.join(timeout=5)
        if self.process.exitcode is None:
            self.process.kill()
            self.process.join(timeout=5)
        self.conn.close()
        return self.process.exitcode


def busy_reply(path: str, request_id: str | None, detail: str) -> Reply:
    problem = ProblemError.of(BUSY, detail, headers={"retry-after": str(RETRY_AFTER_SECONDS)})
    return problem_reply(problem, instance=path, request_id=request_id)


class WorkerPool:
    """``POOL_WORKERS`` processes for big requests, admitted within ``POOL_BUDGET_MIB``; see the module docstring.

    Reservations happen on the event loop, so they need no lock. The
    processes start on first use, or at app start-up (``start()``).
    """

    def __init__(self, settings: Settings) -> None:
        self.workers = settings.pool_workers
        self.budget = settings.pool_budget_mib * MIB
        # The pool processes share what the event-loop process leaves.
        share = (settings.memory_limit_mib - LOOP_RESERVE_MIB) // settings.pool_workers
        self.address_space_bytes = share * MIB if settings.memory_limit_mib else None
        self.in_flight = 0  # bytes reserved
        self.replaced = 0  # pool processes replaced (grown, or died)
        self._idle: asyncio.Queue[_Worker] | None = None
        self._all: set[_Worker] = set()
        self._lock = threading.Lock()
        self._replacing: set[asyncio.Task[None]] = set()

    async def _idle_workers(self) -> asyncio.Queue[_Worker]:
        if self._idle is None:
            self._idle = asyncio.Queue()
            started = await asyncio.gather(*(asyncio.to_thread(self._new_worker) for _ in range(self.workers)))
            for worker in started:
                self._idle.put_nowait(worker)
        return self._idle

    def _new_worker(self) -> _Worker:
        worker = _Worker(self.address_space_bytes)
        with self._lock:
            self._all.add(worker)
        worker.wait_ready()
        return worker

    async def start(self) -> None:
        """Start the processes and wait until each has imported the service (about a second)."""
        await self._idle_workers()

    @staticmethod
    def cost(body_bytes: int, work_items: int = 0) -> int:
        """A request's share of the budget: its body, or its work if that is more."""
        return max(body_bytes, work_items * ITEM_BYTES)

    def reserve(self, cost: int) -> str | None:
        """Reserve ``cost`` bytes of the budget; None when done, else why not (the 503's detail)."""
        if self.in_flight and self.in_flight + cost > self.budget:
            return (
                f"Expected at most {self.budget // MIB} MiB of big requests at once in this worker "
                f"(POOL_BUDGET_MIB), got {self.in_flight / MIB:.1f} MiB in progress and {cost / MIB:.1f} MiB more; "
                f"retry after {RETRY_AFTER_SECONDS} s"
            )
        self.in_flight += cost
        return None

    def release(self, cost: int) -> None:
        self.in_flight -= cost
        if not self.in_flight:
            # The last big body and reply are gone from this process too: a millisecond, once per burst.
            trim_heap(collect=False)

    async def execute(
        self,
        path: str,
        body: Body | bytes,
        settings: Settings,
        request_id: str | None,
        content_type: bytes | None = None,
        multipart: bool = False,
    ) -> tuple[Reply, ReplyBody]:
        """Run one reserved request in a pool process: the reply's head and its body.

        ``body`` is the request's body file (which the caller closes), or its bytes. ``multipart`` asks for a
        multipart reply (``service.binary``).
        """
        if isinstance(body, bytes):
            file = Body(body)
            try:
                return await self.execute(path, file, settings, request_id, content_type, multipart)
            finally:
                file.close()
        idle = await self._idle_workers()
        worker = await idle.get()
        while not worker.process.is_alive():  # it died while idle (killed from outside): not this request's fault
            await asyncio.to_thread(worker.kill)
            self._retire(worker)
            worker = await idle.get()
        try:
            reply, reply_body, grown = await asyncio.to_thread(
                worker.exchange, path, body, settings, request_id, content_type, multipart
            )
        except (EOFError, OSError, RuntimeError):  # RuntimeError: recv_handle found no descriptor
            status = await asyncio.to_thread(worker.kill)
            self._retire(worker)
            if status in _OUT_OF_MEMORY:
                reply = _memory_reply(path, request_id, settings)
            elif status == -signal.SIGSEGV:
                reply = _memory_reply(path, request_id, settings, crashed=True)
            else:
                reply = busy_reply(
                    path,
                    request_id,
                    f"Expected the pool process to answer, got its exit "
                    f"(status {status}); it is replaced, retry the request",
                )
            return reply, ReplyBody.of(reply.body)
        if grown is not None and grown > RECYCLE_ABOVE_MIB * MIB:
            worker.stop()
            self._retire(worker)
            asyncio.get_running_loop().run_in_executor(None, worker.kill)
        else:
            idle.put_nowait(worker)
        return reply, reply_body

    def _retire(self, worker: _Worker) -> None:
        """Replace a pool process that is gone or going, in the background."""
        with self._lock:
            self._all.discard(worker)
        self.replaced += 1
        idle = self._idle
        loop = asyncio.get_running_loop()

        async def replace() -> None:
            if idle is not None:
                idle.put_nowait(await asyncio.to_thread(self._new_worker))

        task = loop.create_task(replace())
        self._replacing.add(task)
        task.add_done_callback(self._replacing.discard)

    def pids(self) -> list[int]:
        with self._lock:
            return [w.process.pid for w in self._all if w.process.pid is not None]

    def close(self) -> None:
        """Stop every pool process (at app shutdown)."""
        with self._lock:
            workers, self._all = list(self._all), set()
        for worker in workers:
            worker.stop()
        for worker in workers:
            worker.process.join(timeout=5)
            if worker.process.exitcode is None:
                worker.process.kill()
        self._idle = None
