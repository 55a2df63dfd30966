"""Physics: MuJoCo models of the built-in robots, and a performance run through them.

=====================  ==========================================================
:func:`load_model`     the MuJoCo model and data of a robot (``sim/<robot>/scene.xml``)
:func:`run_physics`    play a performance's servo trajectory through position actuators and
                       report self-collisions, joint-limit contacts and MuJoCo warnings
=====================  ==========================================================

mujoco is imported inside the functions (extra ``sim``); set ``MUJOCO_GL=egl`` before rendering
offscreen on a machine without a display (:mod:`melomotion.render.video` does).
"""

from .physics import PhysicsReport, load_model, model_path, run_physics

__all__ = ["PhysicsReport", "load_model", "model_path", "run_physics"]
