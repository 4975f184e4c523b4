"""The structure controller of `omniform simulate --model dynamic`, run closed loop on an exported
MJCF (motor actuators) in MuJoCo, step for step as omniform runs it:

- every control period dt = 10 ms: measure the chassis pose p_k, sample the reference r(t_k), PI
  per world axis (feed-forward velocity + k_p e + k_i ∫e), rotate into the structure frame by −ψ,
  Ω = M V; the command leaves a delay line d = round(delay / dt) = 2 periods later (zeros before);
- every motor period h = 2 ms (500 Hz): each wheel's speed PI loop (k_p = 2 V per rad/s,
  k_i = 40 V/rad, clamped to the 6 V supply, the integrator held while it would push further into
  the clamp) sets the armature voltage U, the actuator's command;
- recorded per period: the pose error, the wheel speeds averaged over the period (omniform's
  Σω² uses them), and the electrical energy ∫ U i dt with i = (U − k_e G ω) / R_a;
- the energy ledger by omniform's keys (docs/physics.md), per physics step: copper ∫ i² R_a dt,
  drivetrain ∫ ((1 − η) k G i ω + b ω²) dt, and from MuJoCo's constraint forces the rollers'
  friction loss (their dry-friction rows) and the floor contacts' loss (where omniform has slip).

The reference is the figure-eight of src/trajectory (lemniscate of Gerono, size a = 0.3 m,
period 60 s, heading amplitude 0.5 rad); the test checks it against omniform's CSV.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import List

import numpy as np

from engines import MujocoRun

# omniform's defaults (src/params.rs, src/control, src/physics/settings.rs).
DT, DELAY, MOTOR_RATE = 0.01, 0.02, 500.0
KP, KI = (1.0, 1.0, 1.0), (0.1, 0.1, 0.1)
SPEED_KP, SPEED_KI, SUPPLY = 2.0, 40.0, 6.0
RA, KT, GEAR = 3.75, 1.68e-3, 1000.0
EFFICIENCY, AXLE_FRICTION = 0.33, 0.0165
SETTLE_S = 0.3


def figure8(t: float, size: float = 0.3, period: float = 60.0, amp: float = 0.5):
    """(pose, velocity) of the figure-eight at t (m, m, rad and their rates)."""
    w = 2.0 * math.pi / period
    s1, c1 = math.sin(w * t), math.cos(w * t)
    s2, c2 = math.sin(2 * w * t), math.cos(2 * w * t)
    pose = np.array([size * s1, 0.5 * size * s2, amp * s1])
    vel = np.array([size * w * c1, size * w * c2, amp * w * c1])
    return pose, vel


def wrap(a: float) -> float:
    """a wrapped to (−π, π]."""
    return a - 2.0 * math.pi * math.ceil((a - math.pi) / (2.0 * math.pi))


class SpeedLoop:
    """One wheel's PI speed loop with the supply clamp and conditional integration."""

    def __init__(self) -> None:
        self.integral = 0.0

    def voltage(self, reference: float, omega: float, h: float) -> float:
        e = reference - omega
        trial = self.integral + e * h
        u = SPEED_KP * e + SPEED_KI * trial
        if abs(u) <= SUPPLY:
            self.integral = trial
            return u
        clamped = max(-SUPPLY, min(SUPPLY, u))
        if e * clamped < 0.0:
            self.integral = trial
        return clamped


@dataclass
class ClosedLoopRun:
    """What one closed-loop run recorded, per control period."""

    poses: List[np.ndarray] = field(default_factory=list)
    errors: List[np.ndarray] = field(default_factory=list)
    sum_w2: List[float] = field(default_factory=list)
    electrical_j: float = 0.0
    copper_j: float = 0.0
    drivetrain_j: float = 0.0
    rolling_j: float = 0.0
    contact_j: float = 0.0

    @property
    def energy(self) -> float:
        """Σ_k Σ_i ω̄_i² dt, rad²/s (omniform's `energy`)."""
        return float(np.sum(self.sum_w2) * DT)

    def rms_xy(self) -> float:
        """RMS of the position error over every period, m."""
        e = np.array(self.errors)
        return float(np.sqrt(np.mean(e[:, 0] ** 2 + e[:, 1] ** 2)))


def run_closed_loop(mjcf: str, ids: List[str], matrix: np.ndarray, duration: float) -> ClosedLoopRun:
    """Runs the structure controller on the MJCF (exported with --actuator motor) for `duration` s."""
    sim = MujocoRun(mjcf)
    m, d, mj = sim.model, sim.data, sim.mj
    acts = [sim.actuator(f"{i}_wheel") for i in ids]
    dofs = [m.jnt_dofadr[mj.mj_name2id(m, mj.mjtObj.mjOBJ_JOINT, f"{i}_wheel")] for i in ids]
    h = 1.0 / MOTOR_RATE
    physics_per_motor = int(round(h / m.opt.timestep))
    motor_steps = int(round(DT * MOTOR_RATE))
    delay_steps = int(round(DELAY / DT))
    queue = [np.zeros(len(ids))] * delay_steps
    loops = [SpeedLoop() for _ in ids]
    integral = np.zeros(3)
    out = ClosedLoopRun()
    kind = mj.mjtConstraint
    contacts = (kind.mjCNSTR_CONTACT_ELLIPTIC, kind.mjCNSTR_CONTACT_PYRAMIDAL, kind.mjCNSTR_CONTACT_FRICTIONLESS)
    # Let the wheels settle onto the floor (the contacts start a fraction of a millimetre deep),
    # then measure from where the structure stands: omniform starts at rest on the reference.
    d.ctrl[acts] = 0.0
    sim.step(SETTLE_S)
    d.qvel[:] = 0.0
    start = sim.pose()
    for k in range(int(round(duration / DT))):
        t = k * DT
        ref, ref_v = figure8(t)
        pose = sim.pose() - start
        e = np.array([ref[0] - pose[0], ref[1] - pose[1], wrap(ref[2] - pose[2])])
        out.poses.append(pose)
        out.errors.append(e)
        integral += e * DT
        w = ref_v + np.array(KP) * e + np.array(KI) * integral
        c, s = math.cos(pose[2]), math.sin(pose[2])
        v = np.array([c * w[0] + s * w[1], -s * w[0] + c * w[1], w[2]])
        queue.append(matrix @ v)
        applied = queue.pop(0)
        speeds = np.zeros(len(ids))
        samples = 0
        for _ in range(motor_steps):
            omega = d.qvel[dofs]
            u = np.array([lp.voltage(r, om, h) for lp, r, om in zip(loops, applied, omega)])
            d.ctrl[acts] = u
            for _ in range(physics_per_motor):
                mj.mj_step(m, d)
                omega = d.qvel[dofs]
                current = (u - KT * GEAR * omega) / RA
                out.electrical_j += float(np.dot(u, current)) * m.opt.timestep
                out.copper_j += float(np.dot(current, current)) * RA * m.opt.timestep
                out.drivetrain_j += (
                    (1.0 - EFFICIENCY) * KT * GEAR * float(np.dot(current, omega))
                    + AXLE_FRICTION * float(np.dot(omega, omega))
                ) * m.opt.timestep
                power = d.efc_force * d.efc_vel
                out.rolling_j -= float(power[d.efc_type == kind.mjCNSTR_FRICTION_DOF].sum()) * m.opt.timestep
                out.contact_j -= float(power[np.isin(d.efc_type, contacts)].sum()) * m.opt.timestep
                speeds += omega
                samples += 1
        mean = speeds / samples
        out.sum_w2.append(float(np.dot(mean, mean)))
    return out
