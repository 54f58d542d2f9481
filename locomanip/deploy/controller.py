"""The 50 Hz chain of the paper's deployment (Sec. IV-C): delta -> upper -> lower.

The chain is read from each policy's export metadata (``chain``: its role, its order in the
tick, the stages it needs beside it), which each stage declares (``CHAIN`` in its module), so a
new stage needs no edit here.

Each tick reads a ``RobotState`` and the user's ``Commands`` and returns a ``JointCommand``
(targets and gains for every joint; the robot's joint PD law tau = Kp (q_des - q) - Kd dq).

Without a delta policy the user gives the upper policy's hand goals in the torso frame
(``Commands.hand_goal_pos_torso`` / ``hand_goal_quat_torso``). With one, the user gives the
baseline goal in the heading frame (``hand_ref_heading``: x, y, yaw) and the world-frame
targets G^h (``hand_target_w``: height above the floor, roll, pitch); each tick the delta
policy's offsets are composed in (F, ``deploy/goals.py``) and the result is moved into the
torso frame with the torso's pose, which the robot's state estimate provides
(``RobotState.torso_pos_w`` / ``torso_quat_w``), exactly as in the delta stage's training.

Every tick is checked (``deploy/safety.py``): a non-finite or out-of-range input, or a
non-finite output, gives the damping command and a ``Status`` with the reasons, and leaves the
controller's state (last actions, clock) as it was; ``step`` never returns NaN.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from locomanip.deploy import observations as obs_builder
from locomanip.deploy.policy import OnnxPolicy
from locomanip.deploy.safety import DAMP, RUN, SafetyLimits, Status, check_commands, check_state


@dataclass
class RobotState:
    """What the robot provides, joints in ``Controller.joint_names`` order (SI units)."""

    joint_pos: np.ndarray  # [29] rad
    joint_vel: np.ndarray  # [29] rad/s
    imu_quat_wxyz: np.ndarray  # [4] IMU orientation (IMU frame -> world)
    imu_gyro: np.ndarray  # [3] rad/s, IMU frame
    hand_pos_torso: np.ndarray | None = None  # [2, 3] m (policies that observe their hands)
    hand_quat_torso: np.ndarray | None = None  # [2, 4]
    # the delta chain: the torso's world pose (a state estimate; z = height above the floor)
    torso_pos_w: np.ndarray | None = None  # [3] m
    torso_quat_w: np.ndarray | None = None  # [4] (w, x, y, z), torso frame -> world


def _default_goal_pos():
    return np.array([[0.3, 0.2, 0.1], [0.3, -0.2, 0.1]], dtype=np.float32)


def _default_goal_quat():
    return np.array([[1.0, 0.0, 0.0, 0.0]] * 2, dtype=np.float32)


def _default_ref():
    return np.array([[0.3, 0.2, 0.0], [0.3, -0.2, 0.0]], dtype=np.float32)


def _default_target():
    return np.array([[0.9, 0.0, 0.0]] * 2, dtype=np.float32)


@dataclass
class Commands:
    lin_vel_x: float = 0.0  # m/s, heading frame
    ang_vel_z: float = 0.0  # rad/s
    force_n: float = 0.0  # f*, the force to exert [N]
    force_sign: float = 1.0  # +1 push (lean forward), -1 pull
    height_m: float = 0.78  # h*, pelvis height (only policies trained with the squat extension)
    hand_goal_pos_torso: np.ndarray = field(default_factory=_default_goal_pos)  # [2, 3] m, left then right
    hand_goal_quat_torso: np.ndarray = field(default_factory=_default_goal_quat)  # [2, 4]
    # with a delta policy (left hand, then right): G^u_ref's x, y [m] in the heading frame and
    # yaw [rad]; G^h = (d*_z [m] above the floor, roll*, pitch* [rad], world frame)
    hand_ref_heading: np.ndarray = field(default_factory=_default_ref)  # [2, 3]
    hand_target_w: np.ndarray = field(default_factory=_default_target)  # [2, 3]


@dataclass
class JointCommand:
    q_des: np.ndarray  # [29] rad
    kp: np.ndarray  # [29] N m / rad
    kd: np.ndarray  # [29] N m s / rad
    effort_limit: np.ndarray  # [29] N m
    # what the tick did: status.mode "run" (the policies' targets) or "damp" (kp = 0, targets at
    # the measured position), with the reasons; the caller acts on it (deploy/safety.py)
    status: Status = field(default_factory=Status)


# the chain entry of files exported before ``chain`` was written: what their stage was then
_CHAIN_BEFORE_METADATA = {"delta": {"role": "hand_goals", "order": 0, "requires": ["upper", "lower"]},
                          "upper": {"role": "joint_targets", "order": 1, "requires": []},
                          "lower": {"role": "joint_targets", "order": 2, "requires": []}}  # fmt: skip
ROLES = ("joint_targets", "hand_goals")


def chain_entry(p: OnnxPolicy) -> dict:
    """A policy's place in the chain, from its export metadata (``chain``: role, order, requires)."""
    entry = p.meta.get("chain") or _CHAIN_BEFORE_METADATA.get(p.stage)
    if entry is None:
        raise ValueError(f"Controller: {p.path} ({p.stage!r}) has no 'chain' entry in its metadata; re-export it")
    if entry.get("role") not in ROLES:
        raise ValueError(f"Controller: {p.path}: chain role {entry.get('role')!r}, expected one of {ROLES}")
    return entry


class Controller:
    """``Controller(lower="exported/lower.onnx", upper="exported/upper.onnx")``; ``step``
    once per 20 ms tick. ``lower=None``: the upper policy alone (the arms, on a fixed torso).
    ``policies``: more exported policies of any stage (``Controller(policies=[...])`` alone
    works too); each file's ``chain`` metadata says what it does in the tick (joint targets,
    or offsets of the hand goals), in which order, and what it needs beside it.
    ``joint_names``: the robot's joint order (default: the joint policies' joints in the G1's
    motor order). ``limits``: what ``step`` accepts (deploy/safety.py)."""

    def __init__(self, lower: str | OnnxPolicy | None = None, upper: str | OnnxPolicy | None = None,
                 delta: str | OnnxPolicy | None = None, *, policies=(), joint_names: list[str] | None = None,
                 limits: SafetyLimits | None = None) -> None:  # fmt: skip
        def load(p):
            return p if isinstance(p, OnnxPolicy) or p is None else OnnxPolicy(p)

        named = {"lower": load(lower), "upper": load(upper), "delta": load(delta)}
        for want, p in named.items():
            if p is not None and p.stage != want:
                raise ValueError(f"Controller: {p.path} is a {p.stage!r} policy, expected {want!r}")
        loaded = [p for p in named.values() if p is not None] + [load(p) for p in policies]
        if not loaded:
            raise ValueError("Controller: no policy given")
        stages = [p.stage for p in loaded]
        if len(set(stages)) != len(stages):
            raise ValueError(f"Controller: one policy per stage, got {stages}")
        entries = {p.stage: chain_entry(p) for p in loaded}
        self.chain = sorted(loaded, key=lambda p: (entries[p.stage]["order"], p.stage))
        self.roles = {p.stage: entries[p.stage]["role"] for p in loaded}
        self.by_stage = {p.stage: p for p in self.chain}
        for p in self.chain:
            need = [s for s in entries[p.stage].get("requires", []) if s not in self.by_stage]
            if need:
                order = " -> ".join(q.stage for q in self.chain)
                raise ValueError(f"Controller: the {p.stage} policy needs the {', '.join(need)} "
                                 f"{'policy' if len(need) == 1 else 'policies'} beside it (loaded: {order})")  # fmt: skip
        self.policies = tuple(p for p in self.chain if self.roles[p.stage] == "joint_targets")
        goal_policies = [p for p in self.chain if self.roles[p.stage] == "hand_goals"]
        if len(goal_policies) > 1:
            raise ValueError(f"Controller: one hand-goal policy at most, got {[p.stage for p in goal_policies]}")
        self.goal_policy = goal_policies[0] if goal_policies else None
        if not self.policies:
            raise ValueError(f"Controller: no policy drives joints among {stages}")
        if self.goal_policy is not None and not any(
                e["key"] == "hand_goal_torso" for p in self.policies for e in p.layout):  # fmt: skip
            raise ValueError(f"Controller: the {self.goal_policy.stage} policy offsets hand goals, "
                             "but no loaded joint policy reads them (hand_goal_torso)")  # fmt: skip
        rates = {float(p.meta["rate_hz"]) for p in self.chain}
        if len(rates) != 1:
            raise ValueError(f"Controller: the policies run at different rates {sorted(rates)} Hz")
        self.rate_hz = rates.pop()
        self.limits = limits or SafetyLimits()
        if joint_names is None:  # the robot's motor order (the vendored model's), then any others
            from locomanip.deploy.policy import model_joint_names

            driven = {j for p in self.policies for j in p.joint_names}
            robot = model_joint_names()
            joint_names = [j for j in robot if j in driven] + sorted(driven - set(robot))
        self.joint_names = list(joint_names)
        missing = sorted({j for p in self.chain for j in p.joint_names if j not in self.joint_names})
        if missing:
            raise ValueError(f"Controller: joints {missing} are not in joint_names")
        # the hand-goal policy's "last_action" is the joint policies' previous outputs, in its joint order
        self.index = {p.stage: np.array([self.joint_names.index(j) for j in p.joint_names]) for p in self.chain}
        postures = [p for p in self.chain if p.posture is not None]
        if len(postures) > 1:
            raise ValueError(f"Controller: two squat postures ({[p.stage for p in postures]})")
        self._posture_policy = postures[0] if postures else None
        if self._posture_policy is not None:  # the squat posture's joints, in the robot's order
            names = self._posture_policy.posture["joint_names"]
            self._posture_index = np.array([self.joint_names.index(j) for j in names])
        # a policy may ask for another's action to be low-passed as it was in its training
        # (the lower policy learned beside arms filtered with a = ema a_upper + (1 - ema) a_prev)
        self.action_ema: dict[str, float] = {}
        for p in self.chain:
            ema_of = p.meta.get("action_ema_of")
            if ema_of is None and p.meta.get("upper_action_ema") is not None:  # exported before action_ema_of
                ema_of = {"upper": p.meta["upper_action_ema"]}
            self.action_ema.update({k: float(v) for k, v in (ema_of or {}).items()})
        # and how another's network is asked (stage.upper_query): the hand-goal policy's word
        # is last, as its stage ran the arms its own way over the frozen lower policy
        self.query_of: dict[str, str] = {}
        for p in sorted(self.chain, key=lambda p: p is self.goal_policy):
            self.query_of.update(p.meta.get("query_of") or {})
        from locomanip.deploy.per_arm import QUERIES, PerArmPolicy

        self._asked: dict[str, object] = {}  # stage -> the per-arm wrapper of its policy
        for stage, q in self.query_of.items():
            if q not in QUERIES:
                raise ValueError(f"Controller: query_of[{stage!r}] = {q!r} in the metadata; allowed {list(QUERIES)}")
            if q == "per_arm" and stage not in self.by_stage:  # else the arms would run the one query silently
                raise ValueError(f"Controller: query_of[{stage!r}] = 'per_arm' in the metadata, but no policy of the chain "
                                 f"has stage {stage!r}; stages: {sorted(self.by_stage)}")  # fmt: skip
            if q == "per_arm":
                self._asked[stage] = PerArmPolicy(self.by_stage[stage])
        n = len(self.joint_names)
        self.kp, self.kd, self.effort_limit = np.zeros(n), np.zeros(n), np.zeros(n)
        self.default = np.zeros(n)
        self.joint_range = np.tile([-np.inf, np.inf], (n, 1))
        for p in self.chain:
            i = self.index[p.stage]
            if p in self.policies:
                self.kp[i], self.kd[i], self.effort_limit[i], self.default[i] = p.kp, p.kd, p.effort_limit, p.default64
            if p.joint_range is not None:
                self.joint_range[i] = p.joint_range
        unknown = np.flatnonzero(~np.isfinite(self.joint_range).all(1))
        if unknown.size:  # metadata exported before joint ranges were written: the model's own
            from locomanip.deploy.policy import model_joint_range

            self.joint_range[unknown] = model_joint_range([self.joint_names[k] for k in unknown])
        self.damping_kd = self.kd.copy() if self.limits.damping_kd is None else np.full(n, self.limits.damping_kd)
        # the commands' trained ranges, from every policy that reads them
        self.command_ranges: dict = {}
        for p in self.chain:
            self.command_ranges.update(p.meta.get("command_ranges") or {})
        self._needs_hands = any(e["key"] in obs_builder.READS_HANDS for p in self.chain for e in p.layout)
        # a delta policy that reads its hand-height errors' integral: the controller keeps it
        self._integral_clip_ms, self._integral_window_m = None, None
        g = self.goal_policy
        if g is not None and any(e["key"] == obs_builder.INTEGRAL_KEY for e in g.layout):
            self._integral_clip_ms = float(g.meta["height_error_integral_clip_ms"])
            # training's conditional integration (None: every error; older exports lack the key)
            w = g.meta.get("height_error_integral_window_m")
            self._integral_window_m = None if w is None else float(w)
        self.reset()

    def _ask(self, p):
        """``p``, or its per-arm wrapper where the metadata says ``query_of: per_arm`` (kept in
        step with ``swap``)."""
        w = self._asked.get(p.stage)
        if w is None:
            return p
        if w.policy is not p:
            from locomanip.deploy.per_arm import PerArmPolicy

            w = self._asked[p.stage] = PerArmPolicy(p)
        return w

    def swap(self, stage: str, policy) -> None:
        """Run ``policy`` in ``stage``'s place (same interface: a wrapper that injects a fault,
        a recorder); the chain, roles and joints stay those of the policy it replaces."""
        old = self.by_stage[stage]

        def same(p):
            return policy if p is old else p

        self.chain = [same(p) for p in self.chain]
        self.policies = tuple(same(p) for p in self.policies)
        self.goal_policy = same(self.goal_policy)
        self._posture_policy = same(self._posture_policy)
        self.by_stage = {p.stage: p for p in self.chain}

    # the named policies, for callers that ask for one (None where it is not loaded)
    @property
    def lower(self) -> OnnxPolicy | None:
        return self.by_stage.get("lower")

    @property
    def upper(self) -> OnnxPolicy | None:
        return self.by_stage.get("upper")

    @property
    def delta(self) -> OnnxPolicy | None:
        return self.by_stage.get("delta")

    def reset(self) -> None:
        self.last_action = {stage: np.zeros(p.act_dim, dtype=np.float32) for stage, p in self.by_stage.items()}
        self.last_obs: dict[str, np.ndarray] = {}
        self.ticks = 0  # the controller's clock (a gait phase), as training's from a reset
        self.last_status = Status()
        self.last_hand_goal_torso: tuple[np.ndarray, np.ndarray] | None = None
        # [2] m s: the integral as of the last clean tick (0 from a reset, as training's episode)
        self.height_error_integral = np.zeros(2, dtype=np.float32)
        # per stage, each <key>_history input's [frames, d] as of the last clean tick (none from
        # a reset: the first tick fills every slot with its own value, as training's reset does)
        self.history: dict[str, dict[str, np.ndarray]] = {stage: {} for stage in self.by_stage}

    def integral_after(self, state: RobotState, cmd: Commands) -> np.ndarray | None:
        """This tick's hand-height error integral (None where no policy reads it): the last
        clean tick's plus dt x this tick's error (only within the export's
        ``height_error_integral_window_m`` where it has one), clipped; 0 on the first tick after
        a reset, where training's first observation of an episode reads 0 too."""
        c = self._integral_clip_ms
        if c is None:
            return None
        if self.ticks == 0:
            return np.zeros(2, dtype=np.float32)
        err = obs_builder.delta_height_error(state, cmd)
        if self._integral_window_m is not None:
            err = np.where(np.abs(err) <= self._integral_window_m, err, np.float32(0.0))
        return np.clip(self.height_error_integral + np.float32(1.0 / self.rate_hz) * err, -c, c).astype(np.float32)

    def observation(self, stage: str, state: RobotState, cmd: Commands, pose_offset: np.ndarray | None = None,
                    last_action: dict | None = None, height_error_integral: np.ndarray | None = None,
                    history_out: dict | None = None) -> np.ndarray:  # fmt: skip
        """``pose_offset``: ``self.pose_offset(cmd)`` when the caller has it (``step``, once a
        tick); ``last_action``: the previous actions to read (default: the controller's);
        ``height_error_integral``: ``self.integral_after(state, cmd)`` when the caller has it;
        ``history_out``: receives this tick's history frames (``self.history`` is unchanged)."""
        p = self.by_stage.get(stage)
        if p is None:
            raise ValueError(f"Controller: no {stage} policy loaded")
        last = self.last_action if last_action is None else last_action
        t = self.ticks / self.rate_hz
        offset = self.pose_offset(cmd) if pose_offset is None else pose_offset
        own = None if offset is None else offset[self.index[stage]].astype(np.float32)
        if p is not self.goal_policy:
            return obs_builder.build(p, state, cmd, last[stage], self.index[stage], t, pose_offset=own,
                                     history=self.history.get(stage), history_out=history_out)  # fmt: skip
        joints = np.zeros(len(self.joint_names), dtype=np.float32)  # every joint's previous action
        for q in self.policies:
            joints[self.index[q.stage]] = last[q.stage]
        integral = self.integral_after(state, cmd) if height_error_integral is None else height_error_integral
        return obs_builder.build(p, state, cmd, joints[self.index[stage]], self.index[stage], t,
                                 delta_last_action=last[stage], pose_offset=own, height_error_integral=integral,
                                 history=self.history.get(stage), history_out=history_out)  # fmt: skip

    def pose_offset(self, cmd: Commands) -> np.ndarray | None:
        """Per robot joint [rad]: the lower policy's squat posture at ``cmd.height_m`` (None
        without one). Training moves the default pose of every policy's joints by it, so the
        observations and the PD targets here do too; h* should move no faster than the
        posture's ``rate_mps`` did in training."""
        if self._posture_policy is None:
            return None
        posture = self._posture_policy.pose_offset(cmd.height_m)
        out = np.zeros(len(self.joint_names))
        out[self._posture_index] = posture
        return out

    def compose_goal(self, state: RobotState, cmd: Commands, delta_action: np.ndarray) -> Commands:
        """The upper policy's torso-frame goals: F(G^u_ref, scale * a^h), then heading -> torso."""
        from dataclasses import replace

        from locomanip.deploy import goals

        if state.torso_pos_w is None or state.torso_quat_w is None:
            raise ValueError("Controller: with a hand-goal policy, RobotState.torso_pos_w and torso_quat_w are required")
        ref_xy_yaw, target = np.asarray(cmd.hand_ref_heading, np.float32), np.asarray(cmd.hand_target_w, np.float32)
        ref = np.concatenate([ref_xy_yaw[:, :2], target, ref_xy_yaw[:, 2:]], -1)  # [2, (x, y, z, roll, pitch, yaw)]
        goal = goals.compose(ref, np.float32(self.goal_policy.action_scale) * delta_action)
        pos, quat = goals.heading_to_torso(goal, state.torso_pos_w, state.torso_quat_w)
        return replace(cmd, hand_goal_pos_torso=pos, hand_goal_quat_torso=quat)

    def damping(self, state: RobotState | None = None, reasons=(), clamped=()) -> JointCommand:
        """The safe command: zero stiffness, each joint's damping, targets at the measured
        position where it is finite (the default pose elsewhere), so no torque but damping."""
        q_des = self.default.copy()
        if state is not None:
            try:
                q = np.asarray(state.joint_pos, dtype=np.float64).reshape(-1)
                if q.shape == q_des.shape:
                    good = np.isfinite(q) & (q >= self.joint_range[:, 0]) & (q <= self.joint_range[:, 1])
                    q_des[good] = q[good]
            except (TypeError, ValueError):
                pass
        status = Status(DAMP, tuple(reasons) or ("damping requested",), tuple(clamped))
        self.last_status = status
        return JointCommand(q_des, np.zeros_like(self.kp), self.damping_kd.copy(), self.effort_limit.copy(), status)

    def step(self, state: RobotState, cmd: Commands) -> JointCommand:
        """One tick. A bad input or output (deploy/safety.py) returns ``damping`` with the
        reasons and changes nothing the controller keeps, so the next good tick is clean."""
        problems = check_state(state, joint_range=self.joint_range, limits=self.limits,
                               needs_torso=self.goal_policy is not None, needs_hands=self._needs_hands)  # fmt: skip
        cmd, cmd_problems, clamped = check_commands(cmd, self.command_ranges, self.limits)
        problems += cmd_problems
        if problems:
            return self.damping(state, problems, clamped)
        try:
            integral = self.integral_after(state, cmd)
            q_des, last_action, last_obs, goal_cmd, history = self._targets(state, cmd, integral)
        except (ValueError, KeyError, FloatingPointError) as exc:
            return self.damping(state, [f"{type(exc).__name__}: {exc}"], clamped)
        bad = [f"{stage} policy output is not finite" for stage, a in last_action.items() if not np.isfinite(a).all()]
        if not np.isfinite(q_des).all():
            bad.append("joint targets are not finite")
        if bad:
            return self.damping(state, bad, clamped)
        margin = self.limits.target_margin_rad
        if margin is not None:
            lo, hi = self.joint_range[:, 0] - margin, self.joint_range[:, 1] + margin
            out = np.flatnonzero((q_des < lo) | (q_des > hi))
            if out.size:
                q_des = np.clip(q_des, lo, hi)
                clamped.append(f"targets of joints {out.tolist()[:8]} to the range +- {margin} rad")
        # a clean tick: only now does the controller's own state move
        self.last_action, self.last_obs, self.history = last_action, last_obs, history
        if integral is not None:
            self.height_error_integral = integral
        # the hand goals the joint policies read this tick (torso frame; composed by a hand-goal policy)
        self.last_hand_goal_torso = (np.asarray(goal_cmd.hand_goal_pos_torso), np.asarray(goal_cmd.hand_goal_quat_torso))
        self.ticks += 1
        self.last_status = Status(RUN, (), tuple(clamped))
        return JointCommand(q_des, self.kp.copy(), self.kd.copy(), self.effort_limit.copy(), self.last_status)

    def _targets(self, state: RobotState, cmd: Commands, integral: np.ndarray | None = None
                 ) -> tuple[np.ndarray, dict, dict, Commands, dict]:  # fmt: skip
        """(q_des, the new last actions, the observations, the commands with the composed hand
        goals, the new history frames) of a tick, without changing ``self``."""
        q_des = self.default.copy()
        last = dict(self.last_action)
        obs: dict[str, np.ndarray] = {}
        history: dict[str, dict[str, np.ndarray]] = {stage: {} for stage in self.by_stage}
        offset = self.pose_offset(cmd)  # h* is the user's command, before the goals are composed
        for p in self.chain:
            o = obs[p.stage] = self.observation(p.stage, state, cmd, offset, last, integral, history[p.stage])
            if p is self.goal_policy:
                a = np.clip(p(o), -p.action_clip, p.action_clip).astype(np.float32)
                last[p.stage] = a
                if not np.isfinite(a).all():
                    return q_des, last, obs, cmd, history
                cmd = self.compose_goal(state, cmd, a)
                continue
            a = self._ask(p)(o)
            ema = self.action_ema.get(p.stage, 1.0)
            if ema < 1.0:
                a = ema * a + (1.0 - ema) * last[p.stage]
            a = np.clip(a, -p.action_clip, p.action_clip).astype(np.float32)
            last[p.stage] = a
            i = self.index[p.stage]
            q_des[i] = p.default64 + p.action_scale * a.astype(np.float64)
            if offset is not None:
                q_des[i] += offset[i]
        return q_des, last, obs, cmd, history
