"""Does a lower-stage checkpoint step? A 5 s rollout of 32 envs on the nominal model at
v* = 0.5 m/s, w* = 0, f* = 0, arms moving fully, deterministic policy; prints one markdown row:
run | iteration | env steps | peak foot lift [cm] | knee range [rad] | contact share | steps/s.

    python scripts/lower_gait_probe.py runs/lower/jointref_w5_phase5

Peak foot lift: the mean over feet and envs of the highest foot-body height above its 3.5 cm
standing height; knee range: max - min knee angle; contact share: the fraction of foot-steps in
contact (0.55 for the gait clock's stance); steps/s: touchdowns after >= 0.1 s in the air, both
feet (the eval's ``touchdowns_per_s``; 2.5 for the 0.8 s clock).
"""

import sys

import torch


def main(run: str, num_envs: int = 32, seconds: float = 5.0) -> str:
    from omegaconf import OmegaConf

    from locomanip.config import compose, to_typed
    from locomanip.envs import make_training_env
    from locomanip.rl import checkpoint as ckpt_io
    from locomanip.rl.policy import load_actor
    from locomanip.robot import g1
    from locomanip.stages.lower import step_touchdowns
    from locomanip.transforms import POLICY_OBS_KEY

    ck = ckpt_io.load(run)
    saved = OmegaConf.create(ck["config_yaml"]).stage
    over = ["stage=lower", f"env.num_envs={num_envs}", "stage.randomization.enabled=false",
            "stage.upper_ramp_iterations=0", "stage.disturbance_ramp_iterations=0",
            f"stage.action_scale={saved.action_scale}", f"stage.gait.enabled={str(saved.gait.enabled).lower()}",
            f"stage.policy_obs=[{','.join(saved.policy_obs)}]", f"stage.critic_obs=[{','.join(saved.critic_obs)}]"]  # fmt: skip
    env = make_training_env(to_typed(compose(over)), seed=3)
    base = env.base_env
    next(t for t in env.transform.transforms if hasattr(t, "rule")).rule.fixed = (0.0, 1.0)
    base.task.command("velocity").fixed = (torch.full((num_envs,), 0.5), torch.zeros(num_envs))
    actor = load_actor(run)
    knees = [g1.JOINT_NAMES.index(f"{s}_knee_joint") for s in ("left", "right")]
    feet = base.task.event_manager["feet"]
    td = env.reset()
    z, q, contact, steps = [], [], [], torch.zeros(num_envs)
    n = round(seconds / base.step_dt_s)
    with torch.no_grad():
        for _ in range(n):
            td["action"] = actor.net(td[POLICY_OBS_KEY])[0]
            td = env.step(td)["next"]
            z.append(base.state.foot_pos_w()[..., 2].clone())
            q.append(base.state.joint_pos[:, knees].clone())
            contact.append(feet.contact.clone())
            steps += step_touchdowns(feet)
    z, q, contact = torch.stack(z), torch.stack(q), torch.stack(contact)
    lift_cm = 100 * (z.amax(0).mean() - 0.035)
    knee = (q.amax(0) - q.amin(0)).mean()
    return (f"| {run.rstrip('/').split('/')[-1]} | {ck['iteration']} | {ck['env_steps'] / 1e6:.2f} M | {lift_cm:.1f} | "
            f"{knee:.2f} | {contact.mean():.2f} | {steps.mean() / (n * base.step_dt_s):.2f} |")  # fmt: skip


if __name__ == "__main__":
    for r in sys.argv[1:]:
        print(main(r))
