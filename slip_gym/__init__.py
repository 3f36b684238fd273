"""slip_gym: SLIP return-map and humanoid running environments for foot-placement agents.

Importing the package registers the Gymnasium environments in the ``slip_gym``
namespace::

    import gymnasium as gym
    env = gym.make("slip_gym:slip_gym/SlipReturnMap-v0")
"""

from gymnasium.envs.registration import WrapperSpec, register, registry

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
    register(
        id="slip_gym/SlipReturnMap-v0",
        entry_point="slip_gym.envs.slip_return_map_v0:SlipReturnMapEnv",
        vector_entry_point="slip_gym.envs.slip_return_map_v0_vector:SlipReturnMapVectorEnv",
        max_episode_steps=200,
        # an episode return of -2: a mean tracking error of 1 % over 200 strides, no failure
        reward_threshold=-2.0,
        # no EpisodeHorizon: gymnasium.make_vec refuses a vector_entry_point beside
        # additional wrappers. The failure penalty counts against the registered 200 (the
        # env's DEFAULT_HORIZON); the vector env counts against its own max_episode_steps;
        # EpisodeHorizon(gym.make(..., max_episode_steps=k)) makes it k.
    )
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
