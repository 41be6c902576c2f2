"""The follow loop's motion and perception built from a job's config: one way for ``touchlab follow``,
the Gymnasium env and scripts alike."""
from __future__ import annotations

import inspect

from hydra.utils import get_object
from omegaconf import DictConfig

from touchlab.contour import Contour
from touchlab.errors import TouchlabError
from touchlab.motion.base import Motion
from touchlab.object.surface import SurfaceObject
from touchlab.perception.base import Perception, PosePerception
from touchlab.plugins import build, build_kind

MM = 1e-3


def build_perception(cfg: DictConfig, contour: Contour) -> Perception:
    """The ``perception`` plugin; it is handed the exact ``contour`` (an oracle's truth)."""
    return build_kind("perception", cfg.perception, contour=contour)


def build_motion(cfg: DictConfig) -> Motion:
    """The ``motion`` plugin, its contact ``depth_offset_mm`` deeper (the paper's Δ)."""
    return build_kind("motion", cfg.motion).deeper(float(cfg.depth_offset_mm) * MM)


def build_pose_perception(cfg: DictConfig, surface: SurfaceObject) -> PosePerception:
    """The ``perception`` plugin of a 3-D follow, a :class:`PosePerception`; it is handed the followed
    object as ``surface`` (an oracle's truth)."""
    try:
        target = get_object(str(cfg.perception["_target_"]))
    except Exception:  # noqa: BLE001 - an unimportable target is reported by build
        target = None
    cls = target.__self__ if inspect.ismethod(target) else target  # a classmethod factory: its class
    if isinstance(cls, type) and not issubclass(cls, PosePerception):
        raise TouchlabError(f"perception={cfg.perception.get('name', '?')} reads a planar edge (r, θ); following "
                            f"3-D object={surface.name} needs a pose perception: perception=pose_oracle or a pose model's")
    return build(cfg.perception, PosePerception, kind="perception", surface=surface)
