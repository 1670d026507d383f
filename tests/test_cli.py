"""The command-line entry points run and write what they promise."""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import re
import subprocess
import sys

import pytest

import ecs_loco.cli
from ecs_loco.__main__ import SUBCOMMANDS
from ecs_loco.bench import main as bench_main
from ecs_loco.cli import output_dir, output_file, plain
from ecs_loco.extras import MissingExtraError, missing_message, require

ROOT = pathlib.Path(__file__).resolve().parents[1]


def run(*args, cwd):
    # The checkout first on the path, so the commands test this tree whether or not it is installed.
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run([sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


@pytest.mark.slow
def test_the_headless_walk_prints_a_row_per_run_and_writes_json(tmp_path):
    out = tmp_path / "walk.json"
    r = run("-m", "ecs_loco", "--creature", "alien_crab", "--scenario", "flat", "--scenario", "wall",
            "--json", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    lines = [l for l in r.stdout.splitlines() if l.startswith("alien_crab")]
    assert len(lines) == 2
    data = json.loads(out.read_text())
    assert [row["scenario"] for row in data["results"]] == ["flat", "wall"]
    assert all(row["foot_skate_max_m"] == 0.0 for row in data["results"])


@pytest.mark.slow
def test_the_benchmark_writes_timings_per_size_and_system(tmp_path):
    out = tmp_path / "bench.json"
    r = run("-m", "ecs_loco.bench", "--sizes", "1", "3", "--ticks", "5", "--warmup", "1",
            "--metrics-spiders", "2", "--startup", "off", "--out", str(out), cwd=tmp_path)  # launches take minutes
    assert r.returncode == 0, r.stderr
    data = json.loads(out.read_text())
    assert [row["spiders"] for row in data["results"]] == [1, 3]
    for row in data["results"]:
        assert len(row["tick_ms"]) == 5
        assert set(row["systems_ms_median"]) >= {"ArcLimit", "Movement", "Anchoring", "Traversability", "Stepping", "Gait", "IK"}
        assert row["tick_ms_median"] > 0
    assert data["metrics"]["worst"]["foot_skate_max_m"] == 0.0


def test_the_benchmark_refuses_a_crowd_of_zero(tmp_path):
    r = run("-m", "ecs_loco.bench", "--sizes", "0", cwd=tmp_path)
    assert r.returncode != 0
    assert "--sizes must be >= 1" in r.stderr


# ---------------------------------------------------------------------- help, paths, extras

REST_MARKUP = re.compile(r"``|:[a-z]+:`")


def test_help_lists_the_sub_commands():
    r = run("-m", "ecs_loco", "--help", cwd=ROOT)
    assert r.returncode == 0, r.stderr
    listed = r.stdout.split("sub-commands:")[1]
    for name in SUBCOMMANDS:
        assert re.search(rf"^\s+{name}\s", listed, re.M), name


@pytest.mark.slow
@pytest.mark.parametrize("command", [("ecs_loco",), ("ecs_loco", "course"), ("ecs_loco", "bench"),
                                     ("ecs_loco.bench",), ("demo_game",)])
def test_help_text_shows_no_rest_markup(command):
    r = run("-m", *command, "--help", cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert "usage:" in r.stdout
    assert not REST_MARKUP.search(r.stdout), REST_MARKUP.search(r.stdout).group(0)


@pytest.mark.slow
@pytest.mark.parametrize("command", [("ecs_loco",), ("ecs_loco", "course")])
def test_a_json_path_in_a_missing_folder_is_refused_before_any_run(tmp_path, command):
    r = run("-m", *command, "--json", str(tmp_path / "missing" / "out.json"), cwd=tmp_path)
    assert r.returncode == 2
    assert "--json" in r.stderr and "does not exist" in r.stderr
    assert r.stdout == ""  # not even the table's header: nothing ran


def test_output_file_refuses_a_directory_a_missing_folder_and_an_unwritable_one(tmp_path, monkeypatch):
    assert output_file(str(tmp_path / "a.json")) == str(tmp_path / "a.json")
    with pytest.raises(argparse.ArgumentTypeError, match="is a directory"):
        output_file(str(tmp_path))
    with pytest.raises(argparse.ArgumentTypeError, match="does not exist"):
        output_file(str(tmp_path / "no" / "a.json"))
    with pytest.raises(argparse.ArgumentTypeError, match="empty"):
        output_file("")
    # os.access, not the mode bits: the test runs as root in CI, where every folder is writable.
    monkeypatch.setattr(ecs_loco.cli.os, "access", lambda path, mode: False)
    with pytest.raises(argparse.ArgumentTypeError, match="not writable"):
        output_file(str(tmp_path / "a.json"))


def test_output_dir_accepts_a_folder_to_be_made_under_a_writable_one_and_refuses_a_file(tmp_path):
    assert output_dir(str(tmp_path / "new" / "deeper")) == str(tmp_path / "new" / "deeper")
    (tmp_path / "f").write_text("x")
    with pytest.raises(argparse.ArgumentTypeError, match="is a file"):
        output_dir(str(tmp_path / "f" / "out"))


def test_plain_takes_literals_and_roles_out_of_help_text():
    assert plain("``python -m ecs_loco``: see :mod:`ecs_loco.course` and :class:`~ecs_loco.Simulation`") == (
        "python -m ecs_loco: see ecs_loco.course and ecs_loco.Simulation")


def test_a_missing_extra_is_named_with_its_install_command(monkeypatch):
    assert missing_message("plot", "plotting") is None  # the test extra installs it
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    message = missing_message("plot", "plotting")
    assert message.startswith("plotting needs the 'plot' extra (matplotlib not installed)")
    assert "pip install 'ecs-loco[plot]'" in message and "-e '.[plot]'" in message
    with pytest.raises(MissingExtraError, match="'plot' extra"):
        require("plot", "plotting")
    with pytest.raises(ValueError, match="extra must be one of"):
        missing_message("plots", "plotting")


def test_the_benchmark_without_matplotlib_names_the_plot_extra_before_it_starts(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(SystemExit) as e:
        bench_main(["--sizes", "1"])
    assert e.value.code == 2
    err = capsys.readouterr()
    assert "'plot' extra" in err.err and err.out == ""
