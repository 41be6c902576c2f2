"""A sensor that plays back a recorded dataset's frames in order: tap by tap, frame by frame."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from touchlab.dataset import open_dataset
from touchlab.errors import TouchlabError
from touchlab.sensor.base import SensorBackend


class ReplaySensor(SensorBackend):
    """Frames of a touchlab dataset file; ``frame_index`` keeps one frame per tap; ``loop`` restarts at the end."""

    def __init__(
        self,
        path: str | Path,
        frame_index: int | None = None,
        loop: bool = False,
        name: str = "replay",
    ) -> None:
        self.name = name
        self.loop = bool(loop)
        self._data = open_dataset(path)
        frames = self._data.frames
        if frame_index is not None and not -frames <= int(frame_index) < frames:
            self._data.close()
            raise TouchlabError(f"sensor=replay: frame_index={frame_index} is outside 0..{frames - 1} for {path}")
        self._frames = [int(frame_index) % frames] if frame_index is not None else list(range(frames))
        self._position = 0
        self._cached_tap: tuple[int, np.ndarray] | None = None

    @property
    def image_shape(self) -> tuple[int, int]:
        return self._data.image_shape

    @property
    def channels(self) -> int:
        return self._data.channels

    def __len__(self) -> int:
        """Frames in one pass through the recording."""
        return len(self._data) * len(self._frames)

    def read(self) -> np.ndarray:
        """The next recorded frame (uint8); past the last one, restart if ``loop`` else raise TouchlabError."""
        if self._position >= len(self):
            if not self.loop:
                raise TouchlabError(
                    f"sensor=replay reached the end of {self._data.path} after {len(self)} frames; "
                    "set loop=true to start again, or record more taps"
                )
            self._position = 0
        tap, frame = divmod(self._position, len(self._frames))
        if self._cached_tap is None or self._cached_tap[0] != tap:
            self._cached_tap = (tap, self._data.images[tap])
        self._position += 1
        return self._cached_tap[1][self._frames[frame]].copy()

    def reset(self, seed: int | None = None) -> None:
        """Playback position is kept: a reset between taps does not rewind the recording."""

    def rewind(self) -> None:
        """Play again from the first frame."""
        self._position = 0

    def close(self) -> None:
        self._data.close()
