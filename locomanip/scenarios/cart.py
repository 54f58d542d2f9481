"""``cart_push`` / ``cart_pull``: the 112.8 kg cart of the paper's pushing and pulling experiments
(``robot/cart.py`` states its mass, bar, rolling resistance and the grips), with the commands of
the paper's control-signal figure: rest until 3.7 s, f* up in 5 N steps until 6.3 s, v* once the
cart moves (at the latest at 6.3 s) for 10 s, then v* = 0 and, 1 s later, f* = 0. The palms take
the handle at 2 s; the force on the robot comes from the cart through its hands (no torso wrench).
``grip``: ``slide`` (a handle free to slide vertically: no vertical support, the default) or
``weld`` (the palms welded to the cart, which can carry the robot's weight).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from locomanip.scenarios.base import Commands, Event, Scenario

CART = {"cart_push": {"force_n": 40.0, "sign": 1.0, "v_mps": 0.8},
        "cart_pull": {"force_n": 35.0, "sign": -1.0, "v_mps": -0.4}}  # fmt: skip
REST_S, RAMP_END_S, GRASP_S, MOVE_SPEED_MPS, DRIVE_S = 3.7, 6.3, 2.0, 0.05, 10.0
HOLD = {"slide": "each palm welded at the grasp (t = 2 s) to a handle free to slide vertically (no vertical support)",
        "weld": "each palm welded at the grasp (t = 2 s) to the cart, which cannot move vertically (it can carry the robot)"}  # fmt: skip


def cart_commands(kind: str, t: float, moving_since: float | None) -> tuple[float, float]:
    """(v*_x, f*) at time t under the control-signal figure, given when the cart began to move."""
    c = CART[kind]
    if t < REST_S:
        return 0.0, 0.0
    steps = int(c["force_n"] // 5)
    f = min(c["force_n"], 5.0 * (1 + int((t - REST_S) / ((RAMP_END_S - REST_S) / steps))))
    if moving_since is None:
        return 0.0, f
    if t < moving_since + DRIVE_S:
        return c["v_mps"], f
    return 0.0, (f if t < moving_since + DRIVE_S + 1.0 else 0.0)


def grip_summary(force_w: np.ndarray, torque: np.ndarray) -> dict:
    """The grip's wrench on the robot over the drive: the vertical support (upward force, the
    help a real handle would not give), the lateral and horizontal forces, the torque."""
    fz = force_w[:, 2]
    tau = np.linalg.norm(torque, axis=-1)
    return {"cart_vertical_support_n": float(fz.mean()), "cart_vertical_support_p95_n": float(np.percentile(fz, 95)),
            "cart_grip_force_x_n": float(force_w[:, 0].mean()), "cart_grip_lateral_n": float(np.abs(force_w[:, 1]).mean()),
            "cart_grip_lateral_p95_n": float(np.percentile(np.abs(force_w[:, 1]), 95)),
            "cart_grip_torque_nm": float(tau.mean()), "cart_grip_torque_p95_nm": float(np.percentile(tau, 95))}  # fmt: skip


def drive_measures(t, cart_x, cart_v, hand_force, hand_z, grip_force_w, grip_torque, x0, moving_since) -> dict:
    """The cart's numbers from its traces (both runners): displacement (at the end and after the
    10 s drive), speed and the hands' push over the drive, the hands' height error from the
    grasp on, the grip's wrench over the drive."""
    from locomanip.robot import cart

    drive = (t >= (moving_since or 1e9)) & (t < (moving_since or 1e9) + DRIVE_S)
    held = t >= GRASP_S
    return {"cart_displacement_m": float(cart_x[-1] - x0) if x0 is not None and t.size else 0.0,
            "cart_displacement_10s_m": float(cart_x[drive][-1] - x0) if drive.any() else 0.0,
            "cart_speed_mps": float(cart_v[drive].mean()) if drive.any() else 0.0,
            "hand_force_n": float(hand_force[drive].mean()) if drive.any() else float("nan"),
            "hand_height_error_m": float(np.abs(hand_z[held].mean(1) - cart.BAR_HEIGHT_M).mean()) if held.any() else float("nan"),
            "velocity_command_at_s": moving_since,
            **(grip_summary(grip_force_w[drive], grip_torque[drive]) if drive.any() else {})}  # fmt: skip


@dataclass
class Cart(Scenario):
    keys: ClassVar[tuple[str, ...]] = ("delta", "lower", "duration_s", "grip")
    clock: ClassVar[str] = "start"
    schedule_changes: ClassVar[bool] = True
    grip: str = "slide"

    def __post_init__(self) -> None:
        from locomanip.robot import cart

        if self.grip not in cart.GRIPS:
            raise ValueError(f"scenario {self.name}: grip={self.grip!r}; allowed: {list(cart.GRIPS)}")
        # a seed > 0 draws the cart's mass and rolling resistance x U(0.9, 1.1) each
        self.mass_kg, self.resistance_n = cart.draw(self.seed)
        self.start()

    @property
    def variant(self) -> str:  # the model variant of the grip
        from locomanip.robot import cart

        return cart.GRIPS[self.grip]

    def start(self) -> None:
        self.grasped, self.moving_since, self.x0, self.grip_offset, self.qv = False, None, None, None, 0.0

    def setup(self, ep) -> None:
        """Before the reset the hands' target goes to the bar's height, the torso wrench is
        switched off and the cart gets its drawn mass and resistance; v* and f* are written from
        the first step on."""
        from locomanip.robot import cart

        if ep.force is None:
            raise ValueError(f"scenario {self.name}: the delta checkpoint {self.delta!r} was trained with "
                             "stage.force.enabled=false; the cart scenarios command the lower policy's force")  # fmt: skip
        ep.base.task.command("delta").fixed = (cart.BAR_HEIGHT_M, 0.0, 0.0)
        ep.force.apply_wrench = False  # the force on the robot comes from the cart through its hands
        cart.set_cart_env(ep.base.sim, ep.base.model, self.mass_kg, self.resistance_n)

    def events(self, t_s: float, dt_s: float) -> list[Event]:
        return [Event("grasp")] if not self.grasped and t_s >= GRASP_S else []

    def observe(self, t_s: float, obs: dict) -> None:
        from locomanip.robot import cart

        if obs.get("event") == "grasp":
            self.grasped, self.x0 = True, obs["cart_x_m"]
            self.grip_offset = cart.BAR_HEIGHT_M - obs["hand_z_m"]
        if "cart_v_mps" in obs:
            self.qv = obs["cart_v_mps"]

    def commands(self, t_s: float) -> Commands:
        from locomanip.robot import cart

        if self.grasped and self.moving_since is None and t_s >= REST_S and (abs(self.qv) > MOVE_SPEED_MPS or t_s >= RAMP_END_S):
            self.moving_since = t_s
        v, f = cart_commands(self.name, t_s, self.moving_since)
        return Commands(lin_vel_x_mps=v, force_n=f, force_sign=CART[self.name]["sign"], hand_height_m=cart.BAR_HEIGHT_M)

    def push_n(self, acc: float, qv: float) -> float:
        """The hands' net horizontal push on the cart: its m a plus what resists the motion."""
        from locomanip.robot import cart

        return self.mass_kg * acc + cart.BEARING_DAMPING * qv + (self.resistance_n * np.sign(qv) if abs(qv) > 1e-3 else 0.0)

    def trace_setup(self, ep):
        from locomanip.robot import g1

        m, sim = ep.base.model, ep.base.sim
        for name in ("subtree_com", "site_xpos"):
            sim.field(name)  # bound, so the steps fill them
        return {"jx": m.joint("cart_x").qposadr[0], "dx": m.joint("cart_x").dofadr[0],
                "feet": [m.body(b).id for b in g1.FOOT_BODIES]}  # fmt: skip

    def record(self, ep, tr: dict, extra) -> None:
        from locomanip.robot import cart

        sim, m = ep.base.sim, ep.base.model
        acc, qv = float(sim.field("qacc")[0, extra["dx"]]), float(sim.field("qvel")[0, extra["dx"]])
        tr.setdefault("cart_x", []).append(float(sim.field("qpos")[0, extra["jx"]]))
        tr.setdefault("cart_v", []).append(qv)
        tr.setdefault("hand_force", []).append(self.push_n(acc, qv) if self.grasped else 0.0)
        cfrc = sim.field("cfrc_ext")[0].double().cpu().numpy()
        f_grip, tau_grip = cart.grip_wrench(m, cfrc, sim.field("subtree_com")[0].double().cpu().numpy(),
                                            sim.field("site_xpos")[0].double().cpu().numpy())  # fmt: skip
        tr.setdefault("grip_force_w", []).append(f_grip.tolist())
        tr.setdefault("grip_torque", []).append(tau_grip.tolist())
        tr.setdefault("feet_force_z", []).append(float(cfrc[extra["feet"], 5].sum()))
        self.observe(0.0, {"cart_v_mps": qv})

    def header(self) -> dict:
        from locomanip.robot import cart

        return {"scenario": self.name, "cart": {"mass_kg": cart.MASS_KG, "bar_height_m": cart.BAR_HEIGHT_M,
                                                "rolling_resistance": cart.ROLLING_RESISTANCE, "resistance_n": cart.RESISTANCE_N,
                                                "grip": self.grip, "hold": HOLD.get(self.grip, self.grip)},
                "commands": CART[self.name], "lower": self.lower, "seed": self.seed}  # fmt: skip

    def measures(self, tr: dict) -> dict:
        return {**drive_measures(tr["t"], tr["cart_x"], tr["cart_v"], tr["hand_force"], tr["hand_z"], tr["grip_force_w"],
                                 tr["grip_torque"], self.x0, self.moving_since),
                "grip_offset_m": self.grip_offset, "grip": self.grip, "cart_mass_kg": self.mass_kg,
                "cart_resistance_n": self.resistance_n}  # fmt: skip

    def plot(self, result: dict, traces: dict, path) -> None:
        from locomanip.scenarios.plots import heights

        heights(self.name, traces, path)


@dataclass
class CartPush(Cart):
    name: ClassVar[str] = "cart_push"


@dataclass
class CartPull(Cart):
    name: ClassVar[str] = "cart_pull"
