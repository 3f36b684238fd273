"""Ray for the training envs and the comparison jobs: the connection to a cluster and a
stable-baselines3 ``VecEnv`` whose environments live in Ray actors.

:func:`connect` joins the cluster at an address (``"auto"``, ``"host:port"`` of the head
node's GCS, ``"ray://host:port"`` of its Ray Client server) or starts a local Ray
instance; a missing Ray or a cluster that is not there is a
:class:`BackendUnavailableError` saying so (``pip install 'slip-gym[ray]'``, the
address). :class:`RayVecEnv` steps ``n`` environments in Ray actors, each holding one
environment or a few (a ``DummyVecEnv`` of them), spread over the cluster's nodes: the
same transitions as a ``DummyVecEnv`` or ``SubprocVecEnv`` of the same environment
factories and seeds, so the same seed gives the same training whatever runs the
environments. Every node must have the same slip-gym installed (the actors build the
environments there).
"""

from __future__ import annotations

import math
import socket
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import DummyVecEnv, VecEnv

__all__ = ["INSTALL_HINT", "BackendUnavailableError", "RayVecEnv", "connect", "import_ray",
           "parse_address"]

#: How to get Ray.
INSTALL_HINT = "pip install 'slip-gym[ray]'"
#: Seconds to wait for a TCP connection to the address before calling it absent.
PROBE_SECONDS = 3.0


class BackendUnavailableError(ValueError):
    """Ray cannot run here: it is not installed, or no cluster answers at the address."""


def import_ray() -> Any:
    """The ``ray`` module; :class:`BackendUnavailableError` (saying how to install it)
    when it is not installed."""
    try:
        import ray
    except ImportError:
        raise BackendUnavailableError(
            f"backend 'ray' needs Ray, which is not installed: {INSTALL_HINT} "
            "(or use backend process)"
        ) from None
    return ray


def parse_address(address: str, what: str = "--address") -> tuple[str, int] | None:
    """``(host, port)`` of a Ray address, None for ``"auto"``; ``ValueError`` naming
    ``what`` and the value for anything else than ``auto``, ``host:port`` or
    ``ray://host:port`` (port 1-65535)."""
    if address == "auto":
        return None
    rest = address.removeprefix("ray://")
    host, sep, port = rest.rpartition(":")
    if not sep or not host or not port.isdigit() or not 1 <= int(port) <= 65535 \
            or "/" in rest:
        raise ValueError(f"{what} {address!r}: not a Ray address; expected 'auto', "
                         "'host:port' (the head node's GCS port, 6379 by default) or "
                         "'ray://host:port' (its Ray Client server, 10001 by default)")
    return host.strip("[]"), int(port)


def connect(address: str | None = None, num_cpus: int | None = None,
            what: str = "--address") -> bool:
    """Connect this process to Ray: the cluster at ``address`` or, with None, a new
    local instance of ``num_cpus`` CPUs (None: the machine's). Nothing happens when Ray is
    already initialised here. Returns whether this call started the connection (the
    caller then ends it with ``ray.shutdown()``).

    An address nothing listens on (a TCP connection within :data:`PROBE_SECONDS`), or
    one Ray refuses, raises :class:`BackendUnavailableError` naming ``what`` and the
    address; so does a missing Ray (:func:`import_ray`)."""
    ray = import_ray()
    if ray.is_initialized():
        return False
    kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False}
    if address:
        target = parse_address(address, what)
        if target is not None:
            try:
                socket.create_connection(target, timeout=PROBE_SECONDS).close()
            except OSError as err:
                raise BackendUnavailableError(
                    f"{what} {address!r}: no Ray cluster there (nothing answers on "
                    f"{target[0]}:{target[1]}: {err.strerror or err}); start one with "
                    "`ray start --head` or give the address it prints") from None
        kwargs["address"] = address
    elif num_cpus:
        kwargs["num_cpus"] = num_cpus
    try:
        ray.init(**kwargs)
    except (ConnectionError, RuntimeError, ValueError) as err:
        if not address:
            raise
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise BackendUnavailableError(f"{what} {address!r}: no Ray cluster to join there "
                                      f"({first})") from None
    return True


class _EnvHost:
    """What one Ray actor holds: a ``DummyVecEnv`` of some of the environments."""

    def __init__(self, env_fns: Sequence[Callable[[], gym.Env]]) -> None:
        self.vec = DummyVecEnv(list(env_fns))

    def spaces(self) -> tuple[spaces.Space, spaces.Space]:
        return self.vec.observation_space, self.vec.action_space

    def node(self) -> str:
        """The id of the Ray node this actor runs on."""
        import ray

        return ray.get_runtime_context().get_node_id()

    def reset(self, seeds: list[int | None], options: list[dict[str, Any]]
              ) -> tuple[Any, list[dict[str, Any]]]:
        self.vec._seeds = list(seeds)
        self.vec._options = list(options)
        obs = self.vec.reset()
        return obs, list(self.vec.reset_infos)

    def step(self, actions: np.ndarray
             ) -> tuple[Any, np.ndarray, np.ndarray, list[dict], list[dict]]:
        """One step of every environment here; the last item: the reset infos (those of
        the environments an episode ended in are new)."""
        self.vec.step_async(actions)
        obs, rewards, dones, infos = self.vec.step_wait()
        return obs, rewards, dones, infos, list(self.vec.reset_infos)

    def get_attr(self, name: str, indices: list[int]) -> list[Any]:
        return self.vec.get_attr(name, indices)

    def set_attr(self, name: str, value: Any, indices: list[int]) -> None:
        self.vec.set_attr(name, value, indices)

    def env_method(self, name: str, args: tuple, kwargs: dict[str, Any],
                   indices: list[int]) -> list[Any]:
        return self.vec.env_method(name, *args, indices=indices, **kwargs)

    def env_is_wrapped(self, wrapper_class: type, indices: list[int]) -> list[bool]:
        return self.vec.env_is_wrapped(wrapper_class, indices)

    def get_images(self) -> list[np.ndarray | None]:
        return list(self.vec.get_images())

    def close(self) -> None:
        self.vec.close()


def _concat(parts: list[Any], space: spaces.Space) -> Any:
    """The actors' batched observations as one batch (Box, Dict or Tuple spaces)."""
    if isinstance(space, spaces.Dict):
        return {k: _concat([p[k] for p in parts], s) for k, s in space.spaces.items()}
    if isinstance(space, spaces.Tuple):
        return tuple(_concat([p[i] for p in parts], s) for i, s in enumerate(space.spaces))
    return np.concatenate(parts, axis=0)


class RayVecEnv(VecEnv):
    """``len(env_fns)`` environments stepped in Ray actors (see the module docstring).

    ``env_fns``: picklable zero-argument callables building one environment each (as for
    ``SubprocVecEnv``; ``make_vec_env(..., vec_env_cls=RayVecEnv)`` builds it);
    ``envs_per_actor``: environments in each actor (the last may hold fewer); None: one
    per actor while the cluster has a CPU for each, else the environments split evenly
    over as many actors as it has CPUs; ``cpus_per_actor``: the CPUs each actor
    reserves. Actors are placed with Ray's ``SPREAD`` strategy, over the nodes. Ray is
    connected to (:func:`connect`, a local instance) unless it is already; the
    connection made here ends with :meth:`close`.
    """

    def __init__(self, env_fns: Sequence[Callable[[], gym.Env]],
                 envs_per_actor: int | None = None, cpus_per_actor: float = 1.0) -> None:
        n = len(env_fns)
        if n < 1:
            raise ValueError("RayVecEnv needs at least one environment factory")
        if envs_per_actor is not None and not (isinstance(envs_per_actor, int)
                                               and envs_per_actor >= 1):
            raise ValueError(f"RayVecEnv: envs_per_actor must be an integer >= 1 or None, "
                             f"got {envs_per_actor!r}")
        if not (isinstance(cpus_per_actor, int | float) and cpus_per_actor > 0):
            raise ValueError(f"RayVecEnv: cpus_per_actor must be > 0, got {cpus_per_actor!r}")
        self._owns = connect()
        ray = import_ray()
        self._ray = ray
        if envs_per_actor is None:
            cpus = float(ray.cluster_resources().get("CPU", 0.0))
            slots = max(1, int(cpus // cpus_per_actor))
            envs_per_actor = math.ceil(n / min(n, slots))
        starts = list(range(0, n, envs_per_actor))
        #: environment index range ``(start, stop)`` of each actor
        self.slices = [(s, min(s + envs_per_actor, n)) for s in starts]
        host = ray.remote(num_cpus=cpus_per_actor)(_EnvHost).options(
            scheduling_strategy="SPREAD")
        self.actors = [host.remote(list(env_fns[a:b])) for a, b in self.slices]
        obs_space, act_space = self._get(self.actors[0].spaces.remote())
        super().__init__(n, obs_space, act_space)
        self._pending: list[Any] | None = None
        self.closed = False

    def _get(self, refs: Any) -> Any:
        """``ray.get``; an actor that failed to start or was lost on the way (its node
        gone) raises ``ConnectionError`` with Ray's reason and the actors' environments."""
        try:
            return self._ray.get(refs)
        except self._ray.exceptions.RayActorError as err:
            held = ", ".join(f"{a}-{b - 1}" for a, b in self.slices)
            first = str(err).strip().splitlines()[0] if str(err).strip() else ""
            raise ConnectionError(f"a Ray actor of the training envs (envs {held} in "
                                  f"{len(self.actors)} actors) failed or is gone: "
                                  f"{first}") from None

    def nodes(self) -> list[str]:
        """The Ray node id each actor runs on, in actor order."""
        return self._get([a.node.remote() for a in self.actors])

    def reset(self) -> Any:
        refs = [actor.reset.remote(self._seeds[a:b], self._options[a:b])
                for actor, (a, b) in zip(self.actors, self.slices, strict=True)]
        results = self._get(refs)
        self.reset_infos = [info for _, infos in results for info in infos]
        self._reset_seeds()
        self._reset_options()
        return _concat([obs for obs, _ in results], self.observation_space)

    def step_async(self, actions: np.ndarray) -> None:
        actions = np.asarray(actions)
        self._pending = [actor.step.remote(actions[a:b])
                         for actor, (a, b) in zip(self.actors, self.slices, strict=True)]

    def step_wait(self) -> tuple[Any, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        if self._pending is None:
            raise RuntimeError("RayVecEnv.step_wait without step_async")
        results = self._get(self._pending)
        self._pending = None
        obs = _concat([r[0] for r in results], self.observation_space)
        rewards = np.concatenate([r[1] for r in results])
        dones = np.concatenate([r[2] for r in results])
        infos = [info for r in results for info in r[3]]
        self.reset_infos = [info for r in results for info in r[4]]
        return obs, rewards, dones, infos

    def _groups(self, indices: Any) -> list[tuple[int, list[int]]]:
        """``(actor, local indices)`` of the global ``indices``, in their order."""
        out: list[tuple[int, list[int]]] = []
        for i in self._get_indices(indices):
            k = next(k for k, (a, b) in enumerate(self.slices) if a <= i < b)
            if out and out[-1][0] == k:
                out[-1][1].append(i - self.slices[k][0])
            else:
                out.append((k, [i - self.slices[k][0]]))
        return out

    def _gather(self, call: Callable[[Any, list[int]], Any], indices: Any) -> list[Any]:
        groups = self._groups(indices)
        results = self._get([call(self.actors[k], local) for k, local in groups])
        return [x for part in results for x in part]

    def get_attr(self, attr_name: str, indices: Any = None) -> list[Any]:
        return self._gather(lambda actor, local: actor.get_attr.remote(attr_name, local),
                            indices)

    def set_attr(self, attr_name: str, value: Any, indices: Any = None) -> None:
        self._get([self.actors[k].set_attr.remote(attr_name, value, local)
                   for k, local in self._groups(indices)])

    def env_method(self, method_name: str, *method_args: Any, indices: Any = None,
                   **method_kwargs: Any) -> list[Any]:
        return self._gather(lambda actor, local: actor.env_method.remote(
            method_name, method_args, method_kwargs, local), indices)

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: Any = None
                       ) -> list[bool]:
        return self._gather(lambda actor, local: actor.env_is_wrapped.remote(
            wrapper_class, local), indices)

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [x for part in self._get([a.get_images.remote() for a in self.actors])
                for x in part]

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        try:
            self._get([a.close.remote() for a in self.actors])
        finally:
            for actor in self.actors:
                self._ray.kill(actor)
            if self._owns:
                self._ray.shutdown()
