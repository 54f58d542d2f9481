"""The lower-body force command's rule (paper Sec. III-C, Eq. force sampling and the curriculum
condition C): what ``transforms.ForceCommand`` samples, where the reaction goes, and when
f_max grows. Pure tensor functions first (tested against the equations), then the rule that
binds them to a ``G1Env``.

Decisions (issue 9):
- f_max is **per env** by default (``stage.force.scope=env``): each env's curriculum advances
  on its own cycles, as terrain levels do in rsl_rl/IsaacLab. ``scope=global`` (ours) keeps one
  f_max for the batch and applies the same update to it, once in a step in which any ended
  cycle meets C. Why both: per env, the mean f_max needs every env to pass 20 cycles for 40 N,
  and only cycles whose command can cover 4 m (|v*_x| >= 0.4 m/s, little turning) can pass, so
  on a CPU budget it barely moves (0.004 N at 69 M env steps). But nothing about an env persists
  between its cycles (commands, forces and randomisation are redrawn), so a pass says what the
  *policy* can do at that force, not what the env can; globally f_max follows the policy, at
  most +2 N per cycle length (C_force fails for cycles drawn before a raise), and stalls at the
  force where no cycle at f_max passes any more.
- The reaction on the torso is horizontal, ``-s * f* * e_heading`` (world frame), where
  ``e_heading`` is the pelvis' yaw direction and ``s`` the sign of the exerted force: +1 push
  (the robot pushes forward, the reaction pushes it back, it leans forward), -1 pull.
  While walking, ``s = sign(v*_x)`` (force opposite the motion, Newton's third law as the
  paper says); at ``v*_x = 0`` ``s`` is drawn +-1 with probability 1/2 per cycle and exposed
  in G^l as ``force_sign`` (an extension: the paper's cart experiments start both a push and a
  pull at rest).
"""

from __future__ import annotations

import torch

# Eq. (force sampling): u <= 0.1 -> 0; 0.1 < u <= 0.5 -> U(0, f_max); u > 0.5 -> f_max
P_ZERO, P_UNIFORM = 0.1, 0.4


def sample_force(f_max: torch.Tensor, gen: torch.Generator, p_zero: float = P_ZERO,
                 p_uniform: float = P_UNIFORM) -> torch.Tensor:  # fmt: skip
    """f* [n] for per-env bounds ``f_max`` [n]."""
    u = torch.rand(f_max.shape, generator=gen)
    uniform = torch.rand(f_max.shape, generator=gen) * f_max
    return torch.where(u <= p_zero, torch.zeros_like(f_max),
                       torch.where(u <= p_zero + p_uniform, uniform, f_max))  # fmt: skip


def mix_uniform(force: torch.Tensor, p_mix: float, cap_n: float, gen: torch.Generator) -> torch.Tensor:
    """Ours (``stage.force.mix_prob``): each cycle's f* is replaced, with probability ``p_mix``,
    by a draw from U(0, cap_n), the no-curriculum ablation's distribution. ``p_mix = 0`` draws
    nothing, so the paper's runs keep their random stream."""
    if p_mix <= 0:
        return force
    u = torch.rand(force.shape, generator=gen)
    wide = torch.rand(force.shape, generator=gen) * cap_n
    return torch.where(u < p_mix, wide, force)


def extra_zero(force: torch.Tensor, p_zero: float, gen: torch.Generator) -> torch.Tensor:
    """Ours (``stage.force.zero_prob``): each cycle's f* is set to 0 with probability ``p_zero``,
    on top of the paper's 0.1, so the policy walks without force (sign input 0 under
    ``sign_obs=with_force``) more often. ``p_zero = 0`` draws nothing (the paper's stream)."""
    if p_zero <= 0:
        return force
    return torch.where(torch.rand(force.shape, generator=gen) < p_zero, torch.zeros_like(force), force)


def curriculum_condition(lin_err_mean, ang_err_mean, displacement_m, force, f_max, eps_lin=0.3,
                         eps_ang=0.45, eps_dis=4.0) -> dict[str, torch.Tensor]:  # fmt: skip
    """C = C_lin & C_ang & C_dis & C_force over one command cycle, per env (bool tensors)."""
    c = {
        "lin": lin_err_mean < eps_lin,
        "ang": ang_err_mean < eps_ang,
        "dis": displacement_m > eps_dis,
        "force": force >= f_max,  # f* = f_max (sampled at its bound)
    }
    c["all"] = c["lin"] & c["ang"] & c["dis"] & c["force"]
    return c


def update_f_max(f_max: torch.Tensor, condition: torch.Tensor, step_n: float = 2.0,
                 cap_n: float = 50.0) -> torch.Tensor:  # fmt: skip
    """f_max_{t+1} = min(f_max_t + delta_f, f_max_cap) where C holds, else f_max_t."""
    return torch.where(condition, (f_max + step_n).clamp(max=cap_n), f_max)


def reaction_wrench(force: torch.Tensor, sign: torch.Tensor, heading_w: torch.Tensor) -> torch.Tensor:
    """[N, 1, 6] world-frame wrench on the torso: -sign * f* along the heading, no torque."""
    w = torch.zeros(force.shape[0], 1, 6)
    w[:, 0, 0:2] = -(sign * force)[:, None] * heading_w
    return w


def cart_load(force: torch.Tensor, sign: torch.Tensor, resistance_scale: torch.Tensor, mass_kg: torch.Tensor,
              accel_fwd: torch.Tensor) -> torch.Tensor:  # fmt: skip
    """Ours (``stage.force.load_*``): the force [N] a held cart exerts against the robot along
    its heading, for ``reaction_wrench`` with sign +1: its resistance s f* r (the commanded
    force scaled by r, the share of f* the cart really resists with) plus its inertia m a (it
    pushes back while the robot speeds up, pulls it on while it slows down). Where f* = 0 the
    robot holds nothing: no load."""
    return torch.where(force > 0, sign * force * resistance_scale + mass_kg * accel_fwd, torch.zeros_like(force))


def heading_w(root_quat_w: torch.Tensor) -> torch.Tensor:
    """Unit xy direction [N, 2] of the pelvis' x-axis projected on the ground."""
    w, x, y, z = root_quat_w.unbind(-1)
    hx, hy = 1 - 2 * (y * y + z * z), 2 * (x * y + w * z)
    h = torch.stack((hx, hy), -1)
    return h / h.norm(dim=-1, keepdim=True).clamp_min(1e-9)


class LowerForceRule:
    """The ``ForceRule`` of the lower stage. Reads the robot from the base env and the
    velocity command from ``env.task.command(velocity_command)`` (``lin_vel_x``,
    ``ang_vel_z``, [N] each). Keeps per-cycle sums for the condition and the shares of cycles
    meeting each condition (``metrics``)."""

    SAMPLINGS = ("paper", "max", "uniform")

    def __init__(self, env, velocity_command: str = "velocity", eps_lin: float = 0.3, eps_ang: float = 0.45,
                 eps_dis_m: float = 4.0, step_n: float = 2.0, cap_n: float = 50.0, sampling: str = "paper",
                 curriculum: bool = True, mix_prob: float = 0.0, zero_prob: float = 0.0,
                 load_mass_kg: tuple[float, float] = (0.0, 0.0), load_resistance_scale: tuple[float, float] = (1.0, 1.0),
                 load_filter_s: float = 0.1) -> None:  # fmt: skip
        """``sampling``: ``paper`` (Eq. force sampling), ``max`` (f* = f_max always: the
        no-sampling ablation), ``uniform`` (f* ~ U(0, f_max): with ``curriculum=False`` and
        f_max at the cap, the no-curriculum ablation). ``curriculum=False`` never moves f_max.
        ``mix_prob`` (ours, 0 = the paper): the share of cycles whose f* is drawn from
        U(0, cap_n) whatever f_max is (``mix_uniform``). Such a cycle meets C_force when its
        draw is at or above f_max: the robot then did at least what the curriculum asks.
        ``zero_prob`` (ours, 0 = the paper): the share of cycles set to f* = 0 after that
        (``extra_zero``); such a cycle never meets C_force."""
        if sampling not in self.SAMPLINGS:
            raise ValueError(f"stage.force.sampling={sampling!r}; allowed: {list(self.SAMPLINGS)}")
        if not 0.0 <= mix_prob <= 1.0:
            raise ValueError(f"stage.force.mix_prob={mix_prob!r}; allowed: a probability in [0, 1]")
        if not 0.0 <= zero_prob <= 1.0:
            raise ValueError(f"stage.force.zero_prob={zero_prob!r}; allowed: a probability in [0, 1]")
        for key, (lo, hi), least in (("load_mass_kg", load_mass_kg, 0.0),
                                     ("load_resistance_scale", load_resistance_scale, 0.0)):  # fmt: skip
            if not least <= lo <= hi:
                raise ValueError(f"stage.force.{key}={[lo, hi]!r}; allowed: [lo, hi] with {least} <= lo <= hi")
        if not load_filter_s > 0:
            raise ValueError(f"stage.force.load_filter_s={load_filter_s!r}; allowed: > 0 (seconds)")
        self.load_mass_range, self.load_scale_range = tuple(load_mass_kg), tuple(load_resistance_scale)
        # the cart load is on when it can differ from the paper's constant reaction; off, no
        # draws are made, so the paper's runs keep their random stream
        self.cart = self.load_mass_range != (0.0, 0.0) or self.load_scale_range != (1.0, 1.0)
        self.load_filter_s = float(load_filter_s)
        self.mix_prob, self.zero_prob = float(mix_prob), float(zero_prob)
        self.sampling, self.curriculum = sampling, curriculum
        self.fixed: tuple[float, float] | None = None  # eval: (f* [N], sign) for every env
        self.env, self.velocity_command = env, velocity_command
        self.eps = (eps_lin, eps_ang, eps_dis_m)
        self.step_n, self.cap_n = step_n, cap_n
        n = env.num_envs
        self.sign = torch.ones(n)
        self.lin_sum, self.ang_sum, self.steps = torch.zeros(n), torch.zeros(n), torch.zeros(n)
        self.start_xy = torch.zeros(n, 2)
        # the cart load's per-cycle draws and its acceleration filter state
        self.load_mass, self.load_scale = torch.zeros(n), torch.ones(n)
        self.v_fwd_prev, self.accel_fwd = torch.zeros(n), torch.zeros(n)
        self.counts = {k: 0 for k in ("cycles", "lin", "ang", "dis", "force", "all")}

    def _vel_cmd(self):
        c = self.env.task.command(self.velocity_command)
        return c.lin_vel_x, c.ang_vel_z

    def sample(self, n, f_max, gen):
        if self.fixed is not None:
            return torch.full((n,), float(self.fixed[0]))
        if self.sampling == "max":
            f = f_max.clone()
        elif self.sampling == "uniform":
            f = torch.rand(f_max.shape, generator=gen) * f_max
        else:
            f = sample_force(f_max, gen)
        return extra_zero(mix_uniform(f, self.mix_prob, self.cap_n, gen), self.zero_prob, gen)

    def start_cycle(self, ids: torch.Tensor, gen: torch.Generator) -> None:
        vx, _ = self._vel_cmd()
        rest = vx[ids] == 0
        coin = torch.where(torch.rand(ids.numel(), generator=gen) < 0.5, 1.0, -1.0)
        self.sign[ids] = torch.where(rest, coin, torch.sign(vx[ids]))
        if self.fixed is not None:
            self.sign[ids] = float(self.fixed[1])
        self.lin_sum[ids] = self.ang_sum[ids] = self.steps[ids] = 0.0
        self.start_xy[ids] = self.env.state.root_pos_w[ids, :2]
        if self.cart:
            n = ids.numel()
            (m0, m1), (r0, r1) = self.load_mass_range, self.load_scale_range
            self.load_mass[ids] = m0 + (m1 - m0) * torch.rand(n, generator=gen)
            self.load_scale[ids] = r0 + (r1 - r0) * torch.rand(n, generator=gen)
            fresh = ids[self.env.episode_step[ids] == 0]  # a reset, not a new cycle mid-episode
            self.v_fwd_prev[fresh] = self._forward_speed()[fresh]
            self.accel_fwd[fresh] = 0.0

    def _forward_speed(self) -> torch.Tensor:
        """[N] the pelvis' world velocity along its heading [m/s]."""
        s = self.env.state
        return (s.root_lin_vel_w[:, :2] * heading_w(s.root_quat_w)).sum(-1)

    def wrench(self, td, force):
        h = heading_w(self.env.state.root_quat_w)
        if not self.cart:
            return reaction_wrench(force, self.sign, h)
        # the pelvis' forward acceleration over the last policy step, low-passed: the stepping
        # sways the pelvis at the gait frequency, which a cart on a compliant grip only partly
        # returns (and an unfiltered m a fed back one step late would be unstable for m >> M)
        v = self._forward_speed()
        dt = self.env.step_dt_s
        a = (v - self.v_fwd_prev) / dt
        self.v_fwd_prev = v
        self.accel_fwd += min(1.0, dt / self.load_filter_s) * (a - self.accel_fwd)
        load = cart_load(force, self.sign, self.load_scale, self.load_mass, self.accel_fwd)
        return reaction_wrench(load, torch.ones_like(load), h)

    def on_step(self, next_td, command) -> None:
        vx, wz = self._vel_cmd()
        s = self.env.state
        # v* = (v*_x, 0) in the heading frame; v the root velocity in the same frame
        h = heading_w(s.root_quat_w)
        v_w = s.root_lin_vel_w[:, :2]
        v_fwd = (v_w * h).sum(-1)
        v_lat = h[:, 0] * v_w[:, 1] - h[:, 1] * v_w[:, 0]
        self.lin_sum += torch.sqrt((vx - v_fwd) ** 2 + v_lat**2)
        self.ang_sum += (wz - s.base_ang_vel_b[:, 2]).abs()
        self.steps += 1

    def on_cycle_end(self, ids, command):
        steps = self.steps[ids].clamp_min(1)
        disp = (self.env.state.root_pos_w[ids, :2] - self.start_xy[ids]).norm(dim=-1)
        c = curriculum_condition(self.lin_sum[ids] / steps, self.ang_sum[ids] / steps, disp,
                                 command.force[ids], command.f_max[ids], *self.eps)  # fmt: skip
        self.counts["cycles"] += ids.numel()
        for k in ("lin", "ang", "dis", "force", "all"):
            self.counts[k] += int(c[k].sum())
        if not self.curriculum:
            return command.f_max[ids]
        return update_f_max(command.f_max[ids], c["all"], self.step_n, self.cap_n)

    def state_dict(self) -> dict:
        return {k: getattr(self, k).clone() for k in ("sign", "lin_sum", "ang_sum", "steps", "start_xy", "load_mass",
                                                       "load_scale", "v_fwd_prev", "accel_fwd")}  # fmt: skip

    def load_state_dict(self, state: dict) -> None:
        for k, v in state.items():  # (checkpoints from before the cart load lack its keys)
            getattr(self, k).copy_(v)

    def metrics(self) -> dict[str, float]:
        n = max(1, self.counts["cycles"])
        out = {f"curriculum/share_{k}": self.counts[k] / n for k in ("lin", "ang", "dis", "force", "all")}
        out["curriculum/cycles"] = self.counts["cycles"]
        self.counts = dict.fromkeys(self.counts, 0)
        return out
