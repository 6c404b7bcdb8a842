"""Binary batches: a multipart/form-data body whose number arrays travel as ``.npy`` parts, both ways.

The JSON stays the one source of truth for formats, conventions and
warnings; only the numbers move out of it. In a request, any number array of
the JSON (a rotation's value field, ``vectors``, ``source``, ``target``,
``weights``, ``times``) may be a reference ``{"npy": "<part name>"}`` to a
part of the body that holds an ``.npy`` file: raw little-endian float64
(descr ``'<f8'``), C or Fortran order, of the shape the field takes ((N, 4)
quaternions, (N, 3, 3) matrices, (N,) angles). The JSON is the part named
``request``. Every part is referenced exactly once.

A reply is multipart when the request's ``Accept`` asks for
``multipart/form-data``: its JSON is the part named ``response``, in which
every array of numbers is a reference named by its place
(``rotation.quaternion``, ``vectors``, ``times``); each reference's ``.npy``
part follows. Lone numbers stay in the JSON. Problems are problem+json
whatever the ``Accept``.

Costs are bounded before they are paid: at most ``MAX_PARTS`` parts, part
headers of at most ``MAX_PART_HEADER_BYTES``, ``.npy`` headers of at most
``MAX_NPY_HEADER_BYTES`` (parsed as literals, never unpickled), and every
array's bytes must match its header's shape exactly. Arrays are views on the
body: no copy of the numbers is made.
"""

from __future__ import annotations

import ast
import io
import math
import mmap
import re
import secrets
from collections.abc import Iterator
from typing import Any

import numpy as np

from service.fastjson import dumps
from service.problems import MALFORMED_MULTIPART, UNSUPPORTED_MEDIA_TYPE, ProblemError, validation_problem

MULTIPART_MEDIA_TYPE = "multipart/form-data"
NPY_MEDIA_TYPE = "application/x-npy"
#: The part that holds a request's JSON, and a reply's.
REQUEST_PART = "request"
RESPONSE_PART = "response"
#: Parts in one body: the JSON and its arrays (a compose of many batches needs one per batch).
MAX_PARTS = 64
MAX_PART_HEADER_BYTES = 4096
#: numpy writes about 120 bytes; it reads up to 10,000.
MAX_NPY_HEADER_BYTES = 4096
NPY_DTYPE = "<f8"

_NAME = re.compile(r"[A-Za-z0-9._-]{1,64}")
# RFC 2046: 1 to 70 characters, of these.
_BOUNDARY = re.compile(rb"[0-9A-Za-z'()+_,\-./:=? ]{0,69}[0-9A-Za-z'()+_,\-./:=?]")
_NPY_MAGIC = b"\x93NUMPY"
_ARRAY_MEDIA_TYPES = frozenset({NPY_MEDIA_TYPE, "application/octet-stream"})
_JSON_MEDIA_TYPES = frozenset({"application/json"})
_NPY_KEYS = {"descr", "fortran_order", "shape"}


def _media_type(value: bytes | str) -> tuple[str, dict[str, str]]:
    """A Content-Type's media type (lower case) and parameters (names lower case, quotes removed)."""
    text = value.decode("latin-1") if isinstance(value, bytes) else value
    kind, *params = _split_params(text)
    parsed: dict[str, str] = {}
    for param in params:
        name, _, raw = param.partition("=")
        raw = raw.strip()
        if len(raw) >= 2 and raw[0] == raw[-1] == '"':
            raw = raw[1:-1].replace('\\"', '"').replace("\\\\", "\\")
        parsed[name.strip().lower()] = raw
    return kind.strip().lower(), parsed


def _split_params(text: str) -> list[str]:
    """Split at the semicolons outside quoted strings."""
    pieces: list[str] = []
    current: list[str] = []
    quoted = escaped = False
    for char in text:
        if escaped:
            escaped = False
        elif char == "\\" and quoted:
            escaped = True
        elif char == '"':
            quoted = not quoted
        elif char == ";" and not quoted:
            pieces.append("".join(current))
            current = []
            continue
        current.append(char)
    pieces.append("".join(current))
    return pieces


def is_multipart(content_type: bytes | None) -> bool:
    return content_type is not None and _media_type(content_type)[0] == MULTIPART_MEDIA_TYPE


def wants_multipart(accept: bytes | None) -> bool:
    """Whether an ``Accept`` header asks for ``multipart/form-data`` (with a q-value above 0)."""
    if not accept:
        return False
    for media_range in accept.decode("latin-1").split(","):
        kind, params = _media_type(media_range)
        if kind == MULTIPART_MEDIA_TYPE:
            try:
                return float(params.get("q", "1")) > 0
            except ValueError:
                return False
    return False


def _malformed(message: str, where: str | None = None) -> ProblemError:
    loc: list[str | int] = ["body"] if where is None else ["body", where]
    return ProblemError.of(MALFORMED_MULTIPART, message, errors=[{"loc": loc, "message": message}])


def split(body: bytes | mmap.mmap, content_type: bytes) -> tuple[memoryview, dict[str, memoryview]]:
    """The JSON part and the array parts of a multipart body, as views on it; a ProblemError (400, 415) if bad."""
    _, params = _media_type(content_type)
    boundary = params.get("boundary", "").encode("latin-1")
    if not _BOUNDARY.fullmatch(boundary):
        raise _malformed(
            f"Expected Content-Type multipart/form-data with a boundary of 1 to 70 characters (RFC 2046), "
            f"got {content_type.decode('latin-1')!r}"
        )
    view = memoryview(body)
    parts: dict[str, memoryview] = {}
    request: memoryview | None = None
    for headers, start, end in _parts(body, b"--" + boundary):
        name, kind = _part_headers(headers)
        if name in parts or (name == REQUEST_PART and request is not None):
            raise _malformed(f"Expected each part name once, got {name!r} twice", name)
        if name == REQUEST_PART:
            if kind is not None and kind not in _JSON_MEDIA_TYPES:
                raise _unsupported(f"Expected the part {REQUEST_PART!r} as application/json, got {kind!r}")
            request = view[start:end]
        else:
            if kind is not None and kind not in _ARRAY_MEDIA_TYPES:
                raise _unsupported(f"Expected the part {name!r} as {NPY_MEDIA_TYPE}, got {kind!r}")
            parts[name] = view[start:end]
    if request is None:
        raise _malformed(f"Expected a part named {REQUEST_PART!r} holding the request's JSON, got none")
    return request, parts


def _unsupported(message: str) -> ProblemError:
    return ProblemError.of(UNSUPPORTED_MEDIA_TYPE, message, errors=[{"loc": ["body"], "message": message}])


def _parts(body: bytes | mmap.mmap, delimiter: bytes) -> Iterator[tuple[bytes, int, int]]:
    """Each part's header bytes and the bounds of its content, in order (RFC 2046 framing)."""
    position = body.find(delimiter)
    if position < 0 or (position and body[position - 2 : position] != b"\r\n"):
        raise _malformed("Expected the body to start with its boundary delimiter, got none")
    count = 0
    while True:
        position += len(delimiter)
        if body[position : position + 2] == b"--":
            return
        line_end = body.find(b"\r\n", position, position + 80)
        if line_end < 0 or body[position:line_end].strip(b" \t"):
            raise _malformed("Expected a line break after each boundary delimiter, got other bytes")
        count += 1
        if count > MAX_PARTS:
            raise _malformed(f"Expected at most {MAX_PARTS} parts, got more")
        headers_end = body.find(b"\r\n\r\n", line_end, line_end + MAX_PART_HEADER_BYTES + 4)
        if headers_end < 0:
            raise _malformed(f"Expected part {count}'s headers within {MAX_PART_HEADER_BYTES} bytes, got more or none")
        start = headers_end + 4
        end = _npy_end(body, start, b"\r\n" + delimiter)
        if end < 0:
            end = body.find(b"\r\n" + delimiter, start)
        if end < 0:
            raise _malformed(f"Expected part {count} to end with the boundary delimiter, got the end of the body")
        yield body[line_end + 2 : headers_end], start, end
        position = end + 2


def _npy_end(body: bytes | mmap.mmap, start: int, delimiter: bytes) -> int:
    """Where an .npy part that starts at ``start`` ends, from its header, if its delimiter is there; else -1.

    A search for the delimiter through a million matrices takes tens of milliseconds; this takes none.
    """
    if body[start : start + 6] != _NPY_MAGIC:
        return -1
    try:
        offset, header = _npy_prefix(memoryview(body)[start : start + 12 + MAX_NPY_HEADER_BYTES])
    except ValueError:
        return -1  # npy_array will say what is wrong
    end = start + offset + math.prod(header["shape"]) * 8
    return end if body[end : end + len(delimiter)] == delimiter else -1


def _part_headers(raw: bytes) -> tuple[str, str | None]:
    """A part's name (from Content-Disposition) and media type (None if it states none)."""
    name: str | None = None
    kind: str | None = None
    for line in raw.split(b"\r\n") if raw else []:
        field, sep, value = line.partition(b":")
        field = field.strip().lower()
        if not sep:
            raise _malformed(f"Expected part headers as 'Name: value' lines, got {line[:60].decode('latin-1')!r}")
        if field == b"content-disposition":
            disposition, params = _media_type(value)
            if disposition != "form-data" or "name" not in params:
                raise _malformed(f"Expected Content-Disposition: form-data; name=..., got {value.decode('latin-1')!r}")
            name = params["name"]
        elif field == b"content-type":
            kind = _media_type(value)[0]
        elif field == b"content-transfer-encoding" and value.strip().lower() not in (b"binary", b"8bit", b"7bit"):
            shown = value.strip().decode("latin-1")
            raise _unsupported(f"Expected parts in binary, got Content-Transfer-Encoding {shown!r}")
    if name is None:
        raise _malformed("Expected every part to have Content-Disposition: form-data; name=..., got a part without")
    if not _NAME.fullmatch(name):
        raise _malformed(f"Expected part names of 1 to 64 letters, digits, '.', '_' or '-', got {name[:80]!r}")
    return name, kind


def resolve(document: Any, parts: dict[str, memoryview]) -> Any:
    """``document`` with each ``{"npy": name}`` replaced by its part's array; every part must be used once."""
    used: set[str] = set()
    errors: list[dict[str, Any]] = []

    def visit(item: Any, loc: tuple[str | int, ...]) -> Any:
        if isinstance(item, dict):
            if len(item) == 1 and isinstance(item.get("npy"), str):
                return reference(item["npy"], loc)
            return {key: visit(value, (*loc, key)) for key, value in item.items()}
        if isinstance(item, list) and item and isinstance(item[0], dict):  # keyframes, compose's rotations
            return [visit(value, (*loc, i)) for i, value in enumerate(item)]
        return item  # numbers, and lists of them: nothing to look into

    def reference(name: str, loc: tuple[str | int, ...]) -> Any:
        part = parts.get(name)
        if part is None or name in used:
            known = ", ".join(repr(n) for n in parts) or "none"
            again = "once" if name in used else "a part of that name"
            errors.append(_error(loc, f"Expected {again} for the reference {name!r}, got parts {known}"))
            return None
        used.add(name)
        try:
            return npy_array(part)
        except ValueError as error:
            errors.append(_error(loc, f"Expected an .npy array of little-endian float64 ('<f8'), got {error}"))
            return None

    resolved = visit(document, ())
    unused = [name for name in parts if name not in used]
    if unused:
        shown = ", ".join(repr(n) for n in unused)
        errors.append(_error((), f'Expected every array part referenced as {{"npy": name}}, got unreferenced {shown}'))
    if errors:
        raise validation_problem(errors, prefix=("body",), tagged=False)
    return resolved


def _error(loc: tuple[str | int, ...], message: str) -> dict[str, Any]:
    return {"type": "value_error", "loc": loc, "msg": message}


def npy_array(data: memoryview) -> np.ndarray:
    """The float64 array of an ``.npy`` file's bytes, a read-only view on them; ValueError says what is wrong."""
    start, header = _npy_prefix(data)
    shape, fortran = header["shape"], header["fortran_order"]
    expected = math.prod(shape) * 8
    if len(data) - start != expected:
        raise ValueError(f"{len(data) - start} bytes of data for shape {tuple(shape)} ({expected} bytes)")
    array = np.frombuffer(data, dtype=NPY_DTYPE, count=expected // 8, offset=start)
    return array.reshape(shape[::-1]).T if fortran else array.reshape(shape)


def _npy_prefix(data: memoryview) -> tuple[int, dict[str, Any]]:
    """An .npy file's data offset and its checked header; ValueError says what is wrong."""
    if bytes(data[:6]) != _NPY_MAGIC or len(data) < 10:
        raise ValueError(f"a part that does not start as an .npy file does ({bytes(data[:8])!r})")
    major = data[6]
    if major not in (1, 2, 3):
        raise ValueError(f".npy format version {major}.{data[7]}")
    size_bytes = 2 if major == 1 else 4
    length = int.from_bytes(data[8 : 8 + size_bytes], "little")
    start = 8 + size_bytes + length
    if length > MAX_NPY_HEADER_BYTES or start > len(data):
        raise ValueError(f"an .npy header of {length} bytes (at most {MAX_NPY_HEADER_BYTES})")
    return start, _npy_header(bytes(data[8 + size_bytes : start]).decode("utf-8" if major == 3 else "latin-1"))


def _npy_header(text: str) -> dict[str, Any]:
    try:
        header = ast.literal_eval(text)  # literals only: no code runs, nothing is unpickled
    except (ValueError, SyntaxError, MemoryError, RecursionError):
        raise ValueError(f"an .npy header that is no Python literal ({text[:60]!r})") from None
    if not isinstance(header, dict) or set(header) != _NPY_KEYS:
        raise ValueError(f"an .npy header without exactly the keys descr, fortran_order, shape ({text[:60]!r})")
    if header["descr"] != NPY_DTYPE:
        raise ValueError(f"descr {header['descr']!r}; convert with .astype('<f8')")
    shape = header["shape"]
    if not (isinstance(shape, tuple) and all(type(n) is int and n >= 0 for n in shape)) or len(shape) > 8:
        raise ValueError(f"shape {shape!r}")
    if not isinstance(header["fortran_order"], bool):
        raise ValueError(f"fortran_order {header['fortran_order']!r}")
    return header


def reply(document: dict[str, Any]) -> tuple[str, list[bytes | memoryview]]:
    """The multipart reply of a JSON document: its Content-Type and its body in pieces (arrays not copied)."""
    envelope, arrays = references(document)
    boundary = f"rotation-{secrets.token_hex(16)}"
    delimiter = f"--{boundary}\r\n".encode("ascii")
    pieces: list[bytes | memoryview] = [
        delimiter + _disposition(RESPONSE_PART, "application/json") + dumps(envelope) + b"\r\n"
    ]
    for name, array in arrays:
        array = np.ascontiguousarray(array, dtype=NPY_DTYPE)
        pieces.append(delimiter + _disposition(name, NPY_MEDIA_TYPE, f"{name}.npy") + npy_header(array))
        pieces.append(array.data.cast("B") if array.size else b"")
        pieces.append(b"\r\n")
    pieces.append(f"--{boundary}--\r\n".encode("ascii"))
    return f'{MULTIPART_MEDIA_TYPE}; boundary="{boundary}"', pieces


def _disposition(name: str, media_type: str, filename: str | None = None) -> bytes:
    file = f'; filename="{filename}"' if filename else ""
    return f'Content-Disposition: form-data; name="{name}"{file}\r\nContent-Type: {media_type}\r\n\r\n'.encode()


def npy_header(array: np.ndarray) -> bytes:
    """The ``.npy`` (version 1.0) header of ``array``, as ``np.save`` writes it."""
    buffer = io.BytesIO()
    np.lib.format.write_array_header_1_0(buffer, np.lib.format.header_data_from_array_1_0(array))
    return buffer.getvalue()


def references(document: dict[str, Any]) -> tuple[dict[str, Any], list[tuple[str, np.ndarray]]]:
    """A reply's JSON part, and its arrays by part name, in order."""
    arrays: list[tuple[str, np.ndarray]] = []
    return _extract(document, (), arrays), arrays


def _extract(item: Any, loc: tuple[str, ...], arrays: list[tuple[str, np.ndarray]]) -> Any:
    """``item`` with each numpy array of numbers replaced by a reference named by its dotted place."""
    if isinstance(item, dict):
        return {key: _extract(value, (*loc, str(key)), arrays) for key, value in item.items()}
    if isinstance(item, list):
        return [_extract(value, (*loc, str(i)), arrays) for i, value in enumerate(item)]
    if isinstance(item, np.ndarray) and item.ndim and item.dtype.kind in "fiu":
        name = ".".join(loc)
        arrays.append((name, item))
        return {"npy": name}
    return item
