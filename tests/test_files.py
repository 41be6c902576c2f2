"""Atomic output files and exclusive locks (touchlab/files.py), on the real file system."""
import multiprocessing
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402

from touchlab.errors import TouchlabError  # noqa: E402
from touchlab.files import ExclusiveLock, atomic_open, atomic_write_text, local_file, save_figure  # noqa: E402
from touchlab.jobs.train import checkpoint_lock  # noqa: E402


def test_a_failed_write_keeps_the_previous_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "steps.csv"
    atomic_write_text(target, "step\n0\n1\n")
    with pytest.raises(RuntimeError, match="killed"):
        with atomic_open(target, "w") as fh:
            fh.write("step\n0\n")
            raise RuntimeError("killed half way")
    assert target.read_text() == "step\n0\n1\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["steps.csv"]


def test_a_completed_write_replaces_the_file(tmp_path):
    target = tmp_path / "sub" / "summary.md"
    atomic_write_text(target, "old")
    with atomic_open(target, "w") as fh:
        fh.write("new")
    assert target.read_text() == "new" and sorted(p.name for p in target.parent.iterdir()) == ["summary.md"]


def test_save_figure_writes_the_format_of_the_suffix(tmp_path):
    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    png, pdf = save_figure(fig, tmp_path / "a.png"), save_figure(fig, tmp_path / "a.pdf")
    plt.close(fig)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and pdf.read_bytes()[:5] == b"%PDF-"


def _hold(path, ready, done):
    with ExclusiveLock(path, "busy"):
        ready.set()
        done.wait(10)


def test_a_lock_refuses_a_second_taker_until_the_holder_exits(tmp_path):
    lock_path = tmp_path / ".lock"
    ctx = multiprocessing.get_context("fork")
    ready, done = ctx.Event(), ctx.Event()
    holder = ctx.Process(target=_hold, args=(lock_path, ready, done))
    holder.start()
    assert ready.wait(10)
    with pytest.raises(TouchlabError, match="^busy$"):
        ExclusiveLock(lock_path, "busy").acquire()
    os.kill(holder.pid, 9)  # however the holder dies, the kernel drops its lock
    holder.join(10)
    with ExclusiveLock(lock_path, "busy"):
        pass


def test_two_trainings_on_one_checkpoint_folder_are_refused(tmp_path):
    with checkpoint_lock(tmp_path / "ckpt"):
        with pytest.raises(TouchlabError, match=r"checkpoint_dir=.*ckpt is in use by another training"):
            checkpoint_lock(tmp_path / "ckpt").acquire()
    checkpoint_lock(tmp_path / "ckpt").acquire().release()


def test_local_file_gives_the_path_or_names_the_key_and_the_fix(tmp_path):
    there = tmp_path / "model.pt"
    there.write_bytes(b"x")
    assert local_file(str(there), "model_path", "give one") == there
    with pytest.raises(TouchlabError, match=r"^model_path=.*missing\.pt does not exist; give one$"):
        local_file(str(tmp_path / "missing.pt"), "model_path", "give one")
    with pytest.raises(TouchlabError, match=r"^policy\.model_path=models:/x does not exist; give one$"):
        local_file("models:/x", "policy.model_path", "give one", ("runs:/", "mlflow-artifacts:/"))
