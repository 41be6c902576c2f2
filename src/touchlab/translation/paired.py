"""Paired real and simulated tactile images for training a translator: tap i of the sim dataset was
rendered at the labelled pose of tap i of the real one.

:func:`read_pairs` reads one frame of the first ``max_taps`` taps of both files and checks they pair up
(the same number of taps, and every label column the two share agreeing within ``LABEL_TOLERANCE``);
:class:`PairedImages` is the torch view, shifting each pair's two images by the same random amount.
"""
from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from touchlab.dataset import TactileDataset, open_dataset
from touchlab.errors import TouchlabError
from touchlab.training import random_shift

LABEL_TOLERANCE = 1e-6
PAIRING_HINT = "the sim dataset must be rendered at the real taps' labelled poses, in the same order"


@dataclass(frozen=True)
class Pairs:
    """One frame of each of the first taps of a real and a sim dataset, uint8 ``[taps, H, W]`` each."""

    real: np.ndarray
    sim: np.ndarray
    real_path: Path
    sim_path: Path
    frame: int
    checked_columns: tuple[str, ...]  # the label columns found to agree

    def __len__(self) -> int:
        return len(self.real)


def read_pairs(real_path: str | Path, sim_path: str | Path, max_taps: int | None = 200, frame: int = 0) -> Pairs:
    """The first ``max_taps`` taps (all if None) of the two datasets at frame ``frame``, checked to pair up."""
    real_path, sim_path = Path(real_path), Path(sim_path)
    with open_dataset(real_path) as real, open_dataset(sim_path) as sim:
        if len(real) != len(sim):
            raise TouchlabError(f"real={real_path} has {len(real)} taps but sim={sim_path} has {len(sim)}; "
                                f"{PAIRING_HINT} (one sim tap per real tap)")
        n = len(real) if max_taps is None else int(max_taps)
        if n > len(real):
            raise TouchlabError(f"max_taps={n} but real={real_path} and sim={sim_path} hold {len(real)} taps; "
                                f"pass max_taps={len(real)} or fewer")
        for key, data in (("real", real), ("sim", sim)):
            _check_images(key, data, frame)
        if real.image_shape != sim.image_shape:
            raise TouchlabError(f"real={real_path} has {real.image_shape[0]}x{real.image_shape[1]} images but "
                                f"sim={sim_path} has {sim.image_shape[0]}x{sim.image_shape[1]}; render the sim "
                                "dataset at the real sensor's image_size")
        checked = check_labels_pair(real, sim)
        return Pairs(real.images[:n, frame], sim.images[:n, frame], real_path, sim_path, frame, checked)


def _check_images(key: str, data: TactileDataset, frame: int) -> None:
    if data.channels != 1:
        raise TouchlabError(f"{key}={data.path} holds {data.channels}-channel images; a translator maps grey images")
    if not 0 <= frame < data.frames:
        raise TouchlabError(f"frame={frame} but {key}={data.path} keeps {data.frames} frame(s) per tap; "
                            f"pass frame=0..{data.frames - 1}")


def check_labels_pair(real: TactileDataset, sim: TactileDataset) -> tuple[str, ...]:
    """The numeric label columns of ``real`` that ``sim`` also has (by name or pose alias), each checked to agree
    tap by tap within ``LABEL_TOLERANCE``; the first tap that does not is one error naming it."""
    checked = []
    for name, values in sorted(real.labels.items()):
        if values.dtype.kind not in "fiub":
            continue
        try:
            other = sim.column(name)
        except TouchlabError:
            continue
        if other.dtype.kind not in "fiub":
            continue
        a, b = values.astype(np.float64), other.astype(np.float64)
        differ = ~((np.abs(a - b) <= LABEL_TOLERANCE) | (np.isnan(a) & np.isnan(b)))
        if differ.any():
            tap = int(np.argmax(differ))
            raise TouchlabError(f"tap {tap} is not a pair: its {name} is {a[tap]:.6g} in real={real.path} but "
                                f"{b[tap]:.6g} in sim={sim.path}; {PAIRING_HINT}")
        checked.append(name)
    return tuple(checked)


class PairedImages(torch.utils.data.Dataset):
    """Pairs ``taps`` of :class:`Pairs` as ``(real, sim)`` float ``[1, H, W]`` in 0..1; with ``max_shift`` > 0 both
    images of a pair are shifted by the same random (dy, dx) in ±``max_shift`` pixels (edges repeated)."""

    def __init__(self, pairs: Pairs, taps: Sequence[int] | None = None, max_shift: int = 0) -> None:
        taps = np.arange(len(pairs)) if taps is None else np.asarray(taps, dtype=np.int64)
        if taps.size == 0:
            raise TouchlabError("no pairs chosen to train or validate a translator on; choose at least one")
        both = np.stack([pairs.real[taps], pairs.sim[taps]], axis=1)
        self.images = torch.from_numpy(np.ascontiguousarray(both))  # [taps, 2, H, W] uint8
        self.max_shift = int(max_shift)

    def __len__(self) -> int:
        return len(self.images)

    def __getitem__(self, i: int) -> tuple[torch.Tensor, torch.Tensor]:
        pair = self.images[i].float().div_(255.0)
        if self.max_shift > 0:
            pair = random_shift(pair[None], self.max_shift)[0]
        return pair[:1], pair[1:]
