"""The momentum-aware QP on recorded ticks: the same solutions as the recorded software.

``tests/data/momentum_wbc_ticks.npz`` (``tools/record_momentum_wbc_ticks.py``) holds the
inputs of 280 ticks of HumanoidRun-v2, -v1 and of standing (pinocchio state and every
target, with the controller's gains and posture) and what ``MomentumWbc.solve`` returned
for them. Each tick is replayed on one controller, out of its recorded order's context
(the ticks kept are not consecutive and the episodes follow each other), through the
public setters; ``qdd``, the wrenches and the torques must equal the recorded ones to
1e-9. The compiled orientation error rounds as numpy's.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("placo")
pin = pytest.importorskip("pinocchio")

from slip_gym.controllers.momentum_wbc import (  # noqa: E402
    MomentumGains,
    MomentumWbc,
    _rotation_error,
)
from slip_gym.robots import g1  # noqa: E402

FIXTURE = Path(__file__).parent / "data" / "momentum_wbc_ticks.npz"
TOL = 1e-9
SIDES = ("left", "right")


@pytest.fixture(scope="module")
def recorded():
    with np.load(FIXTURE) as data:
        arrays = {k: data[k] for k in data.files}
    return json.loads(str(arrays.pop("meta"))), arrays


@pytest.fixture(scope="module")
def robot():
    return g1.make_placo_robot()


def _apply(wbc: MomentumWbc, a: dict[str, np.ndarray], k: int) -> None:
    """Tick ``k``'s state and targets onto ``wbc``, through its setters."""
    wbc.set_state(a["q"][k], a["qd"][k])
    for i, side in enumerate(SIDES):
        wbc.set_contact(side, bool(a["contact"][k, i]))
        wbc.set_foot_target(side, *a["foot_target"][k, i])
        wbc.set_foot_rotation(side, a["foot_rotation"][k, i])
        force = a["force_target"][k, i]
        wbc.set_force_target(side, None if np.isnan(force).any() else force)
        wbc.set_foot_kp(side, float(a["foot_kp"][k, i]))
        wbc.set_swing_weights(side, *map(float, a["swing_weights"][k, i]))
    wbc.set_com_target(*a["com_target"][k])
    wbc.set_com_active(bool(a["com_active"][k]))
    wbc.set_trunk_target(a["trunk_target"][k])
    wbc.trunk_yaw_free = bool(a["trunk_yaw_free"][k])
    wbc.cam_target = np.array(a["cam_target"][k])
    wbc.set_arm_weight(float(a["arm_weight"][k]))


def test_recorded_ticks_solve_as_recorded(recorded, robot):
    meta, arrays = recorded
    episodes = meta["episodes"]
    assert set(episodes) == {"v2", "v1", "stand"}
    contacts = set()
    for name, info in episodes.items():
        a = {key.split("/", 1)[1]: v for key, v in arrays.items()
             if key.startswith(f"{name}/")}
        wbc = MomentumWbc(robot, MomentumGains(**info["gains"]),
                          g1.bent_leg_posture(info["bend"]))
        assert len(a["q"]) == info["ticks"] > 0
        for k in range(info["ticks"]):
            _apply(wbc, a, k)
            result = wbc.solve()
            where = f"{name} tick {info['tick_index'][k]}"
            assert result.ok == bool(a["ok"][k]), where
            assert result.joint_limit_fallback == bool(a["joint_limit_fallback"][k]), where
            np.testing.assert_allclose(result.qdd, a["qdd"][k], rtol=0, atol=TOL, err_msg=where)
            for i, side in enumerate(SIDES):
                np.testing.assert_allclose(result.wrench[side], a["wrench"][k, i], rtol=0,
                                           atol=TOL, err_msg=f"{where} {side}")
            np.testing.assert_allclose(result.tau, a["tau"][k], rtol=0, atol=TOL, err_msg=where)
            contacts.add(tuple(bool(c) for c in a["contact"][k]))
    # flight, either stance and double support are all among the recorded ticks, and
    # ticks solved by the joint-limit fallback
    assert contacts == {(False, False), (True, False), (False, True), (True, True)}
    assert arrays["v2/joint_limit_fallback"].any()


def test_a_tick_does_not_depend_on_the_one_before(recorded, robot):
    """The same tick solved after different ticks (other contacts, another controller's
    history) gives the same solution, bit for bit."""
    meta, arrays = recorded
    info = meta["episodes"]["v2"]
    a = {key.split("/", 1)[1]: v for key, v in arrays.items() if key.startswith("v2/")}
    wbc = MomentumWbc(robot, MomentumGains(**info["gains"]), g1.bent_leg_posture(info["bend"]))
    order = [0, info["ticks"] - 1, info["ticks"] // 2, 0, info["ticks"] // 2]
    taus = []
    for k in order:
        _apply(wbc, a, k)
        taus.append(wbc.solve().tau)
    assert np.array_equal(taus[0], taus[3]) and np.array_equal(taus[2], taus[4])


def _rotation_error_reference(R_ref: np.ndarray, R: np.ndarray) -> np.ndarray:
    """The orientation error as numpy and Python's math compute it."""
    E = R_ref @ R.T
    vee = np.array([E[2, 1] - E[1, 2], E[0, 2] - E[2, 0], E[1, 0] - E[0, 1]])
    cos = min(max(0.5 * (E[0, 0] + E[1, 1] + E[2, 2] - 1.0), -1.0), 1.0)
    theta = math.acos(cos)
    if theta < 1e-6:
        return 0.5 * vee
    if theta > math.pi - 1e-3:
        return np.asarray(pin.log3(E))
    return (theta / (2.0 * math.sin(theta))) * vee


def test_the_compiled_orientation_error_rounds_as_numpy():
    """The compiled error of two rotations equals numpy's bit for bit, at every angle up
    to a half turn (and pinocchio's log3 within 1e-3 rad of it)."""
    rng = np.random.default_rng(3)
    for angle in [0.0, 1e-9, 1e-6, 2e-6, 0.01, 0.3, 1.0, 2.0, 3.0, math.pi - 2e-3,
                  math.pi - 5e-4, math.pi, *rng.uniform(0.0, math.pi, 40)]:
        axis = rng.normal(size=3)
        R_ref = pin.exp3(rng.normal(size=3))
        R = pin.exp3(angle * axis / np.linalg.norm(axis)) @ R_ref
        got = _rotation_error(R_ref, R)
        want = _rotation_error_reference(R_ref, R)
        assert got.tobytes() == want.tobytes(), angle
