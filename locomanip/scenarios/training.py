"""The scenarios' runner on the training env: the torch policies in the 5 ms x 4 simulation.

``run(scenario)`` plays each of the scenario's arms (with the delta, a^h = 0, the torso-frame
goal) as one episode of one env and returns ``(result, traces)``: ``result`` holds the header,
each arm's ``measures`` and the ``summary`` across arms, ``traces`` each arm's arrays.

Two loops: ``run_delta_arm`` (the delta stage's loop: walk, payload, squat, the cart) and the
lower stage's standing loop (``letters``, ``lower_squat_alone``), where the upper policy's goal
is written each step.
"""

from __future__ import annotations

import numpy as np
import torch

from locomanip.scenarios.base import TRANSIENT_S, Commands, Event, Scenario
from locomanip.stages.delta import BASELINE_UPPER_QUERY


def stage_env(stage_ref: str, overrides: list[str], seed: int = 0):
    """(config, checkpoint, make_training_env) of ``stage_ref``'s stage (its saved config), 1
    env: the nominal model for seed 0; a seed > 0 draws the stage's Table III (initial joints,
    friction, masses, the base's pushes) from that seed, without the hand pushes (the scenarios
    measure the hands)."""
    from locomanip.factory import compose, make_training_env, to_typed
    from locomanip.rl import checkpoint as ckpt_io
    from locomanip.rl.checkpoint import config_from_checkpoint

    ckpt = ckpt_io.load(stage_ref)
    cfg = config_from_checkpoint(ckpt, to_typed(compose([f"stage={ckpt['stage']}", *overrides])))
    cfg.env.num_envs = 1
    cfg.env.nan_actions = "reset"
    cfg.stage.randomization.enabled = seed > 0
    if seed > 0:
        cfg.stage.randomization.hand_force_n = (0.0, 0.0)
    cfg.stage.randomization.hand_load_prob = 0.0  # a scenario puts its own payload on
    for k in ("upper_ramp_iterations", "disturbance_ramp_iterations"):
        if hasattr(cfg.stage, k):
            setattr(cfg.stage, k, 0)
    if hasattr(cfg.stage, "squat_share"):  # one env: the delta's own lower policy (or the scenario's lower=)
        cfg.stage.squat_share = 0.0
    return cfg, ckpt, make_training_env


def pinned_env(ckpt: dict, vx: torch.Tensor, wz: torch.Tensor, force_n: float = 0.0, sign: float = 1.0,
               seconds: float = 20.0, seed: int = 0, overrides: tuple[str, ...] = ()):  # fmt: skip
    """The probe scripts' env (``scripts/lower_gait_probe.py``, ``lower_velocity_response.py``):
    the checkpoint's own stage config (observations, filters, normaliser floors) on the nominal
    model, arms and disturbances at full scale as after training, one env per entry of the
    commands ``vx`` [n] m/s and ``wz`` [n] rad/s, pinned with f* = ``force_n`` and the push/pull
    ``sign``, and no time-out inside ``seconds``."""
    from locomanip.factory import compose, make_training_env, to_typed
    from locomanip.rl.checkpoint import config_from_checkpoint

    cfg = config_from_checkpoint(ckpt, to_typed(compose(["stage=lower", f"env.num_envs={vx.numel()}", *overrides])))
    cfg.stage.randomization.enabled = False
    cfg.stage.upper_ramp_iterations = cfg.stage.disturbance_ramp_iterations = 0
    cfg.stage.episode_length_s = max(cfg.stage.episode_length_s, seconds + 1.0)
    env = make_training_env(cfg, seed=seed)
    env.base_env.task.command("velocity").fixed = (vx, wz)
    from locomanip.transforms.force_command import find_force_command

    find_force_command(env).pin(force_n, sign)
    return env


class DeltaEpisode:
    """One env of the delta stage's loop (``stage_env``), its trained delta policy and its
    force command; ``act`` runs one policy step (a^h = 0 without the delta)."""

    def __init__(self, delta_ref: str, duration_s: float, variant: str | None = None, lower: str | None = None,
                 seed: int = 0, upper_query: str | None = None) -> None:  # fmt: skip
        """``lower``: a lower policy in place of the one the delta was trained with (the squat's
        height-commanded lower; the delta policy's inputs do not include the lower's);
        ``upper_query``: ``stage.upper_query`` in place of the delta's own (the oracles)."""
        from locomanip.rl.policy import load_actor
        from locomanip.transforms.force_command import find_force_command

        cfg, ckpt, make = stage_env(delta_ref, [], seed)
        if variant is not None:
            cfg.stage.model_variant = variant
        if lower is not None:
            cfg.stage.lower_policy = lower
        if upper_query is not None:
            cfg.stage.upper_query = upper_query
        cfg.stage.episode_length_s = duration_s + 1.0
        self.env = make(cfg, seed=seed)
        self.base = self.env.base_env
        self.force = find_force_command(self.env)
        self.actor = load_actor(ckpt)
        self.action_scale = float(cfg.stage.action_scale)  # a^h x scale -> m / rad
        self.steps = round(duration_s / self.base.step_dt_s)
        self.td = None

    def reset(self):
        self.td = self.env.reset()
        return self.td

    def act(self, use_delta: bool, action: torch.Tensor | None = None) -> bool:
        """One step; True when the robot fell. ``action`` [1, 6] (a^h in policy units) replaces
        the delta policy's (an oracle's)."""
        from locomanip.transforms import POLICY_OBS_KEY

        if action is None:
            a = self.actor.net(self.td[POLICY_OBS_KEY])[0]
            action = a if use_delta else torch.zeros_like(a)
        self.td["action"] = action
        self.td = self.env.step(self.td)["next"]
        return bool(self.td["terminated"][0])

    def pin(self, c: Commands) -> None:
        """Pin ``c`` for the episode (before its reset): v*, w*, the hands' target, f*."""
        base = self.base
        base.task.command("velocity").fixed = (c.lin_vel_x_mps, c.ang_vel_z_radps)
        base.task.command("delta").fixed = (c.hand_height_m, 0.0, 0.0)
        if self.force is not None:
            self.force.pin(c.force_n, c.force_sign)

    def command(self, c: Commands) -> None:
        """Set ``c`` now, mid-episode (a schedule that changes)."""
        vel = self.base.task.command("velocity")
        vel.fixed = (c.lin_vel_x_mps, c.ang_vel_z_radps)
        vel.lin_vel_x[:], vel.ang_vel_z[:] = c.lin_vel_x_mps, c.ang_vel_z_radps
        self.force.hold(c.force_n, c.force_sign)

    def hold_goal(self) -> None:
        """G^u_ref's x, y and yaw at the hands' default-pose values, never resampled (as ``deploy
        sim2sim`` commands them); the observations are then made anew from the held goal."""
        from locomanip.mdp.goals import HandGoals

        goal, s = self.base.task.command("hand_goal"), self.base.state
        goal.set_fixed_goals(HandGoals(goal.joint_pos.clone(), s.hand_pos_torso().clone(), s.hand_quat_torso().clone()))
        self.reset()


def apply_event(ep: DeltaEpisode, e: Event) -> dict:
    """Carry ``e`` out on env 0; returns what the scenario may want to know of it."""
    base = ep.base
    if e.name == "payload":
        from locomanip.robot.model import build_model

        body = int(build_model("floating")[0].site(f"{e.hand}_palm").bodyid[0])
        mass = base.sim.model_field("body_mass")
        mass[0, body] += e.mass_kg
        base.sim.set_const()
        return {}
    if e.name == "grasp":
        from locomanip.robot import cart

        hand_z = float(base.state.hand_pos_w()[0, :, 2].mean())
        cart.grasp_env(base, 0)
        jx = base.model.joint("cart_x").qposadr[0]
        return {"hand_z_m": hand_z, "cart_x_m": float(base.sim.field("qpos")[0, jx])}
    raise ValueError(f"scenario event {e.name!r} unknown; allowed: ['payload', 'grasp']")


def run_delta_arm(sc: Scenario, mode: str, use_delta: bool, controller=None, upper_query: str | None = None) -> dict:
    """One episode of the delta stage's loop under ``sc``'s schedule; its trace (arrays) with
    ``fell`` and ``duration_s``. ``torso_frame_goal`` (a^h = 0): from the end of the start
    transient on, the upper policy's goal is held in the torso frame at the torso's height then
    (``HeadingGoalToTorso.torso_frame_height_m``), the paper's baseline without the delta.
    ``controller(ep, t_s) -> a^h [1, 6]``, if given, acts in place of the delta policy, in the
    same loop and measures (the oracles, ``scripts/delta_payload_oracle.py``), with
    ``upper_query`` as ``DeltaEpisode``'s."""
    from locomanip.log.robot3d import record_env
    from locomanip.mdp.delta import hand_world_errors
    from locomanip.mdp.math import quat_rotate_inv, yaw_of
    from locomanip.transforms import HeadingGoalToTorso

    ep = DeltaEpisode(sc.delta, sc.duration_s, variant=sc.variant, lower=sc.lower, seed=sc.seed,
                      upper_query=upper_query)  # fmt: skip
    env, base = ep.env, ep.base
    dt = base.step_dt_s
    sc.start()
    sc.setup(ep)
    ep.reset()
    if sc.hold_goal:
        ep.hold_goal()
    to_torso = next(t for t in env.transform.transforms if isinstance(t, HeadingGoalToTorso))
    height = base.task.command_manager.terms.get("height")
    tr = {k: [] for k in ("t", "torso_z", "pelvis_z", "pelvis_cmd_z", "hand_z", "hand_angle", "v_x", "v_err", "base_xy",
                          "base_yaw", "hand_pos_w", "hand_pos_torso", "cmd_v", "cmd_f")}  # fmt: skip
    extra = sc.trace_setup(ep)
    fell = False
    with torch.no_grad():
        for k in range(ep.steps):
            t = (k + 1) * dt if sc.clock == "end" else k * dt
            for e in sc.events(t, dt):
                sc.observe(t, {"event": e.name, **apply_event(ep, e)})
            c = sc.commands(t)
            if sc.schedule_changes:
                ep.command(c)
            if c.pelvis_height_m is not None:
                if height is None:
                    raise ValueError(f"scenario {sc.name}: the lower policy has no height command; give lower=<ref> of "
                                     "one trained with stage.height.enabled=true (experiment=lower_squat)")  # fmt: skip
                height.pin(c.pelvis_height_m)
            if mode == "torso_frame_goal" and to_torso.torso_frame_height_m is None and t >= TRANSIENT_S:
                to_torso.torso_frame_height_m = float(base.state.torso_pos_w[0, 2])
            fell = ep.act(use_delta, None if controller is None else controller(ep, t))
            s = base.state
            tr["t"].append(t if sc.clock == "end" else t + dt)
            tr["torso_z"].append(float(s.torso_pos_w[0, 2]))
            tr["pelvis_z"].append(float(s.root_pos_w[0, 2]))
            tr["pelvis_cmd_z"].append(float(height.height_m[0]) if c.pelvis_height_m is not None else float("nan"))
            tr["hand_z"].append(s.hand_pos_w()[0, :, 2].tolist())
            tr["hand_angle"].append(float(hand_world_errors(base)[1][0]))  # roll/pitch from the target's
            tr["v_x"].append(float(s.root_lin_vel_w[0, 0]))
            tr["base_xy"].append(s.root_pos_w[0, :2].tolist())
            tr["base_yaw"].append(float(yaw_of(s.root_quat_w[0])))
            tr["hand_pos_w"].append(s.hand_pos_w()[0].tolist())
            tr["hand_pos_torso"].append(s.hand_pos_torso()[0].tolist())
            v_b = quat_rotate_inv(s.root_quat_w, s.root_lin_vel_w)[0]
            tr["v_err"].append(float(torch.hypot(c.lin_vel_x_mps - v_b[0], v_b[1])))
            tr["cmd_v"].append(c.lin_vel_x_mps)
            tr["cmd_f"].append(c.force_n)
            goal = to_torso.last_goal_torso
            record_env(tr, base, None if goal is None else (goal[0][0], goal[1][0]), c.force_n * c.force_sign)
            sc.record(ep, tr, extra)  # a scenario that reacts to the step observes it here (the cart's speed)
            if fell:
                break
    env.close()
    arr = {k: np.asarray(v) for k, v in tr.items()}
    return {"fell": fell, "duration_s": float(arr["t"][-1]) if len(arr["t"]) else 0.0, "trace": arr}


def run(sc: Scenario) -> tuple[dict, dict]:
    """Every arm of ``sc`` on the training env: (result, traces)."""
    if getattr(sc, "runner", "delta") != "delta":
        return sc.run_training()
    out = sc.header()
    traces = {}
    for mode, use in sc.modes:
        # the arms without the delta (a^h = 0, the torso-frame goal) are the paper's chain: its
        # upper policy asked with one query, whatever query the delta was trained with, so a
        # delta's reduction is against the same baseline as every other delta's
        r = run_delta_arm(sc, mode, use, upper_query=None if use else BASELINE_UPPER_QUERY)
        tr = r.pop("trace")
        out[mode] = {**r, **sc.measures(tr)}
        traces[mode] = tr
    out.update(sc.summary(out))
    return out, traces


# --- the lower stage's standing loop --------------------------------------------------------


def impose_posture(cfg, stance_rad) -> None:
    """Give a lower stage config without a height command the squat's posture prior
    (``stage.height.posture``) from ``stance_rad``: the zero-shot check of the prior."""
    from locomanip.stages.lower import HeightConfig

    h = cfg.stage.height
    cfg.stage.height = HeightConfig(enabled=True, range_m=tuple(h.range_m), period_s=h.period_s, posture=True,
                                    nominal_m=h.nominal_m, stance_rad=tuple(stance_rad))  # fmt: skip


def stand_still(env) -> None:
    """Pin a lower-stage env's commands to standing: v* = 0 and, with a force command, f* = 0
    (push sign)."""
    from locomanip.transforms.force_command import find_force_command

    env.base_env.task.command("velocity").fixed = (0.0, 0.0)
    fc = find_force_command(env)
    if fc is not None:
        fc.pin(0.0, 1.0)


def standing_env(cfg, ckpt, make, command: str, seed: int = 0):
    """(env, its base env, the command term ``command`` never resampled, the checkpoint's
    actor): a lower-stage env standing still, whose ``command`` the caller sets each step."""
    from locomanip.rl.policy import load_actor

    env = make(cfg, seed=seed)
    base = env.base_env
    stand_still(env)
    term = base.task.command(command)
    term.period_steps = 10**9
    return env, base, term, load_actor(ckpt)


def lower_squat_alone(lower_ref: str, duration_s: float, height_m, posture_stance: tuple[float, ...] | None = None,
                      seed: int = 0) -> dict:  # fmt: skip
    """The squat's h* (``height_m(t)``) on a lower policy alone, standing in its own stage's env
    (frozen upper arms, no delta): the torso drop the legs make. ``posture_stance`` imposes the
    posture prior (``stage.height.posture``) from that stance on a policy trained without a
    height command, the prior's share of the squat, credited apart from the trained policy's."""
    from locomanip.scenarios.squat import squat_torso_drop_m
    from locomanip.transforms import POLICY_OBS_KEY

    cfg, ckpt, make = stage_env(lower_ref, [], seed)
    if posture_stance is not None:
        impose_posture(cfg, posture_stance)
    if not cfg.stage.height.enabled:
        raise ValueError(f"{lower_ref}: no height command; give posture_stance to impose the posture prior")
    cfg.stage.episode_length_s = duration_s + 1.0
    env, base, height, actor = standing_env(cfg, ckpt, make, "height", seed)
    td = env.reset()
    t, torso_z, fell = [], [], False
    with torch.no_grad():
        for k in range(round(duration_s / base.step_dt_s)):
            tk = (k + 1) * base.step_dt_s
            height.pin(height_m(tk))
            td["action"] = actor.net(td[POLICY_OBS_KEY])[0]
            td = env.step(td)["next"]
            t.append(tk)
            torso_z.append(float(base.state.torso_pos_w[0, 2]))
            if bool(td["terminated"][0]):
                fell = True
                break
    env.close()
    return {"lower": lower_ref, "posture_prior_imposed": posture_stance is not None, "fell": fell,
            "torso_drop_m": squat_torso_drop_m(t, torso_z)}


def commanded_episode(delta_ref: str, vx: float, duration_s: float, hold_goal: bool = False, lower: str | None = None,
                      seed: int = 0) -> DeltaEpisode:  # fmt: skip
    """A reset ``DeltaEpisode`` under the walk's commands at v*_x = ``vx`` (w* = 0, f* = 0, both
    hands' targets at 0.9 m with zero roll and pitch); ``hold_goal`` as ``Walk.hold_goal``. The
    oracles' starting point (``scripts/delta_walk_oracles.py``)."""
    ep = DeltaEpisode(delta_ref, duration_s, lower=lower, seed=seed)
    ep.pin(Commands(lin_vel_x_mps=vx))
    ep.reset()
    if hold_goal:
        ep.hold_goal()
    return ep
