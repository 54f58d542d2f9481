"""The CPU physics backend: N MuJoCo simulations stepped by mjbatch's C++ thread pool.

This is the only module that steps MuJoCo. The GIL is released for the whole ``decimation``
substeps of all envs; there is no Python loop over envs anywhere.
"""

from __future__ import annotations

import mujoco
import numpy as np
import torch
from mjbatch import Batch

# MuJoCo warnings that mean the state is no longer trustworthy; MuJoCo resets such a
# simulation to qpos0 by itself, so a counter increment is the only trace it leaves.
_UNSTABLE_WARNINGS = (
    int(mujoco.mjtWarning.mjWARN_BADQPOS),
    int(mujoco.mjtWarning.mjWARN_BADQVEL),
    int(mujoco.mjtWarning.mjWARN_BADQACC),
)


ALWAYS_BOUND = ("qpos", "qvel", "qacc", "ctrl", "sensordata", "cfrc_ext", "xfrc_applied", "xpos", "xquat",
                "actuator_force")


# the thread count a simulator built with num_threads=0 gets: 0 is mjbatch's own default (every
# logical CPU). Commands that run side by side with others (two benchmark processes on two
# cores) set it once, as torch.set_num_threads sets torch's, so every env they build agrees.
_default_threads = 0


def set_default_threads(n: int) -> None:
    """Make ``num_threads=0`` mean ``n`` threads in every simulator built from now on (0: every
    logical CPU). An explicit ``env.num_threads`` still wins."""
    global _default_threads
    if n < 0:
        raise ValueError(f"threads={n}: allowed: 0 (every logical CPU) or a count >= 1")
    _default_threads = int(n)


def default_threads() -> int:
    return _default_threads


def _as_ids(env_ids) -> np.ndarray | None:
    if env_ids is None:
        return None
    if isinstance(env_ids, torch.Tensor):
        env_ids = env_ids.cpu().numpy()
    env_ids = np.asarray(env_ids)
    if env_ids.dtype == bool:
        env_ids = np.flatnonzero(env_ids)
    return np.ascontiguousarray(np.unique(env_ids.astype(np.int64)))


class MjBatchSim:
    """Batched CPU simulation of one compiled model. See ``SimBackend`` for the contract."""

    def __init__(
        self, model: mujoco.MjModel, num_envs: int, decimation: int = 4, num_threads: int = 0
    ) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        if decimation < 1:
            raise ValueError(f"decimation must be >= 1, got {decimation}")
        self.model = model
        self.num_envs = num_envs
        self.decimation = decimation
        self.device = torch.device("cpu")
        self._batch = Batch(model, num_envs, num_threads or _default_threads)
        self._views: dict[str, torch.Tensor] = {}
        self._model_views: dict[str, torch.Tensor] = {}
        # resets land on keyframe 0 (the default pose) when the model has one
        self._reset_key = 0 if model.nkey > 0 else -1
        self._warning = self._batch.bind("warning")  # [N, nwarning, 2] (last info, count)
        self._warn_count = self._warning[:, _UNSTABLE_WARNINGS, 1].copy()
        # mjbatch fills a derived field only from the first call after it is bound: bind every
        # field the envs read before the first reset, so none is ever read empty
        for name in ALWAYS_BOUND:
            self.field(name)
        self.reset()

    @property
    def num_threads(self) -> int:
        return self._batch.num_threads

    def field(self, name: str) -> torch.Tensor:
        """Live view of an MjData field. Derived fields not in ALWAYS_BOUND are valid from the
        first physics call after their first ``field`` call."""
        view = self._views.get(name)
        if view is None:
            view = torch.from_numpy(self._batch.bind(name))
            self._views[name] = view
        return view

    def model_field(self, name: str) -> torch.Tensor:
        view = self._model_views.get(name)
        if view is None:
            view = torch.from_numpy(self._batch.expand(name))
            self._model_views[name] = view
        return view

    def body_id(self, name: str) -> int:
        return self.model.body(name).id

    def apply_wrench(self, body: str | int, force_w: torch.Tensor, torque_w: torch.Tensor | None = None,
                     env_ids=None) -> None:
        """Set the external wrench [N, N m] (world frame, at the body's CoM) on one body of each
        env. It stays applied on every substep until overwritten or the env is reset."""
        bid = self.body_id(body) if isinstance(body, str) else int(body)
        xfrc = self.field("xfrc_applied")
        rows = slice(None) if env_ids is None else torch.as_tensor(_as_ids(env_ids))
        xfrc[rows, bid, 0:3] = force_w.to(xfrc.dtype)
        xfrc[rows, bid, 3:6] = 0.0 if torque_w is None else torque_w.to(xfrc.dtype)

    def set_const(self, env_ids=None) -> None:
        self._batch.set_const(_as_ids(env_ids))

    def expanded_model_fields(self) -> dict[str, torch.Tensor]:
        """The per-env model fields expanded so far (what randomisation changed)."""
        return dict(self._model_views)

    def step(self, nstep: int | None = None) -> torch.Tensor:
        self._batch.step(nstep=self.decimation if nstep is None else nstep)
        counts = self._warning[:, _UNSTABLE_WARNINGS, 1]
        warned = (counts != self._warn_count).any(axis=1)
        self._warn_count[:] = counts
        qpos, qvel = self.field("qpos"), self.field("qvel")
        finite = torch.isfinite(qpos).all(dim=1) & torch.isfinite(qvel).all(dim=1)
        return torch.from_numpy(warned) | ~finite

    def reset(self, env_ids=None) -> None:
        ids = _as_ids(env_ids)
        if ids is not None and ids.size == 0:
            return
        self._batch.reset(ids, keyframe=self._reset_key)
        # mj_resetData clears the warning counters of the reset sims
        self._warn_count[:] = self._warning[:, _UNSTABLE_WARNINGS, 1]

    def forward(self, env_ids=None) -> None:
        ids = _as_ids(env_ids)
        if ids is not None and ids.size == 0:
            return
        self._batch.forward(ids)

    def get_state(self) -> np.ndarray:
        """Copy of every env's full integration state [N, nstate] (for save/restore)."""
        return self._batch.bind("state").copy()

    def set_state(self, state: np.ndarray) -> None:
        self._batch.bind("state")[:] = state
        self._batch.forward()
