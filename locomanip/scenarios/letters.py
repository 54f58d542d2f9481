"""``letters``: the LED figure. The robot stands under the lower policy at a zero command (no
delta) while the upper policy's goals trace a letter with each hand (default a "T" left and a
"J" right; any polyline of ``conf/letters.yaml`` or ``letters_file=``), in the plane x = 0.35 m
ahead of the torso, the palms pointing forward (``orientation``), each arm driven by a per-arm
mirrored query of the upper policy (``query=per_arm``, ``locomanip/rl/per_arm.py``; ``joint``
is the plain query). Measures per hand: the nearest-point RMS from the letter, its coverage,
the error in the letter's plane, and the time-aligned error (hand vs the goal of that instant).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import ClassVar

import numpy as np
import torch

from locomanip.scenarios.base import TRANSIENT_S, Scenario

LETTERS_FILE = Path(__file__).resolve().parents[2] / "conf" / "letters.yaml"
LETTER_PLANE_X_M, LETTER_CENTRE_Y_M = 0.35, 0.2  # the letters' plane ahead of the torso; each hand's centre |y|
SIDES = ("left", "right")
LETTER_ORIENTATIONS = ("forward", "reset")


def letter_shapes(letters_file: str | Path | None = None) -> dict[str, np.ndarray]:
    """Letter name -> its polyline [k, 2] of (y, z) points [m] (``conf/letters.yaml``, or a
    file of the same layout); a point list that is not (y, z) pairs fails naming the letter."""
    import yaml

    path = Path(letters_file) if letters_file else LETTERS_FILE
    if not path.is_file():
        raise ValueError(f"scenario letters: letters_file={str(path)!r} does not exist")
    raw = yaml.safe_load(path.read_text()) or {}
    out = {}
    for name, pts in raw.items():
        a = np.asarray(pts, dtype=np.float64)
        if a.ndim != 2 or a.shape[1] != 2 or len(a) < 2 or not np.isfinite(a).all():
            raise ValueError(f"scenario letters: letter {name!r} in {path}: need a list of at least two [y, z] points")
        out[str(name)] = a
    return out


def letter_paths(n: int = 200, shapes: tuple[str, str] = ("T", "J"), letters_file=None) -> dict[str, np.ndarray]:
    """Polylines [m, 3] in the torso frame, in the plane x = 0.35 m, sampled every 1/n of their
    length with the corners kept: ``shapes[0]`` for the left hand (centred at y = +0.2),
    ``shapes[1]`` for the right (y = -0.2). Keyed by side."""
    defs = letter_shapes(letters_file)
    unknown = [s for s in shapes if s not in defs]
    if unknown:
        raise ValueError(f"scenario letters: unknown letters {unknown}; known: {sorted(defs)} (add one to "
                         f"{LETTERS_FILE.name} or give letters_file=)")  # fmt: skip

    def along(points):
        p = np.asarray(points, dtype=np.float64)
        seg = np.linalg.norm(np.diff(p, axis=0), axis=1)
        s = np.concatenate([[0], np.cumsum(seg)])
        u = np.union1d(np.linspace(0, s[-1], n), s)  # the corners themselves are on the path
        return np.stack([np.interp(u, s, p[:, i]) for i in range(3)], -1)

    out = {}
    for side, name, y0 in zip(SIDES, shapes, (LETTER_CENTRE_Y_M, -LETTER_CENTRE_Y_M)):
        yz = defs[name]
        out[side] = along([[LETTER_PLANE_X_M, y0 + y, 0.0 + z] for y, z in yz])
    return out


def letter_goal_pos(paths: dict[str, np.ndarray], frac: float) -> torch.Tensor:
    """Both hands' goal positions [2, 3] (torso frame) a fraction ``frac`` of the way along
    their letters (left, then right)."""
    pts = [paths[k][min(int(frac * len(paths[k])), len(paths[k]) - 1)] for k in SIDES]
    return torch.as_tensor(np.stack(pts), dtype=torch.float32)


def letter_goal_quat(reset_quat: torch.Tensor, orientation: str = "forward") -> torch.Tensor:
    """Both palms' goal orientation [2, 4] (w, x, y, z, torso frame) while tracing the letters.
    ``reset``: the reset pose's (the palms point 45 deg down). ``forward``: that orientation
    turned by the smallest rotation that points the palm's x-axis (the direction the hand points,
    where the paper's LED sits) along the torso's forward axis, so the light faces the camera in
    front of the robot."""
    if orientation == "reset":
        return reset_quat.clone()
    from locomanip.mdp.math import quat_mul, quat_rotate

    x = quat_rotate(reset_quat, torch.tensor([[1.0, 0.0, 0.0]]).expand(reset_quat.shape[0], 3))
    fwd = torch.tensor([1.0, 0.0, 0.0]).expand_as(x)
    q_align = torch.cat(((1.0 + (x * fwd).sum(-1, keepdim=True)), torch.cross(x, fwd, dim=-1)), -1)
    q_align = q_align / q_align.norm(dim=-1, keepdim=True)
    return quat_mul(q_align, reset_quat)


def _dist_to_polyline(p: np.ndarray, line: np.ndarray) -> np.ndarray:
    a, b = line[:-1], line[1:]
    ab = b - a
    t = np.clip(((p[:, None] - a[None]) * ab[None]).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-12)[None], 0, 1)
    proj = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(p[:, None] - proj, axis=-1).min(axis=1)


def path_errors(hand: np.ndarray, letter: np.ndarray) -> tuple[float, float]:
    """(RMS distance of the hand's points from the letter, RMS distance of the letter's points
    from the hand's path) [m]. The first is the issue's path error; it alone is blind to a hand
    that stays on one stroke (near the letter, but not drawing it), which the second sees."""
    if len(hand) < 2:
        return float("nan"), float("nan")
    d, c = _dist_to_polyline(hand, letter), _dist_to_polyline(letter, hand)
    return float(np.sqrt((d**2).mean())), float(np.sqrt((c**2).mean()))


def plane_rms(hand: np.ndarray, letter: np.ndarray) -> float:
    """The path error of ``hand`` projected onto the letter's plane x = const [m]: what a
    long-exposure photo from the front sees (the depth error left out). The gate is the 3-D
    ``path_errors``; this says how much of it is depth."""
    if len(hand) < 2:
        return float("nan")
    flat = np.column_stack([np.full(len(hand), letter[0, 0]), hand[:, 1:]])
    return path_errors(flat, letter)[0]


def time_aligned_rms(hand: np.ndarray, goal: np.ndarray) -> float:
    """RMS of the hand's distance to the goal point of the same instant (a hand that lags along
    the letter is counted, which the nearest-point RMS does not see)."""
    if len(hand) == 0:
        return float("nan")
    return float(np.sqrt(np.mean(np.sum((np.asarray(hand) - np.asarray(goal)) ** 2, axis=-1))))


@dataclass
class Letters(Scenario):
    name: ClassVar[str] = "letters"
    keys: ClassVar[tuple[str, ...]] = ("lower", "upper", "orientation", "query", "trace_s", "shapes", "letters_file")
    runner: ClassVar[str] = "letters"
    delta: str | None = None
    lower: str | None = "pretrained:lower"
    # the precision fine-tune of pretrained:upper (experiment=upper_precise); the lower and delta
    # stages keep pretrained:upper, the policy they were trained with
    upper: str = "pretrained:upper_precise"
    orientation: str = "forward"
    query: str = "per_arm"
    trace_s: float = 8.0
    shapes: list[str] = field(default_factory=lambda: ["T", "J"])
    letters_file: str | None = None

    def __post_init__(self) -> None:
        from locomanip.rl.per_arm import QUERIES

        if self.orientation not in LETTER_ORIENTATIONS:
            raise ValueError(f"scenario letters: orientation={self.orientation!r}; allowed: {list(LETTER_ORIENTATIONS)}")
        if self.query not in QUERIES:
            raise ValueError(f"scenario letters: query={self.query!r}; allowed: {list(QUERIES)}")
        if len(self.shapes) != 2:
            raise ValueError(f"scenario letters: shapes={list(self.shapes)!r}: two letters, the left hand's then the right's")
        self.paths = letter_paths(shapes=tuple(self.shapes), letters_file=self.letters_file)

    def goal_pos(self, k: int, settle_steps: int, trace_steps: int) -> torch.Tensor:
        """Both hands' goals at step ``k``: the letters' start while settling, then along them."""
        return letter_goal_pos(self.paths, max(0, k - settle_steps) / max(1, trace_steps))

    def run_training(self) -> tuple[dict, dict]:
        """The lower stage's standing loop with the goals written each step."""
        from locomanip.scenarios.training import stage_env, standing_env
        from locomanip.transforms import POLICY_OBS_KEY

        cfg, ckpt, make = stage_env(self.lower, [], self.seed)
        cfg.stage.upper_policy = self.upper
        cfg.stage.upper_query = self.query
        cfg.stage.episode_length_s = TRANSIENT_S + self.trace_s + 2.0
        env, base, goal, actor = standing_env(cfg, ckpt, make, "hand_goal", self.seed)
        td = env.reset()
        quat = letter_goal_quat(base.state.hand_quat_torso()[0], self.orientation)
        settle, steps = round(TRANSIENT_S / base.step_dt_s), round(self.trace_s / base.step_dt_s)
        hand = {"left": [], "right": []}
        aimed = {"left": [], "right": []}  # the goal point at each instant (the time-aligned error's reference)
        fell = False
        with torch.no_grad():
            for k in range(settle + steps):
                goal.pos[0] = self.goal_pos(k, settle, steps)
                goal.quat[0] = quat
                td["action"] = actor.net(td[POLICY_OBS_KEY])[0]
                td = env.step(td)["next"]
                if k >= settle:
                    p = base.state.hand_pos_torso()[0].numpy()
                    for i, side in enumerate(SIDES):
                        hand[side].append(p[i])
                        aimed[side].append(goal.pos[0, i].numpy().copy())
                if bool(td["terminated"][0]):
                    fell = True
                    break
        env.close()
        traces = {"paths": self.paths, "hand": {k: np.asarray(v).reshape(-1, 3) for k, v in hand.items()},
                  "goal": {k: np.asarray(v).reshape(-1, 3) for k, v in aimed.items()}}  # fmt: skip
        return {**self.header(), "fell": fell, **self.measures(traces)}, traces

    def header(self) -> dict:
        return {"scenario": "letters", "seed": self.seed, "upper": self.upper, "orientation": self.orientation,
                "query": self.query, "shapes": list(self.shapes), "plane_x_torso_m": LETTER_PLANE_X_M}  # fmt: skip

    def measures(self, traces: dict) -> dict:
        res = {}
        for name, side in zip(self.shapes, SIDES):
            h, p = traces["hand"][side], self.paths[side]
            res[f"{side}_letter"] = name
            res[f"{side}_rms_m"], res[f"{side}_coverage_rms_m"] = path_errors(h, p)
            res[f"{side}_plane_rms_m"] = plane_rms(h, p)
            res[f"{side}_time_aligned_rms_m"] = time_aligned_rms(h, traces["goal"][side])
        res["rms_worst_m"] = max(res["left_rms_m"], res["right_rms_m"])
        return res

    def plot(self, result: dict, traces: dict, path) -> None:
        from locomanip.scenarios.plots import letters

        letters(result, traces, path)
