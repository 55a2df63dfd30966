"""Video of a performance with its music: H.264 + AAC MP4 (imageio-ffmpeg's bundled ffmpeg).

Frames come from the servo model's trajectory (what the servos do, not the raw commands), posed in
the robot's MuJoCo model and rendered offscreen (``MUJOCO_GL=egl``, no display needed). Where
MuJoCo or GL is not available, or the robot has no MuJoCo model, a 2D stick figure drawn with
matplotlib takes its place, with the same command. The video lasts the performance plus ``tail``
seconds; the song, when given, is the audio track, cut to the same length and brought to
``loudness`` LUFS (ITU-R BS.1770 integrated loudness; -16 LUFS, the level web video and streaming
platforms play at, by default), its peaks kept under -1 dBFS by a soft limiter; the FluidSynth
render of a MIDI song alone sits near -40 LUFS, too quiet to hear next to other videos.
"""

from __future__ import annotations

import math
import os
import tempfile
import wave
from collections.abc import Callable
from pathlib import Path

from .._io import atomic_write
from ..errors import InputError
from ..motion.servo import Trajectory, simulate
from ..performance import Performance

AZIMUTH = {"al5a": 135.0, "khr1": -65.0}  # the side each robot is seen from
ELEVATION = -15.0


def reach_sphere(model, data, robot, samples: int = 96, seed: int = 0):
    """The centre and radius (m) of a sphere holding every robot geom (not the floor) over the
    robot's reach: home, each joint alone at its limits, and random poses within the limits of
    the joints that dance."""
    import random

    import mujoco
    import numpy as np

    names = [j.name for j in robot.joints]
    adr = {}
    for n in names:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n)
        if jid >= 0:
            adr[n] = model.jnt_qposadr[jid]
    limits = {j.name: (j.min, j.max) for j in robot.joints if j.name in adr}
    poses = [dict(robot.home)]
    for n, (lo, hi) in limits.items():
        poses += [{**robot.home, n: lo}, {**robot.home, n: hi}]
    rng = random.Random(seed)
    dancers = [j.name for j in robot.joints if j.dance and j.name in adr]
    for _ in range(samples):
        pose = dict(robot.home)
        for n in dancers:
            lo, hi = limits[n]
            pose[n] = rng.choice((lo, hi, rng.uniform(lo, hi)))
        poses.append(pose)
    body_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] != 0]
    pts = []
    for pose in poses:
        for n, a in adr.items():
            data.qpos[a] = math.radians(pose.get(n, 0.0))
        mujoco.mj_forward(model, data)
        for g in body_geoms:
            pts.append((data.geom_xpos[g].copy(), model.geom_rbound[g]))
    for n, a in adr.items():  # leave the model at home
        data.qpos[a] = math.radians(robot.home.get(n, 0.0))
    mujoco.mj_forward(model, data)
    centres = np.array([p for p, _r in pts])
    lo = (centres - np.array([[r] for _p, r in pts])).min(axis=0)
    hi = (centres + np.array([[r] for _p, r in pts])).max(axis=0)
    centre = (lo + hi) / 2
    radius = max(float(np.linalg.norm(p - centre)) + r for p, r in pts)
    return centre, radius


def frame_camera(model, data, robot, width: int, height: int, margin: float = 1.08):
    """A free camera that keeps the robot's whole reach in the picture (:func:`reach_sphere`
    seen through the narrower of the two fields of view, with ``margin``)."""
    import mujoco

    centre, radius = reach_sphere(model, data, robot)
    fovy = math.radians(model.vis.global_.fovy)
    fovx = 2 * math.atan(math.tan(fovy / 2) * width / height)
    half = min(fovy, fovx) / 2
    cam = mujoco.MjvCamera()
    mujoco.mjv_defaultFreeCamera(model, cam)
    cam.lookat[:] = centre
    cam.distance = margin * radius / math.sin(half)
    cam.azimuth = AZIMUTH.get(robot.name, 130.0)
    cam.elevation = ELEVATION
    return cam


def _frames_mujoco(perf: Performance, traj: Trajectory, times, width: int, height: int):
    os.environ.setdefault("MUJOCO_GL", "egl")
    import mujoco
    import numpy as np

    from ..sim.physics import load_model

    model, data = load_model(perf.robot.name)
    renderer = mujoco.Renderer(model, height, width)
    jid = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, n) for n in traj.joints]
    qadr = [model.jnt_qposadr[j] for j in jid]
    cam = frame_camera(model, data, perf.robot, width, height)
    opt = mujoco.MjvOption()
    try:
        for t in times:
            for i, a in enumerate(qadr):
                data.qpos[a] = math.radians(float(np.interp(t, traj.t, traj.q[:, i])))
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera=cam, scene_option=opt)
            for flag in (mujoco.mjtRndFlag.mjRND_SHADOW, mujoco.mjtRndFlag.mjRND_REFLECTION):
                renderer.scene.flags[flag] = 0
            yield renderer.render()
    finally:
        renderer.close()


ARM_COLOUR, BODY_COLOUR, HEAD_COLOUR = "#c0392b", "#34495e", "#7f8c8d"


def _draw_humanoid(ax, robot, pose: dict) -> None:
    """Front view (x right, z up, mm) of a robot with an arm model (the KHR-1): torso and hips
    from its body boxes, the arms from :func:`melomotion.gestures.collision.arm_points`, the head
    tilting and panning, the legs still (they do not dance)."""
    from matplotlib.patches import Circle, Rectangle

    from ..gestures.collision import arm_points

    geo = robot.geometry
    for box in geo.get("body_boxes_mm", {}).values():
        (x0, x1), (z0, z1) = box["x"], box["z"]
        ax.add_patch(Rectangle((x0, z0), x1 - x0, z1 - z0, color=BODY_COLOUR, zorder=2))
    hips = geo.get("body_boxes_mm", {}).get("hips", {"x": [-40, 40], "z": [-30, 0]})
    for x in (hips["x"][0] / 2, hips["x"][1] / 2):
        ax.plot([x, x], [hips["z"][0], hips["z"][0] - 100], "-", lw=6, color="#95a5a6", zorder=1)
    top = max((b["z"][1] for b in geo.get("body_boxes_mm", {}).values()), default=100)
    tilt = math.radians(pose.get("head_tilt", 0.0))
    pan = math.radians(pose.get("head_pan", 0.0))
    ax.add_patch(Circle((0, top + 28), 24, color=HEAD_COLOUR, zorder=2))
    ax.plot(
        [16 * math.sin(pan)], [top + 28 + 12 * math.sin(tilt)], "s", ms=5, color="#2980b9", zorder=3
    )
    width = 2 * float(geo.get("link_radius_mm", 10))
    for arm in geo.get("arms", {}).values():
        s, e, h = arm_points(arm, pose)
        ax.plot(
            [s[0], e[0], h[0]],
            [s[2], e[2], h[2]],
            "-o",
            lw=width / 2,
            ms=width / 3,
            color=ARM_COLOUR,
            solid_capstyle="round",
            zorder=4,
        )
    ax.set_xlim(-220, 220)
    ax.set_ylim(-150, 230)


def _draw_arm(ax, robot, pose: dict) -> None:
    """Side view (mm) of an arm robot with link lengths (the AL5A): the base, the upper arm
    turned by the shoulder (0: straight up), the forearm by the elbow, the gripper turned by the
    head's roll; a dial at the top right shows the base's pan."""
    from matplotlib.patches import Circle, Rectangle

    links = robot.geometry["links_mm"]
    base_h, upper, fore = (float(links[k]) for k in ("base_height", "upper_arm", "forearm"))
    ax.add_patch(Rectangle((-35, 0), 70, base_h, color=BODY_COLOUR, zorder=2))
    a1 = math.radians(pose.get("shoulder", 0.0))
    a2 = a1 + math.radians(pose.get("elbow", 0.0))
    sx, sz = 0.0, base_h
    ex, ez = sx - upper * math.sin(a1), sz + upper * math.cos(a1)
    hx, hz = ex - fore * math.sin(a2), ez + fore * math.cos(a2)
    ax.plot(
        [sx, ex, hx],
        [sz, ez, hz],
        "-o",
        lw=7,
        ms=6,
        color=ARM_COLOUR,
        solid_capstyle="round",
        zorder=4,
    )
    roll = math.radians(pose.get("head", 0.0))
    gx, gz = 18 * math.cos(roll), 18 * math.sin(roll)
    ax.plot([hx - gx, hx + gx], [hz - gz, hz + gz], "-", lw=5, color=HEAD_COLOUR, zorder=5)
    reach = base_h + upper + fore
    r = 0.12 * reach
    cx, cz = 1.05 * (upper + fore) - 1.3 * r, 0.85 * reach
    ax.add_patch(Circle((cx, cz), r, fill=False, color=BODY_COLOUR, lw=1.5))
    pan = math.radians(pose.get("base", 0.0))
    ax.plot(
        [cx, cx + r * math.sin(pan)], [cz, cz + r * math.cos(pan)], "-", lw=2.5, color=ARM_COLOUR
    )
    ax.text(cx, cz - 1.35 * r, "base pan", ha="center", fontsize=8)
    ax.set_xlim(-1.05 * (upper + fore), 1.05 * (upper + fore))
    ax.set_ylim(-0.05 * reach, 1.05 * reach)


def _draw_groups(ax, robot, pose: dict, names: list[str]) -> None:
    """A robot without geometry: a chain per joint group, each joint a link turned by its angle."""
    groups: dict[str, list[str]] = {}
    for n in names:
        groups.setdefault(robot.joint(n).group, []).append(n)
    for g, (name, js) in enumerate(groups.items()):
        x, y, heading = g * 2.4, -1.0, math.pi / 2
        xs, ys = [x], [y]
        for n in js:
            heading += math.radians(pose.get(n, 0.0))
            x += math.cos(heading) * 1.8 / len(js)
            y += math.sin(heading) * 1.8 / len(js)
            xs.append(x)
            ys.append(y)
        ax.plot(xs, ys, "-o", lw=4, ms=7, color=f"C{g % 10}")
        ax.text(g * 2.4, -1.3, name, ha="center", fontsize=9)
    ax.set_xlim(-1.2, len(groups) * 2.4 - 1.2)
    ax.set_ylim(-1.4, 1.4)


def draw_pose(ax, robot, pose: dict, names: list[str] | None = None) -> None:
    """Draw ``robot`` in ``pose`` (degrees) on matplotlib axes, from its geometry: a humanoid
    from the front, an arm from the side, anything else as chains of its joint groups."""
    ax.set_aspect("equal" if robot.geometry.get("arms") or "links_mm" in robot.geometry else "auto")
    full = {**robot.home, **pose}
    if robot.geometry.get("arms"):
        _draw_humanoid(ax, robot, full)
    elif "links_mm" in robot.geometry:
        _draw_arm(ax, robot, full)
    else:
        _draw_groups(ax, robot, full, names or robot.joint_names)


def _frames_2d(perf: Performance, traj: Trajectory, times, width: int, height: int):
    """The robot drawn from its geometry (:func:`draw_pose`) in each frame, with Agg."""
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    import numpy as np

    dpi = 100
    fig = plt.figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    ax = fig.add_axes([0, 0, 1, 1])
    try:
        for t in times:
            ax.clear()
            ax.set_axis_off()
            pose = {n: float(np.interp(t, traj.t, traj.q[:, i])) for i, n in enumerate(traj.joints)}
            draw_pose(ax, perf.robot, pose, traj.joints)
            ax.text(
                0.02, 0.95, f"{perf.robot.name}  {t:6.2f} s", fontsize=10, transform=ax.transAxes
            )
            fig.canvas.draw()
            buf = np.asarray(fig.canvas.buffer_rgba())[:, :, :3]
            yield np.ascontiguousarray(buf)
    finally:
        plt.close(fig)


def gl_available(robot_name: str) -> bool:
    """Whether MuJoCo can render this robot offscreen here."""
    try:
        os.environ.setdefault("MUJOCO_GL", "egl")
        import mujoco

        from ..sim.physics import load_model

        model, _ = load_model(robot_name)
        r = mujoco.Renderer(model, 32, 32)
        r.close()
        return True
    except Exception:  # noqa: BLE001 - no mujoco, no GL, no model: fall back
        return False


def _write_wav(path: Path, samples, sr: int, seconds: float) -> None:
    import numpy as np

    n = int(round(seconds * sr))
    data = samples[:n]
    if len(data) < n:
        data = np.concatenate([data, np.zeros((n - len(data), data.shape[1]), data.dtype)])
    pcm = (np.clip(data, -1, 1) * 32767).astype("<i2")
    with wave.open(str(path), "wb") as w:
        w.setnchannels(pcm.shape[1])
        w.setsampwidth(2)
        w.setframerate(sr)
        w.writeframes(pcm.tobytes())


LOUDNESS_LUFS = -16.0
PEAK_CEILING = 10 ** (-1 / 20)  # -1 dBFS


def normalise_loudness(samples, sr: int, target_lufs: float = LOUDNESS_LUFS):
    """``samples`` brought to ``target_lufs`` integrated loudness, peaks softly limited under
    -1 dBFS; ``(samples, gain_db)``. Silence is returned unchanged."""
    import numpy as np

    from ..music.level import integrated_loudness

    x = np.asarray(samples, np.float64)
    now = integrated_loudness(x, sr)
    if not np.isfinite(now):
        return samples, 0.0
    gain_db = target_lufs - now
    y = x * 10 ** (gain_db / 20)
    knee = 0.7 * PEAK_CEILING
    over = np.abs(y) > knee
    if over.any():  # soft limiter above the knee: tanh toward the ceiling
        room = PEAK_CEILING - knee
        y[over] = np.sign(y[over]) * (knee + room * np.tanh((np.abs(y[over]) - knee) / room))
    return y.astype(np.float32), float(gain_db)


def render_video(
    perf: Performance,
    path: str | os.PathLike,
    *,
    audio: str | os.PathLike | None = None,
    loudness: float | None = LOUDNESS_LUFS,
    size: tuple[int, int] = (640, 480),
    fps: float = 30.0,
    tail: float = 1.0,
    renderer: str = "auto",
    progress: Callable[[int, int], None] | None = None,
) -> dict:
    """Render ``perf`` to an MP4 file; return what was done (renderer, frames, seconds, the
    sound track's gain). ``loudness``: the sound track's integrated loudness in LUFS (``None``:
    as the song is)."""
    import imageio_ffmpeg

    width, height = size
    if width % 16 or height % 16 or not (64 <= width <= 3840 and 64 <= height <= 2160):
        raise InputError(
            None, f"size must be a multiple of 16 in 64..3840 x 64..2160, got {width}x{height}"
        )
    if not 1 <= fps <= 120:
        raise InputError(None, f"fps must be 1..120, got {fps:g}")
    if renderer not in ("auto", "mujoco", "2d"):
        raise InputError(None, f"renderer must be auto, mujoco or 2d, got {renderer!r}")
    duration = perf.duration_s + tail
    traj = simulate(perf, rate=max(fps * 2, 100.0), tail=tail + 0.5)
    n = int(math.ceil(duration * fps - 1e-9))
    times = [k / fps for k in range(n)]
    use = renderer
    if use == "auto":
        use = "mujoco" if gl_available(perf.robot.name) else "2d"
    frames = (_frames_mujoco if use == "mujoco" else _frames_2d)(perf, traj, times, width, height)
    samples, gain_db = None, 0.0
    if audio is not None:
        from ..music.synth import song_audio

        samples, sr, _how = song_audio(audio)
        samples = samples[: int(round(n / fps * sr))]
        if loudness is not None:
            samples, gain_db = normalise_loudness(samples, sr, loudness)

    def write(tmp: Path) -> None:
        with tempfile.TemporaryDirectory() as td:
            wav = None
            if samples is not None:
                wav = Path(td) / "audio.wav"
                _write_wav(wav, samples, sr, n / fps)
            writer = imageio_ffmpeg.write_frames(
                str(tmp),
                (width, height),
                fps=fps,
                codec="libx264",
                macro_block_size=16,
                audio_path=str(wav) if wav else None,
                audio_codec="aac" if wav else None,
                output_params=["-f", "mp4"],
                ffmpeg_log_level="error",
            )
            writer.send(None)
            for k, frame in enumerate(frames):
                writer.send(frame)
                if progress is not None:
                    progress(k + 1, n)
            writer.close()

    atomic_write(path, write)
    return {
        "renderer": use,
        "frames": n,
        "seconds": n / fps,
        "audio": samples is not None,
        "audio_gain_db": gain_db,
    }
