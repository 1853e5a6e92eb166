"""run_formation.sh --record's options (issue 13): checked before any node starts, one line, exit 2."""

from __future__ import annotations

import pytest

from nmpc_formation.launch.args import check_outputs, parse_args
from nmpc_formation.launch.commands import recorder_command


@pytest.mark.parametrize(("argv", "says"), [
    (["--storage", "sqlite3"], "--storage: only with --record PATH"),
    (["--overwrite"], "--overwrite: only with --record PATH"),
    (["--compression", "zstd"], "--compression: only with --record PATH"),
    (["--record", "x", "--storage", "sqlite3", "--compression", "zstd"], "only with --storage mcap"),
])
def test_record_options_need_their_record(argv, says, capsys):
    with pytest.raises(SystemExit) as e:
        parse_args(argv)
    assert e.value.code == 2 and says in capsys.readouterr().err.splitlines()[-1]


def test_an_existing_path_is_refused_before_the_flight_unless_it_is_a_bag_and_overwrite(tmp_path):
    bag = tmp_path / "old"
    bag.mkdir()
    (bag / "old_0.mcap").write_bytes(b"x")
    assert "exists already; not overwriting it (give --overwrite" in check_outputs(parse_args(["--record", str(bag)]))
    assert check_outputs(parse_args(["--record", str(bag), "--overwrite"])) is None
    notes = tmp_path / "notes"
    notes.mkdir()
    (notes / "thesis.tex").write_text("precious")
    why = check_outputs(parse_args(["--record", str(notes), "--overwrite"]))
    assert why is not None and why.startswith(f"--record {notes}: exists and is not a bag")
    assert check_outputs(parse_args(["--record", str(tmp_path / "new" / "bag")])) is None


def test_the_recorder_gets_storage_compression_and_overwrite(tmp_path):
    argv = recorder_command(tmp_path / "b", "sqlite3", True)
    assert argv[argv.index("--ros-args"):] == ["--ros-args", "-p", f"path:={tmp_path / 'b'}", "-p", "storage:=sqlite3",
                                               "-p", "compression:=none", "-p", "overwrite:=true",
                                               "-p", "announce_ready:=true"]


def test_a_record_path_whose_folder_cannot_be_made_is_refused_before_any_node(tmp_path, capsys):
    """Issue 25: --record /proc/nope/bag passed the os.access check (root) and the recorder died after every node
    had started (exit 1)."""
    assert check_outputs(parse_args(["--record", "/proc/nope/bag"])) == (
        "--record /proc/nope/bag: cannot be created in /proc (No such file or directory): must be a path whose "
        "folder is writable")
    from nmpc_formation.launch import run

    logs = tmp_path / "logs"
    assert run.main(["--record", "/proc/nope/bag", "--log-dir", str(logs), "--domain-id", "0"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err == ["run_formation: --record /proc/nope/bag: cannot be created in /proc (No such file or directory): "
                   "must be a path whose folder is writable"]
    assert not logs.exists()  # refused before the run folder, so before any node
    assert not list(tmp_path.glob(".run_formation_probe_*"))
