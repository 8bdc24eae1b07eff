#!/usr/bin/env python3
"""Speed and answer comparison: ours (implicit Radau IIA, RK45) vs OpenSim 4.6 vs MuJoCo.

Run through ``bench/opensim_mujoco/run.sh`` (makes the venv). Cases, all on the right ankle:

  a  passive release from ankle -30 deg (1 s), every excitation 0.01
  b  tibialis anterior excitation 0.5, the others 0.01, from neutral at rest (1 s)
  c  driven ankle sweep -30 -> +40 deg at 10 deg/s (7 s; prescribed motion), excitations 0.01

Ours: the IMPORTED gait2392 model (``ankle.Model.from_osim``, Thelen2003 curve set, gravity,
welded toes' mass), no ligaments, as OpenSim has none. OpenSim: gait2392 reduced to femur +
tibia + talus + calcn + toes with the OpenSim API: a new Model with the femur welded to ground,
the knee replaced by a WeldJoint at the pose of knee_angle_r = 0, the original ankle_r and
subtalar_r CustomJoints, mtp_r replaced by a WeldJoint (toes welded); 2 DOF, the 12 muscles
that cross the ankle (conditional gastrocnemius points, active at knee 0, made plain points).
Excitations by a PrescribedController; case c by prescribed coordinate functions (ankle
linear in time, subtalar constant 0). MuJoCo: the reduced MyoLeg ankle (mujoco/, Apache-2.0) at
its default timestep with ``mujoco.rollout``; case c by setting qpos/qvel each step (Python loop).

Timings: wall seconds per simulated second, median of RUNS runs after one warm-up in each of
ROUNDS rounds (ours, OpenSim, MuJoCo in turn, pooled), integration only (models built and
initial states computed outside the timed region).
Writes ../results/opensim_mujoco.json and ../results/opensim_mujoco.md (the table).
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
RUNS = int(os.environ.get("BENCH_RUNS", "5"))
# The three programs are timed in turn, ROUNDS times, and each cell's timings are pooled: a slow
# phase of the shared machine (its speed moves by up to 1.5x within minutes) then hits all
# three instead of whichever was running.
ROUNDS = int(os.environ.get("BENCH_ROUNDS", "3"))
ACCURACIES = [1e-3, 1e-5, 1e-8]
BATCH_N = int(os.environ.get("BENCH_BATCH_N", "10000"))
U_REST = 0.01
DEG = math.pi / 180.0

CASES = {
    "a": {"what": "passive release from ankle -30 deg", "T": 1.0, "q0": -30.0, "tib_ant": U_REST},
    "b": {"what": "tib_ant excitation 0.5, others 0.01, from neutral", "T": 1.0, "q0": 0.0, "tib_ant": 0.5},
    "c": {"what": "driven sweep -30 -> +40 deg at 10 deg/s", "T": 7.0, "q0": -30.0, "tib_ant": U_REST},
}


def timed(fn, runs=RUNS):
    out = fn()  # warm-up
    ts = []
    for _ in range(runs):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return statistics.median(ts), ts, out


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
        "date": datetime.date.today().isoformat(),
        "nproc": os.cpu_count(),
        "cpu": cpu,
        "python": platform.python_version(),
        "platform": platform.platform(),
    }


# ---------------------------------------------------------------------------------------------
# Ours
def ours_cases():
    import ankle

    m = ankle.Model.from_osim(str(OSIM), 0.0)
    names = m.muscle_names
    out = {"model": m.name, "muscles": names, "runs": {}}
    for key, case in CASES.items():
        T = case["T"]
        # Timed runs report every 0.1 s (our integrators also stop at every output time, so a
        # dense grid costs steps); the answer comparison uses a separate 1 ms grid, untimed.
        t_fast = np.linspace(0.0, T, int(round(T * 10)) + 1)
        t_fine = np.linspace(0.0, T, int(round(T * 1000)) + 1)
        for method in ("implicit", "rk45"):
            for acc in ACCURACIES:
                def make(t):
                    u = np.full((len(t), len(names)), U_REST)
                    u[:, names.index("tib_ant")] = case["tib_ant"]
                    if key == "c":
                        qa = (case["q0"] + 10.0 * t) * DEG
                        return lambda: ankle.prescribe(
                            m, t, qa=qa, qs=0.0 * t, excitation=u, method=method, rtol=acc, atol=acc
                        )
                    # Rest state with every activation 0.01 (fibres in equilibrium), then the step.
                    u0 = np.full((2, len(names)), U_REST)
                    x0 = ankle.simulate(m, [0.0, 1e-9], excitation=u0, q0=[case["q0"] * DEG, 0.0]).final_state
                    return lambda: ankle.simulate(
                        m, t, excitation=u, method=method, rtol=acc, atol=acc, initial_state=list(x0)
                    )

                try:
                    med, ts, r = timed(make(t_fast))
                    fine = make(t_fine)()
                except Exception as e:  # report, go on
                    out["runs"][f"{key}/{method}/{acc:g}"] = {"error": repr(e)}
                    continue
                t = t_fine
                rec = {
                    "wall_s": med,
                    "wall_s_all": ts,
                    "wall_per_sim_s": med / T,
                    "steps": int(r.stats.get("steps", -1)),
                    "rhs": int(r.stats.get("rhs_evals", -1)),
                    "stats": {k: int(v) for k, v in r.stats.items()},
                }
                r = fine
                if key == "c":
                    rec["final_tendon_force"] = {n: float(r[f"{n}.tendon_force"][-1]) for n in names}
                    rec["tendon_force_traj"] = {
                        n: r[f"{n}.tendon_force"].tolist() for n in ("soleus", "tib_ant")
                    }
                    rec["t_full"] = t.tolist()
                else:
                    rec["qa_deg"] = (r["qa"] / DEG).tolist()
                    rec["t_full"] = t.tolist()
                out["runs"][f"{key}/{method}/{acc:g}"] = rec
                print(f"ours {key} {method:8s} acc {acc:g}: {med / T * 1e3:9.3f} ms per simulated s, "
                      f"steps {rec['steps']}, rhs {rec['rhs']}", flush=True)
    return out


def ours_batch():
    import ankle

    m = ankle.Model.from_osim(str(OSIM), 0.0)
    names = m.muscle_names
    t = np.linspace(0.0, 1.0, 11)
    u = np.full((len(t), len(names)), U_REST)
    rng = np.random.default_rng(0)
    q0 = np.zeros((BATCH_N, 2))
    q0[:, 0] = rng.uniform(-30.0, 20.0, BATCH_N) * DEG
    res = {"n": BATCH_N, "what": "1-s passive releases from ankle angles uniform in [-30, 20] deg"}
    if hasattr(ankle, "simulate_batch"):
        def run():
            return ankle.simulate_batch(m, t, excitation=u, q0=q0, rtol=1e-5, atol=1e-5)

        res["via"] = "ankle.simulate_batch (implicit, rtol = atol = 1e-5, all cores)"
    else:
        from concurrent.futures import ThreadPoolExecutor

        def one(q):
            return ankle.simulate(m, t, excitation=u, q0=[float(q[0]), 0.0], rtol=1e-5, atol=1e-5)

        def run():
            with ThreadPoolExecutor(os.cpu_count()) as ex:
                return list(ex.map(one, q0))

        res["via"] = "ankle.simulate in a thread pool (ankle.simulate_batch not available)"
    t0 = time.perf_counter()
    run()
    res["wall_s"] = time.perf_counter() - t0
    res["per_trajectory_ms"] = res["wall_s"] / BATCH_N * 1e3
    print(f"ours batch {BATCH_N}: {res['wall_s']:.2f} s ({res['via']})", flush=True)
    return res


# ---------------------------------------------------------------------------------------------
# OpenSim
MUSCLES_R = [
    "tib_ant_r", "ext_dig_r", "ext_hal_r", "per_tert_r", "per_brev_r", "per_long_r",
    "tib_post_r", "flex_dig_r", "flex_hal_r", "soleus_r", "med_gas_r", "lat_gas_r",
]


def reduced_osim_text(osim):
    """gait2392 reduced to the right ankle complex, as .osim text.

    Welds are made by REPLACING joints with WeldJoints (not by locking coordinates, which would
    keep 23 DOF plus constraints): femur_r welded to ground, knee_r replaced by a WeldJoint at
    the tibia pose OpenSim computes for knee_angle_r = 0, mtp_r replaced by a WeldJoint with its
    own offset frames (toes welded). ankle_r and subtalar_r are the file's CustomJoints. The
    12 muscles crossing the ankle are kept; their ConditionalPathPoints (active at knee 0)
    become PathPoints. (Built by editing the model document; building it object by object
    with the 4.6 Python API crashed in CustomJoint's constructor and in addJoint of a clone.)
    """
    import xml.etree.ElementTree as ET

    osim.Logger.removeFileSink()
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
                e = cpp.find(tag)
                cpp.remove(e)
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


def opensim_reduced(osim, case_key):
    """The reduced model (reduced_osim_text) with this case's controls and prescribed motion."""
    path = RESULTS / "gait2392_ankle_r_reduced.osim"
    if not path.exists():
        RESULTS.mkdir(parents=True, exist_ok=True)
        path.write_text(reduced_osim_text(osim))
    r = osim.Model(str(path))
    case = CASES[case_key]
    ctrl = osim.PrescribedController()
    ctrl.setName("excitations")
    for i in range(r.getMuscles().getSize()):
        mus = r.getMuscles().get(i)
        ctrl.addActuator(mus)
        u = case["tib_ant"] if mus.getName() == "tib_ant_r" else U_REST
        ctrl.prescribeControlForActuator(mus.getName(), osim.Constant(u))
    r.addController(ctrl)
    if case_key == "c":
        ca = r.getCoordinateSet().get("ankle_angle_r")
        ca.setPrescribedFunction(osim.LinearFunction(10.0 * DEG, case["q0"] * DEG))
        ca.setDefaultIsPrescribed(True)
        cs = r.getCoordinateSet().get("subtalar_angle_r")
        cs.setPrescribedFunction(osim.Constant(0.0))
        cs.setDefaultIsPrescribed(True)
    r.finalizeConnections()
    return r


def opensim_cases():
    import opensim as osim

    osim.Logger.setLevelString("error")
    osim.Logger.removeFileSink()  # no opensim.log next to the model file
    out = {"version": osim.GetVersion() if hasattr(osim, "GetVersion") else "4.6", "runs": {}}
    for key, case in CASES.items():
        T = case["T"]
        model = opensim_reduced(osim, key)
        s0 = model.initSystem()
        model.getCoordinateSet().get("ankle_angle_r").setValue(s0, case["q0"] * DEG)
        model.getCoordinateSet().get("subtalar_angle_r").setValue(s0, 0.0)
        for i in range(model.getMuscles().getSize()):
            model.getMuscles().get(i).setActivation(s0, U_REST)
        if key == "c":
            model.getCoordinateSet().get("ankle_angle_r").setSpeedValue(s0, 10.0 * DEG)
        model.equilibrateMuscles(s0)
        out["n_dof"] = model.getNumCoordinates()
        out["n_muscles"] = model.getMuscles().getSize()
        out["n_states"] = model.getNumStateVariables()
        for acc in ACCURACIES:
            def run():
                s = osim.State(s0)
                s.setTime(0.0)
                man = osim.Manager(model)
                man.setIntegratorAccuracy(acc)
                man.initialize(s)
                fs = man.integrate(T)
                return man, fs

            try:
                med, ts, (man, fs) = timed(run)
            except Exception as e:
                out["runs"][f"{key}/{acc:g}"] = {"error": repr(e)}
                print(f"opensim {key} acc {acc:g}: ERROR {e!r}", flush=True)
                continue
            table = man.getStatesTable()
            times = np.array(table.getIndependentColumn())
            rec = {"wall_s": med, "wall_s_all": ts, "wall_per_sim_s": med / T, "steps": len(times) - 1}
            try:
                integ = man.getIntegrator()
                rec["steps"] = int(integ.getNumStepsTaken())
                rec["steps_attempted"] = int(integ.getNumStepsAttempted())
                rec["rhs"] = int(integ.getNumRealizations())
            except Exception:
                pass
            if key == "c":
                model.realizeDynamics(fs)
                rec["final_tendon_force"] = {
                    model.getMuscles().get(i).getName().removesuffix("_r"): float(
                        model.getMuscles().get(i).getTendonForce(fs)
                    )
                    for i in range(model.getMuscles().getSize())
                }
            else:
                col = table.getDependentColumn("/jointset/ankle_r/ankle_angle_r/value")
                rec["t"] = times.tolist()
                rec["qa_deg"] = (np.array([col[i] for i in range(col.size())]) / DEG).tolist()
            out["runs"][f"{key}/{acc:g}"] = rec
            print(f"opensim {key} acc {acc:g}: {med / T * 1e3:9.3f} ms per simulated s, "
                  f"steps {rec['steps']}, realizations {rec.get('rhs', '-')}", flush=True)
    return out


# ---------------------------------------------------------------------------------------------
# MuJoCo
def mujoco_cases(batch=True):
    import mujoco
    from mujoco import rollout

    mj = mujoco.MjModel.from_xml_path(str(MJCF))
    d = mujoco.MjData(mj)
    dt = mj.opt.timestep
    names = [mujoco.mj_id2name(mj, mujoco.mjtObj.mjOBJ_ACTUATOR, i) for i in range(mj.nu)]
    ia = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, "ankle_angle_r")
    qa_adr = mj.jnt_qposadr[ia]
    va_adr = mj.jnt_dofadr[ia]
    out = {"version": mujoco.__version__, "timestep": dt, "integrator": int(mj.opt.integrator),
           "nq": mj.nq, "nu": mj.nu, "runs": {}}
    for key, case in CASES.items():
        T = case["T"]
        nstep = int(round(T / dt))
        ctrl = np.full((nstep, mj.nu), U_REST)
        ctrl[:, names.index("tibant_r")] = case["tib_ant"]
        mujoco.mj_resetData(mj, d)
        d.qpos[qa_adr] = case["q0"] * DEG
        d.act[:] = U_REST
        mujoco.mj_forward(mj, d)
        if key != "c":
            spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
            x0 = np.zeros(mujoco.mj_stateSize(mj, spec))
            mujoco.mj_getState(mj, d, x0, spec)
            with rollout.Rollout(nthread=0) as ro:
                def run():
                    return ro.rollout(mj, d, x0[None, :], ctrl[None, :, :])

                med, ts, (state, _sensor) = timed(run)
            # state[..., 0] is time; qpos follows.
            qa = state[0, :, 1 + qa_adr] / DEG
            rec = {"wall_s": med, "wall_s_all": ts, "wall_per_sim_s": med / T, "steps": nstep,
                   "rhs": nstep, "qa_deg": qa.tolist(), "via": "mujoco.rollout"}
        else:
            def run():
                mujoco.mj_resetData(mj, d)
                d.act[:] = U_REST
                d.ctrl[:] = ctrl[0]
                for k in range(nstep):
                    tk = k * dt
                    d.qpos[qa_adr] = (case["q0"] + 10.0 * tk) * DEG
                    d.qvel[:] = 0.0
                    d.qvel[va_adr] = 10.0 * DEG
                    mujoco.mj_step(mj, d)
                return float(d.actuator_force[names.index("soleus_r")])

            med, ts, f = timed(run)
            rec = {"wall_s": med, "wall_s_all": ts, "wall_per_sim_s": med / T, "steps": nstep,
                   "rhs": nstep, "via": "Python loop over mj_step with qpos/qvel set each step"}
        out["runs"][key] = rec
        print(f"mujoco {key}: {med / T * 1e3:9.3f} ms per simulated s ({rec['via']})", flush=True)

    if not batch:
        return out
    # Batch: BATCH_N one-second passive releases.
    nstep = int(round(1.0 / dt))
    rng = np.random.default_rng(0)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x0 = np.zeros((BATCH_N, mujoco.mj_stateSize(mj, spec)))
    for i, q in enumerate(rng.uniform(-30.0, 20.0, BATCH_N)):
        mujoco.mj_resetData(mj, d)
        d.qpos[qa_adr] = q * DEG
        d.act[:] = U_REST
        mujoco.mj_getState(mj, d, x0[i], spec)
    ctrl = np.full((BATCH_N, nstep, mj.nu), U_REST)
    nthread = os.cpu_count()
    datas = [mujoco.MjData(mj) for _ in range(nthread)]
    t0 = time.perf_counter()
    rollout.rollout(mj, datas, x0, ctrl)
    wall = time.perf_counter() - t0
    out["batch"] = {"n": BATCH_N, "wall_s": wall, "per_trajectory_ms": wall / BATCH_N * 1e3,
                    "via": f"mujoco.rollout, {nthread} threads"}
    print(f"mujoco batch {BATCH_N}: {wall:.2f} s", flush=True)
    return out


# ---------------------------------------------------------------------------------------------
def compare(ours, os_, mj):
    """Answer differences ours vs OpenSim (same accuracy), and speed ratios."""
    rows = []
    for key, case in CASES.items():
        for acc in ACCURACIES:
            o = os_["runs"].get(f"{key}/{acc:g}", {}) if os_ else {}
            for method in ("implicit", "rk45"):
                w = ours["runs"].get(f"{key}/{method}/{acc:g}", {})
                if "wall_s" not in w:
                    continue
                row = {"case": key, "acc": acc, "method": method,
                       "ours_ms_per_s": w["wall_per_sim_s"] * 1e3,
                       "ours_steps": w["steps"], "ours_rhs": w["rhs"]}
                if "wall_s" in o:
                    row["opensim_ms_per_s"] = o["wall_per_sim_s"] * 1e3
                    row["opensim_steps"] = o["steps"]
                    row["opensim_rhs"] = o.get("rhs")
                    row["speedup_vs_opensim"] = o["wall_per_sim_s"] / w["wall_per_sim_s"]
                    if key == "c":
                        fo, fw = o["final_tendon_force"], w["final_tendon_force"]
                        row["max_final_tendon_force_diff_N"] = max(abs(fo[n] - fw[n]) for n in fw)
                    else:
                        qo = np.array(o["qa_deg"])
                        qw = np.interp(o["t"], w["t_full"], w["qa_deg"])
                        row["final_angle_diff_deg"] = float(qw[-1] - qo[-1])
                        row["max_abs_angle_diff_deg"] = float(np.max(np.abs(qw - qo)))
                        row["final_angle_opensim_deg"] = float(qo[-1])
                        row["final_angle_ours_deg"] = float(w["qa_deg"][-1])
                if mj and key in mj["runs"]:
                    row["mujoco_ms_per_s"] = mj["runs"][key]["wall_per_sim_s"] * 1e3
                    row["speedup_vs_mujoco"] = mj["runs"][key]["wall_per_sim_s"] / w["wall_per_sim_s"]
                rows.append(row)
    return rows


def slim(result, every=10):
    """The result with trajectories thinned (every 10th sample) to keep the JSON small."""
    import copy

    r = copy.deepcopy(result)
    for side in ("ours", "opensim", "mujoco"):
        for rec in ((r.get(side) or {}).get("runs") or {}).values():
            for k in ("t_full", "qa_deg", "t"):
                if isinstance(rec.get(k), list) and len(rec[k]) > 200:
                    rec[k] = rec[k][::every]
            for n, v in (rec.get("tendon_force_traj") or {}).items():
                rec["tendon_force_traj"][n] = v[::every]
    return r


def table_md(info, rows, ours_b, mj):
    f = lambda v, fmt: ("–" if v is None else format(v, fmt))
    lines = [
        f"Run {info['date']} on {info['nproc']} × {info['cpu']} (Python {info['python']}); "
        f"median of {RUNS} runs after a warm-up in each of {ROUNDS} rounds (the three programs in "
        f"turn); ms of wall time per simulated second.",
        "",
        "| case | acc | ours method | ours ms/s | steps | RHS | OpenSim ms/s | OS steps | OS realiz. | × OpenSim | final Δθ (°) | max |Δθ| (°) | MuJoCo ms/s | × MuJoCo |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        if r["case"] == "c":
            d_final = f"ΔF {f(r.get('max_final_tendon_force_diff_N'), '.2f')} N"
            d_max = "(prescribed)"
        else:
            d_final = f(r.get("final_angle_diff_deg"), "+.3f")
            d_max = f(r.get("max_abs_angle_diff_deg"), ".3f")
        lines.append(
            f"| {r['case']} | {r['acc']:g} | {r['method']} | {r['ours_ms_per_s']:.3f} | {r['ours_steps']} | {r['ours_rhs']} | "
            f"{f(r.get('opensim_ms_per_s'), '.1f')} | {f(r.get('opensim_steps'), 'd')} | {f(r.get('opensim_rhs'), 'd')} | "
            f"{f(r.get('speedup_vs_opensim'), '.0f')} | {d_final} | {d_max} | {f(r.get('mujoco_ms_per_s'), '.2f')} | {f(r.get('speedup_vs_mujoco'), '.2f')} |"
        )
    lines.append("")
    if ours_b:
        lines.append(f"Batch: {ours_b['n']} one-second trajectories, ours {ours_b['wall_s']:.2f} s "
                     f"({ours_b['per_trajectory_ms']:.3f} ms each; {ours_b['via']})"
                     + (f"; MuJoCo {mj['batch']['wall_s']:.2f} s ({mj['batch']['per_trajectory_ms']:.3f} ms each; {mj['batch']['via']})"
                        if mj and "batch" in mj else "") + ".")
    return "\n".join(lines) + "\n"


def pool_rounds(rounds):
    """The first round's records with every round's timings pooled (medians over all)."""
    rounds = [r for r in rounds if r]
    if not rounds:
        return None
    first = rounds[0]
    for key, rec in first.get("runs", {}).items():
        if "wall_s_all" not in rec:
            continue
        per_sim = rec["wall_per_sim_s"] / rec["wall_s"]
        for other in rounds[1:]:
            o = other.get("runs", {}).get(key, {})
            rec["wall_s_all"] = rec["wall_s_all"] + o.get("wall_s_all", [])
        rec["wall_s"] = statistics.median(rec["wall_s_all"])
        rec["wall_per_sim_s"] = rec["wall_s"] * per_sim
        rec["rounds"] = len(rounds)
    return first


def main():
    info = machine()
    print(json.dumps(info), flush=True)
    result = {"machine": info, "runs_per_timing": RUNS, "rounds": ROUNDS, "cases": CASES}
    rounds = {"ours": [], "opensim": [], "mujoco": []}
    for r in range(ROUNDS):
        print(f"== round {r + 1} of {ROUNDS}", flush=True)
        programs = (("ours", ours_cases), ("opensim", opensim_cases),
                    ("mujoco", lambda: mujoco_cases(batch=(r == 0))))
        for name, fn in programs:
            try:
                rounds[name].append(fn())
            except Exception as e:  # keep going: report what fails
                import traceback

                traceback.print_exc()
                result[f"{name}_error"] = repr(e)
    for name, rs in rounds.items():
        result[name] = pool_rounds(rs)
    try:
        result["ours_batch"] = ours_batch()
    except Exception as e:
        import traceback

        traceback.print_exc()
        result["ours_batch"] = None
        result["ours_batch_error"] = repr(e)
    rows = compare(result["ours"], result["opensim"], result["mujoco"]) if result["ours"] else []
    result["comparison"] = rows
    RESULTS.mkdir(parents=True, exist_ok=True)
    (RESULTS / "opensim_mujoco.json").write_text(json.dumps(slim(result), indent=1) + "\n")
    md = table_md(info, rows, result.get("ours_batch"), result.get("mujoco"))
    (RESULTS / "opensim_mujoco.md").write_text(md)
    print(md)
    return 0


if __name__ == "__main__":
    sys.exit(main())
