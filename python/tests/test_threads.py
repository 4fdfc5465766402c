"""The GIL is released while C++ runs (two extractions in two Python threads overlap),
progress is reported on the calling thread, and a callback returning False, a callback
raising, or Ctrl-C stops the work."""

import os
import signal
import sys
import threading
import time

import numpy as np
import pytest

import edgegroups as eg
from conftest import sphere_volume


@pytest.fixture(scope="module")
def big_volume():
    # Large enough that one single-threaded extraction reports progress several times.
    return sphere_volume((160, 160, 160))


@pytest.fixture
def no_gil_switching():
    """A switch interval far longer than the test: a thread holding the GIL in C++ would
    keep it until it finished, so overlapping work proves the GIL was released."""
    interval = sys.getswitchinterval()
    sys.setswitchinterval(100.0)
    yield
    sys.setswitchinterval(interval)


def test_two_extractions_in_two_threads_overlap(big_volume, no_gil_switching):
    events = []  # (thread, fraction) in the order the callbacks ran
    start = threading.Barrier(2)
    results = {}

    def work(name):
        start.wait()
        results[name] = eg.extract(big_volume, 60.0, threads=1,
                                   progress=lambda f: events.append((name, f)) or True)

    threads = [threading.Thread(target=work, args=(name,)) for name in "ab"]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert set(results) == {"a", "b"}
    np.testing.assert_array_equal(results["a"].faces, results["b"].faces)
    order = [name for name, _ in events]
    last = {name: len(order) - 1 - order[::-1].index(name) for name in "ab"}
    first = {name: order.index(name) for name in "ab"}
    # Each started before the other finished: both were inside extract at once.
    assert first["a"] < last["b"] and first["b"] < last["a"], order
    assert [f for name, f in events if name == "a"][-1] == 1.0


def test_progress_runs_on_the_calling_thread_and_rises_to_one(big_volume):
    fractions, threads = [], set()

    def progress(f):
        fractions.append(f)
        threads.add(threading.get_ident())

    eg.extract(big_volume, 60.0, threads=2, progress=progress)  # None continues
    assert threads == {threading.get_ident()}
    assert len(fractions) >= 2 and fractions[-1] == 1.0
    assert all(0.0 <= a <= b <= 1.0 for a, b in zip(fractions, fractions[1:]))


def test_returning_false_cancels(big_volume):
    calls = []

    def progress(f):
        calls.append(f)
        return False

    with pytest.raises(eg.Cancelled, match="extraction cancelled"):
        eg.extract(big_volume, 60.0, threads=1, progress=progress)
    assert 1 <= len(calls) <= 2 and calls[-1] < 1.0  # stopped at once


def test_an_exception_in_the_callback_propagates(big_volume):
    class Stop(Exception):
        pass

    def progress(f):
        raise Stop("from the callback")

    with pytest.raises(Stop, match="from the callback"):
        eg.extract(big_volume, 60.0, progress=progress)


def send_ctrl_c_when(condition):
    """A thread that sends SIGINT to this process once condition() holds (polled)."""
    def run():
        while not condition():
            time.sleep(0.001)
        os.kill(os.getpid(), signal.SIGINT)
    sender = threading.Thread(target=run)
    sender.start()
    return sender


@pytest.fixture(scope="module")
def huge_raw(tmp_path_factory):
    """A 256^3 float32 raw file holding a periodic surface (Schwarz P: sin x + sin y + sin z
    = 0.1, about 40 cells a period) whose single-threaded extraction reports progress
    many times (every 50 ms): a Ctrl-C sent after the first report is seen long before
    the last. Only the extraction itself reports progress, so Ctrl-C is checked there."""
    z, y, x = (np.sin(a * (2 * np.pi / 40)) for a in np.ogrid[:256, :256, :256])
    path = tmp_path_factory.mktemp("huge") / "schwarz_256x256x256_float32.raw"
    (x + y + z).astype(np.float32).tofile(path)
    return path


def test_ctrl_c_cancels_an_extraction(tmp_path, huge_raw):
    # The callback is a builtin (list.append): calling it runs no Python bytecode, so the
    # interpreter itself never looks at the pending signal while C++ runs. Only the
    # module's own check can stop the work, and then the output is never written.
    assert threading.current_thread() is threading.main_thread()
    fractions = []
    sender = send_ctrl_c_when(lambda: len(fractions) > 0)
    with pytest.raises(KeyboardInterrupt):
        eg.extract_file(huge_raw, tmp_path / "out.ply", 0.1, threads=1, progress=fractions.append)
    sender.join()
    assert 1.0 not in fractions and not (tmp_path / "out.ply").exists()


def test_ctrl_c_without_a_callback(tmp_path, huge_raw):
    # Ctrl-C while the main thread is inside extract_file (no callback): the work stops,
    # so the output, written only after the extraction, never appears.
    main = threading.main_thread().ident
    inside = lambda: sys._current_frames()[main].f_code is eg.extract_file.__code__
    sender = send_ctrl_c_when(inside)
    with pytest.raises(KeyboardInterrupt):
        eg.extract_file(huge_raw, tmp_path / "out.ply", 0.1, threads=1)
    sender.join()
    assert not (tmp_path / "out.ply").exists()


def test_cancelled_extract_file_writes_nothing(tmp_path):
    volume = sphere_volume((64, 64, 64)).astype(np.float32)
    raw = tmp_path / "v_64x64x64_float32.raw"
    volume.tofile(raw)
    with pytest.raises(eg.Cancelled):
        eg.extract_file(raw, tmp_path / "out.ply", 20.0, brick=16, progress=lambda f: False)
    assert sorted(p.name for p in tmp_path.iterdir()) == [raw.name]


def test_the_callback_must_be_callable():
    with pytest.raises(TypeError, match="progress must be a callable"):
        eg.extract(sphere_volume((8, 8, 8)), 3.0, progress=42)
