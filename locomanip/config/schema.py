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

from locomanip.config.domain import choice, num, pair

ACTIVATIONS = ("elu", "relu", "tanh", "silu")


def _check_choice(key: str, value, allowed: tuple) -> None:
    if value not in allowed:
        raise ValueError(f"{key}={value!r} is not allowed; choose one of {list(allowed)}")


BACKENDS = ("mjbatch", "warp")


@dataclass
class EnvConfig:
    num_envs: int = num(1024, ge=1)
    num_threads: int = num(0, ge=0)  # 0: every logical CPU
    decimation: int = num(4, ge=1, le=100)  # physics steps per policy step (5 ms x 4 = 50 Hz)
    action_clip: float = num(10.0, gt=0.0)
    nan_actions: str = choice("reset", ("raise", "reset"))  # "raise" or "reset" (count and reset the env)
    # physics backend: mjbatch (CPU threads, float64) or warp (mujoco-warp: CUDA, or Warp's
    # CPU device for tests; float32). Same envs, stages and tests on either.
    backend: str = "mjbatch"
    nconmax: int = num(48, ge=1)  # warp: contacts per env (preallocated; standing uses 28)
    njmax: int = num(256, ge=1)  # warp: constraint rows per env

    def __post_init__(self) -> None:
        _check_choice("env.backend", self.backend, BACKENDS)


@dataclass
class DistConfig:
    """Data-parallel training over ranks, read only under ``torchrun`` (docs/sweeps.md)."""

    # auto: gloo on CPU, NCCL on CUDA
    backend: str = choice("auto", ("auto", "gloo", "nccl"))
    # a collective that waits longer ends the job on every rank with a DistributedError
    # (a dead or stalled rank); long enough for rank 0's checkpoint writes and Rerun traces
    timeout_s: float = num(300.0, gt=0.0)


@dataclass
class ScheduleStage:
    """One stage of the upper-body heuristic-reward schedule (Table IV)."""

    alpha_joint: float = num(1.0)
    alpha_pose: float = num(0.0)  # negative from Stage III (Table IV)
    sigma: float = num(2.0, gt=0.0)


@dataclass
class WorkspaceConfig:
    """Left hand task-space cuboid W_L in the torso frame [m]; the right one is its mirror."""

    x: tuple[float, float] = pair((0.05, 0.55))
    y: tuple[float, float] = pair((0.0, 0.55))
    z: tuple[float, float] = pair((-0.35, 0.45))
    # Orientation aperture delta [rad] of the cone around the cuboid's reference direction;
    # pi (Sec. IV-A) admits every orientation.
    aperture_rad: float = num(3.141592653589793, ge=0.0, le=3.141592653589793)
    max_elbow_angle_rad: float = num(1.5707963267948966, ge=0.0, le=3.141592653589793)  # elbow-link vs hand direction filter
    # our addition to Alg. 1: reject goals whose q* is in self-collision (MuJoCo contact check)
    collision_free: bool = True
    max_tries: int = num(200, ge=1)  # acceptance is ~17 %: 200 rounds leave a 1e-16 chance per goal
    # Alg. 1 mirrors the left arm's joints onto the right (true). Ours, false: the right arm
    # mirrors a second, independent left sample, so the two hands' goals differ (tracing a T and
    # a J at once); collision_free then checks the pair
    mirror: bool = True
    # with mirror=false: the second left sample's joints within +-pair_spread_rad of the first's
    # (null: over their whole range), so the pair is near-mirrored, a milder step from Alg. 1
    pair_spread_rad: float | None = num(None, gt=0.0)


@dataclass
class RandomizationConfig:
    """Table III, upper-body column. ``enabled: false`` turns all of it off."""

    enabled: bool = True
    static_friction: tuple[float, float] = pair((0.6, 1.0), ge=0.0)
    dynamic_friction: tuple[float, float] = pair((0.4, 0.8), ge=0.0)
    hand_mass_scale: tuple[float, float] = pair((1.0, 1.5), gt=0.0)
    joint_pos_scale: tuple[float, float] = pair((0.5, 1.5), ge=0.0)
    hand_force_interval_s: tuple[float, float] = pair((2.0, 5.0), gt=0.0)
    hand_force_n: tuple[float, float] = pair((0.0, 35.0), ge=0.0)
    hand_force_duration_s: float = num(0.5, ge=0.0)
    # Ours, not Table III (0 = the paper): the actuation latency, drawn per episode, ms. For
    # that long at the start of every policy step the step before's PD targets stay in force
    # (``mdp.events.ActionDelay``); at most one policy step (20 ms at 5 ms x 4). The robot's
    # loop takes ~8 ms and the shipped lower policy falls from 14 ms (docs/deploy.md).
    action_delay_ms: tuple[float, float] = pair((0.0, 0.0), ge=0.0)
    # Ours, not Table III (0 = the paper): a held payload, the benchmark's ``payload`` in
    # training. With probability hand_load_prob each hand of an episode carries U(hand_load_kg)
    # from U(hand_load_onset_s) s to the episode's end, as the downward force m g on the hand
    # body (``mdp.randomization.HandPushes``): a force, so the hand's inertia is unchanged.
    hand_load_prob: float = num(0.0, ge=0.0, le=1.0)
    hand_load_kg: tuple[float, float] = pair((0.0, 4.0), ge=0.0)
    hand_load_onset_s: tuple[float, float] = pair((1.0, 10.0), ge=0.0)
    # only the start of an episode is drawn (initial joints, and the floating base's initial
    # velocity): the nominal model with a seed that changes where each episode starts, the
    # benchmark's nominal rows (docs/benchmark.md)
    start_only: bool = False


RAMP_MODES = ("linear", "step", "off")


@dataclass
class RewardTermConfig:
    """``stage.rewards.<name>``: a term of ``locomanip.mdp.rewards.REWARDS`` by name, its
    weight, and keyword params for its function."""

    weight: float = num(MISSING)
    params: dict[str, Any] = field(default_factory=dict)
    func: str | None = None  # the REWARDS function; None: the entry's own name


@dataclass
class PhaseCurriculumConfig:
    """``stage.curriculum.phase``: the heuristic reward's (alpha_joint, alpha_pose, sigma)
    phases (Table IV), advanced on reward plateaus (``locomanip.mdp.schedule``)."""

    enabled: bool = True
    schedule: list[ScheduleStage] = MISSING
    window: int = num(100, ge=1)  # episodes per plateau window
    threshold: float = num(1.5, ge=0.0)  # advance when the windowed mean return moved less than this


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
    end: float = num(MISSING)
    iterations: int = num(3000, ge=0)
    mode: str = choice("linear", RAMP_MODES)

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
    episode_length_s: float = num(20.0, gt=0.0)
    action_scale: float = num(0.1, gt=0.0)
    policy_obs: list[str] = field(default_factory=list)
    critic_obs: list[str] = field(default_factory=list)
    iterations: int = num(1000, ge=0)
    # ours: the steps a ``<key>_history`` input of policy_obs / critic_obs spans (this one and
    # the ones before, oldest first; transforms/history.py); 0 when no input is a history
    obs_history_frames: int = num(0, ge=0)
    # ours: observation key -> the least std its running normaliser divides by, in the key's
    # units (RunningNorm.std_floor); for inputs constant over a stretch of training
    obs_std_floor: dict[str, float] = num(ge=0.0, default_factory=dict)
    # terms by name (locomanip.mdp.rewards.REWARDS); the stage's yaml is their one source
    rewards: dict[str, RewardTermConfig] = field(default_factory=dict)
    # the content sha256 of each frozen policy the stage names (stage.upper_policy, lower_policy),
    # by reference: recorded when a run starts, so a later resume, eval or init_from that finds
    # a different file under the same name refuses it (rl/checkpoint.py, pin_frozen_policies)
    frozen_sha256: dict[str, str] = field(default_factory=dict)


@dataclass
class PPOConfig:
    steps_per_env: int = num(24, ge=1)
    epochs: int = num(5, ge=1)
    minibatches: int = num(4, ge=1)  # <= env.num_envs * steps_per_env (Config.__post_init__)
    gamma: float = num(0.99, ge=0.0, le=1.0)
    lam: float = num(0.95, ge=0.0, le=1.0)
    clip_eps: float = num(0.2, gt=0.0, le=1.0)
    value_coef: float = num(1.0, ge=0.0)
    entropy_coef: float = num(0.005, ge=0.0)
    max_grad_norm: float = num(1.0, gt=0.0)
    learning_rate: float = num(1e-3, gt=0.0, le=1.0)
    lr_schedule: str = choice("adaptive", ("adaptive", "fixed", "decay"))  # "adaptive" (KL rule), "fixed", or "decay" (see lr_at)
    # "decay": learning_rate until iteration lr_decay_start, then linear to lr_final over
    # lr_decay_iterations; a function of the iteration only, so a run resumed with a later
    # lr_decay_start equals a fresh run with that setting
    lr_decay_start: int = num(0, ge=0)
    lr_decay_iterations: int = num(1000, ge=1)
    lr_final: float = num(1e-4, gt=0.0, le=1.0)
    entropy_final: float | None = num(None, ge=0.0)  # "decay" only: anneal entropy_coef to this over the same window
    desired_kl: float = num(0.01, gt=0.0)
    lr_min: float = num(1e-5, gt=0.0, le=1.0)
    lr_max: float = num(1e-2, gt=0.0, le=1.0)
    init_std: float = num(1.0, gt=0.0)
    # Ours (None = the paper: no cap). An upper bound on the policy's action std, applied to its
    # state-independent log-std after every optimiser step and when a checkpoint is loaded. The
    # lower stage's curriculum condition C_ang reads the per-step gyro yaw rate, which the
    # exploration noise alone drives to 0.80 rad/s mean at std ~0.36 (0.37 deterministic), so no
    # training cycle met C_ang (< 0.45) in any run (docs/results.md, "From stepping to walking").
    max_std: float | None = num(None, gt=0.0)
    actor_hidden: list[int] = num(ge=1, nonempty=True, default_factory=lambda: [512, 256, 128])
    critic_hidden: list[int] = num(ge=1, nonempty=True, default_factory=lambda: [512, 256, 128])
    activation: str = choice("elu", ACTIVATIONS)
    normalize_obs: bool = True
    obs_norm_warm_start: str = choice("rollout", ("rollout", "reset", "none"))  # "rollout" | "reset" | "none" (see PPO.warm_start_normalizers)
    torch_threads: int = num(0, ge=0)  # 0: leave torch's default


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


@dataclass
class WandbConfig:
    mode: str = choice("offline", ("offline", "online", "disabled"))
    project: str = "locomanip"
    entity: str | None = None


@dataclass
class RerunConfig:
    enabled: bool = True
    eval_every: int = num(0, ge=0)  # iterations between eval traces; 0: only at the end
    eval_steps: int = num(250, ge=1)


@dataclass
class LoggerConfig:
    wandb: WandbConfig = field(default_factory=WandbConfig)
    rerun: RerunConfig = field(default_factory=RerunConfig)
    progress: bool = True
    print_every: int = num(10, ge=1)  # non-TTY: one line every this many iterations


@dataclass
class EvalConfig:
    """``python -m locomanip.eval``: the held-out goal set and how errors are measured."""

    num_goals: int = num(1000, ge=1)  # one goal per env, all evaluated in parallel
    seed: int = num(12345, ge=0)  # fixed: every evaluation sees the same goals
    settle_s: float = num(2.0, ge=0.0)  # the hand gets this long to reach each goal from the default pose
    measure_s: float = num(0.5, gt=0.0)  # errors are averaged over this window after settling
    randomization: bool = False  # evaluate on the nominal model, without pushes
    # stage=lower: the command grid, each cell for this many episodes of episode_s
    episodes_per_cell: int = num(100, ge=1)
    episode_s: float = num(20.0, gt=0.0)


@dataclass
class Config:
    stage: Any = MISSING
    # where the env tensors, networks and rollout buffers live: cpu, cuda or cuda:<i>.
    # cuda needs env.backend=warp (the mjbatch simulations are host memory).
    device: str = "cpu"
    env: EnvConfig = field(default_factory=EnvConfig)
    algo: PPOConfig = field(default_factory=PPOConfig)
    logger: LoggerConfig = field(default_factory=LoggerConfig)
    dist: DistConfig = field(default_factory=DistConfig)
    ablation: str = "none"
    seed: int = num(0, ge=0)
    iterations: int | None = num(None, ge=0)  # None: the stage's own number
    save_every: int = num(50, ge=1)
    milestone_every: int = num(500, ge=1)
    resume: str | None = None
    # a fresh run whose actor and critic start from this checkpoint's, input key by input key
    # (new inputs get zero weights; locomanip/rl/init_from.py)
    init_from: str | None = None
    checkpoint: str | None = None  # eval: run folder, .pt file or pretrained:<stage>
    eval: EvalConfig = field(default_factory=EvalConfig)
    run_dir: str | None = None  # set by train(); Hydra's output dir by default
    # "<run folder>@<iteration>": the run this one branched from (resume=<run> run_dir=<new>),
    # set by the trainer; the branch's folder logs only its own iterations, and
    # log.metrics.read_lineage reads the whole chain
    parent: str | None = None
    smoke: bool = False


def check_config(cfg: Config) -> None:
    """Every field's domain (``config/domain.py``), then what relates two fields; one line
    naming the key, the value and what is allowed."""
    from locomanip.config.domain import validate

    validate(cfg)
    batch = cfg.env.num_envs * cfg.algo.steps_per_env
    if cfg.algo.minibatches > batch:
        raise ValueError(f"algo.minibatches={cfg.algo.minibatches}: must be <= env.num_envs * algo.steps_per_env "
                         f"= {batch} (the batch it splits)")  # fmt: skip
    if cfg.algo.lr_min > cfg.algo.lr_max:
        raise ValueError(f"algo.lr_min={cfg.algo.lr_min!r}: must be <= algo.lr_max={cfg.algo.lr_max!r}")
    height = getattr(cfg.stage, "height", None)
    if height is not None:
        lo, hi = height.range_m
        if not 0.4 < lo <= hi <= height.nominal_m + 0.05:
            raise ValueError(f"stage.height.range_m={list(height.range_m)!r}: must be 0.4 < low <= high <= "
                             f"stage.height.nominal_m + 0.05 (nominal_m={height.nominal_m})")  # fmt: skip
    move = getattr(cfg.stage, "goal_move_s", None)
    if move is not None and not move[1] < cfg.stage.goal_period_s:
        raise ValueError(f"stage.goal_move_s={list(move)!r}: must be [lo, hi] seconds with hi < stage.goal_period_s="
                         f"{cfg.stage.goal_period_s} ([0, 0]: goals jump, the paper)")  # fmt: skip
    force = getattr(cfg.stage, "force", None)
    if force is not None and force.f_max_init_n > force.cap_n:
        raise ValueError(f"stage.force.f_max_init_n={force.f_max_init_n!r}: must be <= stage.force.cap_n={force.cap_n!r}")


def register_configs() -> None:
    """Store the schemas in Hydra's ConfigStore: the root, and each registered stage's
    (``config/registry.py``; the stages must have been imported, which ``locomanip.factory`` does)."""
    from locomanip.config.registry import stage_schemas

    cs = ConfigStore.instance()
    # schemas live in their own group so that `Available options in 'stage'` lists only
    # the real choices; each YAML pulls its schema in with `- /schema/<group>/<name>@_here_`
    cs.store(name="config_schema", node=Config)
    for name, schema in stage_schemas().items():
        cs.store(group="schema/stage", name=name, node=schema)
    cs.store(group="schema/env", name="default", node=EnvConfig)
    cs.store(group="schema/algo", name="ppo", node=PPOConfig)
    cs.store(group="schema/logger", name="default", node=LoggerConfig)
