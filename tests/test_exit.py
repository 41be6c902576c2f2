"""Jobs leave their objects frozen for a fast interpreter exit, and a later job in the process unfreezes them."""
from __future__ import annotations

import gc

import pytest

from touchlab.cli import main
from touchlab.jobs import follow


def test_each_job_starts_unfrozen_and_ends_frozen(outputs, monkeypatch: pytest.MonkeyPatch) -> None:
    frozen_during_job = []
    monkeypatch.setattr(follow, "run", lambda cfg: frozen_during_job.append(gc.get_freeze_count()))
    try:
        gc.freeze()  # as a worker process is after its previous job
        for _ in range(2):
            assert main(["follow", "perception=oracle", "tracking.enabled=false"]) == 0
            assert gc.get_freeze_count() > 0  # exit skips the collection of everything alive
        assert frozen_during_job == [0, 0]  # nothing stays uncollectable while a job runs
    finally:
        gc.unfreeze()
