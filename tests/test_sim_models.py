"""Every robot's simulation model, discovered, checked against its robot file (Menagerie-style):
its joints are the robot's, their ranges are the robot's limits, its actuators hold them, and the
model stays inside them when stepped under random commands."""

from __future__ import annotations

import math
import random
from importlib import resources
from pathlib import Path

import pytest

from melomotion.robots import builtin_robots, load_robot

SIM = Path(str(resources.files("melomotion").joinpath("sim")))
MODELS = sorted(p.parent.name for p in SIM.glob("*/scene.xml"))


def test_every_builtin_robot_has_a_model_and_every_model_a_robot():
    assert MODELS == sorted(builtin_robots())


@pytest.mark.parametrize("name", MODELS)
def test_model_matches_the_robot_file_and_stays_in_its_limits(name):
    import mujoco

    from melomotion.sim.physics import load_model

    robot = load_robot(name)
    model, data = load_model(name)
    joints = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, k): k for k in range(model.njnt)}
    for j in robot.joints:
        assert j.name in joints, f"{name}: the model lacks joint {j.name}"
        k = joints[j.name]
        lo, hi = (math.degrees(x) for x in model.jnt_range[k])
        assert model.jnt_limited[k], f"{name}.{j.name} is not limited in the model"
        assert lo == pytest.approx(j.min, abs=0.01) and hi == pytest.approx(j.max, abs=0.01), (
            name,
            j.name,
            (lo, hi),
            (j.min, j.max),
        )
        a = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, j.name)
        assert a >= 0, f"{name}: no actuator for {j.name}"
    # random commands within the limits, held for random times: the joints stay in range
    rng = random.Random(7)
    names = [j.name for j in robot.joints]
    qadr = {n: model.jnt_qposadr[joints[n]] for n in names}
    act = {n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in names}
    for _ in range(30):
        for j in robot.joints:
            data.ctrl[act[j.name]] = math.radians(rng.uniform(j.min, j.max))
        for _ in range(rng.randint(20, 200)):
            mujoco.mj_step(model, data)
        for j in robot.joints:
            q = math.degrees(data.qpos[qadr[j.name]])
            assert j.min - 2.0 <= q <= j.max + 2.0, (name, j.name, q)
    assert all(math.isfinite(x) for x in data.qpos)
