"""The 1 m/s speed span, measured: which SLIP templates of the G1 have one,
and how the G1 runs them.

A SLIP template conserves its energy ``E``, so a slower apex is a higher one: holding
apex speeds ``v_lo`` and ``v_hi`` needs apex heights ``(v_hi^2 - v_lo^2) / (2 g)`` apart,
and the slow end pays for it with a long flight and a hard landing.

Part 1, the template (seconds). For each stiffness ``k`` and energy ``E`` on a grid
(``E = m g (l0 + h) + m (1 m/s)^2 / 2``, ``h`` the apex height above ``l0`` at 1 m/s), the
fixed points of the return map over 55-89.5 deg; the 1 m/s window ``[v_hi - 1, v_hi]``
with ``v_hi`` the fastest fixed point whose flight is at least ``--min-flight``; printed
for the windows with the shortest slow-end flight: that flight, the vertical landing
speed, the leg compression, peak leg force and stance time of the slow-end gait.

Part 2, the robot (minutes). For each template of ``--robot`` (``k:E`` pairs), the
deadbeat agent of that template places the G1's strides (controllers/running.py, the
shipped configs/humanoid/g1_run.yaml with only ``slip.stiffness`` and ``slip.energy``
changed): first 10 strides at a constant target at the window's low end, middle and high
end, each from a fresh start; then one episode stepping mid -> high -> low (10 strides
each, as the running benchmark). Printed: strides before a fall (of 10 / 30), mean apex-speed
error after two settling strides, how far the CoM stays above the template's stance
(mean over strides of the largest ``z - z_ref`` in stance) and the fraction of stance
ticks with the waist pitch (35 N m) at its torque limit.

    MUJOCO_GL=egl taskset -c 0 python benchmarks/bench_humanoid_span.py \\
        --json results/humanoid_span.json

(about 4 min on one core.)
"""

from __future__ import annotations

import argparse
import json
import math
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent


def slow_end_gait(params, speed: float, angle: float) -> dict[str, float]:
    """Flight, landing speed, compression, peak force and stance of the fixed point."""
    from slip_gym.slip.analysis import fixed_point_flight
    from slip_gym.slip.return_map import stride_trajectory

    tr = stride_trajectory(speed, angle, params)
    stance = tr.phase == 1
    leg = np.hypot(tr.position[stance, 0] - tr.foot_x, tr.position[stance, 1])
    compression = params.rest_length - float(leg.min())
    flight = fixed_point_flight(speed, angle, params)
    return {
        "flight_s": flight,
        "landing_speed": 0.5 * params.gravity * flight,
        "compression_m": compression,
        "peak_force_n": params.stiffness * compression,
        "stance_s": tr.liftoff_time - tr.touchdown_time,
    }


def one_metre_window(params, min_flight: float, span: float = 1.0) -> dict | None:
    """The window ``[v_hi - span, v_hi]`` of fixed points (``v_hi`` the fastest with
    ``min_flight``), or None when the fixed points do not reach that far down."""
    from slip_gym.slip.analysis import fixed_point_curve

    curve = fixed_point_curve(params, np.radians(np.arange(55.0, 89.51, 0.5)), min_flight)
    if not curve:
        return None
    v_hi, a_hi = curve[-1].speed, curve[-1].angle
    low = [fp for fp in curve if fp.speed >= v_hi - span]
    if curve[0].speed > v_hi - span or not low:
        return None
    v_lo, a_lo = low[0].speed, low[0].angle
    return {"v_lo": v_lo, "v_hi": v_hi, "angle_lo_deg": math.degrees(a_lo),
            "angle_hi_deg": math.degrees(a_hi), **slow_end_gait(params, v_lo, a_lo)}


def template_table(min_flight: float, mass: float, l0: float) -> list[dict]:
    from slip_gym.slip.params import SlipParams

    rows = []
    for k in (4000.0, 6000.0, 8000.0, 10000.0, 15000.0, 20000.0, 25000.0):
        for h in np.arange(-0.04, 0.081, 0.01):
            energy = round(mass * 9.81 * (l0 + h) + 0.5 * mass, 1)
            p = SlipParams(mass=mass, stiffness=k, rest_length=l0, gravity=9.81, energy=energy)
            w = one_metre_window(p, min_flight)
            if w is not None:
                rows.append({"stiffness": k, "energy": energy, "h_at_1ms": round(float(h), 3),
                             **w})
    rows.sort(key=lambda r: r["flight_s"])
    return rows


def run_config_with(stiffness: float, energy: float):
    """configs/humanoid/g1_run.yaml with another template stiffness and energy."""
    import yaml

    from slip_gym.controllers.running import load_run_config

    data = yaml.safe_load((ROOT / "configs" / "humanoid" / "g1_run.yaml").read_text())
    data["slip"].update(stiffness=float(stiffness), energy=float(energy))
    with tempfile.NamedTemporaryFile("w", suffix=".yaml", delete=False) as f:
        yaml.safe_dump(data, f)
        path = Path(f.name)
    try:
        return load_run_config(path)
    finally:
        path.unlink()


def robot_episode(config, agent, targets: list[float], hold: int) -> dict:
    """Deadbeat-placed strides on the G1 through the schedule; figures as printed."""
    from slip_gym.controllers.running import G1Runner
    from slip_gym.robots import g1

    runner = G1Runner(config, initial_speed=targets[0])
    waist = list(g1.JOINT_NAMES).index("waist_pitch_joint")
    schedule = [v for v in targets for _ in range(hold)]
    errors, z_above, waist_sat, stance_ticks, ok = [], [], 0, 0, 0
    status = "ok"
    for i, target in enumerate(schedule):
        v, _ = runner.apex_state()
        angle = float(agent.touchdown_angle(float(v), float(target)))
        n0 = len(runner.log.t)
        stride = runner.run_stride(angle)
        mode = np.asarray(runner.log.mode[n0:]) == 1
        if mode.any():
            com = np.asarray(runner.log.com[n0:])[mode]
            ref = np.asarray(runner.log.com_ref[n0:])[mode]
            tau = np.asarray(runner.log.tau[n0:])[mode, waist]
            z_above.append(float(np.nanmax(com[:, 2] - ref[:, 2])))
            waist_sat += int(np.sum(np.abs(tau) >= 0.99 * runner.limits[waist]))
            stance_ticks += int(mode.sum())
        if stride.status != "ok":
            status = stride.status
            break
        ok += 1
        if i % hold >= 2:
            errors.append(abs(stride.next_apex_speed - target) / target)
    return {
        "targets": targets, "strides": len(schedule), "strides_ok": ok, "end": status,
        "error_mean_pct": 100.0 * float(np.mean(errors)) if errors else math.nan,
        "com_above_template_m": float(np.mean(z_above)) if z_above else math.nan,
        "waist_pitch_saturated": waist_sat / stance_ticks if stance_ticks else math.nan,
    }


def robot_table(pairs: list[tuple[float, float]], min_flight: float, hold: int) -> list[dict]:
    from tqdm import tqdm

    from slip_gym import agents

    rows = []
    bar = tqdm(total=4 * len(pairs), desc="robot episodes", unit="episode")
    for stiffness, energy in pairs:
        config = run_config_with(stiffness, energy)
        p = config.humanoid.slip
        window = one_metre_window(p, min_flight)
        if window is None:
            rows.append({"stiffness": stiffness, "energy": energy, "window": None})
            bar.update(4)
            continue
        hi = math.floor(window["v_hi"] * 100.0) / 100.0  # inside the window
        lo, mid = hi - 1.0, hi - 0.5
        agent = agents.make("deadbeat", params=p, angle_min_deg=window["angle_hi_deg"] - 3.0,
                            angle_max_deg=89.5, speed_min=0.05, speed_max=hi + 0.3)
        episodes = {}
        for name, targets in (("low", [lo]), ("mid", [mid]), ("high", [hi]),
                              ("schedule", [mid, hi, lo])):
            episodes[name] = robot_episode(config, agent, targets, hold)
            bar.update(1)
        rows.append({"stiffness": stiffness, "energy": energy, "window": window,
                     "episodes": episodes})
    bar.close()
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--min-flight", type=float, default=0.045,
                        help="flight [s] the fast end of a window must keep (default 0.045: "
                             "30 ms on the robot with a margin)")
    parser.add_argument("--robot", nargs="*", default=["15000:239.4", "10000:236.1",
                                                       "6000:232.9", "4000:229.6"],
                        help="templates K:E [N/m:J] the G1 runs with deadbeat (default: "
                             "the shipped template and three softer ones; none: skip)")
    parser.add_argument("--hold", type=int, default=10, help="strides per target")
    parser.add_argument("--top", type=int, default=12, help="template windows to print")
    parser.add_argument("--json", type=Path, default=None, help="write all figures here")
    args = parser.parse_args()

    from slip_gym.controllers.running import load_run_config

    shipped = load_run_config().humanoid.slip
    print(f"G1 template mass {shipped.mass} kg, l0 {shipped.rest_length} m; 1 m/s windows "
          f"of fixed points with >= {args.min_flight * 1e3:.0f} ms flight at the fast end, "
          "shortest slow-end flight first:")
    table = template_table(args.min_flight, shipped.mass, shipped.rest_length)
    print(f"{'k N/m':>7}{'E J':>7}{'v_lo':>6}{'v_hi':>6}{'a_lo':>6}{'a_hi':>6}{'flight':>8}"
          f"{'v_land':>7}{'compr':>7}{'F_peak':>7}{'stance':>8}")
    for r in table[: args.top]:
        print(f"{r['stiffness']:>7.0f}{r['energy']:>7.1f}{r['v_lo']:>6.2f}{r['v_hi']:>6.2f}"
              f"{r['angle_lo_deg']:>6.1f}{r['angle_hi_deg']:>6.1f}{r['flight_s'] * 1e3:>6.0f}ms"
              f"{r['landing_speed']:>7.2f}{r['compression_m'] * 100:>5.1f}cm"
              f"{r['peak_force_n']:>6.0f}N{r['stance_s'] * 1e3:>6.0f}ms")

    pairs = [tuple(float(x) for x in s.split(":")) for s in args.robot]
    robot = robot_table(pairs, args.min_flight, args.hold) if pairs else []
    if robot:
        print("\nThe G1 with deadbeat on each template (strides ok / strides, mean error "
              "after 2 settling strides, CoM above the template's stance, waist pitch at its "
              "limit):")
    for row in robot:
        if row["window"] is None:
            print(f"k={row['stiffness']:.0f} E={row['energy']:.1f}: no 1 m/s window")
            continue
        print(f"k={row['stiffness']:.0f} N/m E={row['energy']:.1f} J, window "
              f"{row['window']['v_lo']:.2f}-{row['window']['v_hi']:.2f} m/s:")
        for name, ep in row["episodes"].items():
            targets = " ".join(f"{v:.2f}" for v in ep["targets"])
            print(f"   {name:<9}[{targets}] {ep['strides_ok']:>2}/{ep['strides']:<3}"
                  f" err {ep['error_mean_pct']:5.1f} %"
                  f"  CoM above {100 * ep['com_above_template_m']:4.1f} cm"
                  f"  waist sat {100 * ep['waist_pitch_saturated']:3.0f} %  {ep['end']}")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        tmp = args.json.with_suffix(".tmp")
        tmp.write_text(json.dumps({"templates": table, "robot": robot}, indent=1, default=float))
        tmp.replace(args.json)
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
