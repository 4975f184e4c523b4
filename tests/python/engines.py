"""Loading and driving omniform's exported files in MuJoCo and PyBullet (shared by the tests).

The engines are imported only when a test asks for them: `engine("mujoco")` skips the test when
the package is missing, unless OMNIFORM_REQUIRE_CONSUMERS=1 (set by CI), where it fails instead.
"""

from __future__ import annotations

import importlib
import math
import os
from typing import Callable, List, Sequence, Tuple

import numpy as np
import pytest

REQUIRED = os.environ.get("OMNIFORM_REQUIRE_CONSUMERS") == "1"

# The kinematic check: constant wheel speeds Ω = M V for each twist (structure frame), 2 s each.
TWISTS: List[Tuple[float, float, float]] = [(0.05, 0.0, 0.0), (0.0, 0.05, 0.0), (0.0, 0.0, 0.3)]
SEGMENT_S = 2.0


def engine(name: str):
    """The engine's Python module (a skip, or under CI a failure, when it is not installed)."""
    if REQUIRED:
        return importlib.import_module(name)
    return pytest.importorskip(name)


def yaw_of_quaternion(w: float, x: float, y: float, z: float) -> float:
    """Heading (rad) of a unit quaternion (w, x, y, z) about the world z axis."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def in_start_frame(p0: np.ndarray, p1: np.ndarray) -> np.ndarray:
    """The move from pose p0 to p1 (x, y, ψ) in the structure frame at p0 (m, m, rad)."""
    d = p1 - p0
    c, s = math.cos(p0[2]), math.sin(p0[2])
    return np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]])


def kinematic_errors(moves: Sequence[np.ndarray]) -> List[float]:
    """Per segment of TWISTS: |move − commanded| / |commanded|, translation and rotation alike
    (a rotation segment's stray translation is counted against 0.3 rad × 0.1 m, a module's reach)."""
    out = []
    for v, mv in zip(TWISTS, moves):
        want = SEGMENT_S * np.array(v)
        if v[2] == 0.0:
            out.append(float(np.hypot(*(mv[:2] - want[:2])) / np.hypot(*want[:2]) + abs(mv[2])))
        else:
            stray = float(np.hypot(*mv[:2])) / (SEGMENT_S * v[2] * 0.1)
            out.append(max(abs(mv[2] - want[2]) / want[2], stray))
    return out


class MujocoRun:
    """An exported MJCF in MuJoCo: pose of the free chassis, wheel actuators by name."""

    def __init__(self, path: str):
        self.mj = engine("mujoco")
        self.model = self.mj.MjModel.from_xml_path(str(path))
        self.data = self.mj.MjData(self.model)
        self.mj.mj_forward(self.model, self.data)

    def actuator(self, name: str) -> int:
        return self.mj.mj_name2id(self.model, self.mj.mjtObj.mjOBJ_ACTUATOR, name)

    def joint_speed(self, name: str) -> float:
        j = self.mj.mj_name2id(self.model, self.mj.mjtObj.mjOBJ_JOINT, name)
        return float(self.data.qvel[self.model.jnt_dofadr[j]])

    def numeric(self, name: str) -> np.ndarray:
        return np.array(self.model.numeric(name).data)

    def pose(self) -> np.ndarray:
        q = self.data.qpos
        return np.array([q[0], q[1], yaw_of_quaternion(q[3], q[4], q[5], q[6])])

    def step(self, seconds: float) -> None:
        for _ in range(int(round(seconds / self.model.opt.timestep))):
            self.mj.mj_step(self.model, self.data)

    def finite(self) -> bool:
        return bool(np.all(np.isfinite(self.data.qpos)) and np.all(np.isfinite(self.data.qvel)))


class PybulletRun:
    """An exported URDF in PyBullet (DIRECT): a plane, the structure on its free base, the roller
    joints' default motors off and the wheel joints under velocity control."""

    def __init__(self, path: str, timestep: float = 1.0 / 240.0):
        self.p = engine("pybullet")
        self.client = self.p.connect(self.p.DIRECT)
        p = self.p
        p.setGravity(0, 0, -9.81, physicsClientId=self.client)
        p.setTimeStep(timestep, physicsClientId=self.client)
        self.timestep = timestep
        plane = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=self.client)
        p.createMultiBody(0, plane, physicsClientId=self.client)
        self.body = p.loadURDF(
            str(path), [0, 0, 0], flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=self.client
        )
        self.wheels = {}
        self.revolute = 0
        for j in range(p.getNumJoints(self.body, physicsClientId=self.client)):
            info = p.getJointInfo(self.body, j, physicsClientId=self.client)
            if info[2] != p.JOINT_REVOLUTE:
                continue
            self.revolute += 1
            name = info[1].decode()
            if name.endswith("_wheel"):
                self.wheels[name] = j
            else:
                p.setJointMotorControl2(
                    self.body, j, p.VELOCITY_CONTROL, force=0, physicsClientId=self.client
                )
        # Each wheel joint's effort limit is the stall torque at the wheel.
        self.limits = {
            n: p.getJointInfo(self.body, j, physicsClientId=self.client)[10]
            for n, j in self.wheels.items()
        }

    def close(self) -> None:
        self.p.disconnect(physicsClientId=self.client)

    def command(self, speeds: dict) -> None:
        for name, w in speeds.items():
            self.p.setJointMotorControl2(
                self.body,
                self.wheels[name],
                self.p.VELOCITY_CONTROL,
                targetVelocity=float(w),
                force=self.limits[name],
                physicsClientId=self.client,
            )

    def pose(self) -> np.ndarray:
        pos, q = self.p.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
        return np.array([pos[0], pos[1], yaw_of_quaternion(q[3], q[0], q[1], q[2])])

    def step(self, seconds: float) -> None:
        for _ in range(int(round(seconds / self.timestep))):
            self.p.stepSimulation(physicsClientId=self.client)


def drive_segments(
    command: Callable[[np.ndarray], None],
    step: Callable[[float], None],
    pose: Callable[[], np.ndarray],
    matrix: np.ndarray,
) -> List[np.ndarray]:
    """Runs TWISTS through `command` (wheel speeds Ω = M V), each for SEGMENT_S with a 0.3 s
    stop after it; returns each segment's move in its start frame."""
    moves = []
    for v in TWISTS:
        p0 = pose()
        command(matrix @ np.array(v))
        step(SEGMENT_S)
        moves.append(in_start_frame(p0, pose()))
        command(np.zeros(len(matrix)))
        step(0.3)
    return moves
