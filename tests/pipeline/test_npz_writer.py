"""The parallel ``.npz`` writer of ``maps.npz`` (:mod:`swarmtopo._zip`) against numpy and zipfile."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest

import swarmtopo._zip as zipmod
from swarmtopo._zip import write_npz
from swarmtopo.outputs import savez


def _arrays():
    rng = np.random.default_rng(3)
    return {
        "p_free": rng.random((300, 200)),  # incompressible doubles
        "obstacles": np.repeat(np.arange(6, dtype=np.int32), 10_000).reshape(200, 300),  # long runs
        "agvd": rng.random((17, 23)) < 0.2,
        "empty": np.zeros((4, 0)),
        "scalar": np.array(2.5),
        "fortran": np.asfortranarray(rng.random((31, 7))),
        "big_endian": np.arange(50, dtype=">i4"),
        "half": rng.random(1001).astype(np.float16),
    }


def _write(arrays, **kw):
    buf = io.BytesIO()
    write_npz(buf, arrays, **kw)
    return buf.getvalue()


@pytest.mark.parametrize("piece", [zipmod.PIECE, 4096, 1000])  # many pieces per member, some not word-aligned
def test_numpy_reads_back_every_array(monkeypatch, piece):
    monkeypatch.setattr(zipmod, "PIECE", piece)
    arrays = _arrays()
    data = _write(arrays, level=1)
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        assert zf.testzip() is None  # every member's CRC-32 matches its inflated bytes
        assert zf.namelist() == [f"{k}.npy" for k in arrays]
        assert all(i.compress_type == zipfile.ZIP_DEFLATED for i in zf.infolist())
    with np.load(io.BytesIO(data)) as got:
        assert list(got.files) == list(arrays)
        for k, want in arrays.items():
            assert got[k].dtype == want.dtype and got[k].shape == want.shape, k
            np.testing.assert_array_equal(got[k], want)


def test_members_inflate_to_numpys_own_npy_bytes(monkeypatch):
    monkeypatch.setattr(zipmod, "PIECE", 777)
    arrays = _arrays()
    ref = io.BytesIO()
    np.savez(ref, **arrays)  # numpy's stored (uncompressed) archive: the reference member bytes
    with zipfile.ZipFile(io.BytesIO(_write(arrays, level=6))) as ours, zipfile.ZipFile(ref) as theirs:
        for name in theirs.namelist():
            if name != "fortran.npy":  # numpy keeps Fortran order; ours is written in C order (same values)
                assert ours.read(name) == theirs.read(name), name
        assert b"'fortran_order': False" in ours.read("fortran.npy")[:128]


def test_bytes_do_not_depend_on_threads_and_repeat():
    arrays = _arrays()
    one = _write(arrays, level=1, threads=1)
    assert one == _write(arrays, level=1, threads=2) == _write(arrays, level=1)


def test_levels_trade_size_for_time():
    arrays = {"x": np.tile(np.arange(1000.0), 200)}
    assert len(_write(arrays, level=9)) < len(_write(arrays, level=0))


def test_archives_needing_zip64_go_to_zipfile(monkeypatch):
    monkeypatch.setattr(zipmod, "ZIP32_LIMIT", 10_000)  # as if these arrays were over 4 GiB
    arrays = _arrays()
    data = _write(arrays, level=1)
    with zipfile.ZipFile(io.BytesIO(data)) as zf:
        assert zf.testzip() is None
    with np.load(io.BytesIO(data)) as got:
        for k, want in arrays.items():
            np.testing.assert_array_equal(got[k], want)


def test_object_arrays_are_refused():
    with pytest.raises(ValueError, match="plain numbers"):
        _write({"o": np.array([{}], dtype=object)}, level=1)


def test_savez_is_the_parallel_writer():
    arrays = _arrays()
    buf = io.BytesIO()
    savez(buf, arrays)
    assert buf.getvalue() == _write(arrays, level=1)
