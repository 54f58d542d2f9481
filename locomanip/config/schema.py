"""Typed configuration schemas, registered with Hydra's ConfigStore.

YAML under ``conf/`` holds values; these dataclasses validate them at compose time, so a
wrong key or a wrong type fails before anything runs, naming the key. Code below ``train()``
receives these objects (``OmegaConf.to_object``), never a raw ``DictConfig``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING


def _check_choice(key: str, value, allowed: tuple) -> None:
    if value not in allowed:
        raise ValueError(f"{key}={value!r} is not allowed; choose one of {list(allowed)}")


def _check_min(key: str, value, lowest) -> None:
    if value < lowest:
        raise ValueError(f"{key}={value!r} must be >= {lowest}")


BACKENDS = ("mjbatch", "warp")


@dataclass
class EnvConfig:
    num_envs: int = 1024
    num_threads: int = 0  # 0: every logical CPU
    decimation: int = 4  # physics steps per policy step (5 ms x 4 = 50 Hz)
    action_clip: float = 10.0
    nan_actions: str = "reset"  # "raise" or "reset" (count and reset the env)
    # physics backend: mjbatch (CPU threads, float64) or warp (mujoco-warp: CUDA, or Warp's
    # CPU device for tests; float32). Same envs, stages and tests on either.
    backend: str = "mjbatch"
    nconmax: int = 48  # warp: contacts per env (preallocated; standing uses 28)
    njmax: int = 256  # warp: constraint rows per env

    def __post_init__(self) -> None:
        _check_choice("env.nan_actions", self.nan_actions, ("raise", "reset"))
        _check_choice("env.backend", self.backend, BACKENDS)
        _check_min("env.num_envs", self.num_envs, 1)
        _check_min("env.decimation", self.decimation, 1)


@dataclass
class ScheduleStage:
    """One stage of the upper-body heuristic-reward schedule (Table IV)."""

    alpha_joint: float = 1.0
    alpha_pose: float = 0.0
    sigma: float = 2.0


@dataclass
class WorkspaceConfig:
    """Left hand task-space cuboid W_L in the torso frame [m]; the right one is its mirror."""

    x: tuple[float, float] = (0.05, 0.55)
    y: tuple[float, float] = (0.0, 0.55)
    z: tuple[float, float] = (-0.35, 0.45)
    # Orientation aperture delta [rad] of the cone around the cuboid's reference direction;
    # pi (Sec. IV-A) admits every orientation.
    aperture_rad: float = 3.141592653589793
    max_elbow_angle_rad: float = 1.5707963267948966  # elbow-link vs hand direction filter
    # our addition to Alg. 1: reject goals whose q* is in self-collision (MuJoCo contact check)
    collision_free: bool = True
    max_tries: int = 200
    # Alg. 1 mirrors the left arm's joints onto the right (true). Ours, false: the right arm
    # mirrors a second, independent left sample, so the two hands' goals differ (tracing a T and
    # a J at once); collision_free then checks the pair
    mirror: bool = True
    # with mirror=false: the second left sample's joints within +-pair_spread_rad of the first's
    # (null: over their whole range), so the pair is near-mirrored, a milder step from Alg. 1
    pair_spread_rad: float | None = None


@dataclass
class RandomizationConfig:
    """Table III, upper-body column. ``enabled: false`` turns all of it off."""

    enabled: bool = True
    static_friction: tuple[float, float] = (0.6, 1.0)
    dynamic_friction: tuple[float, float] = (0.4, 0.8)
    hand_mass_scale: tuple[float, float] = (1.0, 1.5)
    joint_pos_scale: tuple[float, float] = (0.5, 1.5)
    hand_force_interval_s: tuple[float, float] = (2.0, 5.0)
    hand_force_n: tuple[float, float] = (0.0, 35.0)
    hand_force_duration_s: float = 0.5


RAMP_MODES = ("linear", "step", "off")


@dataclass
class RewardTermConfig:
    """``stage.rewards.<name>``: a term of ``locomanip.mdp.rewards.REWARDS`` by name, its
    weight, and keyword params for its function."""

    weight: float = MISSING
    params: dict[str, Any] = field(default_factory=dict)
    func: str | None = None  # the REWARDS function; None: the entry's own name


@dataclass
class PhaseCurriculumConfig:
    """``stage.curriculum.phase``: the heuristic reward's (alpha_joint, alpha_pose, sigma)
    phases (Table IV), advanced on reward plateaus (``locomanip.mdp.schedule``)."""

    enabled: bool = True
    schedule: list[ScheduleStage] = MISSING
    window: int = 100  # episodes per plateau window
    threshold: float = 1.5  # advance when the windowed mean return moved less than this


@dataclass
class RampCurriculumConfig:
    """``stage.curriculum.<name>``: Table II's arrows, one reward weight growing from its
    configured weight (``stage.rewards.<term>.weight``) to ``end``.

    ``mode``: ``linear`` over ``iterations`` PPO iterations (our first reading of the arrows);
    ``step``: the configured weight until iteration ``iterations``, then ``end`` at once
    (IsaacLab's reach task switches such weights once at a step count); ``off``: the
    configured weight throughout."""

    enabled: bool = True
    term: str = MISSING
    end: float = MISSING
    iterations: int = 3000
    mode: str = "linear"

    def __post_init__(self) -> None:
        _check_choice(f"stage.curriculum.<{self.term}>.mode", self.mode, RAMP_MODES)

    def at(self, iteration: int, start: float) -> float:
        if self.mode == "off":
            return start
        if self.mode == "step":
            return self.end if iteration >= self.iterations else start
        frac = min(1.0, iteration / max(1, self.iterations))
        return start + (self.end - start) * frac


@dataclass
class UpperCurriculumConfig:
    phase: PhaseCurriculumConfig = field(default_factory=PhaseCurriculumConfig)
    action_rate: RampCurriculumConfig = field(default_factory=lambda: RampCurriculumConfig(term="action_rate"))
    joint_vel: RampCurriculumConfig = field(default_factory=lambda: RampCurriculumConfig(term="joint_vel"))


@dataclass
class StageConfig:
    name: str = MISSING
    episode_length_s: float = 20.0
    action_scale: float = 0.1
    policy_obs: list[str] = field(default_factory=list)
    critic_obs: list[str] = field(default_factory=list)
    iterations: int = 1000
    # ours: observation key -> the least std its running normaliser divides by, in the key's
    # units (RunningNorm.std_floor); for inputs constant over a stretch of training
    obs_std_floor: dict[str, float] = field(default_factory=dict)
    # terms by name (locomanip.mdp.rewards.REWARDS); the stage's yaml is their one source
    rewards: dict[str, RewardTermConfig] = field(default_factory=dict)


@dataclass
class PPOConfig:
    steps_per_env: int = 24
    epochs: int = 5
    minibatches: int = 4
    gamma: float = 0.99
    lam: float = 0.95
    clip_eps: float = 0.2
    value_coef: float = 1.0
    entropy_coef: float = 0.005
    max_grad_norm: float = 1.0
    learning_rate: float = 1e-3
    lr_schedule: str = "adaptive"  # "adaptive" (KL rule), "fixed", or "decay" (see lr_at)
    # "decay": learning_rate until iteration lr_decay_start, then linear to lr_final over
    # lr_decay_iterations; a function of the iteration only, so a run resumed with a later
    # lr_decay_start equals a fresh run with that setting
    lr_decay_start: int = 0
    lr_decay_iterations: int = 1000
    lr_final: float = 1e-4
    entropy_final: float | None = None  # "decay" only: anneal entropy_coef to this over the same window
    desired_kl: float = 0.01
    lr_min: float = 1e-5
    lr_max: float = 1e-2
    init_std: float = 1.0
    # Ours (None = the paper: no cap). An upper bound on the policy's action std, applied to its
    # state-independent log-std after every optimiser step and when a checkpoint is loaded. The
    # lower stage's curriculum condition C_ang reads the per-step gyro yaw rate, which the
    # exploration noise alone drives to 0.80 rad/s mean at std ~0.36 (0.37 deterministic), so no
    # training cycle met C_ang (< 0.45) in any run (docs/results.md, "From stepping to walking").
    max_std: float | None = None
    actor_hidden: list[int] = field(default_factory=lambda: [512, 256, 128])
    critic_hidden: list[int] = field(default_factory=lambda: [512, 256, 128])
    activation: str = "elu"
    normalize_obs: bool = True
    obs_norm_warm_start: str = "rollout"  # "rollout" | "reset" | "none" (see PPO.warm_start_normalizers)
    torch_threads: int = 0  # 0: leave torch's default


    def __post_init__(self) -> None:
        _check_choice("algo.lr_schedule", self.lr_schedule, ("adaptive", "fixed", "decay"))
        if self.max_std is not None and not self.max_std > 0:
            raise ValueError(f"algo.max_std={self.max_std!r}: must be > 0, or null for no cap")

    def _decay_frac(self, iteration: int) -> float:
        if self.lr_schedule != "decay" or iteration < self.lr_decay_start:
            return 0.0
        return min(1.0, (iteration - self.lr_decay_start) / max(1, self.lr_decay_iterations))

    def entropy_at(self, iteration: int) -> float:
        if self.entropy_final is None:
            return self.entropy_coef
        frac = self._decay_frac(iteration)
        return self.entropy_final if frac >= 1.0 else self.entropy_coef + (self.entropy_final - self.entropy_coef) * frac

    def lr_at(self, iteration: int) -> float:
        """The scheduled rate of the "fixed" and "decay" schedules at an iteration."""
        if self.lr_schedule != "decay" or iteration < self.lr_decay_start:
            return self.learning_rate
        frac = (iteration - self.lr_decay_start) / max(1, self.lr_decay_iterations)
        return self.lr_final if frac >= 1.0 else self.learning_rate + (self.lr_final - self.learning_rate) * frac
        _check_choice("algo.obs_norm_warm_start", self.obs_norm_warm_start, ("rollout", "reset", "none"))


@dataclass
class WandbConfig:
    mode: str = "offline"  # offline | online | disabled
    project: str = "locomanip"
    entity: str | None = None


@dataclass
class RerunConfig:
    enabled: bool = True
    eval_every: int = 0  # iterations between eval traces; 0: only at the end
    eval_steps: int = 250


@dataclass
class LoggerConfig:
    wandb: WandbConfig = field(default_factory=WandbConfig)
    rerun: RerunConfig = field(default_factory=RerunConfig)
    progress: bool = True
    print_every: int = 10  # non-TTY: one line every this many iterations


@dataclass
class EvalConfig:
    """``python -m locomanip.eval``: the held-out goal set and how errors are measured."""

    num_goals: int = 1000  # one goal per env, all evaluated in parallel
    seed: int = 12345  # fixed: every evaluation sees the same goals
    settle_s: float = 2.0  # the hand gets this long to reach each goal from the default pose
    measure_s: float = 0.5  # errors are averaged over this window after settling
    randomization: bool = False  # evaluate on the nominal model, without pushes
    # stage=lower: the command grid, each cell for this many episodes of episode_s
    episodes_per_cell: int = 100
    episode_s: float = 20.0


@dataclass
class Config:
    stage: Any = MISSING
    # where the env tensors, networks and rollout buffers live: cpu, cuda or cuda:<i>.
    # cuda needs env.backend=warp (the mjbatch simulations are host memory).
    device: str = "cpu"
    env: EnvConfig = field(default_factory=EnvConfig)
    algo: PPOConfig = field(default_factory=PPOConfig)
    logger: LoggerConfig = field(default_factory=LoggerConfig)
    ablation: str = "none"
    seed: int = 0
    iterations: int | None = None  # None: the stage's own number
    save_every: int = 50
    milestone_every: int = 500
    resume: str | None = None
    # a fresh run whose actor and critic start from this checkpoint's, input key by input key
    # (new inputs get zero weights; locomanip/rl/init_from.py)
    init_from: str | None = None
    checkpoint: str | None = None  # eval: run folder, .pt file or pretrained:<stage>
    eval: EvalConfig = field(default_factory=EvalConfig)
    run_dir: str | None = None  # set by train(); Hydra's output dir by default
    smoke: bool = False


def stage_schemas() -> dict[str, type[StageConfig]]:
    """Each registered stage's config schema (defined in its own file, locomanip/stages/)."""
    from locomanip.stages import STAGES, stage_module

    return {name: stage_module(name).Config for name in STAGES}


def register_configs() -> None:
    cs = ConfigStore.instance()
    # schemas live in their own group so that `Available options in 'stage'` lists only
    # the real choices; each YAML pulls its schema in with `- /schema/<group>/<name>@_here_`
    cs.store(name="config_schema", node=Config)
    for name, schema in stage_schemas().items():
        cs.store(group="schema/stage", name=name, node=schema)
    cs.store(group="schema/env", name="default", node=EnvConfig)
    cs.store(group="schema/algo", name="ppo", node=PPOConfig)
    cs.store(group="schema/logger", name="default", node=LoggerConfig)
