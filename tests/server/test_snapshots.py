"""The folder of a server's published maps: beside its database, one server at a time, cleared of
what a killed server left, removed on close."""

from __future__ import annotations

import subprocess
import sys

import pytest

from swarmtopo.errors import ParameterError
from swarmtopo.server._snapshots import LOCK_NAME, SnapshotFolder

pytest.importorskip("fastapi")


def test_the_maps_live_beside_the_database_and_go_on_close(tmp_path, domain, params):
    from swarmtopo.server import make_app

    db = tmp_path / "run.db"
    stale = tmp_path / "run.db.maps" / "v7"
    stale.mkdir(parents=True)
    (stale / "maps.npz").write_bytes(b"left by a server killed with -9")
    _, service = make_app(domain, db, params=params, worker="thread")
    try:
        folder = tmp_path / "run.db.maps"
        assert folder.is_dir() and (folder / LOCK_NAME).is_file()
        assert not stale.exists()  # the killed server's map is gone
    finally:
        service.close()
    assert not folder.exists()
    assert db.exists()  # the records stay


def test_a_second_server_on_the_same_database_is_refused(tmp_path, domain, params):
    from swarmtopo.server import make_app

    db = tmp_path / "run.db"
    _, first = make_app(domain, db, params=params, worker="thread")
    try:
        with pytest.raises(ParameterError, match=r"run\.db: expected a database no other server is using.*locked"):
            make_app(domain, db, params=params, worker="thread")
        # in another process too (flock locks the open file, so this is what a second `serve` sees)
        code = ("from swarmtopo.server._snapshots import SnapshotFolder\n"
                f"SnapshotFolder({str(tmp_path / 'run.db.maps')!r}, owner='x')\n")
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
        assert proc.returncode != 0 and "no other server is using" in proc.stderr
    finally:
        first.close()
    _, again = make_app(domain, db, params=params, worker="thread")  # free once the first one closed
    again.close()


def test_the_lock_goes_with_a_killed_process(tmp_path):
    """A process holding the folder dies without releasing it (SIGKILL): the next one takes it."""
    folder = tmp_path / "m"
    code = ("import os, signal\nfrom swarmtopo.server._snapshots import SnapshotFolder\n"
            f"f = SnapshotFolder({str(folder)!r}, owner='x')\n"
            "(f.path / 'v0').mkdir()\nos.kill(os.getpid(), signal.SIGKILL)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, timeout=60)
    assert proc.returncode == -9 and (folder / "v0").is_dir()
    f = SnapshotFolder(folder, owner="x")
    assert not (folder / "v0").exists()
    f.release()
    assert not folder.exists()


def test_an_unwritable_folder_is_a_parameter_error(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    with pytest.raises(ParameterError, match=r"file/maps: expected a folder the server can write its maps into"):
        SnapshotFolder(blocker / "maps", owner="db")
