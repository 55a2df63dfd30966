"""Running a performance in MuJoCo physics (see the package docstring)."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from ..errors import InputError
from ..motion.servo import Trajectory, command_times, simulate
from ..performance import Performance

LIMIT_TOLERANCE_DEG = 0.5  # physics overshoot past a limit smaller than this is not reported


def model_path(robot_name: str) -> Path:
    p = Path(str(resources.files(__package__).joinpath(robot_name).joinpath("scene.xml")))
    if not p.is_file():
        raise InputError(None, f"no MuJoCo model for robot {robot_name!r} (built in: al5a, khr1)")
    return p


def load_model(robot_name: str):
    """``(model, data)`` for a built-in robot."""
    os.environ.setdefault("MUJOCO_GL", "egl")  # before the first import: it picks the GL backend
    try:
        import mujoco
    except ImportError:
        raise InputError(None, "physics needs mujoco: pip install 'melomotion[sim]'") from None
    model = mujoco.MjModel.from_xml_path(str(model_path(robot_name)))
    return model, mujoco.MjData(model)


@dataclass(frozen=True, slots=True)
class Contact:
    t: float
    body1: str
    body2: str
    cue: int | None  # the latest cue before t that moved a joint of either body
    depth: float  # penetration, metres


@dataclass(slots=True)
class PhysicsReport:
    collisions: list[Contact] = field(default_factory=list)
    limit_contacts: list[tuple[float, str, int | None]] = field(default_factory=list)
    warnings: dict[str, int] = field(default_factory=dict)
    tracking_rms_deg: dict[str, float] = field(default_factory=dict)
    tracking_max_deg: dict[str, float] = field(default_factory=dict)
    t: object = None  # numpy arrays of the physics run, at the trajectory's rate
    q: object = None

    @property
    def collision_pairs(self) -> set[tuple[str, str]]:
        return {(c.body1, c.body2) for c in self.collisions}


def run_physics(
    perf: Performance, *, trajectory: Trajectory | None = None, physics_rate: float = 500.0
) -> PhysicsReport:
    """Feed the servo-model trajectory to the model's position actuators; report what happens.

    Self-collisions are contacts between two bodies of the robot (MuJoCo already ignores a body and
    its parent); each is attributed to the latest cue before it that moved a joint of either body.
    Collisions are listed once per episode (a contact that persists is one entry).
    """
    import mujoco
    import numpy as np

    model, data = load_model(perf.robot.name)
    traj = trajectory or simulate(perf, rate=100.0)
    names = traj.joints
    dt = model.opt.timestep
    substeps = max(1, int(round(1.0 / physics_rate / dt)))
    jid = {n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in names}
    aid = {n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, n) for n in names}
    missing = [n for n in names if jid[n] < 0 or aid[n] < 0]
    if missing:
        raise InputError(None, f"the MuJoCo model of {perf.robot.name} lacks joints {missing}")
    qadr = {n: model.jnt_qposadr[jid[n]] for n in names}
    body_of_joint = {n: model.jnt_bodyid[jid[n]] for n in names}
    # joints that move each body: its own and its ancestors'
    movers: dict[int, set[str]] = {}
    for b in range(model.nbody):
        s, cur = set(), b
        while cur > 0:
            s |= {n for n, jb in body_of_joint.items() if jb == cur}
            cur = model.body_parentid[cur]
        movers[b] = s
    # a cue acts from the moment its command takes effect (the show's lead), not from its note
    cue_times = sorted(
        (
            (tc, set(c.targets), k)
            for k, (c, tc) in enumerate(zip(perf.cues, command_times(perf), strict=True))
        ),
        key=lambda x: x[0],
    )

    def cause(t: float, joints: set[str]) -> int | None:
        best = None
        for ct, moved, k in cue_times:
            if ct > t + 1e-9:
                break
            if moved & joints:
                best = k
        return best

    rep = PhysicsReport()
    t0 = float(traj.t[0])
    t_end = float(traj.t[-1])
    data.qpos[:] = 0
    for n in names:
        data.qpos[qadr[n]] = math.radians(traj.q[0, names.index(n)])
        data.ctrl[aid[n]] = data.qpos[qadr[n]]
    mujoco.mj_forward(model, data)
    active: set[tuple[str, str]] = set()
    limits_active: set[str] = set()
    out_t, out_q = [], []
    t = t0
    step_dt = dt * substeps
    next_sample = t0
    sample_dt = 1.0 / traj.rate
    while t <= t_end + 1e-9:
        row = np.array([np.interp(t, traj.t, traj.q[:, i]) for i in range(len(names))])
        for i, n in enumerate(names):
            data.ctrl[aid[n]] = math.radians(row[i])
        for _ in range(substeps):
            mujoco.mj_step(model, data)
        t += step_dt
        now: set[tuple[str, str]] = set()
        for c in data.contact[: data.ncon]:
            b1, b2 = model.geom_bodyid[c.geom1], model.geom_bodyid[c.geom2]
            if b1 == 0 or b2 == 0:
                continue  # the floor and the world
            n1 = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b1)
            n2 = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b2)
            pair = tuple(sorted((n1, n2)))
            now.add(pair)
            if pair not in active:
                rep.collisions.append(
                    Contact(t, pair[0], pair[1], cause(t, movers[b1] | movers[b2]), -float(c.dist))
                )
        active = now
        over: set[str] = set()
        for k in range(data.nefc):
            if data.efc_type[k] == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT:
                if data.efc_pos[k] < -math.radians(LIMIT_TOLERANCE_DEG):
                    jn = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, data.efc_id[k])
                    over.add(jn)
                    if jn not in limits_active:
                        rep.limit_contacts.append((t, jn, cause(t, {jn})))
        limits_active = over
        if t >= next_sample - 1e-9:
            out_t.append(t)
            out_q.append([math.degrees(data.qpos[qadr[n]]) for n in names])
            next_sample += sample_dt
    for wname in dir(mujoco.mjtWarning):
        if wname.startswith("mjWARN_"):
            count = int(data.warning[int(getattr(mujoco.mjtWarning, wname))].number)
            if count:
                rep.warnings[wname] = count
    rep.t, rep.q = np.array(out_t), np.array(out_q)
    for i, n in enumerate(names):
        ref = np.interp(rep.t, traj.t, traj.q[:, i])
        diff = np.abs(rep.q[:, i] - ref)
        rep.tracking_rms_deg[n] = float(np.sqrt(np.mean(diff**2)))
        rep.tracking_max_deg[n] = float(diff.max())
    return rep
