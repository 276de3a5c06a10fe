#!/usr/bin/env python3
"""MuJoCo C baseline for `lift bench sim`: steps the same mesh-free model (our URDF + sidecar,
feet-only contact spheres against a plane) with the same sim_dt and MuJoCo Playground's solver
settings (Newton, 3 iterations, 5 line-search iterations, Euler, pyramidal cone, friction 0.6),
PD position actuators at the sidecar gains, holding the first keyframe.

Prints JSON: mj_step/s on one core, and env-steps/s (10 mj_step per env-step) with one process
per core. Not a dependency of lift (pip install mujoco). Usage:
    python3 scripts/mujoco_bench.py t1_12dof [--seconds 10] [--procs 2]
"""
import argparse
import json
import multiprocessing as mp
import os
import time
import tomllib

import mujoco

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")


def set_param(obj, name, value):
    """Scalar joint parameters; MuJoCo 4 stores some (damping) as small vectors."""
    try:
        setattr(obj, name, value)
    except TypeError:
        cur = list(getattr(obj, name))
        setattr(obj, name, [value] + [0.0] * (len(cur) - 1))


def build(robot):
    side = tomllib.load(open(os.path.join(ROOT, "assets", "robots", f"{robot}.toml"), "rb"))
    spec = mujoco.MjSpec.from_file(os.path.join(ROOT, "assets", "robots", side["urdf"]))
    spec.option.timestep = 0.002
    spec.option.iterations = 3
    spec.option.ls_iterations = 5
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    spec.option.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
    root = spec.worldbody.first_body()
    root.add_freejoint()
    for g in spec.geoms:  # URDF collision primitives: not in contact (feet-only model)
        g.contype = 0
        g.conaffinity = 0
    floor = spec.worldbody.add_geom()
    floor.type = mujoco.mjtGeom.mjGEOM_PLANE
    floor.size = [0, 0, 1]
    floor.contype = 0
    floor.conaffinity = 1
    floor.friction = [0.6, 0.005, 0.0001]
    for c in side.get("contact", []):
        body = spec.body(c["link"])
        g = body.add_geom()
        g.type = mujoco.mjtGeom.mjGEOM_SPHERE
        g.size = [max(c.get("radius", 0.0), 1e-3), 0, 0]
        g.pos = c["pos"]
        g.contype = 1
        g.conaffinity = 0
        g.friction = [0.6, 0.005, 0.0001]
    for grp in side["actuator_group"]:
        for j in grp["joints"]:
            joint = spec.joint(j)
            set_param(joint, "damping", grp.get("damping", 0.0))
            set_param(joint, "armature", grp.get("armature", 0.0))
            set_param(joint, "frictionloss", grp.get("frictionloss", 0.0))
            a = spec.add_actuator()
            a.target = j
            a.trntype = mujoco.mjtTrn.mjTRN_JOINT
            a.set_to_position(kp=grp["kp"], kv=grp.get("kd", 0.0))
            if "torque_limit" in grp:
                a.forcelimited = True
                a.forcerange = [-grp["torque_limit"], grp["torque_limit"]]
    model = spec.compile()
    # The first keyframe by name, as `lift bench sim` uses (t1_12dof: feet_flat).
    keys = side.get("keyframes", {})
    key = keys[sorted(keys)[0]]
    qpos = list(key["base_pos"]) + list(key.get("base_quat", [1, 0, 0, 0])) + list(key["joints"])
    return model, qpos, key["joints"]


def run(robot, seconds, out=None):
    model, qpos, ctrl = build(robot)
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    data.ctrl[:] = ctrl
    for _ in range(200):
        mujoco.mj_step(model, data)
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for _ in range(1000):
            mujoco.mj_step(model, data)
        n += 1000
    rate = n / (time.perf_counter() - t0)
    if out is not None:
        out.put(rate)
    return rate, model, data


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("robot")
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--procs", type=int, default=os.cpu_count() or 1)
    a = ap.parse_args()
    one, model, data = run(a.robot, a.seconds)
    q = mp.Queue()
    ps = [mp.Process(target=run, args=(a.robot, a.seconds, q)) for _ in range(a.procs)]
    for p in ps:
        p.start()
    total = sum(q.get() for _ in ps)
    for p in ps:
        p.join()
    print(json.dumps({
        "robot": a.robot, "mujoco": mujoco.__version__, "nq": model.nq, "nv": model.nv,
        "ncon_at_end": int(data.ncon), "base_height_at_end": float(data.qpos[2]),
        "mj_step_per_s_one_core": one, "procs": a.procs,
        "mj_step_per_s_all_procs": total, "env_steps_per_s_all_procs": total / 10.0,
    }, indent=2))
