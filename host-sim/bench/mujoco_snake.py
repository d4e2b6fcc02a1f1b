#!/usr/bin/env python3
"""MuJoCo model of the snake's *wheels* reference model, benchmarked as `cargo bench -p snake-sim` is.

NOT run by CI: a manual side-by-side measurement for docs/sim.md ("Speed against MuJoCo").
Needs only the PyPI packages `mujoco` and `numpy`:

    pip install mujoco numpy
    python3 host-sim/bench/mujoco_snake.py            # both models; N = 5, 9, 11; dt 1 ms and 5 ms; 4 s each
    python3 host-sim/bench/mujoco_snake.py --xml 9    # print the four-wheel MJCF for N = 9 and exit

The robot (host-sim/src/robot.rs and spec.rs defaults): N modules in a line along -x, module i at
x = -(i-1) 0.19 m, axis at 0.065 + 0.025 m; each a solid cylinder along x (radius 0.065 m, length
0.171 m, 0.62 kg) with four wheels (radius 0.025 m, width 0.01 m, 0.02 kg) on free axles along the
module's y at x = +-0.05, y = +-0.045, z = -0.065 (model `four`). Model `paired` is the leaner one MuJoCo users
write: one wheel body per side, a wheel of twice the mass at x = 0 (two axles cannot share a hinge), so 2N contact
points and 2N wheel joints fewer. Its footprint is shorter, so its gait speed differs a little; both are printed.
Consecutive modules share a yaw hinge (z) then a
pitch hinge (y) at their ends, range +-42.5 deg, damping 1.1 N m s/rad, motor actuators (+-6.5 N m).
Only wheels touch the ground (friction 3.0). The yaw joints follow the default serpenoid (30 deg,
0.33 Hz, 60 deg lag) through the PD of host-sim/src/gait.rs (kp 40, kd 1, clipped to +-6.5 N m);
pitch joints are held at 0 by the same PD.

MuJoCo's default solver settings are kept (Euler integrator with implicit joint damping, Newton
solver, pyramidal cones, 100 iterations, tolerance 1e-8). steps/s is the wall time of the whole
single-threaded loop (PD in numpy + mj_step); `mj_step/s` counts mj_step alone. Speed is the
centre-of-mass (mean of module positions, as Sim::centre_of_mass) displacement along x over the
4 s from rest, as the rapier benchmark reports it.
"""

import argparse
import math
import time

import mujoco
import numpy as np

LINK = 0.19  # joint to joint, m
RADIUS = 0.065  # module radius, m
LENGTH = 0.9 * LINK  # module cylinder length, m
MODULE_MASS = 0.62  # kg, without wheels
WHEEL_R, WHEEL_W, WHEEL_MASS = 0.025, 0.01, 0.02
AXLE_X, AXLE_Y = 0.05, 0.045
RANGE_DEG, DAMPING, TORQUE = 42.5, 1.1, 6.5
MU = 3.0  # training surface, mu_dynamic
KP, KD = 40.0, 1.0
AMP, FREQ, LAG = math.radians(30.0), 0.33, math.radians(60.0)
SECONDS = 4.0


def module_xml(i, n, depth, paired):
    pad = "  " * depth
    name = f"m{i}"
    if i == 1:
        head = f'{pad}<body name="{name}" pos="0 0 {RADIUS + WHEEL_R}">\n{pad}  <freejoint/>\n'
    else:
        head = (
            f'{pad}<body name="{name}" pos="{-LINK} 0 0">\n'
            f'{pad}  <joint name="yaw{i - 1}" type="hinge" axis="0 0 1" pos="{LINK / 2} 0 0"/>\n'
            f'{pad}  <joint name="pitch{i - 1}" type="hinge" axis="0 1 0" pos="{LINK / 2} 0 0"/>\n'
        )
    body = (
        f'{pad}  <geom class="module" type="cylinder" size="{RADIUS} {LENGTH / 2}" euler="0 90 0" mass="{MODULE_MASS}"/>\n'
    )
    # One body per wheel: four, or one per side.
    if paired:
        axles, mass = [(0.0, AXLE_Y), (0.0, -AXLE_Y)], 2 * WHEEL_MASS
    else:
        axles, mass = [(AXLE_X, AXLE_Y), (AXLE_X, -AXLE_Y), (-AXLE_X, AXLE_Y), (-AXLE_X, -AXLE_Y)], WHEEL_MASS
    for k, (x, y) in enumerate(axles):
        body += (
            f'{pad}  <body name="w{i}_{k}" pos="{x} {y} {-RADIUS}">\n'
            f'{pad}    <joint class="axle" type="hinge" axis="0 1 0"/>\n'
            f'{pad}    <geom class="wheel" type="cylinder" size="{WHEEL_R} {WHEEL_W / 2}" euler="90 0 0" mass="{mass}"/>\n'
            f"{pad}  </body>\n"
        )
    tail = module_xml(i + 1, n, depth + 1, paired) if i < n else ""
    return head + body + tail + f"{pad}</body>\n"


def mjcf(n, paired=False):
    actuators = "".join(
        f'    <motor joint="{a}{j}" gear="1" ctrllimited="true" ctrlrange="{-TORQUE} {TORQUE}"/>\n'
        for j in range(1, n)
        for a in ("yaw", "pitch")
    )
    return f"""<mujoco model="snake{n}">
  <compiler angle="degree"/>
  <option gravity="0 0 -9.81"/>
  <default>
    <joint limited="true" range="{-RANGE_DEG} {RANGE_DEG}" damping="{DAMPING}"/>
    <!-- free wheel axles: no limit, no damping -->
    <default class="axle"><joint limited="false" damping="0"/></default>
    <default class="module"><geom contype="0" conaffinity="0"/></default>
    <default class="wheel"><geom contype="2" conaffinity="0" friction="{MU} 0.005 0.0001"/></default>
  </default>
  <worldbody>
    <geom name="ground" type="plane" size="0 0 1" contype="0" conaffinity="2" friction="{MU} 0.005 0.0001"/>
{module_xml(1, n, 2, paired)}  </worldbody>
  <actuator>
{actuators}  </actuator>
</mujoco>
"""


def build(n, dt, paired):
    model = mujoco.MjModel.from_xml_string(mjcf(n, paired))
    model.opt.timestep = dt
    return model


def run(n, dt, paired):
    model = build(n, dt, paired)
    data = mujoco.MjData(model)
    yaw = [model.joint(f"yaw{j}") for j in range(1, n)]
    pitch = [model.joint(f"pitch{j}") for j in range(1, n)]
    yq = np.array([int(j.qposadr[0]) for j in yaw])
    yv = np.array([int(j.dofadr[0]) for j in yaw])
    pq = np.array([int(j.qposadr[0]) for j in pitch])
    pv = np.array([int(j.dofadr[0]) for j in pitch])
    # ctrl is ordered yaw1, pitch1, yaw2, pitch2, ...
    modules = np.array([model.body(f"m{i}").id for i in range(1, n + 1)])
    lag = np.arange(n - 1) * LAG
    omega = 2.0 * math.pi * FREQ
    mujoco.mj_forward(model, data)
    start = data.xpos[modules].mean(axis=0).copy()
    steps = round(SECONDS / dt)
    ctrl = np.zeros(2 * (n - 1))
    in_step = 0.0
    wall0 = time.perf_counter()
    for _ in range(steps):
        phase = omega * data.time - lag
        ref, ref_v = AMP * np.sin(phase), AMP * omega * np.cos(phase)
        qpos, qvel = data.qpos, data.qvel
        ctrl[0::2] = KP * (ref - qpos[yq]) + KD * (ref_v - qvel[yv])
        ctrl[1::2] = -KP * qpos[pq] - KD * qvel[pv]
        np.clip(ctrl, -TORQUE, TORQUE, out=ctrl)
        data.ctrl[:] = ctrl
        t0 = time.perf_counter()
        mujoco.mj_step(model, data)
        in_step += time.perf_counter() - t0
    wall = time.perf_counter() - wall0
    end = data.xpos[modules].mean(axis=0)
    speed = (end[0] - start[0]) / data.time
    ok = bool(np.all(np.isfinite(data.qpos)))
    return steps / wall, steps / in_step, speed, ok, model


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--xml", type=int, metavar="N", help="print the MJCF for N modules and exit")
    p.add_argument("--model", choices=["four", "paired", "both"], default="both", help="wheel bodies per module")
    p.add_argument("--modules", type=int, nargs="+", default=[5, 9, 11])
    p.add_argument("--dt", type=float, nargs="+", default=[0.001, 0.005])
    args = p.parse_args()
    if args.xml:
        print(mjcf(args.xml, args.model == "paired"))
        return
    o = mujoco.MjModel.from_xml_string("<mujoco/>").opt
    print(
        f"mujoco {mujoco.__version__}: {mujoco.mjtIntegrator(o.integrator).name}, "
        f"{mujoco.mjtSolver(o.solver).name}, {mujoco.mjtCone(o.cone).name}, iterations {o.iterations}, "
        f"tolerance {o.tolerance:g}, single thread"
    )
    models = {"four": [False], "paired": [True], "both": [False, True]}[args.model]
    print(
        f"{'model':>6} {'modules':>7} {'dt':>5} {'nv':>4} {'steps/s':>11} {'mj_step/s':>11} {'realtime':>9} "
        f"{'speed m/s':>10}"
    )
    for dt in args.dt:
        for n in args.modules:
            for paired in models:
                rate, step_rate, speed, ok, model = run(n, dt, paired)
                flag = "" if ok else "  (NaN)"
                print(
                    f"{'paired' if paired else 'four':>6} {n:>7} {dt * 1e3:>3g}ms {model.nv:>4} {rate:>11.0f} "
                    f"{step_rate:>11.0f} {rate * dt:>8.1f}x {speed:>10.3f}{flag}"
                )


if __name__ == "__main__":
    main()
