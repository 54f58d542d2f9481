"""How a lower-stage checkpoint's walking speed follows the command, and how much of the eval's
linear error is a bias rather than the gait's sway. 20 s on the nominal model, 8 envs per
command v*_x in {-0.6, 0, 0.5, 1.0} m/s at w*_z = 0, deterministic policy, arms moving fully;
prints one markdown row per command:

    python scripts/lower_velocity_response.py runs/lower/walk_fine6019_ang2 [f=20]

Columns: v*_x | mean v_x (base frame, whole episode) | the eval's lin error (mean of the
instantaneous ||(v*_x, 0) - v_xy||) | the same error of the velocity averaged over 1 s windows
(the sway inside a gait cycle removed; what is left is bias) | mean |v_y|.
The env is ``scenarios.training.pinned_env`` (the checkpoint's own stage config); f=<N> pushes with that
force's reaction on the torso, as in training, and sign=<+1|-1> is the push/pull sign the
policy observes (+1, a push, as the eval; at v*_x != 0 training always pairs it with the
command's sign). Falls are not counted here (the eval's are).
"""

import sys

import torch

VX = (-0.6, 0.0, 0.5, 1.0)
PER = 8
WINDOW_S = 1.0


@torch.no_grad()
def main(run: str, force_n: float = 0.0, sign: float = 1.0, seconds: float = 20.0) -> list[str]:
    from locomanip.mdp.math import quat_rotate_inv
    from locomanip.rl import checkpoint as ckpt_io
    from locomanip.rl.policy import load_actor
    from locomanip.scenarios.training import pinned_env
    from locomanip.transforms import POLICY_OBS_KEY

    ck = ckpt_io.load(run)
    n = len(VX) * PER
    vx = torch.tensor(VX).repeat_interleave(PER)
    env = pinned_env(ck, vx, torch.zeros(n), force_n, sign, seconds, seed=5, overrides=("env.num_threads=1",))
    base = env.base_env
    actor = load_actor(ck)
    td = env.reset()
    steps = round(seconds / base.step_dt_s)
    v = []
    for _ in range(steps):
        td["action"] = actor.net(td[POLICY_OBS_KEY])[0]
        td = env.step(td)["next"]
        s = base.state
        v.append(quat_rotate_inv(s.root_quat_w, s.root_lin_vel_w)[:, :2].clone())
    v = torch.stack(v)  # [T, n, 2]
    cmd = torch.stack((vx, torch.zeros(n)), -1)
    inst = (v - cmd).norm(dim=-1).mean(0)  # [n]
    win = round(WINDOW_S / base.step_dt_s)
    slow = (v[: steps // win * win].unflatten(0, (-1, win)).mean(1) - cmd).norm(dim=-1).mean(0)
    rows = []
    for i, c in enumerate(VX):
        sl = slice(i * PER, (i + 1) * PER)
        rows.append(f"| {run.rstrip('/').split('/')[-1]} | {ck['iteration']} | {force_n:g} | {c:+.1f} | "
                    f"{v[:, sl, 0].mean():+.3f} | {inst[sl].mean():.3f} | {slow[sl].mean():.3f} | "
                    f"{v[:, sl, 1].abs().mean():.3f} |")  # fmt: skip
    return rows


if __name__ == "__main__":
    keys = ("f=", "sign=")
    opts = {a.split("=", 1)[0]: float(a.split("=", 1)[1]) for a in sys.argv[1:] if a.startswith(keys)}
    print("| run | iteration | f* [N] | v*_x [m/s] | mean v_x | lin error | 1 s-mean error | mean abs v_y |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for r in (a for a in sys.argv[1:] if not a.startswith(keys)):
        print("\n".join(main(r, force_n=opts.get("f", 0.0), sign=opts.get("sign", 1.0))))
