"""Upper-body stage (Sec. III-B): torso fixed, the policy drives the 14 arm joints to hand
goals sampled by forward kinematics (Alg. 1), rewarded by the heuristic joint-space +
task-space reward whose (alpha_pose, sigma) advance on reward plateaus.

Episode: ``episode_length_s`` (10 s) with a new goal every ``goal_period_s`` (5 s); no
termination (the torso is fixed, nothing can fall), so every episode ends in a time-out.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from locomanip.config.schema import RandomizationConfig, StageConfig, UpperCurriculumConfig, WorkspaceConfig


@dataclass
class Config(StageConfig):
    """``stage=upper``; values in conf/stage/upper.yaml."""

    name: str = "upper"
    action_scale: float = 0.5
    episode_length_s: float = 10.0
    goal_period_s: float = 5.0  # a new goal every goal_period_s within an episode
    orientation_encoding: str = "rot6d"  # "rot6d" or "euler" (the paper's)
    curriculum: UpperCurriculumConfig = field(default_factory=UpperCurriculumConfig)
    workspace: WorkspaceConfig = field(default_factory=WorkspaceConfig)
    randomization: RandomizationConfig = field(default_factory=RandomizationConfig)


UpperStageConfig = Config  # the name other modules import

def evaluate(cfg, ckpt: dict, run_dir):
    """``python -m locomanip.eval stage=upper``: errors on the fixed held-out goal set."""
    from locomanip.eval import evaluate_upper

    return evaluate_upper(cfg, ckpt, run_dir)


OBSERVATION_TERMS = ("joint_pos_rel", "joint_vel", "last_action", "hand_goal_torso",
                     "goal_joint_error", "hand_pose_error", "hand_pose_torso")  # fmt: skip
ENCODED = ("hand_goal_torso", "hand_pose_torso")  # take stage.orientation_encoding


def build(cfg: Config):
    from locomanip.managers import CommandManager, CurriculumManager, EventManager, ManagerTask, ObservationManager
    from locomanip.mdp.commands import HandGoalCommand
    from locomanip.mdp.curricula import PhaseCurriculum, RewardWeightRamp
    from locomanip.mdp.events import randomization_events
    from locomanip.mdp.observations import OBSERVATIONS, ORIENTATION_ENCODINGS
    from locomanip.robot import g1
    from locomanip.stages.common import reward_manager

    if cfg.orientation_encoding not in ORIENTATION_ENCODINGS:
        raise ValueError(
            f"stage.orientation_encoding={cfg.orientation_encoding!r}; allowed: {sorted(ORIENTATION_ENCODINGS)}"
        )
    enc = {"encoding": cfg.orientation_encoding}
    observations = ObservationManager(
        {k: (OBSERVATIONS[k], enc if k in ENCODED else {}) for k in OBSERVATION_TERMS}
    )
    curricula = {}
    if cfg.curriculum.phase.enabled:
        curricula["phase"] = PhaseCurriculum(cfg.curriculum.phase)
    for name in ("action_rate", "joint_vel"):
        ramp = getattr(cfg.curriculum, name)
        if ramp.enabled:
            curricula[name] = RewardWeightRamp(ramp)
    return ManagerTask(
        name="upper", variant="fixed_torso", action_joints=g1.UPPER_JOINTS, action_scale=cfg.action_scale,
        episode_length_s=cfg.episode_length_s, observations=observations,
        rewards=reward_manager(cfg.rewards),
        events=EventManager(randomization_events(cfg.randomization)),
        commands=CommandManager({"hand_goal": HandGoalCommand(cfg.workspace, cfg.goal_period_s)}),
        curricula=CurriculumManager(curricula),
    )  # fmt: skip


# --- configs and states written before the term managers (checkpoint format 1) --------------
def upgrade_config(stage: dict) -> dict:
    """Map a pre-manager upper-stage config (``schedule``, ``plateau_*``, ``collision_weight``,
    ramps at the top level) onto ``rewards`` / ``curriculum``; a current one is returned as is."""
    if "rewards" in stage and "curriculum" in stage:
        return stage
    stage = dict(stage)
    ramps = {k: dict(stage.pop(k)) for k in ("action_rate", "joint_vel") if k in stage}
    stage["rewards"] = {
        "heuristic_joint": {"weight": 1.0, "params": {"sigma": 2.0}},
        "heuristic_pose": {"weight": 0.0, "params": {}},
        "collision": {"weight": stage.pop("collision_weight", -1.0), "params": {"threshold_n": 1.0}},
        **{k: {"weight": r.get("start", -1e-4), "params": {}} for k, r in ramps.items()},
    }
    stage["curriculum"] = {
        "phase": {"enabled": True, "schedule": stage.pop("schedule"),
                  "window": stage.pop("plateau_window", 100), "threshold": stage.pop("plateau_threshold", 1.5)},
        **{k: {"enabled": True, "term": k, "end": r["end"], "iterations": r.get("iterations", 3000),
               "mode": r.get("mode", "linear")} for k, r in ramps.items()},
    }  # fmt: skip
    return stage


def upgrade_state(state: dict) -> dict:
    """Map a pre-manager ``UpperTask`` state onto the managers' layout (resume of a run that
    was started before the refactor)."""
    if "commands" in state:
        return state
    phase = state.get("episode_phase", state.get("episode_stage"))
    out = {
        "commands": {"hand_goal": {"joint_pos": state["goal_joint_pos"], "pos": state["goal_pos"],
                                   "quat": state["goal_quat"], "timer_s": state["goal_timer_s"], "err": state["err"]}},
        "curricula": {"phase": {"schedule": state["schedule"], "episode_phase": phase}},
        "rewards": dict(state["weights"]),
        "events": {},
    }  # fmt: skip
    if state.get("pushes") is not None:
        nxt, left, force = state["pushes"]
        out["events"]["hand_pushes"] = {"next_push_s": nxt, "push_left_s": left, "force": force}
    return out
