"""The letters on the fixed torso (the upper stage's env, no lower policy), for diagnosis.

    python scripts/letters_probe.py upper=<ref> [query=joint|per_arm] [pair=letters|mirrored_t] [orientation=forward|reset]

``pair=mirrored_t`` gives the right hand the mirror image of the left hand's T in place of the J:
a goal pair of the kind Alg. 1 draws (docs/results.md, seventh session). Prints the path RMS
and coverage RMS [cm] of each hand.
"""

from __future__ import annotations

import sys

import numpy as np
import torch

from locomanip.scenarios import letters as sc
from locomanip.scenarios.base import TRANSIENT_S
from locomanip.scenarios.training import stage_env
from locomanip.rl.per_arm import PerArmQuery
from locomanip.rl.policy import load_actor
from locomanip.transforms import POLICY_OBS_KEY


def main(argv: list[str]) -> dict:
    a = dict(s.split("=", 1) for s in argv)
    upper, query, pair = a.get("upper", "pretrained:upper_precise"), a.get("query", "per_arm"), a.get("pair", "letters")
    trace_s = float(a.get("trace_s", 8.0))
    cfg, ckpt, make = stage_env(upper, [])
    cfg.stage.episode_length_s = 100.0
    env = make(cfg, seed=0)
    base = env.base_env
    goal = base.task.command("hand_goal")
    goal.period_steps, goal.move_s = 10**9, (0.0, 0.0)  # the probe sets the goals itself
    actor = load_actor(ckpt)
    net = PerArmQuery(actor.net, actor.obs_keys, actor.obs_dims) if query == "per_arm" else actor.net
    paths = sc.letter_paths()
    if pair == "mirrored_t":
        paths["right"] = paths["left"] * np.array([1.0, -1.0, 1.0])
    td = env.reset()
    quat = sc.letter_goal_quat(base.state.hand_quat_torso()[0], a.get("orientation", "forward"))
    ns, nt = round(TRANSIENT_S / base.step_dt_s), round(trace_s / base.step_dt_s)
    hand = {"left": [], "right": []}
    with torch.no_grad():
        for k in range(ns + nt):
            goal.pos[0] = sc.letter_goal_pos(paths, max(0, k - ns) / nt)
            goal.quat[0] = quat
            td["action"] = net(td[POLICY_OBS_KEY])[0]
            td = env.step(td)["next"]
            if k >= ns:
                p = base.state.hand_pos_torso()[0].numpy()
                hand["left"].append(p[0])
                hand["right"].append(p[1])
    out = {side: [round(100 * v, 2) for v in sc.path_errors(np.asarray(hand[side]), paths[side])]
           for side in ("left", "right")}  # fmt: skip
    print({"upper": upper, "query": query, "pair": pair, **out})
    return out


if __name__ == "__main__":
    main(sys.argv[1:])
