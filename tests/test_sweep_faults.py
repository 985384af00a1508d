"""Faults of a sweep (issue #10, items 4-6): kills, damaged stores, two writers, orphaned workers.

Truths: the store of an uninterrupted run (every run is deterministic), the exit status and
stderr of the command line, the lock as the OS reports it, and the process table (/proc).
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest
import xarray as xr

from huygens_sync.sweep import run_sweep, sweep_from_dict
from huygens_sync.sweep import store as sweep_store
from huygens_sync.system.params import InvalidSystemError
from test_cli import assert_one_line_error, run
from test_sweep_runner import SPEC, assert_same_store




@pytest.fixture(scope="module")
def spec():
    return sweep_from_dict(SPEC)


@pytest.fixture(scope="module")
def reference(spec, tmp_path_factory):
    path = tmp_path_factory.mktemp("reference") / "sweep.zarr"
    return run_sweep(spec, path, workers=1, batch_size=2).load()


@pytest.fixture
def finished(spec, tmp_path):
    """A finished store of three batches (one row of support.mass each)."""
    path = tmp_path / "s.zarr"
    run_sweep(spec, path, workers=1, batch_size=2)
    return path


def cli(*args: str, **options) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "huygens_sync.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, **options)


def write_spec(folder: Path, text: str, name: str = "spec.toml") -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


# ---- item 4: a damaged store is detected ---------------------------------------------------

CHUNK_OF_BATCH_2 = {"state": "c/1/0/0", "verdict": "c/1/0", "phase_difference_deg": "c/1/0/0/0"}


def damage(store: Path, variable: str, how: str) -> None:
    chunk = store / variable / CHUNK_OF_BATCH_2[variable]
    if how == "deleted":
        chunk.unlink()
    elif how == "truncated":
        chunk.write_bytes(chunk.read_bytes()[:-3])
    elif how == "garbage":
        chunk.write_bytes(b"garbage")
    else:   # a valid chunk of other values: batch 3's
        other = (store / variable / CHUNK_OF_BATCH_2[variable].replace("c/1", "c/2", 1)).read_bytes()
        assert other != chunk.read_bytes()
        chunk.write_bytes(other)


DAMAGES = [(v, how) for v in CHUNK_OF_BATCH_2 for how in ("deleted", "truncated", "garbage")] + [
    ("phase_difference_deg", "another batch's chunk")]


@pytest.mark.parametrize("variable, how", DAMAGES)
def test_a_damaged_chunk_is_recomputed_on_resume(spec, reference, finished, variable, how):
    damage(finished, variable, how)
    calls = []
    resumed = run_sweep(spec, finished, workers=1, progress=lambda done, total: calls.append(done))
    assert calls == [6]         # the one damaged batch of two points, computed again
    assert_same_store(reference, resumed.load())


def test_a_lost_checksum_is_recomputed_on_resume(spec, reference, finished):
    (finished / "checksum" / "c" / "1").unlink()
    calls = []
    assert_same_store(reference, run_sweep(spec, finished, workers=1, progress=lambda *a: calls.append(a)).load())
    assert calls == [(6, 6)]


@pytest.mark.parametrize("variable, how", [("state", "deleted"), ("verdict", "garbage"),
                                           ("phase_difference_deg", "another batch's chunk")])
def test_reading_a_damaged_store_names_the_batch(monkeypatch, capsys, finished, variable, how):
    damage(finished, variable, how)
    out = finished.parent / "map.png"
    assert_one_line_error(*run(monkeypatch, capsys, "plot", "sweep", "--input", str(finished), "--out", str(out)),
                          "--input", "batch 2 of 3", "support.mass[1:2]")
    assert not out.exists()
    with pytest.raises(InvalidSystemError, match="batch 2 of 3") as caught:
        sweep_store.load_store(finished)
    assert caught.value.path == "store"


def test_the_checked_reader_reads_what_xarray_reads(finished, spec, tmp_path):
    xr.testing.assert_identical(sweep_store.load_store(finished), xr.open_zarr(finished, chunks=None).load())
    # an interrupted store: the batches not done are read as they are (not computed yet)
    partial = tmp_path / "partial.zarr"
    run_sweep(spec, partial, workers=1, batch_size=2)
    (partial / "done" / "c" / "2" / "0").unlink()
    assert sweep_store.load_store(partial)["done"].values.sum() == 4


@pytest.mark.parametrize("metadata", ["zarr.json", "state/zarr.json"])
def test_a_corrupted_zarr_json_is_a_clear_error(monkeypatch, capsys, spec, finished, metadata):
    (finished / metadata).write_text('{"zarr_format": 3, "node_type": ', encoding="utf-8")
    out = finished.parent / "map.png"
    assert_one_line_error(*run(monkeypatch, capsys, "plot", "sweep", "--input", str(finished), "--out", str(out)),
                          "--input", metadata, "damaged")
    with pytest.raises(InvalidSystemError, match="damaged") as caught:
        run_sweep(spec, finished, workers=1)
    assert caught.value.path == "store" and metadata in caught.value.rule


# ---- item 5: one writer per store ----------------------------------------------------------

FIRST_WRITER = """
import pathlib, sys, time
from huygens_sync.sweep import load_sweep, runner

def stalled_batch(*args):
    pathlib.Path(sys.argv[3]).touch()       # the store is open: its lock is held
    time.sleep(120)

runner.run_batch = stalled_batch
runner.run_sweep(load_sweep(sys.argv[1]), sys.argv[2], workers=1)
"""


def test_a_second_writer_is_refused_whatever_its_spec_and_a_killed_writer_leaves_no_lock(tmp_path):
    small = "preset = 'table1-sluggish'\nperiods = 40\n[[axis]]\nparameter = 'support.mass'\nvalues = [40.0, 80.0]\n"
    same = write_spec(tmp_path, small, "first.toml")
    other = write_spec(tmp_path, small.replace("periods = 40", "periods = 50"), "second.toml")
    store, started = tmp_path / "s.zarr", tmp_path / "started"
    first = subprocess.Popen([sys.executable, "-c", FIRST_WRITER, str(same), str(store), str(started)])
    try:
        deadline = time.monotonic() + 60
        while not started.exists() and first.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert started.exists(), "the first writer did not start"
        refused = [cli("sweep", str(spec_file), "--out", str(store), "-w", "1", "-q") for spec_file in (same, other)]
        for second in refused:
            out, err = second.communicate(timeout=60)
            assert_one_line_error(second.returncode, out, err, "--out", "another sweep", f"process {first.pid}")
    finally:
        first.kill()
        first.wait()
    # its lock died with it: a new writer goes ahead at once
    after = cli("sweep", str(other), "--out", str(store), "-w", "1", "-q")
    out, err = after.communicate(timeout=60)
    assert after.returncode == 0 and err == "" and "2 of 2 points done" in out, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["first.toml", "s.zarr", "second.toml", "started"]
