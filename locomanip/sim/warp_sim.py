"""The GPU physics backend: N MuJoCo simulations in one mujoco-warp ``Data`` (``nworld = N``).

Same contract as ``MjBatchSim`` (see ``SimBackend``), so envs, stages and tests do not know
which one runs. Differences that matter to a user:

- Data live on the Warp device (``cuda:0``, or ``cpu`` for tests) as float32; every ``field``
  is a zero-copy torch view through ``wp.to_torch``: writing it writes the simulation.
- ``model_field`` makes a model field per env on first use (mujoco-warp broadcasts a leading
  dimension of 1 over worlds; we replace the array by an [N, ...] copy, as mjbatch's
  ``expand`` does), so only randomised fields cost memory.
- mujoco-warp has no per-world ``forward`` or ``set_const``: both run on every world, and the
  fields the envs read are restored for the worlds that were not asked for, so a partial reset
  leaves the other envs' observations exactly as they were (as the CPU backend does).
- Unstable worlds: non-finite or > 1e10 (MuJoCo's mjMAXVAL) qpos/qvel/qacc. MuJoCo resets
  such a simulation by itself; mujoco-warp does not, so the env's reset of flagged envs is the
  only recovery, as it already is for the CPU backend.
- On CUDA the ``decimation`` substeps are captured once as a CUDA graph and replayed; expanding
  a model field drops the graph (its array pointers changed) and the next step re-captures it.
"""

from __future__ import annotations

import mujoco
import numpy as np
import torch

# the fields the envs read after a forward; restored for the worlds a partial forward skips
_DERIVED = (
    "qacc",
    "sensordata",
    "cfrc_ext",
    "xpos",
    "xquat",
    "actuator_force",
    "xipos",
    "ximat",
    "cvel",
    "subtree_com",
    "cacc",
    "cinert",
    "qfrc_actuator",
    "qfrc_bias",
    "xmat",
)
_MAXVAL = 1e10  # MuJoCo's mjMAXVAL: larger state entries mean the simulation diverged
_STATE_SIG = int(mujoco.mjtState.mjSTATE_INTEGRATION)


def _import_warp():
    try:
        import mujoco_warp as mjw
        import warp as wp
    except ImportError as e:  # pragma: no cover - depends on the install
        raise ImportError(
            "env.backend=warp needs mujoco-warp; install it with: pip install -e '.[gpu]'"
        ) from e
    return wp, mjw


def _mask(env_ids, n: int) -> torch.Tensor | None:
    if env_ids is None:
        return None
    ids = torch.as_tensor(
        np.asarray(env_ids.cpu() if isinstance(env_ids, torch.Tensor) else env_ids)
    )
    if ids.dtype == torch.bool:
        return ids.reshape(n)
    mask = torch.zeros(n, dtype=torch.bool)
    mask[ids.long()] = True
    return mask


class WarpSim:
    """Batched mujoco-warp simulation of one compiled model. See ``SimBackend``.

    ``device``: a Warp device name (``"cuda:0"``, ``"cuda"``, ``"cpu"``). ``nconmax`` /
    ``njmax``: contact and constraint rows per world (mujoco-warp preallocates them; the G1
    standing on a plane uses ~8 contacts, stepping ~16, self-collisions more).
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        num_envs: int,
        decimation: int = 4,
        device: str = "cpu",
        nconmax: int = 48,
        njmax: int = 256,
        graph: bool | None = None,
    ) -> None:
        if num_envs < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs}")
        if decimation < 1:
            raise ValueError(f"decimation must be >= 1, got {decimation}")
        wp, mjw = _import_warp()
        self._wp, self._mjw = wp, mjw
        wp.config.quiet = True
        wp.init()
        self.wp_device = wp.get_device(device)
        self.device = (
            torch.device("cuda", self.wp_device.ordinal)
            if self.wp_device.is_cuda
            else torch.device("cpu")
        )
        self.model = model
        self.num_envs = num_envs
        self.decimation = decimation
        self.num_threads = 1  # for the bench's report; Warp schedules its own
        self._reset_key = 0 if model.nkey > 0 else -1
        data = mujoco.MjData(model)
        if self._reset_key >= 0:
            mujoco.mj_resetDataKeyframe(model, data, self._reset_key)
        mujoco.mj_forward(model, data)
        with wp.ScopedDevice(self.wp_device):
            self.m = mjw.put_model(model)
            self.m.opt.warn_overflow = 0  # counted per step instead of printed (see step)
            self.d = mjw.put_data(model, data, nworld=num_envs, nconmax=nconmax, njmax=njmax)
        self._views: dict[str, torch.Tensor] = {}
        self._model_views: dict[str, torch.Tensor] = {}
        self._graph = None
        self._use_graph = (
            self.wp_device.is_cuda if graph is None else bool(graph and self.wp_device.is_cuda)
        )
        self.reset()

    # --- fields ------------------------------------------------------------------------
    def field(self, name: str) -> torch.Tensor:
        view = self._views.get(name)
        if view is None:
            arr = getattr(self.d, name, None)
            if arr is None:
                raise KeyError(f"WarpSim: mujoco-warp Data has no field {name!r}")
            view = self._wp.to_torch(arr)
            self._views[name] = view
        return view

    def model_field(self, name: str) -> torch.Tensor:
        view = self._model_views.get(name)
        if view is None:
            wp = self._wp
            arr = getattr(self.m, name, None)
            if arr is None:
                raise KeyError(f"WarpSim: mujoco-warp Model has no field {name!r}")
            if arr.shape[0] != self.num_envs:
                if arr.shape[0] != 1:
                    raise ValueError(
                        f"WarpSim: model field {name!r} has leading size {arr.shape[0]}, not 1 or {self.num_envs}"
                    )
                host = arr.numpy()
                tiled = np.ascontiguousarray(np.repeat(host, self.num_envs, axis=0))
                arr = wp.array(tiled, dtype=arr.dtype, device=self.wp_device)
                setattr(self.m, name, arr)
                self._graph = None  # the captured graph points at the old array
            view = wp.to_torch(arr)
            self._model_views[name] = view
        return view

    def expanded_model_fields(self) -> dict[str, torch.Tensor]:
        return dict(self._model_views)

    def body_id(self, name: str) -> int:
        return self.model.body(name).id

    def apply_wrench(
        self,
        body: str | int,
        force_w: torch.Tensor,
        torque_w: torch.Tensor | None = None,
        env_ids=None,
    ) -> None:
        bid = self.body_id(body) if isinstance(body, str) else int(body)
        xfrc = self.field("xfrc_applied")
        rows = slice(None) if env_ids is None else _mask(env_ids, self.num_envs).to(xfrc.device)
        xfrc[rows, bid, 0:3] = force_w.to(xfrc)
        xfrc[rows, bid, 3:6] = 0.0 if torque_w is None else torque_w.to(xfrc)

    # --- partial operations --------------------------------------------------------------
    def _keep_others(self, env_ids, fn) -> None:
        """Run ``fn`` (which touches every world) and restore the derived fields of the worlds
        outside ``env_ids``."""
        mask = _mask(env_ids, self.num_envs)
        if mask is None or bool(mask.all()):
            fn()
            return
        if not bool(mask.any()):
            return
        keep = (~mask).to(self.device)
        saved = {k: self.field(k)[keep].clone() for k in _DERIVED if hasattr(self.d, k)}
        fn()
        for k, v in saved.items():
            self.field(k)[keep] = v

    def set_const(self, env_ids=None) -> None:
        self._keep_others(env_ids, lambda: self._mjw.set_const(self.m, self.d))

    def forward(self, env_ids=None) -> None:
        self._keep_others(env_ids, lambda: self._mjw.forward(self.m, self.d))

    def reset(self, env_ids=None) -> None:
        mask = _mask(env_ids, self.num_envs)
        if mask is not None and not bool(mask.any()):
            return
        wp = self._wp
        if mask is None:
            mask = torch.ones(self.num_envs, dtype=torch.bool)
        with wp.ScopedDevice(self.wp_device):
            if self._reset_key >= 0:
                key = torch.where(mask, self._reset_key, -1).to(torch.int32).to(self.device)
                self._mjw.reset_data_keyframe(self.m, self.d, wp.from_torch(key, dtype=wp.int32))
            else:
                self._mjw.reset_data(
                    self.m, self.d, wp.from_torch(mask.to(self.device), dtype=wp.bool)
                )

    # --- stepping ----------------------------------------------------------------------
    def _substeps(self) -> None:
        for _ in range(self.decimation):
            self._mjw.step(self.m, self.d)

    def advance(self) -> None:
        """``decimation`` physics steps of every world and nothing else (the bench's raw
        mujoco-warp stepping; ``step`` adds the instability check)."""
        wp = self._wp
        with wp.ScopedDevice(self.wp_device):
            if self._use_graph and self._graph is not None:
                wp.capture_launch(self._graph)
            else:
                self._substeps()  # also compiles every kernel before a capture
                if self._use_graph:  # record (not run) the same launches for the next steps
                    with wp.ScopedCapture() as cap:
                        self._substeps()
                    self._graph = cap.graph

    def synchronize(self) -> None:
        self._wp.synchronize_device(self.wp_device)

    def step(self, nstep: int | None = None) -> torch.Tensor:
        if nstep is None or nstep == self.decimation:
            self.advance()
        else:  # another count than the captured graph's (the actuation latency's single substeps)
            with self._wp.ScopedDevice(self.wp_device):
                for _ in range(nstep):
                    self._mjw.step(self.m, self.d)
        bad = torch.zeros(self.num_envs, dtype=torch.bool, device=self.device)
        for k in ("qpos", "qvel", "qacc"):
            v = self.field(k)
            bad |= ~torch.isfinite(v).all(dim=1) | (v.abs() > _MAXVAL).any(dim=1)
        return bad

    # --- checkpoints -------------------------------------------------------------------
    def _state_size(self) -> int:
        return mujoco.mj_stateSize(self.model, _STATE_SIG)

    def get_state(self) -> np.ndarray:
        """Every env's integration state [N, nstate] in MuJoCo's ``mjSTATE_INTEGRATION``
        layout, the same as ``MjBatchSim.get_state`` (checkpoints move between backends)."""
        wp = self._wp
        with wp.ScopedDevice(self.wp_device):
            out = wp.zeros((self.num_envs, self._state_size()), dtype=float)
            self._mjw.get_state(self.m, self.d, out, _STATE_SIG)
            return out.numpy().astype(np.float64)

    def set_state(self, state: np.ndarray) -> None:
        wp = self._wp
        with wp.ScopedDevice(self.wp_device):
            arr = wp.array(np.asarray(state, dtype=np.float32), dtype=float)
            self._mjw.set_state(self.m, self.d, arr, _STATE_SIG)
            self._mjw.forward(self.m, self.d)
