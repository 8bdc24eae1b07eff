#!/usr/bin/env python3
"""Work-precision benchmark: ours (Radau IIA, DOPRI5) vs OpenSim 4.6 vs MuJoCo.

Run through ``bench/opensim_mujoco/run.sh`` (makes the venv). Every system's error is
measured against its own tight reference (ours: implicit at rtol = atol = 1e-10; MuJoCo: RK4 at
0.1 ms; OpenSim: accuracy 1e-10) and plotted against its wall time per trajectory. Cases, all
on the right ankle, excitations 0.01 unless said:

  a      passive release from ankle -30 deg (1 s)
  b      tibialis anterior excitation 0.5 from neutral at rest (1 s)
  c      driven ankle sweep -30 -> +40 deg at 10 deg/s (7 s; prescribed motion)
  batch  random excitation: each muscle's excitation uniform 0-0.5, resampled every 10 ms and
         linear in between, 1 s from rest at neutral, each trajectory its own

Error: a, b, batch: the largest joint-angle difference (ankle and subtalar, degrees) on the
10 ms grid; c: the largest difference of the final tendon forces (N). The batch: median and
largest over its trajectories; wall time per trajectory on all cores (ours: simulate_batch;
MuJoCo: rollout with one MjData per thread; OpenSim: one Manager after another, one core).

Ours: the IMPORTED gait2392 model (``ankle.Model.from_osim``). OpenSim: gait2392 reduced to
the ankle (welded femur, knee, toes; ankle_r and subtalar_r as in the file; the 12 crossing
muscles). MuJoCo: the reduced MyoLeg ankle (mujoco/, Apache-2.0; rigid tendons): a different
model, so its own error and time, not its answers, are compared.

Writes ../results/work_precision.{json,md,svg}.
"""
from __future__ import annotations

import datetime
import json
import math
import os
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
OSIM = REPO / "data" / "sources" / "gait2392_thelen2003muscle.osim"
MJCF = HERE / "mujoco" / "myoankle_r.xml"
RESULTS = REPO / "bench" / "results"
RUNS = int(os.environ.get("BENCH_RUNS", "3"))
N_OURS = int(os.environ.get("BENCH_N", "400"))  # random trajectories, ours and MuJoCo
N_OPENSIM = int(os.environ.get("BENCH_N_OPENSIM", "16"))
OS_RUNS = int(os.environ.get("BENCH_RUNS_OPENSIM", "1"))  # its runs take seconds: less noise
TOLS = [1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8]
OS_ACCS = TOLS
MJ_STEPS = [5e-3, 2e-3, 1e-3, 5e-4]
MJ_INTEGRATORS = ("Euler", "implicitfast", "RK4")
U_REST = 0.01
DEG = math.pi / 180.0
GRID = 0.01  # s: error grid and input sample interval

CASES = {
    "a": {"what": "passive release from ankle -30 deg", "T": 1.0, "q0": -30.0, "tib_ant": U_REST},
    "b": {"what": "tib_ant excitation 0.5 from neutral", "T": 1.0, "q0": 0.0, "tib_ant": 0.5},
    "c": {"what": "driven sweep -30 -> +40 deg at 10 deg/s", "T": 7.0, "q0": -30.0, "tib_ant": U_REST},
}


def machine():
    cpu = "unknown"
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "nproc": os.cpu_count(),
        "cpu": cpu,
        "python": platform.python_version(),
        "platform": platform.platform(),
    }


def timed(fn, runs=RUNS):
    """Median wall seconds of `runs` calls after a warm-up, and the last result."""
    out = fn()
    ts = []
    for _ in range(runs):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), out


def grid(T):
    return np.linspace(0.0, T, int(round(T / GRID)) + 1)


def random_excitations(n, n_muscles, seed=0):
    """(n, 101, n_muscles) samples uniform in [0, 0.5] every 10 ms for 1 s."""
    return np.random.default_rng(seed).uniform(0.0, 0.5, (n, len(grid(1.0)), n_muscles))


def record(wall, err, **extra):
    return {"wall_ms": wall * 1e3, "error": err, **extra}


# ---------------------------------------------------------------------------------------------
# Ours
def ours_case_runner(m, key, method, tol):
    import ankle

    case, names = CASES[key], m.muscle_names
    t = grid(case["T"])
    u = np.full((len(t), len(names)), U_REST)
    u[:, names.index("tib_ant")] = case["tib_ant"]
    if key == "c":
        qa = (case["q0"] + 10.0 * t) * DEG

        def run():
            return ankle.prescribe(m, t, qa=qa, qs=0.0 * t, excitation=u, method=method, rtol=tol, atol=tol)

        return run
    u0 = np.full((2, len(names)), U_REST)
    x0 = list(ankle.simulate(m, [0.0, 1e-9], excitation=u0, q0=[case["q0"] * DEG, 0.0]).final_state)
    return lambda: ankle.simulate(m, t, excitation=u, method=method, rtol=tol, atol=tol, initial_state=x0)


def ours_answer(key, r, names):
    if key == "c":
        return np.array([r[f"{n}.tendon_force"][-1] for n in names])
    return np.stack([r["qa"], r["qs"]]) / DEG


def ours_cases():
    import ankle

    m = ankle.Model.from_osim(str(OSIM), 0.0)
    names = m.muscle_names
    out = {}
    for key in CASES:
        ref = ours_answer(key, ours_case_runner(m, key, "implicit", 1e-10)(), names)
        for method in ("implicit", "rk45", "rk23"):
            for tol in TOLS:
                try:
                    wall, r = timed(ours_case_runner(m, key, method, tol))
                except Exception as e:  # report, go on
                    out[f"{key}/{method}/{tol:g}"] = {"failed": repr(e)}
                    continue
                err = float(np.max(np.abs(ours_answer(key, r, names) - ref)))
                out[f"{key}/{method}/{tol:g}"] = record(wall, err, rhs=int(r.stats["rhs_evals"]))
                print(f"ours {key} {method:8s} {tol:g}: {wall * 1e3:8.3f} ms, err {err:.2e}, "
                      f"rhs {r.stats['rhs_evals']}", flush=True)
    return out


def batch_errors(q, ref, status):
    """Per-trajectory largest joint-angle error (deg) of the successful trajectories."""
    ok = status == 0
    return np.max(np.abs(q[ok] - ref[ok]), axis=(1, 2)), int(np.sum(~ok))


def summary(errs, failed, wall_per_traj, **extra):
    errs = np.asarray(errs)
    return {
        "wall_ms": wall_per_traj * 1e3,
        "error": float(np.median(errs)) if errs.size else None,
        "error_max": float(np.max(errs)) if errs.size else None,
        "error_p90": float(np.quantile(errs, 0.9)) if errs.size else None,
        "failed": failed,
        "n": int(errs.size) + failed,
        **extra,
    }


def ours_batch(u):
    import ankle

    m = ankle.Model.from_osim(str(OSIM), 0.0)
    t = grid(1.0)

    def run(method, tol):
        return ankle.simulate_batch(m, t, excitation=u, method=method, rtol=tol, atol=tol)

    def angles(r):
        return np.stack([np.asarray(r["qa"]), np.asarray(r["qs"])], axis=1) / DEG

    r_ref = run("implicit", 1e-10)
    ref = angles(r_ref)
    out = {}
    for method in ("implicit", "rk45", "rk23"):
        for tol in TOLS:
            wall, r = timed(lambda: run(method, tol))
            errs, failed = batch_errors(angles(r), ref, np.asarray(r.status) | np.asarray(r_ref.status))
            rhs = np.asarray(r.stats["rhs_evals"]) if "rhs_evals" in getattr(r, "stats", {}) else None
            out[f"{method}/{tol:g}"] = summary(
                errs, failed, wall / len(u), rhs_median=None if rhs is None else float(np.median(rhs)))
            s = out[f"{method}/{tol:g}"]
            print(f"ours batch {method:8s} {tol:g}: {s['wall_ms']:.3f} ms/traj, err med {s['error']:.2e} "
                  f"max {s['error_max']:.2e}, failed {failed}", flush=True)
    return out


# ---------------------------------------------------------------------------------------------
# MuJoCo
def mujoco_model(integrator, dt):
    import mujoco

    mj = mujoco.MjModel.from_xml_path(str(MJCF))
    mj.opt.timestep = dt
    mj.opt.integrator = {"Euler": mujoco.mjtIntegrator.mjINT_EULER,
                         "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
                         "RK4": mujoco.mjtIntegrator.mjINT_RK4}[integrator]
    return mj


class MuJoCo:
    def __init__(self):
        import mujoco

        self.mujoco = mujoco
        mj = mujoco.MjModel.from_xml_path(str(MJCF))
        self.names = [mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(mj.nu)]
        self.nu = mj.nu
        self.joints = []
        for jn in ("ankle_angle_r", "subtalar_angle_r"):
            j = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, jn)
            if j >= 0:
                self.joints.append((int(mj.jnt_qposadr[j]), int(mj.jnt_dofadr[j])))

    def start(self, mj, q0_deg, act):
        m = self.mujoco
        d = m.MjData(mj)
        d.qpos[self.joints[0][0]] = q0_deg * DEG
        d.act[:] = act
        m.mj_forward(mj, d)
        spec = m.mjtState.mjSTATE_FULLPHYSICS
        x0 = np.zeros(m.mj_stateSize(mj, spec))
        m.mj_getState(mj, d, x0, spec)
        return x0

    def controls(self, samples, dt, T):
        """Per-step controls: the piecewise-linear samples (every 10 ms) at each step's start."""
        ts = np.arange(int(round(T / dt))) * dt
        k = np.minimum((ts / GRID).astype(int), samples.shape[-2] - 2)
        w = ((ts - k * GRID) / GRID)[:, None]
        return samples[..., k, :] * (1.0 - w) + samples[..., k + 1, :] * w

    def angles_on_grid(self, state, dt, T):
        """Joint angles (deg) at the 10 ms grid from rollout states (row k: after step k + 1)."""
        every = int(round(GRID / dt))
        cols = [1 + qa for qa, _ in self.joints]
        q = state[..., every - 1::every, :][..., cols] / DEG
        return np.swapaxes(q, -1, -2)  # (..., joints, 100): t = 0.01 .. T

    def case(self, key, integrator, dt):
        from mujoco import rollout

        m, case = self.mujoco, CASES[key]
        mj = mujoco_model(integrator, dt)
        T = case["T"]
        nstep = int(round(T / dt))
        ctrl = np.full((nstep, self.nu), U_REST)
        ctrl[:, self.names.index("tibant_r")] = case["tib_ant"]
        if key != "c":
            x0 = self.start(mj, case["q0"], U_REST)
            d = m.MjData(mj)
            with rollout.Rollout(nthread=0) as ro:
                wall, (state, _) = timed(lambda: ro.rollout(mj, d, x0[None, :], ctrl[None]))
            return wall, self.angles_on_grid(state[0], dt, T)
        d = m.MjData(mj)
        qa_adr, va_adr = self.joints[0]

        def run():
            m.mj_resetData(mj, d)
            d.act[:] = U_REST
            d.ctrl[:] = ctrl[0]
            for k in range(nstep):
                d.qpos[qa_adr] = (case["q0"] + 10.0 * k * dt) * DEG
                d.qvel[:] = 0.0
                d.qvel[va_adr] = 10.0 * DEG
                m.mj_step(mj, d)
            return np.array(d.actuator_force)

        return timed(run)

    def batch(self, samples, integrator, dt):
        from mujoco import rollout

        m = self.mujoco
        mj = mujoco_model(integrator, dt)
        x0 = np.stack([self.start(mj, 0.0, s[0]) for s in samples])
        ctrl = self.controls(samples, dt, 1.0)
        nthread = os.cpu_count() or 1
        datas = [m.MjData(mj) for _ in range(nthread)]
        wall, (state, _) = timed(lambda: rollout.rollout(mj, datas, x0, ctrl))
        return wall / len(samples), self.angles_on_grid(state, dt, 1.0)


def mujoco_all(samples):
    mjb = MuJoCo()
    out = {"cases": {}, "batch": {}}
    for key in CASES:
        _, ref = mjb.case(key, "RK4", 1e-4)
        for integ in MJ_INTEGRATORS:
            for dt in MJ_STEPS:
                wall, ans = mjb.case(key, integ, dt)
                err = float(np.max(np.abs(ans - ref)))
                out["cases"][f"{key}/{integ}/{dt:g}"] = record(wall, err)
                print(f"mujoco {key} {integ:12s} {dt * 1e3:g} ms: {wall * 1e3:8.3f} ms, err {err:.2e}", flush=True)
    s = samples[..., : mjb.nu]  # the same random samples, one column per MuJoCo actuator
    _, ref = mjb.batch(s, "RK4", 1e-4)
    for integ in MJ_INTEGRATORS:
        for dt in MJ_STEPS:
            wall, q = mjb.batch(s, integ, dt)
            errs = np.max(np.abs(q - ref), axis=(1, 2))
            finite = np.isfinite(errs)
            out["batch"][f"{integ}/{dt:g}"] = summary(errs[finite], int(np.sum(~finite)), wall)
            b = out["batch"][f"{integ}/{dt:g}"]
            print(f"mujoco batch {integ:12s} {dt * 1e3:g} ms: {b['wall_ms']:.3f} ms/traj, "
                  f"err med {b['error']:.2e} max {b['error_max']:.2e}", flush=True)
    return out


# ---------------------------------------------------------------------------------------------
# OpenSim
MUSCLES_R = [
    "tib_ant_r", "ext_dig_r", "ext_hal_r", "per_tert_r", "per_brev_r", "per_long_r",
    "tib_post_r", "flex_dig_r", "flex_hal_r", "soleus_r", "med_gas_r", "lat_gas_r",
]
OS_QA = "/jointset/ankle_r/ankle_angle_r"
OS_QS = "/jointset/subtalar_r/subtalar_angle_r"


def reduced_osim_text(osim):
    """gait2392 reduced to the right ankle complex, as .osim text.

    Welds are made by REPLACING joints with WeldJoints (not by locking coordinates): femur_r
    welded to ground, knee_r replaced by a WeldJoint at the tibia pose for knee_angle_r = 0,
    mtp_r by a WeldJoint (toes welded). ankle_r and subtalar_r are the file's CustomJoints. The
    12 muscles crossing the ankle are kept; their ConditionalPathPoints (active at knee 0)
    become PathPoints. (Built by editing the document: building it object by object with the
    4.6 Python API crashed in CustomJoint's constructor.)
    """
    import xml.etree.ElementTree as ET

    full = osim.Model(str(OSIM))
    fs = full.initSystem()
    femur, tibia = full.getBodySet().get("femur_r"), full.getBodySet().get("tibia_r")
    p = tibia.findStationLocationInAnotherFrame(fs, osim.Vec3(0, 0, 0), femur)
    tib_in_femur = f"{p.get(0)!r} {p.get(1)!r} {p.get(2)!r}"
    tree = ET.parse(OSIM)
    model = tree.getroot().find("Model")
    keep_bodies = {"femur_r", "tibia_r", "talus_r", "calcn_r", "toes_r"}
    bs = model.find("BodySet/objects")
    for b in list(bs):
        if b.get("name") not in keep_bodies:
            bs.remove(b)
        else:
            for geo in b.findall("attached_geometry"):
                b.remove(geo)
    js = model.find("JointSet/objects")

    def weld(name, parent, child, p_trans):
        w = ET.Element("WeldJoint", name=name)
        ET.SubElement(w, "socket_parent_frame").text = f"{parent}_offset"
        ET.SubElement(w, "socket_child_frame").text = f"{child}_offset"
        frames = ET.SubElement(w, "frames")
        for fname, body, t in ((f"{parent}_offset", parent, p_trans), (f"{child}_offset", child, "0 0 0")):
            f = ET.SubElement(frames, "PhysicalOffsetFrame", name=fname)
            ET.SubElement(f, "socket_parent").text = "/ground" if body == "ground" else f"/bodyset/{body}"
            ET.SubElement(f, "translation").text = t
            ET.SubElement(f, "orientation").text = "0 0 0"
        return w

    mtp = js.find("CustomJoint[@name='mtp_r']")
    mtp_t = mtp.find("frames/PhysicalOffsetFrame[@name='calcn_r_offset']/translation").text
    new = [weld("femur_weld", "ground", "femur_r", "0 0 0"), weld("knee_weld", "femur_r", "tibia_r", tib_in_femur)]
    for j in list(js):
        if j.get("name") in ("ankle_r", "subtalar_r"):
            new.append(j)
        js.remove(j)
    new.append(weld("mtp_weld", "calcn_r", "toes_r", mtp_t))
    for j in new:
        js.append(j)
    fo = model.find("ForceSet/objects")
    for f in list(fo):
        if f.get("name") not in MUSCLES_R:
            fo.remove(f)
            continue
        for cpp in f.iter("ConditionalPathPoint"):
            lo, hi = (float(v) for v in cpp.find("range").text.split())
            assert lo <= 0.0 <= hi, "conditional point inactive at knee 0"
            cpp.tag = "PathPoint"
            for tag in ("socket_coordinate", "range"):
                cpp.remove(cpp.find(tag))
    for setname in ("ConstraintSet", "MarkerSet", "ContactGeometrySet", "ControllerSet", "ProbeSet", "ComponentSet"):
        s_ = model.find(f"{setname}/objects")
        if s_ is not None:
            for c in list(s_):
                s_.remove(c)
    ground = model.find("Ground")
    if ground is not None:
        for geo in ground.findall("attached_geometry"):
            ground.remove(geo)
    return ET.tostring(tree.getroot(), encoding="unicode")


class OpenSim:
    def __init__(self):
        import opensim as osim

        osim.Logger.setLevelString("error")
        osim.Logger.removeFileSink()
        self.osim = osim
        self.path = RESULTS / "gait2392_ankle_r_reduced.osim"
        RESULTS.mkdir(parents=True, exist_ok=True)
        self.path.write_text(reduced_osim_text(osim))

    def model(self, key, excitation):
        """The reduced model with excitations (name -> osim.Function) and case c's motion."""
        osim = self.osim
        r = osim.Model(str(self.path))
        ctrl = osim.PrescribedController()
        ctrl.setName("excitations")
        for i in range(r.getMuscles().getSize()):
            mus = r.getMuscles().get(i)
            ctrl.addActuator(mus)
            ctrl.prescribeControlForActuator(mus.getName(), excitation(mus.getName()))
        r.addController(ctrl)
        if key == "c":
            ca = r.getCoordinateSet().get("ankle_angle_r")
            ca.setPrescribedFunction(osim.LinearFunction(10.0 * DEG, CASES["c"]["q0"] * DEG))
            ca.setDefaultIsPrescribed(True)
            cs = r.getCoordinateSet().get("subtalar_angle_r")
            cs.setPrescribedFunction(osim.Constant(0.0))
            cs.setDefaultIsPrescribed(True)
        r.finalizeConnections()
        return r

    def start(self, model, q0_deg, act, speed=0.0):
        s0 = model.initSystem()
        cs = model.getCoordinateSet()
        cs.get("ankle_angle_r").setValue(s0, q0_deg * DEG)
        cs.get("subtalar_angle_r").setValue(s0, 0.0)
        cs.get("ankle_angle_r").setSpeedValue(s0, speed)
        for i in range(model.getMuscles().getSize()):
            mus = model.getMuscles().get(i)
            mus.setActivation(s0, act(mus.getName()))
        model.equilibrateMuscles(s0)
        return s0

    def integrate(self, model, s0, acc, T):
        osim = self.osim
        s = osim.State(s0)
        s.setTime(0.0)
        man = osim.Manager(model)
        man.setIntegratorAccuracy(acc)
        man.initialize(s)
        t0 = time.perf_counter()
        fs = man.integrate(T)
        return time.perf_counter() - t0, man, fs

    @staticmethod
    def angles_on_grid(man, T):
        """Joint angles (deg) on the 10 ms grid: cubic Hermite on the recorded steps (values and
        speeds), so the interpolation adds no error at the accuracies measured."""
        table = man.getStatesTable()
        ts = np.array(table.getIndependentColumn())
        tg = grid(T)[1:]
        out = []
        for c in (OS_QA, OS_QS):
            v = table.getDependentColumn(c + "/value").to_numpy()
            dv = table.getDependentColumn(c + "/speed").to_numpy()
            k = np.clip(np.searchsorted(ts, tg) - 1, 0, len(ts) - 2)
            h = ts[k + 1] - ts[k]
            s = (tg - ts[k]) / h
            h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
            h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
            out.append((h00 * v[k] + h10 * h * dv[k] + h01 * v[k + 1] + h11 * h * dv[k + 1]) / DEG)
        return np.array(out)

    def final_tendon_forces(self, model, fs):
        model.realizeDynamics(fs)
        return np.array([model.getMuscles().get(i).getTendonForce(fs) for i in range(model.getMuscles().getSize())])

    def case(self, key, acc):
        osim, case = self.osim, CASES[key]
        u = lambda name: osim.Constant(case["tib_ant"] if name == "tib_ant_r" else U_REST)
        model = self.model(key, u)
        s0 = self.start(model, case["q0"], lambda name: U_REST, 10.0 * DEG if key == "c" else 0.0)
        walls = []
        for _ in range(1 if acc < 1e-9 else OS_RUNS + 1):
            wall, man, fs = self.integrate(model, s0, acc, case["T"])
            walls.append(wall)
        wall = statistics.median(walls[1:] or walls)
        if key == "c":
            return wall, self.final_tendon_forces(model, fs)
        return wall, self.angles_on_grid(man, case["T"])

    def trajectory(self, samples):
        """One random-excitation trajectory at every accuracy and the reference: (walls, angles)."""
        osim = self.osim
        tg = grid(1.0)

        def excitation(name):
            f = osim.PiecewiseLinearFunction()
            for t, v in zip(tg, samples[:, MUSCLES_R.index(name)]):
                f.addPoint(float(t), float(v))
            return f

        model = self.model("b", excitation)
        s0 = self.start(model, 0.0, lambda name: float(samples[0, MUSCLES_R.index(name)]))
        out = {}
        for acc in [1e-10] + OS_ACCS:
            try:
                wall, man, _ = self.integrate(model, s0, acc, 1.0)
                out[acc] = (wall, self.angles_on_grid(man, 1.0))
            except Exception:
                out[acc] = (math.nan, None)
        return out


def opensim_all(samples):
    osb = OpenSim()
    out = {"cases": {}, "batch": {}}
    for key in CASES:
        _, ref = osb.case(key, 1e-10)
        for acc in OS_ACCS:
            try:
                wall, ans = osb.case(key, acc)
            except Exception as e:
                out["cases"][f"{key}/{acc:g}"] = {"failed": repr(e)}
                continue
            err = float(np.max(np.abs(ans - ref)))
            out["cases"][f"{key}/{acc:g}"] = record(wall, err)
            print(f"opensim {key} {acc:g}: {wall * 1e3:9.2f} ms, err {err:.2e}", flush=True)
    runs = [osb.trajectory(s) for s in samples[:N_OPENSIM]]
    for acc in OS_ACCS:
        errs, walls, failed = [], [], 0
        for r in runs:
            wall, q = r[acc]
            if q is None or r[1e-10][1] is None:
                failed += 1
                continue
            errs.append(float(np.max(np.abs(q - r[1e-10][1]))))
            walls.append(wall)
        out["batch"][f"{acc:g}"] = summary(errs, failed, statistics.median(walls) if walls else math.nan)
        b = out["batch"][f"{acc:g}"]
        print(f"opensim batch {acc:g}: {b['wall_ms']:.1f} ms/traj, err med {b['error']:.2e} "
              f"max {b['error_max']:.2e} over {len(errs)}", flush=True)
    return out


# ---------------------------------------------------------------------------------------------
# Report
def series(result):
    """{case: {label: [(wall_ms, error, setting)]}} for the figure and the table."""
    out = {k: {} for k in list(CASES) + ["batch"]}
    ours, mj, os_ = result.get("ours", {}), result.get("mujoco", {}), result.get("opensim", {})
    for key in CASES:
        for method in ("implicit", "rk45", "rk23"):
            out[key][f"ours {method}"] = [
                (r["wall_ms"], r["error"], f"{tol:g}") for tol in TOLS
                if "wall_ms" in (r := ours.get("cases", {}).get(f"{key}/{method}/{tol:g}", {}))]
        for integ in MJ_INTEGRATORS:
            out[key][f"MuJoCo {integ}"] = [
                (r["wall_ms"], r["error"], f"{dt * 1e3:g} ms") for dt in MJ_STEPS
                if "wall_ms" in (r := mj.get("cases", {}).get(f"{key}/{integ}/{dt:g}", {}))]
        out[key]["OpenSim"] = [
            (r["wall_ms"], r["error"], f"{acc:g}") for acc in OS_ACCS
            if "wall_ms" in (r := os_.get("cases", {}).get(f"{key}/{acc:g}", {}))]
    for method in ("implicit", "rk45", "rk23"):
        out["batch"][f"ours {method}"] = [
            (r["wall_ms"], r["error"], f"{tol:g}") for tol in TOLS
            if (r := ours.get("batch", {}).get(f"{method}/{tol:g}", {})).get("error") is not None]
    for integ in MJ_INTEGRATORS:
        out["batch"][f"MuJoCo {integ}"] = [
            (r["wall_ms"], r["error"], f"{dt * 1e3:g} ms") for dt in MJ_STEPS
            if (r := mj.get("batch", {}).get(f"{integ}/{dt:g}", {})).get("error") is not None]
    out["batch"]["OpenSim"] = [
        (r["wall_ms"], r["error"], f"{acc:g}") for acc in OS_ACCS
        if (r := os_.get("batch", {}).get(f"{acc:g}", {})).get("error") is not None]
    return out


def figure(result, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    s = series(result)
    fig, axes = plt.subplots(2, 2, figsize=(11, 9))
    styles = {"ours implicit": ("C0", "o-"), "ours rk45": ("C1", "s-"), "ours rk23": ("C6", "P-"), "MuJoCo Euler": ("C2", "v--"),
              "MuJoCo implicitfast": ("C4", "^--"), "MuJoCo RK4": ("C5", "D--"), "OpenSim": ("C3", "x:")}
    titles = {"a": "(a) passive release", "b": "(b) TA 0.5", "c": "(c) driven sweep, 7 s",
              "batch": "random excitation, 1 s (median over trajectories)"}
    for ax, key in zip(axes.flat, [k for k in ("a", "b", "c", "batch") if k in s]):
        for label, pts in s[key].items():
            pts = [p for p in pts if p[1] is not None and p[1] > 0 and np.isfinite(p[0])]
            if not pts:
                continue
            color, style = styles[label]
            ax.loglog([p[0] for p in pts], [p[1] for p in pts], style, color=color, label=label, ms=4)
        ax.set_title(titles[key])
        ax.set_xlabel("wall time per trajectory (ms)")
        ax.set_ylabel("final tendon-force error (N)" if key == "c" else "joint-angle error (deg)")
        ax.grid(True, which="both", alpha=0.3)
    axes.flat[0].legend(fontsize=8)
    info = result["machine"]
    fig.suptitle(f"Work-precision, {info['date']}, {info['nproc']} x {info['cpu']}", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, format="svg")


def fastest_reaching(pts, level):
    ok = [p for p in pts if p[1] is not None and p[1] <= level and np.isfinite(p[0])]
    return min(ok, key=lambda p: p[0]) if ok else None


def targets(result):
    """Where the issue's targets stand, from this run."""
    s = series(result)

    def named(key, prefix):
        return [(w, e, f"{label.split()[1]} {st}") for label, pts in s[key].items()
                if label.startswith(prefix) for (w, e, st) in pts]

    ours_b, mj_b = named("batch", "ours"), named("batch", "MuJoCo")
    rows = []
    for level in (1.0, 0.1, 0.01, 0.001):
        o, m = fastest_reaching(ours_b, level), fastest_reaching(mj_b, level)
        rows.append({"error_deg": level, "ours_ms": o and o[0], "ours": o and o[2],
                     "mujoco_ms": m and m[0], "mujoco": m and m[2],
                     "ratio": (m[0] / o[0]) if (o and m) else None})
    vs_os = []
    for key in list(CASES) + ["batch"]:
        ours_k = named(key, "ours")
        for p in s[key]["OpenSim"]:
            o = fastest_reaching(ours_k, p[1])
            # Per core: ours' batch ran on every core, OpenSim's on one.
            cores = (result["machine"]["nproc"] or 1) if key == "batch" else 1
            vs_os.append({"case": key, "opensim": p[2], "opensim_ms": p[0], "error": p[1],
                          "ours": o and o[2], "ours_ms": o and o[0],
                          "ratio_per_core": (p[0] / (o[0] * cores)) if o else None})
    return {"vs_mujoco_batch": rows, "vs_opensim": vs_os}


def table_md(result):
    info, s = result["machine"], series(result)
    lines = [f"Run {info['date']} on {info['nproc']} × {info['cpu']} (Python {info['python']}); wall "
             f"ms per trajectory, median of {RUNS} after a warm-up (the batch: per trajectory of the "
             f"whole batch); error against each system's own tight reference.", ""]
    for key in list(CASES) + ["batch"]:
        unit = "N" if key == "c" else "°"
        lines += [f"**{key}**" + (" (median error; worst in brackets)" if key == "batch" else ""), "",
                  f"| system | setting | ms | error ({unit}) |", "|---|---|---|---|"]
        for label, pts in s[key].items():
            for wall, err, setting in pts:
                extra = ""
                if key == "batch":
                    src = result["ours"]["batch"] if label.startswith("ours") else (
                        result["mujoco"]["batch"] if label.startswith("MuJoCo") else result["opensim"]["batch"])
                    k = {"ours implicit": f"implicit/{setting}", "ours rk45": f"rk45/{setting}",
                         "ours rk23": f"rk23/{setting}"}.get(label)
                    if label.startswith("MuJoCo"):
                        k = f"{label.split()[1]}/{float(setting.split()[0]) / 1e3:g}"
                    if label == "OpenSim":
                        k = setting
                    rec = src.get(k, {})
                    extra = f" [{rec.get('error_max', float('nan')):.2g}]"
                    if rec.get("failed"):
                        extra += f", {rec['failed']} failed"
                lines.append(f"| {label} | {setting} | {wall:.3g} | {err:.2g}{extra} |")
        lines.append("")
    t = result["targets"]
    lines += ["Fastest setting reaching each error level on the random batch:", "",
              "| error ≤ (°) | ours | ours ms | MuJoCo | MuJoCo ms | MuJoCo / ours |", "|---|---|---|---|---|---|"]
    fmt = lambda v, f: "–" if v is None else format(v, f)
    for r in t["vs_mujoco_batch"]:
        lines.append(f"| {r['error_deg']:g} | {r['ours'] or '–'} | {fmt(r['ours_ms'], '.3g')} | {r['mujoco'] or '–'} | "
                     f"{fmt(r['mujoco_ms'], '.3g')} | {fmt(r['ratio'], '.2f')} |")
    lines += ["", "OpenSim at each accuracy against our cheapest setting with an error at least as small "
              "(per core; the batch: ours on every core, OpenSim on one):", "",
              "| case | OpenSim acc | its error | OpenSim ms | ours | ours ms | × OpenSim per core |", "|---|---|---|---|---|---|---|"]
    for r in t["vs_opensim"]:
        lines.append(f"| {r['case']} | {r['opensim']} | {r['error']:.2g} | {r['opensim_ms']:.3g} | {r['ours'] or '–'} | "
                     f"{fmt(r['ours_ms'], '.3g')} | {fmt(r['ratio_per_core'], '.0f')} |")
    return "\n".join(lines) + "\n"


def main():
    info = machine()
    print(json.dumps(info), flush=True)
    result = {"machine": info, "runs_per_timing": RUNS, "n_ours_batch": N_OURS,
              "n_opensim_batch": N_OPENSIM, "cases": CASES}
    samples = random_excitations(N_OURS, len(MUSCLES_R))
    for name, fn in (("ours", lambda: {"cases": ours_cases(), "batch": ours_batch(samples)}),
                     ("mujoco", lambda: mujoco_all(samples)),
                     ("opensim", lambda: opensim_all(samples))):
        try:
            result[name] = fn()
        except Exception as e:  # keep going: report what fails
            import traceback

            traceback.print_exc()
            result[f"{name}_error"] = repr(e)
            result[name] = {}
    result["targets"] = targets(result)
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "work_precision.json").write_text(json.dumps(result, indent=1) + "\n")
    figure(result, RESULTS / "work_precision.svg")
    md = table_md(result)
    (RESULTS / "work_precision.md").write_text(md)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
