#!/usr/bin/env python3
"""Term-by-term parity of lift's Playground tasks with upstream MuJoCo Playground.

Runs upstream (MJX, jax on the CPU, `impl="jax"`) and lift (`lift env rollout`) on the same task
and policy, and prints, for every reward term, the mean of the *scaled* term (scale · r_k, the
value upstream stores as `metrics["reward/<term>"]`) over the first `--window` control steps of
every episode, each with its standard error (clustered by episode), their ratio, and the mean
episode length. It also evaluates lift's reward terms (the CPU f64 oracle) on the
same states recorded upstream (`lift env terms`), which separates formula differences from
physics differences.

This script installs nothing. It needs, in the Python that runs it:
    pip install playground        # MuJoCo Playground 0.2.0, with mujoco, mujoco-mjx, jax
and a lift binary (`cargo build --release`; `--lift PATH`).

Upstream loads meshes from mujoco_menagerie, which it clones from GitHub on first use. Where
GitHub cannot be reached, give `--menagerie DIR` with a checkout of
google-deepmind/mujoco_menagerie, or `--placeholder-meshes DIR`: that writes a 1 cm cube STL
under every mesh file name the two feet-only task models reference, and uses DIR as the
menagerie. The feet-only models use meshes only for visual geoms (contype = conaffinity = 0,
and every body has an explicit <inertial>), so the placeholders leave dynamics, contacts and
sensors unchanged; the script checks those two conditions on the compiled model and refuses
to run if either fails.

Usage:
    python scripts/playground_parity.py --robot t1 --policy zero --placeholder-meshes /tmp/menagerie
    python scripts/playground_parity.py --placeholder-meshes /tmp/menagerie --cache /tmp/pgcache --markdown docs/tasks.md
        # regenerates the tables between the markers in docs/tasks.md

Exit status 0 whatever the verdicts (this is a measuring tool, not a test); 2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROBOTS = {
    # robot: (upstream registry name, lift task, menagerie folder)
    "t1": ("T1JoystickFlatTerrain", "t1-joystick", "booster_t1"),
    "g1": ("G1JoystickFlatTerrain", "g1-joystick", "unitree_g1"),
}


def fail(msg: str) -> None:
    print(f"playground_parity: {msg}", file=sys.stderr)
    sys.exit(2)


# --------------------------------------------------------------------------- placeholder meshes


def cube_stl(half: float = 0.005) -> bytes:
    """A closed binary STL cube (12 triangles, outward normals)."""
    h = half
    v = [(x, y, z) for x in (-h, h) for y in (-h, h) for z in (-h, h)]
    # faces as quads of vertex indices, counter-clockwise seen from outside
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    tris = []
    for a, b, c, d in quads:
        tris += [(a, b, c), (a, c, d)]
    out = bytearray(b"lift placeholder mesh".ljust(80, b" "))
    out += struct.pack("<I", len(tris))
    for t in tris:
        p = [np.array(v[i]) for i in t]
        n = np.cross(p[1] - p[0], p[2] - p[0])
        n = n / np.linalg.norm(n)
        out += struct.pack("<3f", *n)
        for q in p:
            out += struct.pack("<3f", *q)
        out += struct.pack("<H", 0)
    return bytes(out)


def mesh_files(xml_dir: Path) -> dict[str, list[str]]:
    """Mesh file names per menagerie folder referenced by the task XMLs in xml_dir."""
    found: dict[str, list[str]] = {}
    for xml in xml_dir.glob("*.xml"):
        for m in re.finditer(r'file="[^"]*mujoco_menagerie/([^/"]+)/assets/([^"]+)"', xml.read_text()):
            found.setdefault(m.group(1), [])
            if m.group(2) not in found[m.group(1)]:
                found[m.group(1)].append(m.group(2))
    return found


def make_placeholders(root: Path, playground_src: Path) -> None:
    cube = cube_stl()
    n = 0
    for robot in ("t1", "g1"):
        for folder, names in mesh_files(playground_src / "locomotion" / robot / "xmls").items():
            d = root / folder / "assets"
            d.mkdir(parents=True, exist_ok=True)
            for name in names:
                p = d / name
                if not p.exists():
                    p.write_bytes(cube)
                    n += 1
    print(f"placeholder meshes: {n} written under {root}", file=sys.stderr)


def check_meshes_inert(mj_model) -> None:
    """Refuse placeholder-sensitive models: every mesh geom must be collision-free and every
    body's inertia must come from an explicit <inertial> (not from its geoms)."""
    import mujoco

    for g in range(mj_model.ngeom):
        if mj_model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            if mj_model.geom_contype[g] or mj_model.geom_conaffinity[g]:
                fail(f"mesh geom {g} collides (contype/conaffinity != 0): placeholder meshes would change contacts")


# --------------------------------------------------------------------------- upstream


def upstream_env(robot: str, menagerie: Path | None):
    from mujoco_playground._src import mjx_env

    if menagerie is not None:
        mjx_env.MENAGERIE_PATH = menagerie
    from mujoco_playground import registry

    name = ROBOTS[robot][0]
    env = registry.load(name, config_overrides={"impl": "jax"})
    check_meshes_inert(env.mj_model)
    check_inertia_explicit(env)
    return env


def check_inertia_explicit(env) -> None:
    """Recompile the task XML with inertiafromgeom="false": a body whose inertia came from its
    (placeholder) geoms would then fail to compile or change mass."""
    import mujoco

    xml = Path(env.xml_path).read_text()
    if "inertiafromgeom" in xml:
        fail(f"{env.xml_path}: sets inertiafromgeom; cannot check the placeholders")
    # the scene includes the robot file; patch the robot file in the asset dict
    assets = dict(env._model_assets)
    patched = 0
    for k, v in list(assets.items()):
        if k.endswith(".xml") and b"<compiler" in v:
            assets[k] = v.replace(b"<compiler ", b'<compiler inertiafromgeom="false" ', 1)
            patched += 1
    if patched == 0:
        fail("no <compiler> element found in the task's XML files")
    try:
        m = mujoco.MjModel.from_xml_string(xml, assets=assets)
    except Exception as e:  # noqa: BLE001
        fail(f"task model without geom inertia does not compile ({e}): placeholders unsafe")
    ref = env.mj_model
    if not (np.allclose(m.body_mass, ref.body_mass) and np.allclose(m.body_inertia, ref.body_inertia)):
        fail("a body's inertia comes from its geoms: placeholder meshes would change dynamics")


def install_capture() -> dict:
    """Replace Playground's substep loop by the same loop that also hands out the state before
    the last substep. MuJoCo's mj_step computes positions, sensors, contacts, qacc and
    actuator forces at the state it starts from and then integrates, so after a control step
    upstream's site positions and sensors belong to that state (2 ms before `qpos`), while its
    joint-angle terms read the integrated `qpos`."""
    from mujoco import mjx
    from mujoco_playground._src import mjx_env
    import jax

    capture: dict = {}

    def step(model, data, action, n_substeps=1):
        def single(d, _):
            return mjx.step(model, d.replace(ctrl=action)), None

        data = jax.lax.scan(single, data, (), n_substeps - 1)[0] if n_substeps > 1 else data
        capture["q"], capture["v"] = data.qpos, data.qvel
        return single(data, None)[0]

    mjx_env.step = step
    return capture


def upstream_rollout(env, policy: str, n_envs: int, steps: int, seed: int, record_envs: int = 0, record_steps: int = 0):
    """Scaled reward terms [steps][envs][K], done [steps][envs] (episodes auto-reset), and, for
    the first `record_envs` envs over the first `record_steps` steps, the recorded states (the
    task state each step started from and the MuJoCo state it reached, with upstream's terms)."""
    import jax
    import jax.numpy as jp

    keys = sorted(env._config.reward_config.scales.keys())
    nu = env.action_size
    capture = install_capture()

    def reset(rng):
        return env.reset(rng)

    def step(state, action, rng):
        pre = dict(state.info)  # upstream's step assigns into state.info: keep the old entries
        nxt = env.step(state, action)
        q_prev, v_prev = capture["q"], capture["v"]
        fresh = env.reset(rng)
        done = nxt.done > 0
        terms = jp.stack([nxt.metrics[f"reward/{k}"] for k in keys])
        rec = {
            "q": nxt.data.qpos, "v": nxt.data.qvel, "q_prev": q_prev, "v_prev": v_prev, "qacc": nxt.data.qacc,
            "actuator_force": nxt.data.actuator_force,
            "command": pre["command"], "phase": pre["phase"], "air_time": pre["feet_air_time"],
            "last_contact": pre["last_contact"].astype(jp.float32), "swing_peak": pre["swing_peak"],
            "last_action": pre["last_act"], "action": action, "step": pre["step"],
        }
        cont = jax.tree.map(lambda a, b: jp.where(done, a, b), fresh, nxt)
        return cont, terms, nxt.done, rec

    rng = jax.random.PRNGKey(seed)
    rng, sub = jax.random.split(rng)
    state = jax.jit(jax.vmap(reset))(jax.random.split(sub, n_envs))
    vstep = jax.jit(jax.vmap(step))
    all_terms = np.zeros((steps, n_envs, len(keys)), np.float64)
    all_done = np.zeros((steps, n_envs), bool)
    records = []
    t0 = time.time()
    t_compile = 0.0
    for t in range(steps):
        rng, ka, kr = jax.random.split(rng, 3)
        if policy == "zero":
            act = jp.zeros((n_envs, nu))
        else:
            act = jax.random.uniform(ka, (n_envs, nu), minval=-1.0, maxval=1.0)
        state, terms, done, rec = vstep(state, act, jax.random.split(kr, n_envs))
        all_terms[t] = np.asarray(terms)
        all_done[t] = np.asarray(done) > 0
        if t < record_steps:
            rec = {k: np.asarray(v)[:record_envs] for k, v in rec.items()}
            for e in range(record_envs):
                row = {k: (v[e].tolist() if v[e].ndim else v[e].item()) for k, v in rec.items()}
                row["upstream"] = {"env": e, "t": t, "terms": dict(zip(keys, all_terms[t, e].tolist()))}
                records.append(row)
        if t == 0:
            t_compile = time.time() - t0
    print(
        f"upstream {env.__class__.__name__} {policy}: {steps} steps × {n_envs} envs, "
        f"compile {t_compile:.0f} s, run {time.time() - t0 - t_compile:.0f} s",
        file=sys.stderr,
    )
    return keys, all_terms, all_done, records


def cached_upstream(a, env, robot: str, policy: str, states: bool):
    """upstream_rollout, kept under --cache (keyed by every setting and the versions): the
    statistics run (`--envs` × `--steps`, nothing recorded) or, with `states`, the recording run
    (`--state-envs` × `--state-steps`, every step recorded)."""
    import importlib.metadata as md

    n, steps, rec = (a.state_envs, a.state_steps, a.state_envs) if states else (a.envs, a.steps, 0)
    if a.cache is None:
        return upstream_rollout(env, policy, n, steps, a.seed, rec, steps if rec else 0)
    tag = (
        f"{robot}-{policy}-e{n}-s{steps}-seed{a.seed}{'-states' if states else ''}"
        f"-pg{md.version('playground')}-mj{md.version('mujoco')}"
    )
    npz, js = a.cache / f"{tag}.npz", a.cache / f"{tag}.states.json"
    if npz.exists() and js.exists():
        z = np.load(npz)
        print(f"upstream {robot} {policy}: from the cache {npz}", file=sys.stderr)
        return list(z["keys"]), z["terms"], z["done"], json.loads(js.read_text())
    keys, terms, done, recs = upstream_rollout(env, policy, n, steps, a.seed, rec, steps if rec else 0)
    a.cache.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(npz, keys=np.array(keys), terms=terms, done=done)
    js.write_text(json.dumps(recs))
    return keys, terms, done, recs


def states_header(env) -> dict:
    import mujoco

    m = env.mj_model
    joints = [m.joint(j).name for j in range(m.njnt)]
    if m.jnt_type[0] != mujoco.mjtJoint.mjJNT_FREE or any(m.jnt_type[1:] == mujoco.mjtJoint.mjJNT_FREE):
        fail("upstream model: expected one free joint, first")
    act = [m.joint(m.actuator_trnid[a, 0]).name for a in range(m.nu)]
    return {"joints": joints, "actuator_joints": act, "source": {"task": env.__class__.__module__}}


# Upstream terms that read the integrated joint angles (`data.qpos[7:]`, `qpos[2]`); every other
# term reads positions, sensors and contacts of the state before the last substep.
QPOS_TERMS = {"pose", "joint_deviation_hip", "joint_deviation_knee", "dof_pos_limits", "stand_still", "base_height"}


def lift_terms(lift: str, task: str, header: dict, records: list) -> tuple[list, dict]:
    with tempfile.TemporaryDirectory() as tmp:
        src, out = Path(tmp) / "states.jsonl", Path(tmp) / "terms.jsonl"
        src.write_text("\n".join(json.dumps(x) for x in [header] + records) + "\n")
        cfg = Path(tmp) / "overrides.toml"
        cfg.write_text(LIFT_OVERRIDES)
        cmd = [lift, "env", "terms", task, "--states", str(src), "--config", str(cfg), "--out", str(out)]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            fail(f"{' '.join(cmd[:4])}: {r.stderr.strip()}")
        lines = [json.loads(l) for l in out.read_text().splitlines()]
    return lines[:-1], lines[-1]["scales"]


def compare_states(lift: str, task: str, header: dict, records: list, keys: list):
    """lift's oracle on upstream's recorded states: per term, the share of states that agree
    (|Δ| ≤ 1e-4 + 1e-3·|upstream|, scaled values), the largest |Δ| and both means. Each term is
    evaluated at the state upstream read it from (QPOS_TERMS at the reached state, the others
    at the state before the last substep)."""
    def at(qk, vk):
        rows = []
        for x in records:
            y = {k: v for k, v in x.items() if k not in ("q_prev", "v_prev")}
            y["q"], y["v"] = x[qk], x[vk]
            rows.append(y)
        return rows

    reached, scales = lift_terms(lift, task, header, at("q", "v"))
    before, _ = lift_terms(lift, task, header, at("q_prev", "v_prev"))
    res = {}
    for k in keys:
        lines = reached if k in QPOS_TERMS else before
        li = np.array([scales[k] * x["terms"][k] for x in lines])
        up = np.array([x["upstream"]["terms"][k] for x in lines])
        d = np.abs(li - up)
        ok = d <= 1e-4 + 1e-3 * np.abs(up)
        worst = int(np.argmax(d))
        res[k] = {
            "agree": float(ok.mean()), "max_abs": float(d.max()), "lift_mean": float(li.mean()),
            "upstream_mean": float(up.mean()), "worst": lines[worst]["upstream"],
            "worst_lift": float(li[worst]), "worst_upstream": float(up[worst]),
        }
    return res


def contact_force_definitions(env, records, scale: float, threshold: float):
    """G1's contact_force term two ways on the same MuJoCo states (MuJoCo C, mj_forward with
    the step's motor targets): from upstream's `force` sensors at the foot sites (the force the
    ankle-roll link's parent exerts, in the site frame) and from the ground reaction on each foot
    (lift's definition), projected on the site's z axis. Returns both means (scaled) and the
    mean |F_z| of each."""
    import mujoco

    m = env.mj_model
    d = mujoco.MjData(m)
    floor = m.geom("floor").id
    sides = []
    for side in ("left", "right"):
        foot_geoms = {g for g in range(m.ngeom) if m.geom_bodyid[g] == m.site(f"{side}_foot").bodyid[0]}
        sides.append((m.site(f"{side}_foot").id, f"{side}_foot_force", foot_geoms))
    default = np.array(m.keyframe("knees_bent").qpos[7:])
    sensor_cost, grf_cost, fz_sensor, fz_grf = [], [], [], []
    f6 = np.zeros(6)
    for r in records:
        d.qpos[:] = r["q"]
        d.qvel[:] = r["v"]
        d.ctrl[:] = default + np.array(r["action"]) * env._config.action_scale
        mujoco.mj_forward(m, d)
        cs = cg = 0.0
        for site, sensor, geoms in sides:
            fz_s = d.sensor(sensor).data[2]
            zaxis = d.site_xmat[site].reshape(3, 3)[:, 2]
            grf = np.zeros(3)
            for i in range(d.ncon):
                c = d.contact[i]
                if {c.geom1, c.geom2} & geoms and floor in (c.geom1, c.geom2):
                    mujoco.mj_contactForce(m, d, i, f6)
                    fw = c.frame.reshape(3, 3).T @ f6[:3]  # contact frame -> world
                    # the force acts on geom2 from geom1; make it the force on the foot
                    grf += fw if c.geom2 in geoms else -fw
            fz_g = float(grf @ zaxis)
            cs += max(abs(fz_s) - threshold, 0.0)
            cg += max(abs(fz_g) - threshold, 0.0)
            fz_sensor.append(abs(fz_s))
            fz_grf.append(abs(fz_g))
        sensor_cost.append(scale * cs)
        grf_cost.append(scale * cg)
    return {
        "sensor_term": float(np.mean(sensor_cost)), "grf_term": float(np.mean(grf_cost)),
        "sensor_fz": float(np.mean(fz_sensor)), "grf_fz": float(np.mean(fz_grf)), "states": len(records),
    }


def states_table(robot, policy, res, n):
    rows = [
        f"### {robot.upper()} `{ROBOTS[robot][1]}`, {policy} policy: lift's oracle on {n} states recorded upstream\n\n"
        "Scaled terms of the same states: share of states where |Δ| ≤ 1e-4 + 1e-3·|upstream|, largest |Δ|, means.\n\n"
        "| term | agree | max \\|Δ\\| | lift mean | upstream mean |\n|---|---|---|---|---|"
    ]
    for k, v in res.items():
        if v["max_abs"] == 0 and v["upstream_mean"] == 0:
            continue
        note = " (needs lift's contact solver: not comparable)" if k == "contact_force" else ""
        rows.append(
            f"| {k}{note} | {100 * v['agree']:.1f} % | {v['max_abs']:.2g} | {v['lift_mean']:+.4f} | {v['upstream_mean']:+.4f} |"
        )
    return "\n".join(rows) + "\n"


# --------------------------------------------------------------------------- lift


# Upstream's registry environments have no domain randomization (Playground applies it in its
# training wrapper); lift's presets do, so lift runs with it off.
LIFT_OVERRIDES = "[task]\ndomain_randomization = false\n"


def lift_rollout(lift: str, task: str, policy: str, n_envs: int, steps: int, seed: int):
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "rollout.jsonl"
        cfg = Path(tmp) / "overrides.toml"
        cfg.write_text(LIFT_OVERRIDES)
        cmd = [
            lift, "env", "rollout", task, "--envs", str(n_envs), "--steps", str(steps),
            "--policy", policy, "--seed", str(seed), "--config", str(cfg),
            "--record", ",".join(str(e) for e in range(n_envs)), "--out", str(out),
        ]
        t0 = time.time()
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            fail(f"{' '.join(cmd[:4])}: {r.stderr.strip().splitlines()[-1] if r.stderr.strip() else r.returncode}")
        lines = [json.loads(l) for l in out.read_text().splitlines()]
    summary = lines[-1]
    scales = summary["scales"]
    keys = sorted(scales)
    terms = np.zeros((steps, n_envs, len(keys)))
    done = np.zeros((steps, n_envs), bool)
    for row in lines[:-1]:
        t, e = row["step"], row["env"]
        terms[t, e] = [scales[k] * row["terms"][k] for k in keys]
        done[t, e] = row["terminated"] or row["truncated"]
    print(f"lift {task} {policy}: {steps} steps × {n_envs} envs, {time.time() - t0:.0f} s", file=sys.stderr)
    return keys, terms, done


# --------------------------------------------------------------------------- statistics


def window_stats(terms: np.ndarray, done: np.ndarray, window: int):
    """Mean per step of each term over the first `window` steps of every episode, with the
    standard error clustered by episode, and the mean length of ended episodes."""
    steps, n_envs, k = terms.shape
    sums, counts, nonzero = [], [], []
    lengths = []
    for e in range(n_envs):
        t0 = 0
        while t0 < steps:
            ends = np.nonzero(done[t0:, e])[0]
            t1 = t0 + ends[0] + 1 if len(ends) else steps
            if len(ends):
                lengths.append(t1 - t0)
            w = terms[t0 : min(t1, t0 + window), e]
            sums.append(w.sum(axis=0))
            nonzero.append((w != 0).sum(axis=0))
            counts.append(len(w))
            t0 = t1
    sums, counts = np.array(sums), np.array(counts, float)
    nz = np.array(nonzero).sum(axis=0)
    n = counts.sum()
    mean = sums.sum(axis=0) / n
    resid = sums - counts[:, None] * mean
    se = np.sqrt((resid**2).sum(axis=0)) / n
    return {
        "mean": mean, "se": se, "samples": int(n), "episodes": len(counts),
        # share of samples where the term is not 0, and its mean there (events: landings, hits)
        "nonzero": nz / n, "mean_nonzero": np.where(nz > 0, sums.sum(axis=0) / np.maximum(nz, 1), 0.0),
        "mean_length": float(np.mean(lengths)) if lengths else float("nan"),
        "length_se": float(np.std(lengths) / math.sqrt(len(lengths))) if len(lengths) > 1 else float("nan"),
        "ended": len(lengths),
    }


def verdict(lm, ls, um, us):
    ratio = lm / um if abs(um) > 0 else float("nan")
    z = abs(lm - um) / math.sqrt(ls**2 + us**2) if (ls > 0 or us > 0) else (0.0 if lm == um else float("inf"))
    ok = (abs(um) > 0 and abs(ratio - 1) <= 0.10) or z <= 2.0
    return ratio, z, ok


def table(robot, policy, keys, up, li, window):
    rows = []
    head = (
        f"### {robot.upper()} `{ROBOTS[robot][1]}`, {policy} policy: scaled terms, mean over the first "
        f"{window} steps of every episode (± s.e., clustered by episode)\n\n"
        f"upstream {up['samples']} samples / {up['episodes']} episodes; lift {li['samples']} / {li['episodes']}\n\n"
        "| term | lift | upstream | ratio | z | within | ≠ 0: lift / upstream | mean where ≠ 0: lift / upstream |\n"
        "|---|---|---|---|---|---|---|---|"
    )
    rows.append(head)
    bad = []
    for i, k in enumerate(keys):
        lm, ls, um, us = li["mean"][i], li["se"][i], up["mean"][i], up["se"][i]
        if lm == 0 and um == 0 and ls == 0 and us == 0:
            continue
        ratio, z, ok = verdict(lm, ls, um, us)
        if not ok:
            bad.append(k)
        rows.append(
            f"| {k} | {lm:+.4f} ± {ls:.4f} | {um:+.4f} ± {us:.4f} | {ratio:.2f} | {z:.1f} | {'yes' if ok else '**no**'} "
            f"| {100 * li['nonzero'][i]:.1f} % / {100 * up['nonzero'][i]:.1f} % "
            f"| {li['mean_nonzero'][i]:+.3g} / {up['mean_nonzero'][i]:+.3g} |"
        )
    rows.append(
        f"| episode length (ended) | {li['mean_length']:.1f} ± {li['length_se']:.1f} ({li['ended']}) | "
        f"{up['mean_length']:.1f} ± {up['length_se']:.1f} ({up['ended']}) | "
        f"{li['mean_length'] / up['mean_length']:.2f} | | | | |"
    )
    return "\n".join(rows) + "\n", bad


# --------------------------------------------------------------------------- main

BEGIN, END = "<!-- playground_parity: begin -->", "<!-- playground_parity: end -->"


def write_markdown(path: Path, text: str) -> None:
    """Replace the text between the markers of an existing file (docs/tasks.md), or write a new
    file; atomically."""
    body = text
    if path.exists():
        old = path.read_text()
        if BEGIN in old and END in old:
            head, rest = old.split(BEGIN, 1)
            body = head + BEGIN + "\n" + text + "\n" + END + rest.split(END, 1)[1]
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(body)
    os.replace(tmp, path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robot", default="all", help="t1, g1 or all")
    ap.add_argument("--policy", default="zero,random", help="comma-separated: zero, random")
    ap.add_argument("--envs", type=int, default=128, help="upstream envs")
    ap.add_argument("--steps", type=int, default=1000, help="upstream control steps")
    ap.add_argument("--lift-envs", type=int, default=256)
    ap.add_argument("--lift-steps", type=int, default=1000)
    ap.add_argument("--window", type=int, default=20, help="first steps of each episode averaged")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--state-envs", type=int, default=16, help="envs whose states are recorded upstream (0: none)")
    ap.add_argument("--state-steps", type=int, default=100, help="steps recorded per recorded env")
    ap.add_argument("--lift", default=str(Path(__file__).resolve().parent.parent / "target/release/lift"))
    ap.add_argument("--adapter", default=None, help="LIFT_ADAPTER for the lift runs (default: as set)")
    ap.add_argument("--menagerie", type=Path, default=None, help="a mujoco_menagerie checkout")
    ap.add_argument("--placeholder-meshes", type=Path, default=None, help="write placeholder meshes here and use it as the menagerie")
    ap.add_argument("--cache", type=Path, default=None, help="keep upstream's rollouts here and reuse them")
    ap.add_argument("--upstream-only", action="store_true", help="only run (and cache) upstream")
    ap.add_argument("--markdown", type=Path, default=None, help="also write the tables to this file")
    ap.add_argument("--json", type=Path, default=None, help="also write the raw statistics as JSON")
    a = ap.parse_args()

    robots = ["t1", "g1"] if a.robot == "all" else [a.robot]
    for r in robots:
        if r not in ROBOTS:
            fail(f"--robot: unknown `{r}` (expected t1, g1 or all)")
    policies = a.policy.split(",")
    for p in policies:
        if p not in ("zero", "random"):
            fail(f"--policy: unknown `{p}` (expected zero or random)")
    if not a.upstream_only and not Path(a.lift).exists():
        fail(f"--lift: {a.lift} does not exist (cargo build --release)")
    if a.adapter:
        os.environ["LIFT_ADAPTER"] = a.adapter
    try:
        import mujoco_playground  # noqa: F401
        import jax  # noqa: F401
    except ImportError as e:
        fail(f"{e}: run `pip install playground` first (this script installs nothing)")
    from mujoco_playground._src import mjx_env

    menagerie = a.menagerie
    if a.placeholder_meshes is not None:
        make_placeholders(a.placeholder_meshes, Path(mjx_env.__file__).parent)
        menagerie = a.placeholder_meshes
    if menagerie is None and not mjx_env.MENAGERIE_PATH.exists():
        fail(
            f"mujoco_menagerie is not at {mjx_env.MENAGERIE_PATH}: upstream would clone it from GitHub. "
            "Give --menagerie DIR (a checkout) or --placeholder-meshes DIR"
        )

    import importlib.metadata as md

    out, raw = [], {}
    out.append(
        f"Generated by `scripts/playground_parity.py` ({time.strftime('%Y-%m-%d')}): upstream "
        f"playground {md.version('playground')}, mujoco {md.version('mujoco')}, jax {md.version('jax')} "
        f"(MJX `impl=\"jax\"`, CPU), {a.envs} envs × {a.steps} steps; lift {a.lift_envs} envs × {a.lift_steps} "
        f"steps; seed {a.seed}; menagerie: {'placeholder meshes' if a.placeholder_meshes else menagerie or mjx_env.MENAGERIE_PATH}.\n"
    )
    all_bad = {}
    for r in robots:
        env = upstream_env(r, menagerie)
        for p in policies:
            ukeys, ut, ud, _ = cached_upstream(a, env, r, p, states=False)
            recs = cached_upstream(a, env, r, p, states=True)[3] if a.state_envs > 0 else []
            if a.upstream_only:
                continue
            lkeys, lt, ld = lift_rollout(a.lift, ROBOTS[r][1], p, a.lift_envs, a.lift_steps, a.seed)
            missing = sorted(set(ukeys) - set(lkeys))
            if missing:
                fail(f"lift's {ROBOTS[r][1]} lacks upstream terms {missing}")
            li_idx = [lkeys.index(k) for k in ukeys]
            up = window_stats(ut, ud, a.window)
            li = window_stats(lt[:, :, li_idx], ld, a.window)
            text, bad = table(r, p, ukeys, up, li, a.window)
            out.append(text)
            all_bad[f"{r}/{p}"] = bad
            raw[f"{r}/{p}"] = {
                "keys": ukeys,
                "upstream": {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in up.items()},
                "lift": {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in li.items()},
            }
            print(text, flush=True)
            if recs:
                res = compare_states(a.lift, ROBOTS[r][1], states_header(env), recs, ukeys)
                text = states_table(r, p, res, len(recs))
                out.append(text)
                raw[f"{r}/{p}"]["states"] = res
                if r == "g1":
                    cf = contact_force_definitions(
                        env, recs, env._config.reward_config.scales["contact_force"],
                        env._config.reward_config.max_contact_force,
                    )
                    raw[f"{r}/{p}"]["contact_force_definitions"] = cf
                    text += (
                        f"\ncontact_force on the same {cf['states']} states in MuJoCo C (mj_forward): from the foot `force` "
                        f"sensors (upstream) {cf['sensor_term']:+.4f}, mean |F_z| {cf['sensor_fz']:.0f} N; from the ground "
                        f"reaction (lift's definition) {cf['grf_term']:+.4f}, mean |F_z| {cf['grf_fz']:.0f} N.\n"
                    )
                print(text, flush=True)
    if a.markdown:
        write_markdown(a.markdown, "\n".join(out))
    if a.json:
        a.json.write_text(json.dumps(raw, indent=1))
    for k, bad in all_bad.items():
        if bad:
            print(f"{k}: outside 10 % and 2 s.e.: {', '.join(bad)}", file=sys.stderr)


if __name__ == "__main__":
    main()
