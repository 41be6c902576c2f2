"""Hydra's basic sweeper that checks a batch by composing its first job's config only.

Before launching anything, Hydra's ``BasicSweeper`` composes every job's config in the launching
process to catch composition errors early: ~0.08 s per job here, so a 100-job sweep's workers
wait ~8 s, and a 4-job sweep ~0.25 s. touchlab's CLI has already checked every value of every sweep
override (keys, types and every group option) before Hydra starts, so composing the first job
still catches a config that does not compose at all, and the workers compose each job as before.
"""

from collections.abc import Sequence
from dataclasses import dataclass

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper, BasicSweeperConf
from hydra.core.config_store import ConfigStore


@dataclass
class TouchlabSweeperConf(BasicSweeperConf):
    _target_: str = "hydra_plugins.touchlab_sweeper.touchlab_sweeper.TouchlabSweeper"


class TouchlabSweeper(BasicSweeper):
    """``BasicSweeper`` (same sweep syntax, batches and results) with a first-job-only batch check."""

    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        super().validate_batch_is_legal(batch[:1])


ConfigStore.instance().store(group="hydra/sweeper", name="touchlab", node=TouchlabSweeperConf, provider="touchlab")
