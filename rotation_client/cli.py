"""The ``rotations`` command line: convert and interpolate whole files of rotations through the service.

Files are ``.npy`` or ``.csv``, chosen by extension. A row is one rotation: the format's value fields, in the
catalogue's order, flattened (a quaternion is 4 columns in its ``order``, a matrix 9 in row-major order,
axis-angle 3 + 1). A CSV file may start with a header naming its columns (``quaternion_0``...); the output's
always does. A ``.npy`` file holds (N, *shape) for a format of one value field ((N, 4), (N, 3, 3)), else (N,
columns); interpolation files put the time first, as (K, 1 + columns).

Conventions are options named as the catalogue names them (``--order xyzw``, ``--sequence ZYX``); each goes to
the side whose format has it, or to both, unless given as ``--from-NAME`` or ``--to-NAME``.

Big files stream through in chunks, each within the server's limits (``GET /v1/formats``), with a progress bar
when stderr is a terminal. The output is written beside its final name and moved there only when every row
has succeeded, so a failed run leaves no partial file under that name.

Exit codes: 0 success; 1 a refused input (the problem's message and its row); 2 a usage error; 3 the server
could not be reached or failed.
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import os
import sys
import tempfile
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

import httpx
import numpy as np
import orjson

from rotation_client import ConventionInfo, FormatInfo, RotationClient, Rotations, RotationServiceError, Target

DEFAULT_SERVER = "http://127.0.0.1:8000"
#: Rows per request at most; fewer when the server's limits are lower.
CHUNK_ROWS = 100_000
EXIT_OK, EXIT_REFUSED, EXIT_USAGE, EXIT_UNAVAILABLE = 0, 1, 2, 3
SUFFIXES = (".npy", ".csv")

EXAMPLES = """\
examples:
  rotations convert in.csv out.npy --from quaternion --order xyzw \\
      --to euler --sequence ZYX --frame intrinsic --unit deg
  rotations convert poses.npy matrices.csv --from rotation_vector --to matrix
  rotations interpolate keys.csv path.csv --from quaternion --method squad --samples 1000
  rotations formats --server http://rotations.internal:8000

exit codes: 0 success, 1 a refused input (with its row), 2 a usage error, 3 the server unreachable or failing
"""


class UsageError(Exception):
    """A command line the tool cannot run: exit 2."""


class Refused(Exception):
    """An input the server or the reader refused: exit 1."""


@dataclass(frozen=True)
class Layout:
    """How a format's rotations lie in a file: value fields, their shapes, and the flattened columns."""

    info: FormatInfo

    @property
    def fields(self) -> list[tuple[str, tuple[int, ...]]]:
        return [(name, tuple(shape)) for name, shape in self.info.value_shapes.items()]

    @property
    def columns(self) -> list[str]:
        names: list[str] = []
        for name, shape in self.fields:
            if not shape:
                names.append(name)
            else:
                names += [f"{name}_{''.join(map(str, i))}" for i in np.ndindex(*shape)]
        return names

    def rotations(self, rows: np.ndarray, conventions: dict[str, str], normalize: bool) -> Rotations:
        values: dict[str, np.ndarray] = {}
        start = 0
        for name, shape in self.fields:
            width = int(np.prod(shape, dtype=int))
            values[name] = rows[:, start : start + width].reshape(len(rows), *shape)
            start += width
        return Rotations.of(self.info.name, values, normalize=normalize, **conventions)

    def rows(self, rotations: Rotations) -> np.ndarray:
        arrays = [np.asarray(rotations.values[name]).reshape(len(rotations), -1) for name, _ in self.fields]
        return np.concatenate(arrays, axis=1) if len(arrays) > 1 else arrays[0]

    def npy_shape(self, n: int) -> tuple[int, ...]:
        return (n, *self.fields[0][1]) if len(self.fields) == 1 else (n, len(self.columns))


# Reading


def _suffix(path: Path, what: str) -> str:
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise UsageError(f"expected {what} to end in .npy or .csv, got {str(path)!r}")
    return suffix


@dataclass
class Table:
    """A file of rows: how many, and an iterator over chunks of (rows, columns) float64."""

    count: int
    chunks: Callable[[int], Iterator[np.ndarray]]
    #: The line of the first data row (CSV), for messages.
    first_line: int | None = None


def read_table(path: Path, columns: int) -> Table:
    """The rows of ``path``, ``columns`` numbers each (an .npy array may keep the value's own shape); at least one."""
    table = _table(path, columns)
    if not table.count:
        raise Refused(f"expected at least one row in {path}, got none")
    return table


def _table(path: Path, columns: int) -> Table:
    if not path.is_file():
        raise UsageError(f"expected an input file, got {str(path)!r}, which does not exist")
    if _suffix(path, "the input") == ".npy":
        try:
            array = np.load(path, mmap_mode="r", allow_pickle=False)
        except ValueError as error:
            raise Refused(f"expected an .npy file of numbers in {path}, got: {error}") from None
        if array.ndim == 0 or int(np.prod(array.shape[1:], dtype=int)) != columns or array.dtype.kind not in "fiu":
            raise Refused(
                f"expected an array of {columns} numbers per row in {path}, got shape {array.shape} of {array.dtype}"
            )
        flat = array.reshape(len(array), columns)
        return Table(
            len(flat), lambda size: (np.array(flat[i : i + size], np.float64) for i in range(0, len(flat), size))
        )
    return _csv_table(path, columns)


def _csv_table(path: Path, columns: int) -> Table:
    with open(path, encoding="utf-8") as handle:
        first = next((line for line in handle if line.strip()), "")
        count = sum(1 for line in handle if line.strip())
    header = not _numeric(first)
    if header:
        names = [name.strip() for name in first.split(",")]
        if len(names) != columns:
            raise Refused(f"expected {columns} columns in the header of {path}, got {len(names)}: {first.strip()!r}")
    elif first:
        count += 1

    def chunks(size: int) -> Iterator[np.ndarray]:
        with open(path, encoding="utf-8") as handle:
            lines = (line for line in handle if line.strip())
            if header:
                next(lines)
            row = 0
            while batch := [line for _, line in zip(range(size), lines, strict=False)]:
                yield _parse_csv(batch, columns, path, row + (2 if header else 1))
                row += len(batch)

    return Table(count, chunks, 2 if header else 1)


def _numeric(line: str) -> bool:
    try:
        [float(cell) for cell in line.split(",")]
    except ValueError:
        return False
    return True


def _parse_csv(lines: list[str], columns: int, path: Path, first_row: int) -> np.ndarray:
    try:
        rows = np.loadtxt(lines, delimiter=",", dtype=np.float64, ndmin=2)
    except ValueError as error:
        raise Refused(f"expected {columns} numbers per row in {path}, got: {error} (rows from {first_row})") from None
    if rows.shape[1] != columns:
        raise Refused(f"expected {columns} numbers per row in {path}, got {rows.shape[1]} (rows from {first_row})")
    return rows


# Writing


class Output:
    """The output file, written beside its final name and moved there by ``commit``."""

    def __init__(self, path: Path, layout: Layout, count: int, lead: list[str] | None = None) -> None:
        self.path = path
        self.layout = layout
        self.csv = _suffix(path, "the output") == ".csv"
        self.lead = lead or []
        self.count = count
        self.written = 0
        handle, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent or ".")
        os.close(handle)
        self.partial = Path(name)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(self.partial, 0o666 & ~umask)  # as an ordinary new file, not mkstemp's 0600
        self.file: IO[bytes] | None = None
        self.array: np.memmap[Any, np.dtype[np.float64]] | None = None
        if self.csv:
            self.file = open(self.partial, "wb")  # noqa: SIM115 (closed in commit or discard)
            self.file.write((",".join([*self.lead, *layout.columns]) + "\n").encode())
        else:
            shape = layout.npy_shape(count)
            if self.lead:
                shape = (count, len(self.lead) + len(layout.columns))
            self.array = np.lib.format.open_memmap(self.partial, mode="w+", dtype="<f8", shape=shape)

    def write(self, rows: np.ndarray) -> None:
        if self.file is not None:
            # orjson writes each float in its shortest form that reads back exactly
            text = orjson.dumps(np.ascontiguousarray(rows), option=orjson.OPT_SERIALIZE_NUMPY)
            self.file.write(text[2:-2].replace(b"],[", b"\n") + b"\n")
        else:
            assert self.array is not None
            self.array[self.written : self.written + len(rows)] = rows.reshape(len(rows), *self.array.shape[1:])
        self.written += len(rows)

    def commit(self) -> None:
        if self.written != self.count:
            raise Refused(f"expected {self.count} rows out, got {self.written}")
        if self.file is not None:
            self.file.close()
        if self.array is not None:
            self.array.flush()
            del self.array
        os.replace(self.partial, self.path)

    def discard(self) -> None:
        if self.file is not None:
            self.file.close()
        self.array = None
        with contextlib.suppress(FileNotFoundError):
            self.partial.unlink()


# Conventions


def convention_options(tokens: Sequence[str]) -> list[tuple[str | None, str, str]]:
    """``--NAME VALUE`` options beyond argparse's, as (side or None, name, value); side is "from" or "to"."""
    options: list[tuple[str | None, str, str]] = []
    items = iter(tokens)
    for token in items:
        if not token.startswith("--") or len(token) < 3:
            raise UsageError(f"expected options of the form --NAME VALUE, got {token!r}")
        name, _, value = token[2:].partition("=")
        if not value:
            value = next(items, "")
            if not value or value.startswith("--"):
                raise UsageError(f"expected a value after --{name}, got none")
        side = next((s for s in ("from", "to") if name.startswith(s + "-")), None)
        options.append((side, name[len(side) + 1 :] if side else name, value))
    return options


def resolve_conventions(
    options: list[tuple[str | None, str, str]], sides: dict[str, FormatInfo]
) -> dict[str, dict[str, str]]:
    """Each side's conventions: an option goes to every side whose format has it, or to the side it names."""
    chosen: dict[str, dict[str, str]] = {side: {} for side in sides}
    for side, name, value in options:
        targets = [s for s in sides if (side is None or s == side) and name in sides[s].conventions]
        if not targets:
            known = "; ".join(f"{sides[s].name}: {', '.join(sides[s].conventions) or 'none'}" for s in sides)
            raise UsageError(
                f"expected a convention of the formats ({known}), got --{'-'.join(filter(None, (side, name)))}"
            )
        for target in targets:
            allowed = sides[target].conventions[name].values
            if allowed and value not in allowed and value.upper() not in allowed:
                raise UsageError(f"expected --{name} to be one of {', '.join(allowed)}, got {value!r}")
            chosen[target][name] = value
    for side, info in sides.items():
        for name, convention in info.conventions.items():
            # a preset may give a required convention; the server says so if it does not
            required = convention.default is None and not convention.optional and "preset" not in chosen[side]
            if required and name not in chosen[side]:
                raise UsageError(f"expected --{name} for {info.name} (one of {', '.join(convention.values)}), got none")
    return chosen


# Commands


def _format(client: RotationClient, name: str, what: str) -> FormatInfo:
    formats = client.formats().formats
    if name not in formats:
        raise UsageError(f"expected {what} to be one of {', '.join(formats)}, got {name!r}")
    return formats[name]


def chunk_rows(client: RotationClient, layouts: Sequence[Layout], requested: int) -> int:
    """Rows per request: within MAX_BATCH and, as binary, the body limit of the widest side."""
    limits = client.formats().limits
    widest = max(len(layout.columns) for layout in layouts) * 8 * 2
    return max(1, min(requested, limits.max_batch, limits.max_binary_body_bytes // widest))


def convert(client: RotationClient, args: argparse.Namespace, options: list[Any]) -> int:
    source = Layout(_format(client, args.source, "--from"))
    target = Layout(_format(client, args.target, "--to"))
    conventions = resolve_conventions(options, {"from": source.info, "to": target.info})
    table = read_table(args.input, len(source.columns))
    size = chunk_rows(client, [source, target], args.chunk_rows)
    output = Output(args.output, target, table.count)
    to = Target(target.info.name, **conventions["to"])
    try:
        done = 0
        with _progress(table.count, args.output) as progress:
            for rows in table.chunks(size):
                _check_finite(rows, done, table, args.input)
                batch = source.rotations(rows, conventions["from"], args.normalize)
                result = _refusing(
                    functools.partial(client.convert, batch, to),
                    done,
                    table,
                    args.input,
                )
                output.write(target.rows(result.rotation))
                _report_warnings(result.warnings, done)
                done += len(rows)
                progress(len(rows))
        output.commit()
    except BaseException:
        output.discard()
        raise
    return EXIT_OK


def interpolate(client: RotationClient, args: argparse.Namespace, options: list[Any]) -> int:
    source = Layout(_format(client, args.source, "--from"))
    target = Layout(_format(client, args.target or args.source, "--to"))
    sides = {"from": source.info} if args.target is None else {"from": source.info, "to": target.info}
    conventions = resolve_conventions(options, sides)
    to_conventions = conventions.get("to", conventions["from"])
    table = read_table(args.input, 1 + len(source.columns))
    keys = np.concatenate(list(table.chunks(max(table.count, 1))) or [np.empty((0, 1 + len(source.columns)))])
    _check_finite(keys, 0, table, args.input)
    times = None
    if args.times is not None:
        times_table = read_table(args.times, 1)
        times = np.concatenate(list(times_table.chunks(max(times_table.count, 1)))).ravel()
    keyframes = source.rotations(keys[:, 1:], conventions["from"], args.normalize)
    result = _refusing(
        lambda: client.interpolate(
            keyframes,
            keys[:, 0],
            samples=None if times is not None else args.samples,
            times=times,
            method=args.method,
            path=args.path,
            to=Target(target.info.name, **to_conventions),
        ),
        0,
        table,
        args.input,
    )
    _report_warnings(result.warnings, 0)
    output = Output(args.output, target, len(result.times), lead=["time"])
    try:
        output.write(np.concatenate([result.times[:, None], target.rows(result.rotations)], axis=1))
        output.commit()
    except BaseException:
        output.discard()
        raise
    return EXIT_OK


def formats(client: RotationClient, args: argparse.Namespace, options: list[Any]) -> int:
    if options:
        raise UsageError(f"expected no options beyond --server for formats, got {options[0][1]!r}")
    catalogue = client.formats()
    rows = [("format", "dim", "value fields (one rotation)", "conventions (the default first)")]
    for info in catalogue.formats.values():
        fields = ", ".join(f"{name} {list(shape)}" for name, shape in info.value_shapes.items())
        conventions = "; ".join(
            f"{name}{_requirement(c)}: " + (", ".join(_default_first(c.values, c.default)) or "three letters")
            for name, c in info.conventions.items()
        )
        rows.append((info.name, f"{info.dimension}D", fields, conventions or "-"))
    widths = [max(len(row[i]) for row in rows) for i in range(3)]
    for row in rows:
        print("  ".join(cell.ljust(width) for cell, width in zip(row[:3], widths, strict=True)) + "  " + row[3])
    limits = catalogue.limits
    print(f"\ninterpolation methods: {', '.join(catalogue.interpolation_methods)}")
    print(
        f"limits: {limits.max_batch} rotations per batch, {limits.max_body_bytes} bytes of JSON, "
        f"{limits.max_binary_body_bytes} bytes of binary, tolerance {limits.tolerance:g}"
    )
    print(f"kernels: {catalogue.kernels}")
    return EXIT_OK


def _requirement(convention: ConventionInfo) -> str:
    if convention.optional:
        return " (optional)"
    return " (required)" if convention.default is None else ""


def _default_first(values: Sequence[str], default: str | None) -> list[str]:
    return [v for v in values if v == default] + [v for v in values if v != default]


# Errors, warnings and progress


def _check_finite(rows: np.ndarray, offset: int, table: Table, path: Path) -> None:
    bad = ~np.isfinite(rows)
    if bad.any():
        row = int(np.argmax(bad.any(axis=1)))
        raise Refused(f"expected finite numbers, got {rows[row][bad[row]][0]} in {_where(offset + row, table, path)}")


def _refusing(call: Callable[[], Any], offset: int, table: Table, path: Path) -> Any:
    """``call()``, with a refusal of the server's turned into one that names the file's row."""
    try:
        return call()
    except RotationServiceError as error:
        if error.status >= 500 or error.status in (408, 429):
            raise
        row = next((part for e in error.errors for part in e.get("loc", []) if isinstance(part, int)), None)
        where = f" ({_where(offset + row, table, path)})" if row is not None else ""
        raise Refused(f"{error.detail}{where}") from None


def _where(row: int, table: Table, path: Path) -> str:
    line = f", line {table.first_line + row}" if table.first_line is not None else ""
    return f"row {row + 1} of {path}{line}"


def _report_warnings(warnings: Sequence[Any], offset: int) -> None:
    for warning in warnings:
        index = "" if warning.index is None else f" (row {offset + warning.index + 1})"
        print(f"rotations: warning {warning.code}{index}: {warning.message}", file=sys.stderr)


@contextlib.contextmanager
def _progress(total: int, output: Path) -> Iterator[Callable[[int], None]]:
    """A progress bar on a terminal (tqdm), else nothing."""
    if not sys.stderr.isatty():
        yield lambda n: None
        return
    from tqdm import tqdm

    with tqdm(total=total, unit="rows", unit_scale=True, desc=output.name, file=sys.stderr) as bar:

        def update(rows: int) -> None:
            bar.update(rows)

        yield update


# Parsing


_CONVENTIONS_HELP = (
    "Conventions are options named as in the catalogue (`rotations formats`): --order xyzw, --sequence ZYX, "
    "--frame intrinsic, --unit deg, --convention row_vectors; each goes to the side whose format has it, or to "
    "both, unless written --from-NAME or --to-NAME."
)


def parser() -> argparse.ArgumentParser:
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--server", default=DEFAULT_SERVER, help=f"the service's base URL (default {DEFAULT_SERVER})")
    common.add_argument("--timeout", type=float, default=300.0, help="seconds per request (default 300)")
    main = argparse.ArgumentParser(
        prog="rotations",
        description="Convert and interpolate files of rotations (.npy, .csv) through the Rotation Service.",
        epilog=EXAMPLES,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        parents=[common],
    )
    commands = main.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def add(name: str, help_text: str, description: str | None = None) -> argparse.ArgumentParser:
        return commands.add_parser(
            name,
            help=help_text,
            description=description,
            parents=[common],
            epilog=EXAMPLES,
            formatter_class=argparse.RawDescriptionHelpFormatter,
        )

    _convert_options(add("convert", "convert a file of rotations", _CONVENTIONS_HELP))
    keys = "KEYS holds one keyframe per row: its time, then the rotation's columns. "
    _interpolate_options(add("interpolate", "sample through keyframes", keys + _CONVENTIONS_HELP))
    add("formats", "print the catalogue of formats").set_defaults(run=formats)
    return main


def _convert_options(command: argparse.ArgumentParser) -> None:
    command.add_argument("input", type=Path, metavar="IN", help="rotations, one per row (.npy or .csv)")
    command.add_argument("output", type=Path, metavar="OUT", help="where the converted rows go (.npy or .csv)")
    command.add_argument("--from", dest="source", required=True, metavar="FORMAT", help="the input's format")
    command.add_argument("--to", dest="target", required=True, metavar="FORMAT", help="the output's format")
    command.add_argument("--normalize", action="store_true", help="project values beyond the tolerance")
    command.add_argument("--chunk-rows", type=int, default=CHUNK_ROWS, help=f"rows per request ({CHUNK_ROWS})")
    command.set_defaults(run=convert)


def _interpolate_options(command: argparse.ArgumentParser) -> None:
    command.add_argument("input", type=Path, metavar="KEYS", help="time and rotation per row (.npy or .csv)")
    command.add_argument("output", type=Path, metavar="OUT", help="time and rotation per sample (.npy or .csv)")
    command.add_argument("--from", dest="source", required=True, metavar="FORMAT", help="the keyframes' format")
    command.add_argument("--to", dest="target", metavar="FORMAT", help="the samples' format (default: --from)")
    command.add_argument("--method", default="slerp", help="slerp (default), nlerp, squad, spline, bezier, lerp...")
    samples = command.add_mutually_exclusive_group(required=True)
    samples.add_argument("--samples", type=int, help="this many evenly spaced times, the ends included")
    samples.add_argument("--times", type=Path, help="a file of sample times, one per row (.npy or .csv)")
    command.add_argument("--path", default="shortest", help="quaternion signs: shortest (default) or direct")
    command.add_argument("--normalize", action="store_true", help="project values beyond the tolerance")
    command.set_defaults(run=interpolate)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    arguments = parser()
    args, extra = arguments.parse_known_args(argv)
    try:
        options = convention_options(extra)
        with RotationClient(args.server, timeout=args.timeout) as client:
            code: int = args.run(client, args, options)
            return code
    except UsageError as error:
        arguments.print_usage(sys.stderr)
        print(f"rotations: error: {error}", file=sys.stderr)
        return EXIT_USAGE
    except Refused as error:
        print(f"rotations: refused: {error}", file=sys.stderr)
        return EXIT_REFUSED
    except RotationServiceError as error:
        print(f"rotations: the server failed: {error}", file=sys.stderr)
        return EXIT_UNAVAILABLE
    except httpx.TransportError as error:
        print(f"rotations: cannot reach the server at {args.server}: {error}", file=sys.stderr)
        return EXIT_UNAVAILABLE


def entry_point() -> None:
    """The console script."""
    sys.exit(main())
