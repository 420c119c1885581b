"""``uavcharge show``, ``uavcharge animate`` and ``run --view``: files, exit codes, one-line
errors."""

from __future__ import annotations

import shutil

import pytest
from typer.testing import CliRunner

from uavcharge.cli import app
from uavcharge.io import RUN_FILES

runner = CliRunner()


def test_show_writes_the_viewer_into_the_run_folder(small_dir, tmp_path) -> None:
    run = tmp_path / "run"
    shutil.copytree(small_dir, run)
    res = runner.invoke(app, ["show", str(run)])
    assert res.exit_code == 0, res.output
    page = run / "view.html"
    assert "wrote" in res.output and page.stat().st_size > 1e6  # plotly.js is inside
    res = runner.invoke(
        app, ["show", str(run), "--out", str(tmp_path / "v.html"), "--per-phase", "1"]
    )
    assert res.exit_code == 0 and (tmp_path / "v.html").is_file()


def test_run_view_writes_view_html_beside_the_run_files(tmp_path) -> None:
    out = tmp_path / "r"
    res = runner.invoke(
        app, ["run", "-p", "tiny", "--set", "timing.horizon_s=240", "--view", "--out", str(out)]
    )
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in out.iterdir()) == sorted([*RUN_FILES, "view.html"])


def test_animate_writes_a_gif(short_dir, tmp_path) -> None:
    out = tmp_path / "a.gif"
    args = ["animate", str(short_dir), "--out", str(out), "--per-phase", "1", "--dpi", "30"]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    assert out.read_bytes()[:6] == b"GIF89a"


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["show", "{missing}"], "is not a folder"),
        (["show", "{nolayout}"], "lacks layout.csv"),
        (["animate", "{run}", "--out", "{tmp}/x.avi"], "the suffix must be one of"),
        (["animate", "{run}", "--out", "{tmp}/x.gif", "--fps", "0"], "--fps"),
        (["show", "{run}", "--per-phase", "0"], "--per-phase"),
    ],
)
def test_bad_input_exits_2_with_one_line(small_dir, tmp_path, args, fragment) -> None:
    nolayout = tmp_path / "nolayout"
    shutil.copytree(small_dir, nolayout)
    (nolayout / "layout.csv").unlink()
    names = {"missing": tmp_path / "none", "nolayout": nolayout, "run": small_dir, "tmp": tmp_path}
    res = runner.invoke(app, [a.format(**names) for a in args])
    assert res.exit_code == 2, res.output
    assert fragment in res.output and "Traceback" not in res.output
    assert not list(tmp_path.glob("x.*"))


def test_an_unwritable_output_exits_1(small_dir, tmp_path) -> None:
    folder = tmp_path / "taken"
    folder.mkdir()  # --out names a folder: the file cannot be written
    res = runner.invoke(app, ["show", str(small_dir), "--out", str(folder)])
    assert res.exit_code == 1
    assert "cannot write it" in res.output and "Traceback" not in res.output


def test_the_output_folder_is_made(small_dir, tmp_path) -> None:
    out = tmp_path / "new" / "deeper" / "view.html"
    res = runner.invoke(app, ["show", str(small_dir), "--out", str(out)])
    assert res.exit_code == 0, res.output
    assert out.read_text(encoding="utf-8").lstrip().lower().startswith("<!doctype html")


def test_a_run_folder_with_its_viewer_is_still_a_run_folder(small, tmp_path) -> None:
    from uavcharge.io import RunFolder

    out = tmp_path / "r"
    args = ["run", "-p", "tiny", "--set", "timing.horizon_s=240", "--out", str(out)]
    assert runner.invoke(app, args).exit_code == 0
    assert runner.invoke(app, ["show", str(out)]).exit_code == 0
    assert sorted(p.name for p in out.iterdir()) == sorted([*RUN_FILES, "view.html"])
    res = runner.invoke(app, [*args, "--force"])  # replaced whole, viewer included
    assert res.exit_code == 0, res.output
    assert sorted(p.name for p in out.iterdir()) == sorted(RUN_FILES)
    with RunFolder(tmp_path / "other") as folder, pytest.raises(ValueError, match=r"notes\.txt"):
        folder.write(small, {"notes.txt": lambda fh: fh.write(b"x")})
    assert not (tmp_path / "other").exists()
