"""MuJoCo's speed on the robot `gaitlab export-mjcf` writes: simulated seconds per wall
second, one core, the robot standing in 11111111 with its servos holding, at each given
step. The physics model's own figure is `cargo bench --bench physics` (docs/physics.md,
"Performance"); this is the yardstick the speed target compares it with.

Usage: python speed.py MJCF SECONDS DT [DT ...]
"""

import sys
import time

import mujoco


def main():
    path, seconds = sys.argv[1], float(sys.argv[2])
    m = mujoco.MjModel.from_xml_path(path)
    key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "standing")
    for dt in map(float, sys.argv[3:]):
        m.opt.timestep = dt
        d = mujoco.MjData(m)
        if key >= 0:
            mujoco.mj_resetDataKeyframe(m, d, key)
        steps = int(round(seconds / dt))
        t = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(m, d)
        wall = time.perf_counter() - t
        print(
            f"dt {dt * 1e3:g} ms: {steps} steps in {wall:.3f} s = {steps / wall:.0f} steps/s, "
            f"real-time factor {seconds / wall:.1f}, body height {d.qpos[2]:.4f} m"
        )


if __name__ == "__main__":
    main()
