"""TorchRL transforms between the learner and ``G1Env``, composed with
``TransformedEnv(base, Compose(...))``. Each owns one step of the data flow:

- ``observation_groups``: the policy's and the critic's input vectors from named keys
  (the critic may read privileged keys the policy never sees);
- ``FrozenPolicyAction``: a frozen actor fills its joints of the action (IsaacLab's
  PreTrainedPolicyAction); the learner's action spec shrinks to what it still outputs;
- ``DeltaGoal``: the composition F of Sec. III-D, adding a^h to the height, roll and pitch of
  both hands' world-frame goal before a frozen upper policy reads it;
- ``HeadingGoalToTorso``: the composed heading-frame hand goal in the torso frame, for the
  frozen upper policy, from the robot's current torso pose;
- ``ForceCommand``: samples f*, exposes it as an observation, sends its reaction wrench to
  the env in the action tensordict, and keeps its curriculum state (checkpointed).
"""

from locomanip.transforms.delta_goal import DeltaGoal
from locomanip.transforms.force_command import ForceCommand, ForceRule
from locomanip.transforms.frozen_policy import FrozenPolicyAction, FrozenPolicySplit
from locomanip.transforms.goal_frames import HeadingGoalToTorso
from locomanip.transforms.obs_groups import CRITIC_OBS_KEY, POLICY_OBS_KEY, observation_groups

__all__ = [
    "CRITIC_OBS_KEY", "POLICY_OBS_KEY", "DeltaGoal", "ForceCommand", "ForceRule", "FrozenPolicyAction", "FrozenPolicySplit",
    "HeadingGoalToTorso", "observation_groups",
]  # fmt: skip
