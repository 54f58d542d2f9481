"""Does a lower-stage checkpoint step? A 5 s rollout of 32 envs on the nominal model at
v* = 0.5 m/s, w* = 0, f* = 0, arms moving fully, deterministic policy; prints one markdown row:
run | iteration | env steps | peak foot lift [cm] | knee range [rad] | contact share | steps/s |
forward speed [m/s] | net yaw rate [rad/s] | mean |w_z| [rad/s] | hand error [cm].

    python scripts/lower_gait_probe.py runs/lower/walk_fine6019_ang2 [vx=1.0] [wz=1.0] [f=20]

f=<N> pushes with that force (its reaction on the torso, as in training); the falls are not
counted here (the eval's fall_rate is).

Peak foot lift: the mean over feet and envs of the highest foot-body height above its 3.5 cm
standing height; knee range: max - min knee angle; contact share: the fraction of foot-steps in
contact (0.55 for the gait clock's stance); steps/s: touchdowns after >= 0.1 s in the air, both
feet (the eval's ``touchdowns_per_s``; 2.5 for the 0.8 s clock). Forward speed: the pelvis'
world displacement along its initial heading over the last 3 s, divided by 3 s (0.5 when it
tracks); net yaw rate: the heading's total change over the same 3 s / 3 s (0 when it walks
straight; under wz=<rad/s> signed, w* when it turns as told); mean |w_z|: the gyro's instantaneous |yaw rate|, what the eval's ang error sees at
w* = 0 (a sway of the pelvis counts here, not in the net rate); hand error: the frozen upper
policy's mean palm position error against its goals (torso frame) over the whole rollout,
goal switches included.
"""

import sys

import torch


def main(run: str, num_envs: int = 32, seconds: float = 5.0, vx: float = 0.5, wz: float = 0.0,
         force_n: float = 0.0) -> str:
    from locomanip.mdp.force import heading_w
    from locomanip.rl import checkpoint as ckpt_io
    from locomanip.rl.policy import load_actor
    from locomanip.robot import g1
    from locomanip.scenarios.training import pinned_env
    from locomanip.stages.lower import step_touchdowns
    from locomanip.transforms import POLICY_OBS_KEY

    ck = ckpt_io.load(run)
    env = pinned_env(ck, torch.full((num_envs,), vx), torch.full((num_envs,), wz), force_n, 1.0, seconds, seed=3)  # a push
    base = env.base_env
    actor = load_actor(ck)
    knees = [g1.JOINT_NAMES.index(f"{s}_knee_joint") for s in ("left", "right")]
    feet = base.task.event_manager["feet"]
    td = env.reset()
    base.task.command("hand_goal").metrics()  # drop what the reset logged
    z, q, contact, steps = [], [], [], torch.zeros(num_envs)
    n = round(seconds / base.step_dt_s)
    n_tail = round(3.0 / base.step_dt_s)
    xy, yaw, wz_abs = [], [], []
    with torch.no_grad():
        for _ in range(n):
            td["action"] = actor.net(td[POLICY_OBS_KEY])[0]
            td = env.step(td)["next"]
            z.append(base.state.foot_pos_w()[..., 2].clone())
            q.append(base.state.joint_pos[:, knees].clone())
            contact.append(feet.contact.clone())
            steps += step_touchdowns(feet)
            h = heading_w(base.state.root_quat_w)
            xy.append(base.state.root_pos_w[:, :2].clone())
            yaw.append(torch.atan2(h[:, 1], h[:, 0]))
            wz_abs.append(base.state.base_ang_vel_b[:, 2].abs())
    z, q, contact = torch.stack(z), torch.stack(q), torch.stack(contact)
    lift_cm = 100 * (z.amax(0).mean() - 0.035)
    knee = (q.amax(0) - q.amin(0)).mean()
    xy, yaw = torch.stack(xy)[-n_tail:], torch.stack(yaw)[-n_tail:]
    h0 = torch.stack((yaw[0].cos(), yaw[0].sin()), -1)
    fwd = ((xy[-1] - xy[0]) * h0).sum(-1).mean() / 3.0
    dyaw = torch.diff(yaw, dim=0)
    dyaw = torch.atan2(dyaw.sin(), dyaw.cos())  # unwrap
    # at w* = 0 any drift counts (abs); under a turn command the signed rate, to hold against w*
    net_yaw = (dyaw.sum(0).abs() if wz == 0 else dyaw.sum(0)).mean() / 3.0
    wz_mean_abs = torch.stack(wz_abs)[-n_tail:].mean()
    hand_cm = 100 * base.task.command("hand_goal").metrics()["position_error_m"]
    return (f"| {run.rstrip('/').split('/')[-1]} | {ck['iteration']} | {ck['env_steps'] / 1e6:.2f} M | {lift_cm:.1f} | "
            f"{knee:.2f} | {contact.mean():.2f} | {steps.mean() / (n * base.step_dt_s):.2f} | "
            f"{fwd:.2f} | {net_yaw:.2f} | {wz_mean_abs:.2f} | {hand_cm:.1f} |")  # fmt: skip


if __name__ == "__main__":
    # vx=<m/s>, wz=<rad/s> and f=<N> anywhere on the line set the command (0.5 m/s, 0 rad/s, 0 N)
    keys = ("vx=", "wz=", "f=")
    opts = {a.split("=", 1)[0]: float(a.split("=", 1)[1]) for a in sys.argv[1:] if a.startswith(keys)}
    for r in (a for a in sys.argv[1:] if not a.startswith(keys)):
        print(main(r, vx=opts.get("vx", 0.5), wz=opts.get("wz", 0.0), force_n=opts.get("f", 0.0)))
