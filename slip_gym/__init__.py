"""slip_gym: SLIP return-map and humanoid running environments for foot-placement agents.

Importing the package registers the Gymnasium environments in the ``slip_gym``
namespace::

    import gymnasium as gym
    env = gym.make("slip_gym:slip_gym/SlipReturnMap-v0")
"""

import dataclasses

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

#: Applied by gym.make after its TimeLimit: tells the env the episode limit in force,
#: which its failure penalty counts against (slip_gym.envs.stride_task).
EPISODE_HORIZON = WrapperSpec("EpisodeHorizon", "slip_gym.envs.stride_task:EpisodeHorizon", {})

if "slip_gym/SlipReturnMap-v0" not in registry:
    from slip_gym.envs.stride_task import HorizonSpec

    # EpisodeHorizon for gym.make beside a vector_entry_point for gymnasium.make_vec,
    # which refuses additional wrappers: a HorizonSpec leaves it out of make_vec's copy
    register(
        id="slip_gym/SlipReturnMap-v0",
        entry_point="slip_gym.envs.slip_return_map_v0:SlipReturnMapEnv",
        vector_entry_point="slip_gym.envs.slip_return_map_v0_vector:SlipReturnMapVectorEnv",
        max_episode_steps=200,
        # an episode return of -2: a mean tracking error of 1 % over 200 strides, no failure
        reward_threshold=-2.0,
        additional_wrappers=(EPISODE_HORIZON,),
    )
    registry["slip_gym/SlipReturnMap-v0"] = HorizonSpec(**{
        f.name: getattr(registry["slip_gym/SlipReturnMap-v0"], f.name)
        for f in dataclasses.fields(EnvSpec) if f.init})
if "slip_gym/SlipReturnMap3D-v0" not in registry:
    register(
        id="slip_gym/SlipReturnMap3D-v0",
        entry_point="slip_gym.envs.slip_return_map_3d_v0:SlipReturnMap3DEnv",
        max_episode_steps=200,
        # as the planar env: a mean velocity error of 1 % over 200 strides, no failure
        reward_threshold=-2.0,
        additional_wrappers=(EPISODE_HORIZON,),
    )
if "slip_gym/HumanoidRun-v0" not in registry:
    register(
        id="slip_gym/HumanoidRun-v0",
        entry_point="slip_gym.envs.humanoid_run_v0:HumanoidRunEnv",
        max_episode_steps=60,
        additional_wrappers=(EPISODE_HORIZON,),
    )
if "slip_gym/HumanoidRun-v1" not in registry:
    register(
        id="slip_gym/HumanoidRun-v1",
        entry_point="slip_gym.envs.humanoid_run_v1:HumanoidRunV1Env",
        max_episode_steps=60,
        additional_wrappers=(EPISODE_HORIZON,),
    )
