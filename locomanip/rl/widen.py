"""Add an observation input to a trained run's checkpoint, so a branch can learn to use it
without starting over: ``python -m locomanip.rl.widen <run or checkpoint> run_dir=<new> key=<obs>``.

The new input is appended to the end of the policy's and the critic's observation groups.
Its columns of both networks' first layers are zero, so the widened policy acts exactly as
the one it came from until training moves them; Adam's moments for those columns start at 0.
Its normaliser entries get mean 0 and variance 0, so the divisor is the stage's
``obs_std_floor`` for the key (the running statistics of a long run have a count of tens of
millions and would take as long to learn a new input's scale; ``RunningNorm``'s doc). A
``<key>_history`` of an input the group already has takes that input's statistics, once per
frame: the same quantity, where variance 0 would leave ``RunningNorm``'s 1e-2 eps to divide
it (joint angles would read +-10). The saved rollout state gets the input's value at the
snapshot (0 for a quantity that starts at 0, which is what ``value=`` says; a history: its
base's value in every frame, as after a reset). The branch's ``parent:`` is the source run at
its iteration.
Then resume the new folder with a config that lists the input (e.g. ``experiment=delta_integral``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import torch
from omegaconf import OmegaConf

from locomanip.rl import checkpoint as ckpt_io
from locomanip.transforms.history import history_base, history_keys
from locomanip.transforms.obs_groups import CRITIC_OBS_KEY, POLICY_OBS_KEY

USAGE = ("usage: python -m locomanip.rl.widen <run folder or checkpoint> run_dir=<new run folder> key=<observation>[,...] "
         "dim=<its size>[,...] [value=0.0] [groups=policy,critic] [frames=<stage.obs_history_frames, for <key>_history inputs>]")  # fmt: skip


def _first_layer(net_sd: dict) -> str:
    names = sorted((k for k in net_sd if k.startswith("mlp.") and k.endswith(".weight")), key=lambda k: int(k.split(".")[1]))
    return names[0]


def _param_names(net_sd: dict) -> list[str]:
    """The network's parameters in registration order (the state dict's order, less the
    normaliser's buffers): the order of the optimizer's state entries."""
    return [k for k in net_sd if not k.startswith("norm.")]


def _base_slice(dims: dict, group: str, key: str, dim: int) -> slice | None:
    """Where ``key``'s base sits in ``group``'s input when ``key`` is ``<base>_history`` of an
    input it already has (None otherwise); ``dim`` must then be a whole number of its frames."""
    base = history_base(key)
    keys = dims[f"{group}_keys"]
    if base not in keys:
        return None
    i = keys.index(base)
    start, d = sum(dims[group][:i]), dims[group][i]
    if dim % d:
        raise ValueError(f"dim={dim} for {key!r}: a whole number of frames of {base!r} ({d} values each)")
    return slice(start, start + d)


def widen(ckpt: dict, key: str, dim: int, value: float = 0.0, groups=("policy", "critic")) -> dict:
    """``ckpt`` (as ``checkpoint.load`` returns it) with ``key`` appended to ``groups``; see the
    module doc. Raises where the key is already observed."""
    ppo = ckpt["ppo"]
    nets = {"policy": "actor", "critic": "critic"}
    optim_state = ppo["optimizer"]["state"]
    names = [("actor", n) for n in _param_names(ppo["actor"])] + [("critic", n) for n in _param_names(ppo["critic"])]
    if len(names) != len(ppo["optimizer"]["param_groups"][0]["params"]):
        raise ckpt_io.CheckpointError(f"{ckpt.get('path')!r}: {len(names)} parameters in the networks, "
                                      f"{len(ppo['optimizer']['param_groups'][0]['params'])} in the optimizer")  # fmt: skip
    dims = ckpt["obs_dims"]
    cfg = OmegaConf.create(ckpt["config_yaml"])
    for group in groups:
        if group not in nets:
            raise ValueError(f"groups={group!r}; allowed: policy, critic")
        if key in dims[f"{group}_keys"]:
            raise ValueError(f"key={key!r} is already a {group} input of {ckpt.get('path')!r}")
        sd = ppo[nets[group]]
        w = _first_layer(sd)
        sd[w] = torch.cat((sd[w], sd[w].new_zeros(sd[w].shape[0], dim)), 1)
        base = _base_slice(dims, group, key, dim)
        for buf in ("mean", "var", "std_floor"):
            # a history of an observed key: that key's statistics, once per frame (the same
            # quantity; with variance 0 the 1e-2 eps would divide it, and joint angles read
            # +-10); any other input: mean 0, variance 0, the config's std floor divides
            old = sd[f"norm.{buf}"]
            new = old.new_zeros(dim) if base is None else old[base].repeat(dim // (base.stop - base.start))
            sd[f"norm.{buf}"] = torch.cat((old, new))
        idx = names.index((nets[group], w))
        for moment in ("exp_avg", "exp_avg_sq"):
            m = optim_state[idx][moment]
            optim_state[idx][moment] = torch.cat((m, m.new_zeros(m.shape[0], dim)), 1)
        dims[group] = [*dims[group], dim]
        dims[f"{group}_keys"] = [*dims[f"{group}_keys"], key]
        obs_list = "policy_obs" if group == "policy" else "critic_obs"
        cfg.stage[obs_list] = [*cfg.stage[obs_list], key]
        td = ppo.get("td")
        if td is not None:
            out = POLICY_OBS_KEY if group == "policy" else CRITIC_OBS_KEY
            old = td.get(out)
            b = history_base(key)
            if base is not None and b in td.keys():  # noqa: SIM118 (a TensorDict)
                now = td.get(b).to(old.dtype).repeat(*([1] * (old.ndim - 1)), dim // td.get(b).shape[-1])
            else:
                now = old.new_full((*old.shape[:-1], dim), value)
            td.set(out, torch.cat((old, now), -1))
            if key not in td.keys():  # noqa: SIM118 (a TensorDict)
                td.set(key, now.clone())
    ckpt["config_yaml"] = OmegaConf.to_yaml(cfg)
    return ckpt


def main(argv: list[str] | None = None) -> None:
    from locomanip.log.run_dir import checkpoint_run_folder, portable

    argv = list(sys.argv[1:] if argv is None else argv)
    pos = [a for a in argv if "=" not in a]
    kv = dict(a.split("=", 1) for a in argv if "=" in a)
    unknown = sorted(set(kv) - {"run_dir", "key", "dim", "value", "groups", "frames"})
    if len(pos) != 1 or unknown or not {"run_dir", "key", "dim"} <= set(kv):
        raise SystemExit(f"{USAGE}\n(got {argv}; unknown keys {unknown})")
    src, out = pos[0], Path(kv["run_dir"])
    if (out / "checkpoints").exists():
        raise SystemExit(f"run_dir={str(out)!r} already has checkpoints; give a new folder")
    keys = [k for k in kv["key"].split(",") if k]
    try:
        dims = [int(d) for d in kv["dim"].split(",")]
    except ValueError:
        raise SystemExit(f"dim={kv['dim']!r}: each input's size, a positive integer (comma-separated, one per key)") from None
    if len(dims) != len(keys) or min(dims) <= 0:
        raise SystemExit(f"dim={kv['dim']!r}: one positive size per key of key={kv['key']!r}")
    frames = kv.get("frames")
    if history_keys(keys) and (frames is None or not frames.isdigit() or int(frames) < 2):
        raise SystemExit(f"frames={frames!r}: the inputs {history_keys(keys)} are histories; give frames=<n >= 2>, "
                         "the steps each spans (stage.obs_history_frames), with dim = n x its base's size")  # fmt: skip
    ckpt = ckpt_io.load(src)
    source_run = checkpoint_run_folder(ckpt["path"])
    groups = tuple(g for g in kv.get("groups", "policy,critic").split(",") if g)
    for key, dim in zip(keys, dims, strict=True):  # appended in the order given
        ckpt = widen(ckpt, key, dim, float(kv.get("value", 0.0)), groups)
    cfg = OmegaConf.create(ckpt["config_yaml"])
    if frames is not None:
        cfg.stage.obs_history_frames = int(frames)
    parent = f"{portable(source_run if source_run is not None else ckpt['path'])}@{ckpt['iteration']}"
    cfg.parent = parent
    cfg.run_dir = str(out)
    ckpt["config_yaml"] = OmegaConf.to_yaml(cfg)
    ckpt_io.save_atomic(ckpt, out / "checkpoints" / "last.pt")
    print(f"{', '.join(f'{k} ({d})' for k, d in zip(keys, dims, strict=True))} added to the {' and '.join(groups)} inputs of {ckpt['path']} (iteration "
          f"{ckpt['iteration']}); written to {out / 'checkpoints' / 'last.pt'} (parent {parent})")


if __name__ == "__main__":
    main()
