"""The ``rotations`` command line against a real server: files in and out, errors, exit codes, chunking."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation as ScipyRotation

import core
from infra_support import ServerProcess, running_server
from rotation_client import cli

pytestmark = pytest.mark.server


def run(server: ServerProcess, *args: str | Path) -> int:
    return cli.main([*map(str, args), "--server", server.base_url])


def quaternions(n: int, seed: int = 3) -> np.ndarray:
    return ScipyRotation.random(n, random_state=seed).as_quat()  # xyzw


def write_csv(path: Path, rows: np.ndarray, header: str | None) -> Path:
    np.savetxt(path, rows, delimiter=",", fmt="%.17g", header=header or "", comments="")
    if header is None:  # savetxt writes an empty first line for an empty header
        path.write_text(path.read_text().lstrip("\n"))
    return path


TO_EULER = ["--to", "euler", "--sequence", "ZYX", "--frame", "intrinsic", "--unit", "deg"]


@pytest.mark.parametrize(("source", "target"), [(".csv", ".csv"), (".npy", ".npy"), (".csv", ".npy"), (".npy", ".csv")])
def test_convert_reads_and_writes_by_extension(server: ServerProcess, tmp_path: Path, source: str, target: str) -> None:
    q = quaternions(2500)
    given = tmp_path / f"in{source}"
    if source == ".npy":
        np.save(given, q)
    else:
        write_csv(given, q, "x,y,z,w")
    out = tmp_path / f"out{target}"
    assert run(server, "convert", given, out, "--from", "quaternion", "--order", "xyzw", *TO_EULER) == 0
    if target == ".npy":
        angles = np.load(out)
    else:
        assert out.read_text().splitlines()[0] == "angles_0,angles_1,angles_2"
        angles = np.loadtxt(out, delimiter=",", skiprows=1)
    assert angles.shape == (2500, 3)
    expected = ScipyRotation.from_quat(q).as_euler("ZYX", degrees=True)
    np.testing.assert_allclose(angles, expected, atol=1e-11)


def test_a_matrix_keeps_its_shape_in_npy_and_flattens_row_major_in_csv(server: ServerProcess, tmp_path: Path) -> None:
    q = quaternions(10)
    np.save(tmp_path / "q.npy", q)
    assert (
        run(
            server,
            "convert",
            tmp_path / "q.npy",
            tmp_path / "m.npy",
            "--from",
            "quaternion",
            "--order",
            "xyzw",
            "--to",
            "matrix",
        )
        == 0
    )
    assert run(server, "convert", tmp_path / "m.npy", tmp_path / "m.csv", "--from", "matrix", "--to", "matrix") == 0
    matrices = np.load(tmp_path / "m.npy")
    np.testing.assert_allclose(matrices, ScipyRotation.from_quat(q).as_matrix(), atol=1e-15)
    lines = (tmp_path / "m.csv").read_text().splitlines()
    assert lines[0] == ",".join(f"matrix_{i}{j}" for i in range(3) for j in range(3))
    # a matrix in is taken to the hub and back: equal to the last bits
    np.testing.assert_allclose(np.loadtxt(lines[1:], delimiter=",").reshape(-1, 3, 3), matrices, atol=1e-15)


def test_csv_numbers_are_written_to_read_back_exactly(server: ServerProcess, tmp_path: Path) -> None:
    q = quaternions(100)
    q[q[:, 3] < 0] *= -1  # the canonical sign, which the server keeps
    np.save(tmp_path / "q.npy", q)
    assert (
        run(
            server,
            "convert",
            tmp_path / "q.npy",
            tmp_path / "q.csv",
            "--from",
            "quaternion",
            "--to",
            "quaternion",
            "--order",
            "xyzw",
        )
        == 0
    )
    expected = core.convert(
        "quaternion", {"quaternion": q}, "quaternion", conventions={"order": "xyzw"}, to_conventions={"order": "xyzw"}
    )
    read = np.loadtxt(tmp_path / "q.csv", delimiter=",", skiprows=1)
    assert read.tobytes() == expected.values["quaternion"].tobytes()


def test_a_format_of_several_fields_lies_in_consecutive_columns(server: ServerProcess, tmp_path: Path) -> None:
    q = quaternions(20)
    write_csv(tmp_path / "q.csv", q, None)  # no header: the first line is data
    out = tmp_path / "aa.csv"
    assert (
        run(
            server,
            "convert",
            tmp_path / "q.csv",
            out,
            "--from",
            "quaternion",
            "--order",
            "xyzw",
            "--to",
            "axis_angle",
            "--unit",
            "deg",
        )
        == 0
    )
    lines = out.read_text().splitlines()
    assert lines[0] == "axis_0,axis_1,axis_2,angle"
    rows = np.loadtxt(lines[1:], delimiter=",")
    vectors = rows[:, :3] * np.radians(rows[:, 3:])
    np.testing.assert_allclose(
        ScipyRotation.from_rotvec(vectors).as_matrix(), ScipyRotation.from_quat(q).as_matrix(), atol=1e-12
    )


def test_a_refused_row_is_named_and_no_output_is_left(
    server: ServerProcess, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    q = quaternions(300)
    q[211] = 0.0
    given = write_csv(tmp_path / "q.csv", q, "x,y,z,w")
    out = tmp_path / "out.csv"
    out.write_text("an earlier result\n")
    code = run(
        server,
        "convert",
        given,
        out,
        "--from",
        "quaternion",
        "--order",
        "xyzw",
        "--to",
        "matrix",
        "--chunk-rows",
        "100",
    )
    assert code == 1
    message = capsys.readouterr().err
    assert "Expected a non-zero quaternion, got |quaternion| = 0" in message
    assert f"row 212 of {given}, line 213" in message
    assert out.read_text() == "an earlier result\n"  # untouched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv", "q.csv"]  # no partial file


@pytest.mark.parametrize("bad", ["nan", "inf", "abc"])
def test_unreadable_or_non_finite_numbers_are_refused(
    server: ServerProcess, tmp_path: Path, bad: str, capsys: pytest.CaptureFixture[str]
) -> None:
    given = tmp_path / "q.csv"
    given.write_text(f"x,y,z,w\n0,0,0,1\n0,0,{bad},1\n")
    assert (
        run(server, "convert", given, tmp_path / "o.npy", "--from", "quaternion", "--order", "xyzw", "--to", "matrix")
        == 1
    )
    err = capsys.readouterr().err
    assert "refused" in err and ("row 2" in err or "rows from 2" in err), err
    assert not (tmp_path / "o.npy").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["convert", "q.csv", "o.txt", "--from", "quaternion", "--to", "matrix"],
            "expected the output to end in .npy or .csv",
        ),
        (["convert", "q.csv", "o.csv", "--from", "quaternion", "--to", "euler"], "expected --sequence for euler"),
        (
            ["convert", "q.csv", "o.csv", "--from", "quaternion", "--to", "matrix", "--order", "zyxw"],
            "expected --order to be one of wxyz, xyzw",
        ),
        (["convert", "q.csv", "o.csv", "--from", "quaternion", "--to", "matrix", "--bogus", "1"], "got --bogus"),
        (["convert", "q.csv", "o.csv", "--from", "quaternio", "--to", "matrix"], "expected --from to be one of"),
        (["convert", "none.csv", "o.csv", "--from", "quaternion", "--to", "matrix"], "which does not exist"),
        (["convert", "q.csv", "o.csv", "--from", "quaternion", "--to", "matrix", "--to-unit", "deg"], "got --to-unit"),
    ],
)
def test_usage_errors_exit_2(
    server: ServerProcess,
    tmp_path: Path,
    args: list[str],
    message: str,
    capsys: pytest.CaptureFixture[str],
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.chdir(tmp_path)
    write_csv(tmp_path / "q.csv", quaternions(3), None)
    assert run(server, *args) == 2
    assert message in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["q.csv"]


def test_argparse_errors_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["convert", "only-one-file"])
    assert exit_info.value.code == 2


def test_an_unreachable_server_exits_3(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    write_csv(tmp_path / "q.csv", quaternions(3), None)
    code = cli.main(
        [
            "convert",
            str(tmp_path / "q.csv"),
            str(tmp_path / "o.csv"),
            "--from",
            "quaternion",
            "--to",
            "matrix",
            "--server",
            "http://127.0.0.1:9",
        ]
    )
    assert code == 3
    assert "cannot reach the server at http://127.0.0.1:9" in capsys.readouterr().err


def test_a_big_file_goes_in_chunks_within_the_servers_limits(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    q = quaternions(1000)
    q[650] *= 1.001  # off the unit sphere: refused, unless normalized
    np.save(tmp_path / "q.npy", q)
    with running_server(tmp_path, env={"ROTATION_SERVICE_MAX_BATCH": "100"}) as small:
        out = tmp_path / "m.npy"
        assert (
            run(
                small,
                "convert",
                tmp_path / "q.npy",
                out,
                "--from",
                "quaternion",
                "--order",
                "xyzw",
                "--to",
                "matrix",
                "--normalize",
            )
            == 0
        )
    expected = ScipyRotation.from_quat(q).as_matrix()
    np.testing.assert_allclose(np.load(out), expected, atol=1e-12)
    err = capsys.readouterr().err
    assert "warning normalized (row 651)" in err  # the row in the file, across chunks


def test_interpolate_samples_through_keyframes(server: ServerProcess, tmp_path: Path) -> None:
    keys = ScipyRotation.from_euler("z", [[0], [90], [180]], degrees=True)
    table = np.column_stack([[0.0, 1.0, 2.0], keys.as_quat()])
    write_csv(tmp_path / "keys.csv", table, "time,x,y,z,w")
    out = tmp_path / "path.csv"
    code = run(
        server,
        "interpolate",
        tmp_path / "keys.csv",
        out,
        "--from",
        "quaternion",
        "--order",
        "xyzw",
        "--samples",
        "9",
        "--to",
        "rotation_vector",
    )
    assert code == 0
    lines = out.read_text().splitlines()
    assert lines[0] == "time,rotation_vector_0,rotation_vector_1,rotation_vector_2"
    rows = np.loadtxt(lines[1:], delimiter=",")
    np.testing.assert_allclose(rows[:, 0], np.linspace(0, 2, 9))
    np.testing.assert_allclose(rows[:, 3], np.radians(np.linspace(0, 180, 9)), atol=1e-12)


def test_interpolate_at_given_times_with_squad(server: ServerProcess, tmp_path: Path) -> None:
    keys = ScipyRotation.random(5, random_state=2)
    np.save(tmp_path / "keys.npy", np.column_stack([np.arange(5.0), keys.as_quat(canonical=True)[:, [3, 0, 1, 2]]]))
    np.save(tmp_path / "times.npy", np.array([0.0, 0.5, 3.25, 4.0]))
    out = tmp_path / "path.npy"
    code = run(
        server,
        "interpolate",
        tmp_path / "keys.npy",
        out,
        "--from",
        "quaternion",
        "--method",
        "squad",
        "--times",
        tmp_path / "times.npy",
    )
    assert code == 0
    rows = np.load(out)
    assert rows.shape == (4, 5)
    np.testing.assert_array_equal(rows[:, 0], [0.0, 0.5, 3.25, 4.0])
    ends = ScipyRotation.from_quat(rows[[0, 3], 1:][:, [1, 2, 3, 0]])
    assert (ends * keys[[0, 4]].inv()).magnitude().max() < 1e-12


def test_formats_prints_every_format_with_its_conventions(
    server: ServerProcess, capsys: pytest.CaptureFixture[str]
) -> None:
    assert run(server, "formats") == 0
    text = capsys.readouterr().out
    for name, row in core.FORMATS.items():
        line = next(line for line in text.splitlines() if line.startswith(name + " "))
        assert all(c.name in line for c in row.conventions), line
    assert "sequence (required): XYZ" in text and "limits: 1000000 rotations per batch" in text


def test_the_console_script_and_python_m_both_run_with_examples_in_help() -> None:
    script = Path(sys.executable).with_name("rotations")
    assert script.is_file(), "pip install -e . makes the rotations console script"
    for command in ([str(script), "--help"], [sys.executable, "-m", "rotation_client", "convert", "--help"]):
        done = subprocess.run(command, capture_output=True, text=True, timeout=60, check=False)
        assert done.returncode == 0, done.stderr
        assert "examples:" in done.stdout and "rotations convert in.csv out.npy" in done.stdout
        assert "exit codes: 0 success, 1 a refused input" in done.stdout


def test_a_progress_bar_only_on_a_terminal(
    server: ServerProcess, tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    np.save(tmp_path / "q.npy", quaternions(50))
    args = ("convert", tmp_path / "q.npy", tmp_path / "m.npy", "--from", "quaternion", "--to", "matrix")
    assert run(server, *args) == 0
    assert capsys.readouterr().err == ""
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert run(server, *args) == 0
    bar = capsys.readouterr().err
    assert "100%" in bar and "rows/s" in bar


def test_the_output_file_gets_ordinary_permissions(server: ServerProcess, tmp_path: Path) -> None:
    np.save(tmp_path / "q.npy", quaternions(5))
    assert run(server, "convert", tmp_path / "q.npy", tmp_path / "m.csv", "--from", "quaternion", "--to", "matrix") == 0
    umask = os.umask(0)
    os.umask(umask)
    assert (tmp_path / "m.csv").stat().st_mode & 0o777 == 0o666 & ~umask
