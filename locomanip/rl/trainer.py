"""``train(cfg)``: the PPO loop with checkpoints, resume, metrics, wandb, Rerun and progress.

Callable from tests and notebooks; ``python -m locomanip.train`` is a thin Hydra wrapper.
"""

from __future__ import annotations

import copy
import dataclasses
import math
import time
from collections import deque
from pathlib import Path

import numpy as np
import torch
from omegaconf import OmegaConf

from locomanip.config.schema import Config
from locomanip.log.metrics import MetricsFile
from locomanip.log.progress import Progress
from locomanip.log.run_dir import checkpoint_run_folder, portable
from locomanip.rl import checkpoint as ckpt_io
from locomanip.rl import distributed as ddp
from locomanip.rl.ppo import PPO
from locomanip.sim.device import check_device
from locomanip.transforms.frozen_policy import load_transform_state, transform_state

CHECKPOINT_FORMAT = 2  # 2: plain tensors and containers (weights_only=True)
EPISODE_WINDOW = 100  # metrics average over the last 100 finished episodes, like rsl_rl


def checkpoints_due(iteration: int, save_every: int, milestone_every: int, last: bool = False) -> tuple[bool, bool]:
    """Whether ``iteration`` (0-based) writes ``last.pt`` and whether it writes the milestone
    ``iter_<iteration + 1>.pt``. A milestone is always written with a ``last.pt``, so
    ``milestone_every`` need not be a multiple of ``save_every`` (it was silently skipped then)."""
    milestone = milestone_every > 0 and (iteration + 1) % milestone_every == 0
    return milestone or last or (iteration + 1) % save_every == 0, milestone


def apply_smoke(cfg: Config) -> Config:
    """Shrink any stage to a few envs, short episodes and a few iterations (seconds here)."""
    cfg = copy.deepcopy(cfg)
    cfg.env.num_envs = min(cfg.env.num_envs, 16)
    cfg.iterations = cfg.iterations if cfg.iterations is not None else 3
    cfg.algo.steps_per_env = 8
    cfg.algo.minibatches = 2
    cfg.algo.epochs = 2
    cfg.algo.actor_hidden = [64, 64]
    cfg.algo.critic_hidden = [64, 64]
    cfg.stage.episode_length_s = 0.08  # 4 policy steps: full episodes end in every iteration
    if hasattr(cfg.stage, "goal_period_s"):
        cfg.stage.goal_period_s = 0.04
    cfg.save_every = 1
    cfg.logger.rerun.eval_steps = 20
    cfg.logger.print_every = 1
    return cfg


# what a branch changes by design, or what says where the run lives: not worth a line
_UNLOGGED = ("resume", "run_dir", "parent", "stage.rewards")


def config_changes(saved, new) -> list[str]:
    """``key old -> new`` for each leaf of the two configs that differs (a key only one side
    has reads ``<absent>``), rewards left out (``_apply_changed_rewards`` reports those)."""

    def leaves(node, prefix=""):
        out = {}
        for k, v in (node.items() if hasattr(node, "items") else []):
            key = f"{prefix}{k}"
            if key in _UNLOGGED:
                continue
            out.update(leaves(v, key + ".") if hasattr(v, "items") else {key: v})
        return out

    a = leaves(OmegaConf.to_container(saved))
    b = leaves(OmegaConf.to_container(new))
    return [f"{k} {a.get(k, '<absent>')} -> {b.get(k, '<absent>')}"
            for k in sorted(set(a) | set(b)) if a.get(k, "<absent>") != b.get(k, "<absent>")]  # fmt: skip


def _config_yaml(cfg: Config) -> str:
    return OmegaConf.to_yaml(OmegaConf.structured(cfg))


def _rng_state() -> dict:
    return {"torch": torch.get_rng_state(), "numpy": np.random.get_state()}


def _set_rng_state(state: dict) -> None:
    torch.set_rng_state(state["torch"])
    np.random.set_state(state["numpy"])


def _parent_of(cfg: Config, resume: dict) -> str | None:
    """``<run>@<iteration>`` when ``resume=`` names another run's folder than this run's own
    (a branch); a run continued in its own folder keeps the parent its checkpoint recorded.
    A checkpoint outside any ``<run>/checkpoints/`` folder (an exported or archived ``.pt``, a
    ``pretrained:`` name) is its own parent: ``<file>@<iteration>``."""
    source = checkpoint_run_folder(cfg.resume)
    if source is None:
        return f"{portable(resume.get('path') or cfg.resume)}@{resume['iteration']}"
    if source.resolve() != Path(cfg.run_dir).resolve():
        return f"{portable(source)}@{resume['iteration']}"
    return OmegaConf.create(resume["config_yaml"]).get("parent")


class _Quiet:
    """What a rank other than 0 has instead of the metrics file, wandb, the progress bar and
    train.log: rank 0 alone writes."""

    id = None

    def __getattr__(self, name):
        return lambda *args, **kwargs: None


# metrics that count over all envs (summed over ranks); the others are rates and means
# (averaged over ranks), and rank 0's own timings stand for the iteration's wall
SUMMED_METRICS = ("sim_unstable", "nan_action", "force/cycles_done")
RANK0_METRICS = ("collect_s", "update_s", "comm_s", "sync_s")


def reduce_rows(rows: list[dict]) -> dict:
    """One metrics row from every rank's (rank order)."""
    keys = list(dict.fromkeys(k for r in rows for k in r))
    out = {}
    for k in keys:
        vals = [r[k] for r in rows if k in r]
        if k in RANK0_METRICS or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
            out[k] = rows[0].get(k, vals[0])
        elif k in SUMMED_METRICS:
            out[k] = sum(vals)
        elif all(isinstance(v, int) for v in vals) and len(set(vals)) == 1:
            out[k] = vals[0]  # a phase index or a count that every rank shares stays an int
        else:
            out[k] = float(np.mean(vals))
    return out


class Trainer:
    def __init__(self, cfg: Config, make_env, dist: ddp.Single | None = None) -> None:
        """``make_env(cfg, seed=None)``: the stage's training env (``locomanip.factory``'s
        ``make_training_env``); handed in, so the trainer needs no stage of its own.
        ``dist``: this process's rank in a data-parallel run (``rl/distributed.py``'s
        ``init``); None (one process) runs exactly the single-process loop."""
        if cfg.smoke:
            cfg = apply_smoke(cfg)
        self.dist = dist = dist if dist is not None else ddp.Single()
        self.cfg = cfg
        if cfg.run_dir is None:
            raise ValueError("cfg.run_dir is not set; train() needs a run folder")
        self.run_dir = Path(cfg.run_dir)  # as given: what the command prints and returns
        cfg.run_dir = portable(cfg.run_dir)  # as recorded: config.yaml and checkpoints hold it
        self.total = cfg.iterations if cfg.iterations is not None else cfg.stage.iterations
        # what this rank builds: its share of the envs, its seed stream, its threads
        self.rank_cfg = self._rank_config(cfg)
        if cfg.algo.torch_threads > 0:
            torch.set_num_threads(cfg.algo.torch_threads)
        elif dist.active:  # torch would start one thread per CPU in every rank
            torch.set_num_threads(max(1, self.rank_cfg.env.num_threads))
        resume = ckpt_io.load(cfg.resume) if cfg.resume else None  # fail before building
        if cfg.resume and cfg.init_from:
            raise ValueError(f"resume={cfg.resume!r} and init_from={cfg.init_from!r}: a resumed run keeps its own "
                             "weights; give one of them")  # fmt: skip
        if resume is not None:
            cfg.parent = _parent_of(cfg, resume)
        init = ckpt_io.load(cfg.init_from) if cfg.init_from else None
        saved = [OmegaConf.create(c["config_yaml"]).get("stage") for c in (resume, init) if c is not None]
        self.frozen_lines = ckpt_io.pin_frozen_policies(cfg.stage, *saved)  # train.log; refuses a changed file
        device = check_device(cfg.device, cfg.env.backend)
        if device.type != "cpu":
            # every tensor the env, its terms, the networks and the buffers create without a
            # device then lands on the GPU, so nothing crosses the bus inside an iteration
            torch.set_default_device(device)

        self.make_env = make_env
        self.env = make_env(self.rank_cfg)
        self.ppo = PPO(self.env, cfg.algo, self.rank_cfg.seed, cfg.stage.obs_std_floor, dist)
        self._per_env: set | None = None  # leaf paths of the per-env state (rl/distributed.py)
        self._sync_state()  # over ranks, shared decisions are taken together from the first step on
        if resume is not None and (dist.active or resume.get("world_size", 1) > 1):
            resume = self._local_share(resume)
        self.window: dict[str, deque] = {}
        self.env_steps = 0
        self.start_iteration = 0
        self.wandb_id = None
        self.resume_changes: list[str] = []  # reward terms a resume's config changed (train.log)
        self.config_changes: list[str] = []  # every other key it changed (train.log)
        self.init_lines: list[str] = []  # what init_from copied (train.log)
        if resume is not None:
            self._restore(resume)
        else:
            self.ppo.td = self.env.reset()
            self.ppo.warm_start_normalizers(self.ppo.td)
            if init is not None:  # after the warm start: new inputs keep the statistics it measured
                from locomanip.rl.init_from import load_expanded

                self.init_lines = [f"{line} from {init['path']}" for line in load_expanded(self.ppo, init)]
            if cfg.algo.normalize_obs and cfg.algo.obs_norm_warm_start == "rollout":
                # simulated, not trained on
                self.env_steps += self.env.num_envs * dist.world_size * cfg.algo.steps_per_env
            self.env.stagger_episodes()
        self._sync_state()  # and a restored or warm-started state starts equal on every rank

    # --- ranks --------------------------------------------------------------------------
    def _rank_config(self, cfg: Config) -> Config:
        dist = self.dist
        if not dist.active:
            return cfg
        if cfg.env.num_envs % dist.world_size:
            raise ValueError(f"env.num_envs={cfg.env.num_envs}: must be a multiple of the {dist.world_size} ranks "
                             "(each simulates env.num_envs / ranks)")  # fmt: skip
        out = copy.deepcopy(cfg)
        out.env = dataclasses.replace(
            cfg.env, num_envs=cfg.env.num_envs // dist.world_size,
            num_threads=ddp.threads_per_rank(cfg.env.num_threads, dist.local_world_size),
        )  # fmt: skip
        out.seed = dist.seed(cfg.seed)
        return out

    def _sync_state(self) -> None:
        """Over ranks: the task's and the transforms' shared decisions made equal."""
        if self.dist.active:
            self.env.task.sync(self.dist)
            for t in self._stateful_transforms():
                if hasattr(t, "sync"):
                    t.sync(self.dist)

    def _per_env_paths(self) -> set:
        """Which leaves of a rank's state are per env: two tiny envs of the same config (1 and
        2 envs) stepped once, their states compared (``ddp.per_env_paths``)."""
        if self._per_env is None:
            rng = _rng_state()
            states = []
            for n in (1, 2):
                c = copy.deepcopy(self.rank_cfg)
                c.env = dataclasses.replace(c.env, num_envs=n, num_threads=1, nan_actions="reset")
                env = self.make_env(c)
                td = env.reset()
                td["action"] = torch.zeros(n, self.ppo.num_actions)
                _, td = env.step_and_maybe_reset(td)
                states.append(self._rank_part({"env": {**env.get_env_state(), "transforms": transform_state(env.transform)},
                                               "rng": None, "ppo": {"gen": None, "td": td}}))  # fmt: skip
                env.close()
            _set_rng_state(rng)
            self._per_env = ddp.per_env_paths(states[0], states[1], 1, 2)
        return self._per_env

    @staticmethod
    def _rank_part(state: dict) -> dict:
        """The part of a checkpoint that differs between ranks: the envs' state, the rollout's
        current step and the random streams (networks and optimiser are the same on all)."""
        return {"env": state["env"], "rng": state["rng"],
                "ppo": {"gen": state["ppo"]["gen"], "td": state["ppo"]["td"]}}  # fmt: skip

    def _local_share(self, ckpt: dict) -> dict:
        """This rank's share of a checkpoint written by any number of ranks (one included)."""
        total = ckpt["env"]["sim_state"].shape[0]
        if total != self.cfg.env.num_envs:
            raise ckpt_io.CheckpointError(
                f"checkpoint {ckpt['path']!r} has {total} envs, this run env.num_envs={self.cfg.env.num_envs}: "
                f"a resume keeps the total env count, over any number of ranks"
            )
        fresh = ddp.fresh_stream_for(self.cfg.seed, self.dist.rank, ckpt["iteration"])
        share = ddp.split_state(self._rank_part(ckpt), self._per_env_paths(), self.dist.rank, self.dist.world_size,
                                ckpt.get("rank_streams"), fresh)  # fmt: skip
        out = dict(ckpt)
        out["env"], out["rng"] = share["env"], share["rng"]
        out["ppo"] = {**ckpt["ppo"], "gen": share["ppo"]["gen"], "td": share["ppo"]["td"]}
        return out

    # --- checkpoints --------------------------------------------------------------------
    def obs_dims(self) -> dict:
        return {"policy": self.ppo.obs_dims["policy"], "critic": self.ppo.obs_dims["critic"],
                "policy_keys": self.ppo.policy_keys, "critic_keys": self.ppo.critic_keys}  # fmt: skip

    def checkpoint(self, iteration: int) -> dict | None:
        """The run's state over all ranks (on rank 0; None on the others, after they sent
        their part)."""
        state = self._local_checkpoint(iteration)
        if not self.dist.active:
            return state
        parts = self.dist.gather_objects(self._rank_part(state))
        if parts is None:
            return None
        merged, streams = ddp.merge_states(parts, self._per_env_paths())
        state["env"], state["rng"] = merged["env"], merged["rng"]
        state["ppo"] = {**state["ppo"], "gen": merged["ppo"]["gen"], "td": merged["ppo"]["td"]}
        state["world_size"], state["rank_streams"] = self.dist.world_size, streams
        return state

    def _local_checkpoint(self, iteration: int) -> dict:
        return {
            "format": CHECKPOINT_FORMAT,
            "stage": self.cfg.stage.name,
            "ablation": self.cfg.ablation,
            "iteration": iteration,
            "env_steps": self.env_steps,
            "obs_dims": self.obs_dims(),
            "act_dim": self.ppo.num_actions,
            "config_yaml": _config_yaml(self.cfg),
            "run_dir": self.cfg.run_dir,
            "ppo": self.ppo.state_dict(),
            "env": {**self.env.get_env_state(), "transforms": transform_state(self.env.transform)},
            "window": {k: list(v) for k, v in self.window.items()},
            "rng": _rng_state(),
            "wandb_id": self.wandb_id,
            "schedule_phase": self._schedule_phase(),
            "curriculum_fmax_n": self._curriculum_fmax(),
        }

    def _stateful_transforms(self) -> list:
        ts = getattr(self.env.transform, "transforms", [self.env.transform])
        return [t for t in ts if hasattr(t, "metrics")]

    def _transform_metrics(self) -> dict:
        out: dict = {}
        for t in self._stateful_transforms():
            out.update(t.metrics())
        return out

    def _curriculum_fmax(self) -> float | None:
        """What the stateful transforms put into a checkpoint's header (the force curriculum's
        ``curriculum_fmax_n``, a mean over all envs); the trainer reads it through the generic
        ``checkpoint_info``."""
        info: dict = {}
        for t in self._stateful_transforms():
            info.update(t.checkpoint_info() if hasattr(t, "checkpoint_info") else {})
        value = info.get("curriculum_fmax_n")
        return value if value is None else self.dist.mean_float(value)

    def _phase_curriculum(self):
        """The stage's plateau schedule term (None where the stage has none)."""
        curricula = getattr(self.env.task, "curriculum_manager", None)
        return curricula["phase"] if curricula is not None and "phase" in curricula else None

    def _schedule_phase(self) -> int | None:
        phase = self._phase_curriculum()
        return phase.index if phase is not None else None

    def _restore(self, ckpt: dict) -> None:
        ckpt_io.check_compatible(
            ckpt, stage=self.cfg.stage.name, obs_dims=self.ppo.obs_dims, act_dim=self.ppo.num_actions
        )
        if ckpt["env"]["sim_state"].shape[0] != self.env.num_envs:  # (a share, over ranks)
            raise ckpt_io.CheckpointError(
                f"checkpoint {ckpt['path']!r} has {ckpt['env']['sim_state'].shape[0]} envs, "
                f"this run env.num_envs={self.env.num_envs}"
            )
        from locomanip.config.registry import upgrade_state

        self.ppo.load_state_dict(ckpt["ppo"])
        ckpt["env"]["task"] = upgrade_state(self.cfg.stage.name, ckpt["env"]["task"])  # older layouts
        self.env.set_env_state(ckpt["env"])
        self._fill_new_observations()
        self.resume_changes = self._apply_changed_rewards(ckpt)
        self.config_changes = config_changes(OmegaConf.create(ckpt["config_yaml"]),
                                             OmegaConf.create(_config_yaml(self.cfg)))  # fmt: skip
        load_transform_state(self.env.transform, ckpt["env"].get("transforms", {}))
        self.window = {k: deque(v, maxlen=EPISODE_WINDOW) for k, v in ckpt["window"].items()}
        _set_rng_state(ckpt["rng"])
        self.env_steps = ckpt["env_steps"]
        self.start_iteration = ckpt["iteration"] + 1
        self.wandb_id = ckpt.get("wandb_id")

    def _fill_new_observations(self) -> None:
        """A resume whose env observes more than the checkpoint's did (a frozen policy added
        on resume: the delta's squat_share brings height_command) takes the new keys from the
        restored env; the saved tensordict's own keys are kept as they were."""
        td = self.ppo.td
        if td is None:
            return
        obs = self.env.base_env.task.observations()
        for k in [k for k in obs if k not in td.keys()]:
            td[k] = obs[k]

    def _apply_changed_rewards(self, ckpt: dict) -> list[str]:
        """The checkpoint restores each reward term's running weight and parameters (curricula
        move them); a term whose weight or parameter this resume's config changes from the
        checkpoint's config takes the new value instead, so ``resume=... stage.rewards.X.weight=W``
        does what it says. Returns one line per change (written to train.log)."""
        saved = OmegaConf.create(ckpt["config_yaml"]).stage.get("rewards") or {}
        terms = self.env.base_env.task.reward_manager.terms
        changes = []
        for name, new in (self.cfg.stage.rewards or {}).items():
            if name not in terms:
                continue
            old = saved.get(name)
            if old is not None and not hasattr(old, "get"):  # a bare weight (older config layouts)
                old = {"weight": old, "params": {}}
            if old is None:  # a term the checkpoint's run did not have: this config's values
                changes.append(f"{name} added (weight {new.weight}, params {dict(new.params or {})})")
                continue
            if float(old.get("weight", float("nan"))) != float(new.weight):
                changes.append(f"{name}.weight {terms[name].weight} -> {new.weight}")
                terms[name].weight = float(new.weight)
            old_params = old.get("params") or {}
            for p, v in (new.params or {}).items():
                if p not in old_params or old_params[p] != v:
                    changes.append(f"{name}.params.{p} {terms[name].params.get(p)} -> {v}")
                    terms[name].params[p] = v
        return changes

    def save(self, iteration: int) -> None:
        state = self.checkpoint(iteration)
        if state is None:  # another rank's part, sent to rank 0
            return
        ckpt_dir = self.run_dir / "checkpoints"
        ckpt_io.save_atomic(state, ckpt_dir / "last.pt")
        if checkpoints_due(iteration, self.cfg.save_every, self.cfg.milestone_every)[1]:
            ckpt_io.save_atomic(state, ckpt_dir / f"iter_{iteration + 1:06d}.pt")

    # --- metrics ------------------------------------------------------------------------
    def _episode_metrics(self, finished: list | None = None) -> dict:
        """Means over the last EPISODE_WINDOW ended episodes; ``finished``: every rank's ended
        episodes (rank order), where this process is one of several."""
        for part in [self.env.pop_finished_episodes()] if finished is None else finished:
            for k, v in (part or {}).items():
                self.window.setdefault(k, deque(maxlen=EPISODE_WINDOW)).extend(v.tolist())
        out = {}
        if self.window.get("return"):
            out["reward_mean"] = float(np.mean(self.window["return"]))
            out["episode_length_mean"] = float(np.mean(self.window["length"]))
            for k, v in self.window.items():
                if k.startswith("reward/") and v:
                    out[k] = float(np.mean(v))
        return out

    # --- loop ---------------------------------------------------------------------------
    def run(self) -> Path:
        from locomanip.log.wandb_log import WandbLogger

        cfg, dist = self.cfg, self.dist
        if not dist.is_main:
            return self._run_loop(_Quiet(), _Quiet(), _Quiet(), _Quiet())
        self.run_dir.mkdir(parents=True, exist_ok=True)
        (self.run_dir / "config.yaml").write_text(_config_yaml(cfg))
        # a fresh run starts the file empty; a resumed one keeps the rows up to its checkpoint
        metrics = MetricsFile(self.run_dir / "metrics.jsonl", truncate_after=self.start_iteration - 1)
        wb = WandbLogger(
            cfg.logger.wandb.mode, cfg.logger.wandb.project, cfg.logger.wandb.entity, self.run_dir,
            OmegaConf.to_container(OmegaConf.structured(cfg)), name=self.run_dir.name,
            resume_id=self.wandb_id,
        )  # fmt: skip
        self.wandb_id = wb.id
        log_file = open(self.run_dir / "train.log", "a")
        ranks = (f" over {dist.world_size} ranks ({self.env.num_envs} envs and env.num_threads="
                 f"{self.rank_cfg.env.num_threads} each, backend {dist.backend})") if dist.active else ""  # fmt: skip
        log_file.write(
            f"{'resumed at' if cfg.resume else 'started'} iteration {self.start_iteration} of "
            f"{self.total}: stage={cfg.stage.name} ablation={cfg.ablation} seed={cfg.seed} "
            f"num_envs={self.env.num_envs * dist.world_size}{ranks}\n"
        )
        for line in self.frozen_lines:
            log_file.write(f"{line}\n")
        for line in self.init_lines:
            log_file.write(f"init_from: {line}\n")
        for line in self.resume_changes:
            log_file.write(f"resume: reward {line} (this run's config against the checkpoint's)\n")
        for line in self.config_changes:
            log_file.write(f"resume: config {line} (this run's config against the checkpoint's)\n")
        progress = Progress(
            self.total, self.start_iteration, cfg.logger.progress, cfg.logger.print_every, log_file
        )
        return self._run_loop(metrics, wb, log_file, progress)

    def _iteration_row(self, it: int, steps_per_iter: int) -> dict:
        """Collect, update and the metrics row of iteration ``it`` (reduced over ranks)."""
        dist = self.dist
        self.env.task.on_iteration(it)
        rollout, col = self.ppo.collect()
        upd = self.ppo.update(rollout, it)
        self.env_steps += steps_per_iter
        if not dist.active:
            wall = col["collect_s"] + upd["update_s"]
            return {
                "iteration": it,
                "env_steps": self.env_steps,
                "env_steps_per_s": steps_per_iter / wall,
                "collect_env_steps_per_s": steps_per_iter / col["collect_s"],
                **col, **upd, **self._episode_metrics(), **self.env.task.metrics(),
                **self._transform_metrics(),
            }  # fmt: skip
        t0 = time.perf_counter()
        self._sync_state()
        local = {**col, **upd, **self.env.task.metrics(), **self._transform_metrics()}
        gathered = dist.all_gather_objects((local, self.env.pop_finished_episodes()))
        episodes = self._episode_metrics([f for _, f in gathered])
        reduced = reduce_rows([r for r, _ in gathered])
        reduced["sync_s"] = time.perf_counter() - t0
        reduced["comm_s"] = dist.take_comm_s()
        wall = reduced["collect_s"] + reduced["update_s"] + reduced["sync_s"]
        row = {"iteration": it, "env_steps": self.env_steps, "env_steps_per_s": steps_per_iter / wall,
               "collect_env_steps_per_s": steps_per_iter / reduced["collect_s"]}  # fmt: skip
        for k, v in reduced.items():
            row[k] = v
            if k == "update_s":
                row.update(episodes)  # where the single-process row has them
        return row

    def _check_replicas(self, log_file) -> None:
        """Over ranks: the networks and normalisers must be bit-identical on every rank; their
        digests go to train.log, and a mismatch stops the run."""
        if not self.dist.active:
            return
        nets = (self.ppo.actor_net, self.ppo.critic_net)
        params = b"".join(p.detach().cpu().numpy().tobytes() for n in nets for p in n.parameters())
        norms = b"".join(b.detach().cpu().numpy().tobytes() for n in nets for name, b in n.named_buffers()
                         if name.startswith("norm."))  # fmt: skip
        p_digests, n_digests = self.dist.same_on_all_ranks(params), self.dist.same_on_all_ranks(norms)
        phase = self._phase_curriculum()
        schedule = phase.schedule.state_dict() if phase is not None else None
        s_digests = self.dist.same_on_all_ranks(repr(schedule).encode())
        log_file.write(f"ranks: parameters {' '.join(p_digests)}; normalisers {' '.join(n_digests)}; "
                       f"plateau schedule {' '.join(s_digests)}\n")  # fmt: skip
        if any(len(set(d)) > 1 for d in (p_digests, n_digests, s_digests)):
            raise ddp.DistributedError(f"the ranks differ (parameters {p_digests}, normalisers {n_digests}, "
                                       f"plateau schedule {s_digests})")  # fmt: skip

    def _run_loop(self, metrics, wb, log_file, progress) -> Path:
        cfg, dist = self.cfg, self.dist
        steps_per_iter = self.env.num_envs * dist.world_size * cfg.algo.steps_per_env
        try:
            for it in range(self.start_iteration, self.total):
                row = self._iteration_row(it, steps_per_iter)
                bad = [k for k, v in row.items() if isinstance(v, float) and not math.isfinite(v)]
                if bad:
                    raise FloatingPointError(f"iteration {it}: non-finite metrics {bad}; run stopped")
                metrics.write(row)
                wb.log(row, step=it)
                progress.update(it, row["env_steps_per_s"], row.get("reward_mean"))
                last = it == self.total - 1
                if checkpoints_due(it, cfg.save_every, cfg.milestone_every, last)[0]:
                    self.save(it)
                if dist.is_main and cfg.logger.rerun.enabled and cfg.logger.rerun.eval_every > 0 and not last and (
                    (it + 1) % cfg.logger.rerun.eval_every == 0
                ):
                    self.eval_trace(self.run_dir / "rerun" / f"eval_iter_{it + 1:06d}.rrd")
            if self.start_iteration >= self.total:
                self.save(self.total - 1)
            self._check_replicas(log_file)
            if dist.is_main and cfg.logger.rerun.enabled:
                self.eval_trace(self.run_dir / "rerun" / "eval_final.rrd")
        except ddp.DistributedError as exc:
            log_file.write(f"stopped: {exc}; the last checkpoint written stays as it was\n")
            raise
        finally:
            progress.close()
            log_file.close()
            metrics.close()
            wb.finish()
        return self.run_dir

    @torch.no_grad()
    def eval_trace(self, path: Path) -> None:
        """A deterministic rollout of the current policy in a separate small env (the training
        env's state is untouched, so tracing never changes the training run); env 0 traced."""
        from locomanip.log.rerun_log import RerunTrace
        from locomanip.transforms import POLICY_OBS_KEY

        cfg = copy.deepcopy(self.cfg)
        cfg.env = dataclasses.replace(cfg.env, num_envs=2, nan_actions="reset")
        env = self.make_env(cfg, seed=cfg.seed + 10_000)
        trace = RerunTrace(path, recording=f"{cfg.stage.name}-{path.stem}")
        td = env.reset()
        for step in range(cfg.logger.rerun.eval_steps):
            loc, _ = self.ppo.actor_net(td[POLICY_OBS_KEY])
            td["action"] = loc
            _, td = env.step_and_maybe_reset(td)
            scalars, points = env.task.trace(0)
            trace.log(step, step * env.step_dt_s, scalars, points)
        trace.close()
        env.close()


def train(cfg: Config, make_env, dist: ddp.Single | None = None) -> Path:
    """Train ``cfg.stage`` on the envs ``make_env`` builds; returns the run folder (also printed
    as the last line). ``locomanip.factory.train(cfg)`` hands in the stage's training env;
    ``dist``: this process's rank under torchrun (None: one process)."""
    trainer = Trainer(cfg, make_env, dist)
    t0 = time.perf_counter()
    run_dir = trainer.run()
    if trainer.dist.is_main:
        print(f"trained {trainer.total - trainer.start_iteration} iterations in {time.perf_counter() - t0:.1f} s")
        print(f"run dir: {run_dir}")
    return run_dir
