"""MuJoCo side of the cross-engine check (tests/mujoco.rs): drive the MJCF that
`gaitlab export-mjcf` wrote the way gaitlab's rapier model drives its robot, and print
what it did as JSON.

Usage: python check_mjcf.py PLAN.json

The plan (written by tests/mujoco.rs, so that the Table 1 angles, the velocity limits and
the rest thresholds have one source, the Rust code) gives:
  mjcf         path of the MJCF file
  standing     the 16 joint targets of 11111111, rad, sensor order (= actuator order)
  goal         the 16 targets of the move to check (Example 1: 22222222), rad
  velocity     the 16 joint velocity limits, rad/s
  settle       min_settle_time, max_command_time, rest_window (s), joint_tolerance
               (rad), settle_linear_speed (m/s), settle_angular_speed (rad/s),
               fall_tilt, fall_stop_tilt (rad), contact_distance (m): PhysicsParams
  feet         names of the bodies whose origins are the foot sphere centres

The procedure is PhysicsModel's (crates/physics/src/model.rs): place the robot with its
joints at the standing angles and its lowest geom on the ground, hold it at least
min_settle_time and until at rest; then ramp every joint's target from its measured angle
toward the goal at its velocity limit (velocity target = the ramp speed), and step until
every joint is within tolerance and the body has been still for rest_window, or
max_command_time (or, in a move, until the body tilts past fall_stop_tilt). The time step
and the servo gains are read from the model itself.
"""

import json
import math
import sys
import time

import mujoco
import numpy as np


def euler_zyx(quat):
    """Roll, pitch, yaw (Z-Y-X Euler angles) of a w-first unit quaternion, as rapier's
    `to_euler(EulerRot::ZYX)` gives them to the physics model."""
    w, x, y, z = quat
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


class Robot:
    """The MJCF model with the servo driver of PhysicsModel."""

    def __init__(self, plan):
        self.plan = plan
        self.s = plan["settle"]
        self.m = mujoco.MjModel.from_xml_path(plan["mjcf"])
        self.d = mujoco.MjData(self.m)
        # The MJCF's step is the physics model's dt; the plan may give a finer one, and
        # then everything below (the ramp, the rest test) runs at it. MuJoCo needs it for
        # these servos: its force clamp is explicit, and at 10 ms a saturated servo
        # overshoots its target within a step and chatters (docs/physics.md).
        if plan.get("timestep"):
            self.m.opt.timestep = float(plan["timestep"])
        self.dt = self.m.opt.timestep
        m = self.m
        if m.nu != 16:
            raise SystemExit(f"{plan['mjcf']}: {m.nu} actuators, expected 16")
        self.root = m.jnt_bodyid[0]
        if m.jnt_type[0] != mujoco.mjtJoint.mjJNT_FREE:
            raise SystemExit(f"{plan['mjcf']}: the first joint is not the free root")
        # Actuator i drives joint actuator_trnid[i, 0]; its angle and speed live there.
        joints = m.actuator_trnid[:, 0]
        self.qadr = m.jnt_qposadr[joints]
        self.vadr = m.jnt_dofadr[joints]
        # The law is gain*ctrl - kp*q - kd*qdot; recover kd/kp for the velocity target.
        kp = m.actuator_gainprm[:, 0]
        kd = -m.actuator_biasprm[:, 2]
        self.kd_over_kp = kd / kp
        self.robot_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] != 0]
        self.ground = [g for g in range(m.ngeom) if m.geom_bodyid[g] == 0]
        self.root_geoms = {g for g in range(m.ngeom) if m.geom_bodyid[g] == self.root}
        self.passed_fall_stop = False

    # What the physics model reads back.
    def measured(self):
        return self.d.qpos[self.qadr].copy()

    def pose(self):
        x, y, z = self.d.qpos[0:3]
        roll, pitch, yaw = euler_zyx(self.d.qpos[3:7])
        return {"x": x, "y": y, "z": z, "roll": roll, "pitch": pitch, "yaw": yaw}

    def tilt(self):
        p = self.pose()
        return max(abs(p["roll"]), abs(p["pitch"]))

    def body_touches_ground(self):
        for c in self.d.contact[: self.d.ncon]:
            pair = {c.geom1, c.geom2}
            if pair & self.root_geoms and c.dist <= self.s["contact_distance"]:
                return True
        return False

    def fallen(self):
        """Where the move ended: body on the ground, tilted past fall_tilt, or it passed
        fall_stop_tilt on the way."""
        return (
            self.passed_fall_stop
            or self.body_touches_ground()
            or self.tilt() > self.s["fall_tilt"]
        )

    def still(self):
        """The body is still this step. Free joint: qvel[0:3] is the root's linear velocity
        (its origin is its centre of mass), qvel[3:6] its angular velocity; only the
        norms matter."""
        v = np.linalg.norm(self.d.qvel[0:3])
        w = np.linalg.norm(self.d.qvel[3:6])
        return v < self.s["settle_linear_speed"] and w < self.s["settle_angular_speed"]

    def on_target(self, goal):
        return bool(np.all(np.abs(self.measured() - goal) <= self.s["joint_tolerance"]))

    def lowest_point(self):
        """Lowest z of the robot's geoms (spheres, capsules, boxes, cylinders, exactly)."""
        m, d = self.m, self.d
        low = math.inf
        for g in self.robot_geoms:
            c = d.geom_xpos[g]
            r = d.geom_xmat[g].reshape(3, 3)
            size = m.geom_size[g]
            t = m.geom_type[g]
            if t == mujoco.mjtGeom.mjGEOM_SPHERE:
                z = c[2] - size[0]
            elif t == mujoco.mjtGeom.mjGEOM_CAPSULE:
                z = c[2] - abs(r[2, 2]) * size[1] - size[0]
            elif t == mujoco.mjtGeom.mjGEOM_BOX:
                z = c[2] - sum(abs(r[2, k]) * size[k] for k in range(3))
            elif t == mujoco.mjtGeom.mjGEOM_CYLINDER:
                az = abs(r[2, 2])
                z = c[2] - az * size[1] - math.sqrt(max(0.0, 1.0 - az * az)) * size[0]
            else:
                continue
            low = min(low, z)
        return low

    def place(self, q):
        """Joints at q, level at the origin, lowest geom on z = 0, at rest, servos holding."""
        m, d = self.m, self.d
        mujoco.mj_resetData(m, d)
        d.qpos[0:7] = [0, 0, 0, 1, 0, 0, 0]
        d.qpos[self.qadr] = q
        mujoco.mj_kinematics(m, d)
        d.qpos[2] = -self.lowest_point()
        d.ctrl[:] = q
        mujoco.mj_forward(m, d)
        self.passed_fall_stop = False

    def run(self, goal, ramp, min_steps, stop_on_fall):
        """PhysicsModel::run: the servo ramp, then hold until at rest or the time limit."""
        goal = np.asarray(goal, dtype=float)
        speed = np.asarray(self.plan["velocity"], dtype=float)
        dt = self.dt
        max_steps = math.ceil(self.s["max_command_time"] / dt)
        # The body must stay still this many steps in a row (a rocking body is still
        # for an instant at each turning point).
        rest_steps = max(1, math.ceil(self.s["rest_window"] / dt - 1e-9))
        target = self.measured() if ramp else goal.copy()
        settled = False
        self.passed_fall_stop = False
        still_for = 0
        for n in range(1, max_steps + 1):
            d_ = goal - target
            done = np.abs(d_) <= speed * dt
            vel = np.where(done, 0.0, speed * np.sign(d_))
            target = np.where(done, goal, target + speed * dt * np.sign(d_))
            ramping = not bool(np.all(done))
            self.d.ctrl[:] = target + self.kd_over_kp * vel
            mujoco.mj_step(self.m, self.d)
            if stop_on_fall and self.tilt() > self.s["fall_stop_tilt"]:
                self.passed_fall_stop = True
                break
            still_for = still_for + 1 if self.still() else 0
            rested = still_for >= rest_steps and self.on_target(goal)
            if not ramping and n >= min_steps and rested:
                settled = True
                break
        if not np.all(np.isfinite(self.d.qpos)):
            raise SystemExit(f"{self.plan['mjcf']}: the MuJoCo simulation diverged")
        return {"time": n * dt, "settled": settled}

    def settle_at(self, q):
        self.place(q)
        hold = math.ceil(self.s["min_settle_time"] / self.dt)
        return self.run(q, False, hold, False)


def main():
    if len(sys.argv) != 2:
        raise SystemExit("usage: check_mjcf.py PLAN.json")
    with open(sys.argv[1]) as f:
        plan = json.load(f)
    started = time.perf_counter()
    robot = Robot(plan)
    m, d = robot.m, robot.d
    out = {
        "mujoco_version": mujoco.__version__,
        "timestep": robot.dt,
        "total_mass": float(np.sum(m.body_mass)),
    }

    # The file's `standing` keyframe: the servos' angles, and the lowest foot on z = 0.
    key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "standing")
    if key < 0:
        raise SystemExit(f"{plan['mjcf']}: no keyframe `standing`")
    mujoco.mj_resetDataKeyframe(m, d, key)
    mujoco.mj_kinematics(m, d)
    out["keyframe"] = {
        "lowest_point": robot.lowest_point(),
        "max_joint_error": float(np.max(np.abs(robot.measured() - plan["standing"]))),
        "max_ctrl_error": float(np.max(np.abs(d.ctrl - plan["standing"]))),
    }

    # The kinematic tree: foot centres in the body frame, placed, before any step.
    robot.place(plan["standing"])
    root_pos = d.xpos[robot.root]
    root_rot = d.xmat[robot.root].reshape(3, 3)
    feet = []
    for name in plan["feet"]:
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
        if b < 0:
            raise SystemExit(f"{plan['mjcf']}: no body {name}")
        feet.append(list(root_rot.T @ (d.xpos[b] - root_pos)))
    out["feet_in_body_frame"] = feet

    # (a) Standing in 11111111, settled.
    settle = robot.settle_at(plan["standing"])
    p0 = robot.pose()
    out["standing"] = {
        "height": p0["z"],
        "roll": p0["roll"],
        "pitch": p0["pitch"],
        # Below zero: how deep the lowest foot sinks into MuJoCo's soft ground.
        "lowest_point": robot.lowest_point(),
        "fallen": robot.fallen(),
        **settle,
    }

    # (b) Example 1 from there: displacement in the starting heading's frame.
    move = robot.run(plan["goal"], True, 0, True)
    p1 = robot.pose()
    dx, dy = p1["x"] - p0["x"], p1["y"] - p0["y"]
    c, s = math.cos(p0["yaw"]), math.sin(p0["yaw"])
    dyaw = math.atan2(math.sin(p1["yaw"] - p0["yaw"]), math.cos(p1["yaw"] - p0["yaw"]))
    out["example_1"] = {
        "forward": c * dx + s * dy,
        "left": -s * dx + c * dy,
        "yaw": dyaw,
        "height": p1["z"],
        "fallen": robot.fallen(),
        **move,
    }
    out["wall_time"] = time.perf_counter() - started
    json.dump(out, sys.stdout, indent=2)
    sys.stdout.write("\n")


if __name__ == "__main__":
    main()
