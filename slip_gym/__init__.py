"""slip_gym: SLIP return-map and humanoid running environments for foot-placement agents.

Importing the package registers the Gymnasium environments in the ``slip_gym``
namespace::

    import gymnasium as gym
    env = gym.make("slip_gym:slip_gym/SlipReturnMap-v0")
"""

import copy
import dataclasses
from typing import Any

from gymnasium.envs.registration import EnvSpec, WrapperSpec, register, registry

from slip_gym.slip import (
    SlipParams,
    Status,
    StrideTrajectory,
    StrideTrajectory3D,
    return_map,
    return_map_3d,
    stride_trajectory,
    stride_trajectory_3d,
)

__version__ = "0.1.0"

__all__ = [
    "HorizonSpec",
    "SlipParams",
    "Status",
    "StrideTrajectory",
    "StrideTrajectory3D",
    "__version__",
    "return_map",
    "return_map_3d",
    "stride_trajectory",
    "stride_trajectory_3d",
]

@dataclasses.dataclass
class HorizonSpec(EnvSpec):
    """The registration of an env with both :class:`EpisodeHorizon` (an additional
    wrapper, so that ``gym.make(id, max_episode_steps=H)`` counts the failure penalty
    against ``H``) and a ``vector_entry_point``, beside which ``gymnasium.make_vec``
    refuses additional wrappers. ``make_vec`` works on a deep copy of the spec, so a
    deep copy leaves ``EpisodeHorizon`` out (a plain :class:`EnvSpec`): the vector env
    counts against its own ``max_episode_steps``, and the sync and async envs of
    ``make_vec`` against the registered limit unless ``wrappers=[EpisodeHorizon]`` is
    given. ``gym.make`` takes the registered spec itself and applies it."""

    def __deepcopy__(self, memo: dict[int, Any]) -> EnvSpec:
        fields = {f.name: copy.deepcopy(getattr(self, f.name), memo)
                  for f in dataclasses.fields(EnvSpec) if f.init}
        fields["additional_wrappers"] = tuple(
            w for w in fields["additional_wrappers"] if w.name != "EpisodeHorizon")
        return EnvSpec(**fields)


#: Applied by gym.make after its TimeLimit: tells the env the episode limit in force,
#: which its failure penalty counts against (slip_gym.envs.stride_task).
EPISODE_HORIZON = WrapperSpec("EpisodeHorizon", "slip_gym.envs.stride_task:EpisodeHorizon", {})

if "slip_gym/SlipReturnMap-v0" not in registry:
    # EpisodeHorizon for gym.make beside a vector_entry_point for gymnasium.make_vec,
    # which refuses additional wrappers: a HorizonSpec leaves it out of make_vec's copy
    register(
        id="slip_gym/SlipReturnMap-v0",
        entry_point="slip_gym.envs.slip_return_map_v0:SlipReturnMapEnv",
        vector_entry_point="slip_gym.envs.slip_return_map_v0_vector:SlipReturnMapVectorEnv",
        max_episode_steps=200,
        # -success_tolerance * max_episode_steps = -0.02 * 200 (see _ENVS)
        reward_threshold=-4.0,
        additional_wrappers=(EPISODE_HORIZON,),
    )
    registry["slip_gym/SlipReturnMap-v0"] = HorizonSpec(**{
        f.name: getattr(registry["slip_gym/SlipReturnMap-v0"], f.name)
        for f in dataclasses.fields(EnvSpec) if f.init})
#: the other envs: id -> (entry point, max_episode_steps, reward_threshold). Every
#: reward_threshold is -success_tolerance * max_episode_steps, the return of an episode
#: of the registered length whose every stride ends at the success tolerance
#: (slip_gym.envs.stride_task.score_stride): an episode that ends with info["is_success"]
#: returns at least that much. The template envs' tolerance is 0.02 (2 %) over 200
#: strides, the humanoid's 0.05 (5 %) over 60.
_ENVS = {
    "slip_gym/SlipReturnMapEnergy-v0": (
        "slip_gym.envs.slip_return_map_energy_v0:SlipReturnMapEnergyEnv", 200, -4.0),
    "slip_gym/SlipReturnMap3D-v0": (
        "slip_gym.envs.slip_return_map_3d_v0:SlipReturnMap3DEnv", 200, -4.0),
    "slip_gym/HumanoidRun-v0": ("slip_gym.envs.humanoid_run:HumanoidRunEnv", 60, -3.0),
    "slip_gym/HumanoidRun-v1": ("slip_gym.envs.humanoid_run:HumanoidRunEnv", 60, -3.0),
    "slip_gym/HumanoidRun-v2": ("slip_gym.envs.humanoid_run:HumanoidRunEnv", 60, -3.0),
    "slip_gym/HumanoidRun-v3": ("slip_gym.envs.humanoid_run:HumanoidRunEnv", 60, -3.0),
    "slip_gym/HumanoidSteer-v0": ("slip_gym.envs.humanoid_run:HumanoidRunEnv", 60, -3.0),
}
#: the humanoid ids are configurations of one env (slip_gym.envs.humanoid_run.VERSIONS)
_KWARGS = {f"slip_gym/HumanoidRun-{v}": {"version": v} for v in ("v0", "v1", "v2", "v3")}
_KWARGS["slip_gym/HumanoidSteer-v0"] = {"version": "steer-v0"}
for _id, (_entry, _steps, _threshold) in _ENVS.items():
    if _id not in registry:
        register(id=_id, entry_point=_entry, max_episode_steps=_steps,
                 reward_threshold=_threshold, additional_wrappers=(EPISODE_HORIZON,),
                 kwargs=_KWARGS.get(_id, {}))
