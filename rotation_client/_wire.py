"""Bodies on the wire: JSON, or multipart/form-data whose number arrays travel as ``.npy`` parts.

A document is JSON data (dicts, lists, strings, numbers) in which number arrays are float64 numpy arrays. In a
multipart body (RFC 7578) the first part (``request`` or ``response``, application/json) is the document with
each array replaced by ``{"npy": "<part name>"}``; one ``application/x-npy`` part per reference follows, a whole
``.npy`` file (version 1.0, ``'<f8'``, C order) of the array in its natural shape, named by its place in the
document (``rotation.quaternion``, ``rotations.0.matrix``, ``vectors``).
"""

from __future__ import annotations

import io
import json
import re
import secrets
from collections.abc import Callable, Collection
from dataclasses import dataclass
from typing import Any, TypeAlias

import numpy as np

from rotation_client._model import FloatArray

Piece: TypeAlias = bytes | memoryview
MULTIPART = "multipart/form-data"
NPY = "application/x-npy"


@dataclass(frozen=True)
class Body:
    """A request body: its pieces (array data as memoryviews, not copies), their total length and its type."""

    pieces: tuple[Piece, ...]
    length: int
    content_type: str


def to_json(document: Any) -> bytes:
    """The document as compact JSON; floats as Python's shortest repr, so every bit survives."""
    return json.dumps(document, default=_jsonable, separators=(",", ":")).encode()


def _jsonable(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"Expected JSON data or a numpy array, got {type(value).__name__}")


def json_body(document: Any) -> Body:
    data = to_json(document)
    return Body((data,), len(data), "application/json")


def from_json(data: bytes) -> Any:
    """A JSON reply with its number lists as float64 arrays."""
    return arrays_in(json.loads(data))


def arrays_in(value: Any) -> Any:
    """``value`` with every list of numbers (at any depth) as a float64 array, other data as it is."""
    if isinstance(value, dict):
        return {key: arrays_in(item) for key, item in value.items()}
    if isinstance(value, list):
        leaf: Any = value
        while isinstance(leaf, list) and leaf:
            leaf = leaf[0]
        if isinstance(leaf, (int, float)) and not isinstance(leaf, bool):
            return np.array(value, dtype=np.float64)
        return [arrays_in(item) for item in value]
    return value


def count_numbers(document: Any) -> int:
    """How many numbers the document's arrays hold."""
    if isinstance(document, np.ndarray):
        return int(document.size)
    if isinstance(document, dict):
        return sum(count_numbers(item) for item in document.values())
    if isinstance(document, list):
        return sum(count_numbers(item) for item in document)
    return 0


def _extract(document: Any, place: str, arrays: dict[str, FloatArray], json_only: Collection[str]) -> Any:
    """The document with each array of at least one axis (outside the top-level keys ``json_only``) replaced by a
    reference, the array stored in ``arrays`` under its dotted place."""
    if isinstance(document, np.ndarray) and document.ndim > 0:
        arrays[place] = np.ascontiguousarray(document, dtype="<f8")
        return {"npy": place}
    if isinstance(document, dict):
        return {
            key: item if not place and key in json_only else _extract(item, _join(place, key), arrays, json_only)
            for key, item in document.items()
        }
    if isinstance(document, list):
        return [_extract(item, _join(place, str(i)), arrays, json_only) for i, item in enumerate(document)]
    return document


def _join(place: str, key: str) -> str:
    return f"{place}.{key}" if place else key


def _npy_header(array: FloatArray) -> bytes:
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, np.lib.format.header_data_from_array_1_0(array))
    return header.getvalue()


def multipart_body(document: Any, json_only: Collection[str] = (), first: str = "request") -> Body:
    """The document as multipart/form-data: its JSON part named ``first``, then one ``.npy`` part per array."""
    arrays: dict[str, FloatArray] = {}
    head = to_json(_extract(document, "", arrays, json_only))
    boundary = f"rotation-{secrets.token_hex(16)}"
    delimiter = f"--{boundary}\r\n".encode()
    pieces: list[Piece] = [
        delimiter,
        f'Content-Disposition: form-data; name="{first}"\r\nContent-Type: application/json\r\n\r\n'.encode(),
        head,
        b"\r\n",
    ]
    for name, array in arrays.items():
        disposition = f'Content-Disposition: form-data; name="{name}"; filename="{name}.npy"'
        pieces += [delimiter, f"{disposition}\r\nContent-Type: {NPY}\r\n\r\n".encode(), _npy_header(array)]
        pieces += [array.reshape(-1).view(np.uint8).data, b"\r\n"]
    pieces.append(f"--{boundary}--\r\n".encode())
    return Body(tuple(pieces), sum(len(p) for p in pieces), f"{MULTIPART}; boundary={boundary}")


_BOUNDARY = re.compile(r'boundary=(?:"([^"]+)"|([^;\s]+))', re.IGNORECASE)
_NAME = re.compile(rb'\bname="([^"]*)"', re.IGNORECASE)


def from_multipart(content_type: str, data: bytes) -> tuple[str, Any]:
    """The name of the first part and its JSON, every ``{"npy": name}`` replaced by its part's array."""
    match = _BOUNDARY.search(content_type)
    if match is None:
        raise ValueError(f"Expected a multipart Content-Type with a boundary, got {content_type!r}")
    parts = _parts(data, (match.group(1) or match.group(2)).encode())
    if not parts:
        raise ValueError("Expected a multipart body with parts, got none")
    (first, _, head), arrays = parts[0], {name: _read_npy(view) for name, kind, view in parts[1:] if kind == NPY}
    return first, _substitute(arrays_in(json.loads(bytes(head))), arrays.__getitem__)


def _parts(data: bytes, boundary: bytes) -> list[tuple[str, str, memoryview]]:
    """Each part's name, Content-Type and content (a view of ``data``)."""
    view, delimiter = memoryview(data), b"--" + boundary
    start = data.find(delimiter)
    parts = []
    while start >= 0 and data[start + len(delimiter) : start + len(delimiter) + 2] != b"--":
        header_start = data.index(b"\r\n", start) + 2
        header_end = data.index(b"\r\n\r\n", header_start)
        end = data.index(b"\r\n" + delimiter, header_end)
        headers = data[header_start:header_end]
        name = _NAME.search(headers)
        kind = re.search(rb"(?im)^content-type:\s*([^\s;]+)", headers)
        parts.append(
            (
                name.group(1).decode() if name else "",
                kind.group(1).decode().lower() if kind else "text/plain",
                view[header_end + 4 : end],
            )
        )
        start = end + 2
    return parts


def _read_npy(view: memoryview) -> FloatArray:
    """The array of a ``.npy`` file, read in place (no copy of a little-endian float64 array)."""
    header = io.BytesIO(view[: min(len(view), 65536 + 16)])
    version = np.lib.format.read_magic(header)
    read = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
    shape, fortran_order, dtype = read(header)
    if dtype.hasobject or dtype.kind not in "fiu":
        raise ValueError(f"Expected a .npy file of numbers, got dtype {dtype}")
    count = int(np.prod(shape))
    array = np.frombuffer(view, dtype=dtype, count=count, offset=header.tell())
    array = array.reshape(shape, order="F" if fortran_order else "C")
    return array.astype(np.float64, copy=False)


def _substitute(document: Any, array: Callable[[str], FloatArray]) -> Any:
    if isinstance(document, dict):
        if len(document) == 1 and isinstance(document.get("npy"), str):
            return array(document["npy"])
        return {key: _substitute(item, array) for key, item in document.items()}
    if isinstance(document, list):
        return [_substitute(item, array) for item in document]
    return document
