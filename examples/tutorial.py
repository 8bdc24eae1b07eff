"""A tour of the `ankle` Python package: model, kinematics, a forward run, a prescribed run,
a 100-trajectory parameter sweep, and plots.

    python examples/tutorial.py --out tutorial_out

Writes `forward.png`, `prescribed.png`, `sweep.png` and `sweep.csv` into the output directory.
Units: SI inside (m, N, s, rad); plots in degrees.
"""
from __future__ import annotations

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")  # files only, no window
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import ankle  # noqa: E402


def main(out: pathlib.Path) -> None:
    out.mkdir(parents=True, exist_ok=True)

    # 1. The model: the embedded default right foot (gait2392 geometry, 12 ligaments, 12 MTUs).
    model = ankle.Model.default()
    print(model)
    print("ligaments:", ", ".join(model.ligament_names))
    print("muscles:  ", ", ".join(model.muscle_names))

    # 2. Kinematics: joint angles (rad) -> foot XYZ Euler angles (dorsiflexion+, inversion+,
    #    adduction+), and back through inverse kinematics.
    euler = model.euler_xyz(np.radians(10.0), np.radians(-5.0))
    print("Euler angles (deg) at qa = 10°, qs = -5°:", np.round(np.degrees(euler), 2))
    qa, qs, residual = model.inverse_kinematics(euler)
    print(f"inverse kinematics: qa = {np.degrees(qa):.3f}°, qs = {np.degrees(qs):.3f}°")

    # 3. A forward run: 1 s from neutral rest under a 5 N·m dorsiflexing moment, with the
    #    tibialis anterior half excited.
    t = np.linspace(0.0, 1.0, 101)
    moment = np.tile([5.0, 0.0, 0.0], (len(t), 1))
    # Excitations by muscle name (the others stay at 0), or a (T, n_muscles) array.
    fwd = ankle.simulate(model, t, excitation={"tib_ant": 0.5}, moment=moment)
    print(f"forward: final dorsiflexion {np.degrees(fwd['euler_x'][-1]):.1f}°, "
          f"tib_ant tendon force {fwd['tib_ant.tendon_force'][-1]:.0f} N, "
          f"{fwd.stats['steps']} steps")

    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    ankle.plot.euler_angles(fwd, a1)
    ankle.plot.tensions(fwd, "ligaments", a2)
    fig.tight_layout()
    fig.savefig(out / "forward.png", dpi=80)
    plt.close(fig)

    # 4. A prescribed run: the foot follows a dorsiflexion ramp to 20°; what moment does that
    #    take, and how do the ligaments load?
    pres = ankle.prescribe(model, t, qa=np.radians(20.0) * t, qs=0.0 * t)
    print(f"prescribed: required dorsiflexion moment at 20° = {pres['required_moment_x'][-1]:.2f} N·m")
    fig, (b1, b2) = plt.subplots(1, 2, figsize=(10, 4))
    ankle.plot.moment_angle(pres, b1)
    ankle.plot.moments(pres, b2)
    fig.tight_layout()
    fig.savefig(out / "prescribed.png", dpi=80)
    plt.close(fig)

    # 5. A parameter sweep: 100 trajectories, each with its own ligament stiffness and
    #    tibialis anterior strength, in one call (parallel, GIL released). No models are built
    #    in Python: `variants` scales the parameters per trajectory. `progress=True` draws a
    #    progress line on stderr; Ctrl-C stops a long run or batch.
    n = 100
    rng = np.random.default_rng(0)
    stiffness = rng.uniform(0.5, 2.0, n)
    strength = rng.uniform(0.5, 1.5, n)
    ts = np.linspace(0.0, 0.5, 51)
    sweep = ankle.simulate_batch(
        model, ts, excitation={"tib_ant": 0.5}, method="rk45",
        variants={"ligaments.*.elastic_a": stiffness,
                  "muscles.tib_ant.max_isometric_force": strength},
        progress=True,
    )
    sweep.raise_for_status()
    final_df = np.degrees(sweep["euler_x"][:, -1])
    print(f"sweep: {len(sweep)} trajectories, {int(sweep.ok.sum())} ok; final dorsiflexion "
          f"{final_df.min():.1f}° to {final_df.max():.1f}°")
    np.savetxt(out / "sweep.csv", np.column_stack([stiffness, strength, final_df]),
               delimiter=",", header="elastic_a_scale,tib_ant_force_scale,final_euler_x_deg",
               comments="")

    fig, (c1, c2) = plt.subplots(1, 2, figsize=(10, 4))
    ankle.plot.euler_angles(sweep, c1, axes="x")
    sc = c2.scatter(stiffness, final_df, c=strength, s=12)
    fig.colorbar(sc, ax=c2, label="tib_ant strength scale (1)")
    c2.set_xlabel("ligament stiffness scale (1)")
    c2.set_ylabel("final dorsiflexion (deg)")
    fig.tight_layout()
    fig.savefig(out / "sweep.png", dpi=80)
    plt.close(fig)
    print(f"wrote {out}")


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("tutorial_out"))
    main(p.parse_args().out)
