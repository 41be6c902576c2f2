"""Gymnasium environments of touchlab's tasks; importing this package registers their ids.

* ``touchlab/EdgeFollow-v0``: follow an object's edge by tapping (``conf/env.yaml``, motion=tap)
* ``touchlab/EdgeFollowSlide-v0``: the same by sliding (motion=slide)
* ``touchlab/SurfaceFollow-v0``: follow a 3-D object's surface or 3-D edge (the follow job's config with a
  3-D experiment, ``+experiment=surface_dome`` by default; :mod:`touchlab.envs.surface_follow`)

``gymnasium.make_vec("touchlab/EdgeFollow-v0", num_envs=N)`` gives the batched-rendering vector env
(:class:`~touchlab.envs.edge_follow_vector.EdgeFollowVectorEnv`); ``vectorization_mode="sync"`` or
``"async"`` give Gymnasium's own vectors of single envs.

    import gymnasium, touchlab.envs
    env = gymnasium.make("touchlab/EdgeFollow-v0", overrides=["object=brick"], observe_pose=True)
"""
from __future__ import annotations

from gymnasium.envs.registration import register, registry

from touchlab.envs.edge_follow import EdgeFollowEnv, env_config, plan_in_sensor_frame

ENV_IDS = {"touchlab/EdgeFollow-v0": {}, "touchlab/EdgeFollowSlide-v0": {"motion": "slide"}}
VECTOR_ENTRY_POINTS = {"touchlab/EdgeFollow-v0": "touchlab.envs.edge_follow_vector:EdgeFollowVectorEnv"}

for _env_id, _kwargs in ENV_IDS.items():
    if _env_id not in registry:
        register(id=_env_id, entry_point="touchlab.envs.edge_follow:EdgeFollowEnv", kwargs=_kwargs,
                 vector_entry_point=VECTOR_ENTRY_POINTS.get(_env_id))
SURFACE_ENV_ID = "touchlab/SurfaceFollow-v0"
if SURFACE_ENV_ID not in registry:
    register(id=SURFACE_ENV_ID, entry_point="touchlab.envs.surface_follow:SurfaceFollowEnv")

__all__ = ["ENV_IDS", "SURFACE_ENV_ID", "EdgeFollowEnv", "env_config", "plan_in_sensor_frame"]
