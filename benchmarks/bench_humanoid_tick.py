"""The cost of one 1 ms tick of the G1's closed loop on HumanoidRun-v2, measured and printed.

    MUJOCO_GL=egl taskset -c 0 python benchmarks/bench_humanoid_tick.py \\
        [--seeds 100 101 102] [--strides 20] [--rounds 2] [--against PYTHON] \\
        [--no-reference] [--json F]

Default episodes of ``slip_gym/HumanoidRun-v2`` as a user gets them (``gymnasium.make``,
``reset(seed=s)``, deadbeat_energy built for ``g1_v2`` places the strides), run
alternately (``--rounds`` times each) by:

- ``compiled``: the tick as shipped (``MomentumWbc.build``'s rows filled in place by
  ``controllers/_wbc.c``, its buffers, problem and constraints kept per contact set);
- ``reference``: the same loop with :func:`reference_build` below as the QP's build, the
  build the compiled one replaced (the rows stacked in numpy, a new ``placo.Problem``
  each tick); left out with ``--no-reference``;
- ``against`` (with ``--against PYTHON``): the tick of another installation of the
  project, e.g. a checkout of an earlier revision with its own environment: this file is
  run by that Python (``--worker``, its own ``slip_gym`` imported) in a second process,
  which runs each episode right after the rows above ran it.

Per row: the CPU time of a tick (``time.process_time`` over the episodes' stepping, over
their ticks), its split into MuJoCo's step, the QP build, the QP solve (the loop's own
timers, here reading the thread's CPU clock, ``time.thread_time``, so that other
processes on the core do not count; ``--split-clock perf``: their own
``time.perf_counter``) and the rest (sensing, planning, logging, the agent: the CPU time
less the three), and the real-time factor, simulated time over CPU time. A CPU clock
reading costs about 0.6 us, counted in every row's ticks. On a shared machine the load
moves between episodes; each seed's episode runs in every row one after the other, and
the compiled row's CPU time over each other row's is printed per pair (median and
range). All rows' episodes must run the same torques bit for bit (checked, and printed;
the exit status is 1 otherwise).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from pathlib import Path

import numpy as np

from slip_gym.io import atomic_write_text

ENV_ID = "slip_gym/HumanoidRun-v2"
PARTS = ("mujoco_step", "qp_build", "qp_solve")


def _reference_rotation_error(R_ref: np.ndarray, R: np.ndarray) -> np.ndarray:
    E = R_ref @ R.T
    vee = np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])
    cos = min(max(0.5 * (E[0, 0] + E[1, 1] + E[2, 2] - 1.0), -1.0), 1.0)
    theta = math.acos(cos)
    if theta < 1e-6:
        return 0.5 * vee
    if theta > math.pi - 1e-3:
        import pinocchio as pin

        return np.asarray(pin.log3(E))
    return (theta / (2.0 * math.sin(theta))) * vee


def _expression(A: np.ndarray, b: np.ndarray):
    import placo

    e = placo.Expression()
    e.A = A
    e.b = b
    return e


def reference_build(self, joint_limits: bool):
    """The QP of ``MomentumWbc.build`` (``self``: the controller), assembled as before
    the compiled assembly: every block stacked in numpy, a new problem each tick."""
    import pinocchio as pin
    import placo

    from slip_gym.robots import g1

    g = self.gains
    robot = self.robot
    nv = self.nv
    contacts = [side for side in g1.SIDES if self.contact[side]]
    n = nv + 6 * len(contacts)
    qd = np.asarray(robot.state.qd)
    q = np.asarray(robot.state.q)
    pin.computeCentroidalMomentumTimeVariation(self.model, self.pin_data, q, qd, np.zeros(nv))
    A_G, dAv = np.asarray(robot.centroidal_map()), np.asarray(self.pin_data.dhg.vector)
    self.last_cam = A_G[3:] @ qd
    R_t = self._frame_T(g1.TRUNK_FRAME)[:3, :3]
    e_t = _reference_rotation_error(self.trunk_target, R_t)
    cam_ref = self.cam_target
    if g.cam_orientation_gain > 0.0:
        pin.ccrba(self.model, self.pin_data, q, qd)
        cam_ref = cam_ref + np.asarray(self.pin_data.Ig.inertia) @ (
            g.cam_orientation_gain * e_t)
    nj = len(g1.JOINT_NAMES)
    if not hasattr(self, "_reference_soft"):  # one soft block per controller, as before
        rows = nj + 2 * 6 + 3 + 3 + 3 + nj
        self._reference_soft = (np.zeros((rows, nv + 12)), np.zeros(rows))
    S, sb = self._reference_soft
    S[:, :n] = 0.0
    r = 0
    D = np.zeros((nv, n))
    D[:, :nv] = robot.mass_matrix()
    h = np.asarray(robot.non_linear_effects())
    J_sole, bias_sole, T_sole = {}, {}, {}
    for side in g1.SIDES:
        frame = g1.SOLE_FRAMES[side]
        J_sole[side] = np.asarray(robot.frame_jacobian(frame, "local_world_aligned"))
        bias_sole[side] = np.asarray(
            robot.frame_jacobian_time_variation(frame, "local_world_aligned")) @ qd
        T_sole[side] = self._frame_T(frame)
    for k, side in enumerate(contacts):
        D[:, nv + 6 * k: nv + 6 * k + 6] = -J_sole[side].T
    tau_A = D[self._v_index]
    tau_b = h[self._v_index]
    self._tau_map = (tau_A, tau_b)
    eq_A, eq_b, ineq_A, ineq_b = [D[:6]], [h[:6]], [], []
    if g.torque_cost > 0.0:
        w = math.sqrt(g.torque_cost)
        S[r:r + nj, :n] = w * tau_A
        sb[r:r + nj] = w * tau_b
        r += nj
    sqrt_moment = self._sqrt_moment_w
    half_w = 0.5 * g1.SOLE_WIDTH * g.cop_fraction
    half_l = 0.5 * g1.SOLE_LENGTH * g.cop_fraction
    for side in g1.SIDES:
        J, bias, T = J_sole[side], bias_sole[side], T_sole[side]
        v_sole = J @ qd
        p_ref, v_ref, a_ref = self.foot_target[side]
        e_rot = _reference_rotation_error(self.foot_rotation[side], T[:3, :3])
        kp = self.foot_kp[side]
        kd = 2.0 * math.sqrt(kp)
        if self.contact[side]:
            col = nv + 6 * contacts.index(side)
            target = np.concatenate([kp * (p_ref - T[:3, 3]) - kd * v_sole[:3],
                                     kp * e_rot - kd * v_sole[3:]])
            A = np.zeros((6, n))
            A[:, :nv] = J
            eq_A.append(A)
            eq_b.append(bias - target)
            Rt = T[:3, :3].T
            W = np.zeros((6, n))
            W[:3, col:col + 3] = Rt
            W[3:, col + 3:col + 6] = Rt
            fz = W[2]
            ineq_A.append(np.array([
                fz,
                g.mu * fz - W[0], g.mu * fz + W[0], g.mu * fz - W[1], g.mu * fz + W[1],
                half_w * fz - W[3], half_w * fz + W[3],
                half_l * fz - W[4], half_l * fz + W[4]]))
            lower = np.zeros(9)
            lower[0] = -g.min_normal_force
            ineq_b.append(lower)
            S[r:r + 3, :n] = sqrt_moment[:, None] * W[3:]
            sb[r:r + 3] = 0.0
            r += 3
            force = self.force_target[side]
            if force is not None and g.force_weight > 0.0:
                w = math.sqrt(g.force_weight)
                S[r:r + 3, col:col + 3] = w * np.eye(3)
                sb[r:r + 3] = -w * force
                r += 3
        else:
            target_lin = a_ref + kp * (p_ref - T[:3, 3]) + kd * (v_ref - v_sole[:3])
            target_ang = kp * e_rot - kd * v_sole[3:]
            w_pos, w_rot = self.swing_weights[side]
            w_pos, w_rot = math.sqrt(w_pos), math.sqrt(w_rot)
            S[r:r + 3, :nv] = w_pos * J[:3]
            sb[r:r + 3] = w_pos * (bias[:3] - target_lin)
            S[r + 3:r + 6, :nv] = w_rot * J[3:]
            sb[r + 3:r + 6] = w_rot * (bias[3:] - target_ang)
            r += 6
    if self.com_active and g.com_weight > 0.0:
        p_ref, v_ref, a_ref = self.com_target
        com = np.asarray(robot.com_world())
        v_com = A_G[:3] @ qd / self.mass
        a_star = a_ref + g.com_kp * (p_ref - com) + 2.0 * math.sqrt(g.com_kp) * (
            v_ref - v_com)
        w = math.sqrt(g.com_weight) / self.mass
        S[r:r + 3, :nv] = w * A_G[:3]
        sb[r:r + 3] = w * (dAv[:3] - self.mass * a_star)
        r += 3
    if self._cam_active:
        w = self._sqrt_cam_w
        S[r:r + 3, :nv] = w[:, None] * A_G[3:]
        sb[r:r + 3] = w * (dAv[3:] + g.cam_gain * (self.last_cam - cam_ref))
        r += 3
    J_t = np.asarray(robot.frame_jacobian(g1.TRUNK_FRAME, "local_world_aligned"))[3:]
    bias_t = np.asarray(robot.frame_jacobian_time_variation(
        g1.TRUNK_FRAME, "local_world_aligned"))[3:] @ qd
    a_t = g.trunk_kp * e_t - 2.0 * math.sqrt(g.trunk_kp) * (J_t @ qd)
    if self.com_active:
        trunk_w = np.array([g.trunk_weight_x, g.trunk_weight_y, g.trunk_weight_z])
    else:
        trunk_w = np.full(3, g.flight_trunk_weight)
        if g.flight_trunk_weight_z is not None:
            trunk_w[2] = g.flight_trunk_weight_z
    if self.trunk_yaw_free:
        trunk_w[2] = 0.0
    w = np.sqrt(trunk_w)
    S[r:r + 3, :nv] = w[:, None] * J_t
    sb[r:r + 3] = w * (bias_t - a_t)
    r += 3
    qj = q[self._q_index]
    qdj = qd[self._v_index]
    a_post = g.posture_kp * (self.posture - qj) - 2.0 * math.sqrt(g.posture_kp) * qdj
    w = self._sqrt_posture_w()
    S[r + np.arange(nj), self._v_index] = w
    sb[r:r + nj] = -w * a_post
    r += nj
    if joint_limits:
        up = np.sqrt(2.0 * g.qdd_safe * np.maximum(self.q_upper - qj, 0.0))
        down = np.sqrt(2.0 * g.qdd_safe * np.maximum(qj - self.q_lower, 0.0))
        ineq_A.append(self._limit_rows[:, :n])
        ineq_b.append(np.concatenate([up - qdj, down + qdj]))
    problem = placo.Problem()
    x = problem.add_variable(n)
    problem.add_constraint(_expression(np.vstack(eq_A), np.concatenate(eq_b)) == 0)
    if ineq_A:
        problem.add_constraint(_expression(np.vstack(ineq_A), np.concatenate(ineq_b)) >= 0)
    problem.add_limit(_expression(tau_A, tau_b), self.limits)
    problem.add_constraint(_expression(S[:r, :n], sb[:r]) == 0).configure("soft", 1.0)
    return problem, x


class _CpuClock:
    """The ``time`` module as the loop's timers read it, ``perf_counter`` being the
    thread's CPU clock."""

    perf_counter = staticmethod(time.thread_time)

    def __getattr__(self, name: str):
        return getattr(time, name)


def episode(env, agent, seed: int, build, clock: str = "cpu") -> dict:
    """One default episode with ``build`` as the QP's build (``clock``: what the loop's
    timers read, ``cpu`` or ``perf``): its CPU time, simulated time, ticks, the loop's
    split and the torques it ran."""
    from slip_gym.controllers import g1_loop, momentum_wbc
    from slip_gym.controllers.momentum_wbc import MomentumWbc

    shipped = MomentumWbc.build
    MomentumWbc.build = build
    if clock == "cpu":
        g1_loop.time = momentum_wbc.time = _CpuClock()
    try:
        obs, _ = env.reset(seed=seed)
        done = False
        cpu0 = time.process_time()
        while not done:
            obs, _, terminated, truncated, _ = env.step(agent.predict(obs,
                                                                      deterministic=True)[0])
            done = terminated or truncated
        cpu = time.process_time() - cpu0
    finally:
        MomentumWbc.build = shipped
        g1_loop.time = momentum_wbc.time = time
    runner = env.unwrapped.runner
    return {"seed": seed, "cpu_time": cpu, "sim_time": float(runner.t),
            "ticks": len(runner.log.t), "split": dict(runner.cpu_time),
            "tau": np.asarray(runner.log.tau)}


def summary(runs: list[dict]) -> dict:
    """Per tick [us]: CPU time, the loop's parts and the rest; the real-time factor."""
    ticks = sum(r["ticks"] for r in runs)
    cpu = sum(r["cpu_time"] for r in runs)
    out = {"episodes": len(runs), "ticks": ticks,
           "tick_us": 1e6 * cpu / ticks,
           **{f"{p}_us": 1e6 * sum(r["split"][p] for r in runs) / ticks for p in PARTS}}
    out["rest_us"] = out["tick_us"] - sum(out[f"{p}_us"] for p in PARTS)
    out["rtf_cpu"] = sum(r["sim_time"] for r in runs) / cpu
    return out


def paired_ratios(runs: list[dict], other: list[dict]) -> dict:
    """The CPU time of each episode of ``runs`` over the same episode's in ``other``
    (run one after the other, so under about the same load): median, min, max."""
    ratios = sorted(a["cpu_time"] / b["cpu_time"] for a, b in zip(runs, other, strict=True))
    n = len(ratios)
    median = 0.5 * (ratios[(n - 1) // 2] + ratios[n // 2])
    return {"median": median, "min": ratios[0], "max": ratios[-1]}


def _warm_up(env, agent, builds) -> None:
    """One untimed stride per build: numba's kernels compiled, placo's problems made."""
    from slip_gym.controllers.momentum_wbc import MomentumWbc

    for build in builds:
        obs, _ = env.reset(seed=0, options={"apex_speed": 1.0, "target_schedule": [1.0]})
        shipped = MomentumWbc.build
        MomentumWbc.build = build
        try:
            env.step(agent.predict(obs, deterministic=True)[0])
        finally:
            MomentumWbc.build = shipped


def _make(strides: int):
    import gymnasium as gym

    import slip_gym  # noqa: F401  (registers the envs)
    from slip_gym.agents.builder import build_agent

    return build_agent("deadbeat_energy", None, "g1_v2"), gym.make(ENV_ID,
                                                                  max_episode_steps=strides)


def worker(strides: int, clock: str) -> None:
    """``--worker``: the shipped tick's episodes in this process's installation, one per
    line ``SEED PATH`` read from stdin: the episode's torques saved to ``PATH`` (``.npy``),
    its figures written to stdout as one line of JSON."""
    import sys

    from slip_gym.controllers.momentum_wbc import MomentumWbc

    agent, env = _make(strides)
    _warm_up(env, agent, (MomentumWbc.build,))
    print("ready", flush=True)
    for line in sys.stdin:
        seed, path = line.split(maxsplit=1)
        run = episode(env, agent, int(seed), MomentumWbc.build, clock)
        np.save(path.strip(), run.pop("tau"))
        print(json.dumps(run), flush=True)
    env.close()


class Against:
    """A :func:`worker` run by another installation's ``python``, one episode per call."""

    def __init__(self, python: str, strides: int, clock: str) -> None:
        import subprocess
        import tempfile

        self._tmp = tempfile.TemporaryDirectory()
        self._proc = subprocess.Popen(
            [python, __file__, "--worker", "--strides", str(strides), "--split-clock", clock],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
        if self._proc.stdout.readline().strip() != "ready":
            raise RuntimeError(f"the worker of {python} did not start")

    def episode(self, seed: int) -> dict:
        path = Path(self._tmp.name) / f"tau_{seed}.npy"
        self._proc.stdin.write(f"{seed} {path}\n")
        self._proc.stdin.flush()
        line = self._proc.stdout.readline()
        if not line:
            raise RuntimeError("the worker ended early")
        return {**json.loads(line), "tau": np.load(path)}

    def close(self) -> None:
        self._proc.stdin.close()
        self._proc.wait()
        self._tmp.cleanup()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, nargs="+", default=[100, 101, 102])
    parser.add_argument("--strides", type=int, default=20, help="strides per episode")
    parser.add_argument("--rounds", type=int, default=2,
                        help="times each row runs every seed (alternating)")
    parser.add_argument("--split-clock", choices=("cpu", "perf"), default="cpu",
                        help="what the loop's part timers read (default: the CPU clock)")
    parser.add_argument("--against", metavar="PYTHON", default=None,
                        help="also run the episodes with this Python's installation of "
                             "the project (e.g. an earlier revision's), row 'against'")
    parser.add_argument("--no-reference", action="store_true",
                        help="leave out the reference build's row")
    parser.add_argument("--json", type=Path, default=None, help="write the figures as JSON")
    parser.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.strides < 1 or args.rounds < 1:
        parser.error(f"--strides and --rounds must be >= 1, got {args.strides}, {args.rounds}")
    if args.worker:
        worker(args.strides, args.split_clock)
        return 0
    if args.against is not None and not os.access(args.against, os.X_OK):
        parser.error(f"--against must be an executable Python, got {args.against!r}")
    from slip_gym.controllers.momentum_wbc import MomentumWbc

    print(f"affinity: {sorted(os.sched_getaffinity(0))} (cores this process may use)")
    agent, env = _make(args.strides)
    builds = {"compiled": MomentumWbc.build}
    if not args.no_reference:
        builds["reference"] = reference_build
    _warm_up(env, agent, builds.values())
    runs: dict[str, list[dict]] = {name: [] for name in builds}
    other = None
    if args.against is not None:
        other = Against(args.against, args.strides, args.split_clock)
        runs["against"] = []
    for _ in range(args.rounds):
        for seed in args.seeds:
            for name, build in builds.items():
                runs[name].append(episode(env, agent, seed, build, args.split_clock))
            if other is not None:
                runs["against"].append(other.episode(seed))
    env.close()
    if other is not None:
        other.close()
    first = runs["compiled"]
    same = all(np.array_equal(a["tau"], b["tau"])
               for rows in runs.values() for a, b in zip(first, rows, strict=True))
    table = {name: summary(r) for name, r in runs.items()}
    print(f"\n{ENV_ID}, default reset(seed=s), seeds {args.seeds}, {args.strides} strides, "
          f"{args.rounds} rounds; per 1 ms tick [us], parts on the {args.split_clock} clock:")
    print(f"{'row':<10}{'ticks':>8}{'MuJoCo':>8}{'build':>8}{'solve':>8}{'rest':>8}"
          f"{'tick':>8}{'RTF':>7}")
    for name, s in table.items():
        print(f"{name:<10}{s['ticks']:>8}{s['mujoco_step_us']:>8.0f}{s['qp_build_us']:>8.0f}"
              f"{s['qp_solve_us']:>8.0f}{s['rest_us']:>8.0f}{s['tick_us']:>8.0f}"
              f"{s['rtf_cpu']:>7.2f}")
    ratios = {}
    for name in runs:
        if name != "compiled":
            ratios[name] = paired_ratios(runs["compiled"], runs[name])
            r = ratios[name]
            print(f"compiled / {name}, per episode pair: median "
                  f"{r['median']:.2f}, range {r['min']:.2f}-{r['max']:.2f}")
    if args.against is not None:
        print(f"against: {args.against}")
    print(f"all rows' torques equal bit for bit: {same}")
    if args.json:
        atomic_write_text(args.json, json.dumps({
            "seeds": args.seeds, "strides": args.strides, "rounds": args.rounds,
            "split_clock": args.split_clock, "against": args.against, "same_torques": same,
            "rows": table, "paired_ratios": ratios}, indent=2))
        print(f"wrote {args.json}")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
