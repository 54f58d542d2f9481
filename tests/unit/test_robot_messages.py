"""The G1's low-level messages as the robot expects them: the CRC against the vendor's own word
loop and the standard's check value, the struct images' sizes, a LowCmd whose CRC checks and
one whose CRC does not, the wireless remote's bytes."""

from __future__ import annotations

import os
import struct

import numpy as np
import pytest

pytest.importorskip("cyclonedds")

from locomanip.deploy.robot import codec, crc, remote
from locomanip.deploy.robot import messages as msgs
from locomanip.deploy.robot.fsm import Command, Mode


def test_the_crc_is_crc32_mpeg2_and_equals_the_vendors_word_loop():
    assert crc.crc32_mpeg2(b"123456789") == 0x0376E6E7  # the catalogue's check value of CRC-32/MPEG-2
    rng = np.random.default_rng(0)
    for size in (8, 1004, 2092):
        image = rng.integers(0, 256, size, dtype=np.uint8).tobytes()
        words = np.frombuffer(image[: size - 4], dtype="<u4").tolist()
        assert crc.crc32_image(image) == crc.crc32_words_bitwise(words)


def test_the_struct_images_have_the_robots_sizes():
    assert struct.calcsize(crc.LOWCMD_FORMAT) == 1004 and struct.calcsize(crc.LOWSTATE_FORMAT) == 2092
    assert len(msgs.LowCmd_().motor_cmd) == len(msgs.LowState_().motor_state) == 35
    assert msgs.LowCmd_.__idl_typename__ == "unitree_hg.msg.dds_.LowCmd_"
    assert msgs.LowState_.__idl_typename__ == "unitree_hg.msg.dds_.LowState_"


def _command(n=29, q=0.1):
    return Command(Mode.RUN, np.full(n, q), np.zeros(n), np.zeros(n), np.full(n, 40.0), np.full(n, 1.0))


def test_a_lowcmd_carries_its_crc_and_a_changed_field_breaks_it():
    m = codec.lowcmd(_command(), np.arange(29), mode_machine=5)
    assert codec.crc_ok(m) and m.mode_machine == 5
    assert [c.mode for c in m.motor_cmd] == [1] * 29 + [0] * 6  # the 6 unused slots stay disabled
    again = msgs.LowCmd_.deserialize(m.serialize())  # what the robot receives
    assert codec.crc_ok(again)
    again.motor_cmd[3].kp = 41.0
    assert not codec.crc_ok(again)


def test_a_non_finite_command_is_never_built():
    bad = _command()
    bad.q[7] = np.nan
    with pytest.raises(ValueError, match="non-finite motor command"):
        codec.lowcmd(bad, np.arange(29), 5)


def test_a_lowstate_round_trips_into_the_state_machines_sample():
    q = np.linspace(-0.5, 0.5, 29)
    s = codec.lowstate(q, 2 * q, 3 * q, [1.0, 0.0, 0.0, 0.0], [0.1, 0.2, 0.3], [0.0, 0.0, 9.81], 1234,
                       remote.Remote(frozenset({"A"})).encode())  # fmt: skip
    got = msgs.LowState_.deserialize(s.serialize())
    assert codec.crc_ok(got)
    slots = np.arange(29)[::-1]  # a controller whose joints run the other way round
    sample = codec.sample(got, slots, t_s=1.5)
    np.testing.assert_allclose(sample.q, q[::-1].astype(np.float32))
    np.testing.assert_allclose(sample.imu_gyro, [0.1, 0.2, 0.3], rtol=1e-6)
    assert remote.decode(sample.remote).buttons == {"A"}


def test_the_remote_bytes_decode_to_buttons_sticks_and_actions():
    r = remote.Remote(frozenset({"L2", "B"}), lx=0.25, rx=-0.5, ly=1.0)
    raw = r.encode()
    assert len(raw) == 40 and raw[2:4] == struct.pack("<H", (1 << 5) | (1 << 9))
    back = remote.decode(list(raw))  # LowState carries it as a list of uint8
    assert back.buttons == {"L2", "B"} and (back.lx, back.rx, back.ly) == (0.25, -0.5, 1.0)
    assert remote.actions(back) == {"estop"}
    assert remote.actions(remote.Remote(frozenset({"select"}))) == {"estop"}
    assert remote.actions(remote.Remote(frozenset({"start"}))) == {"start"}
    assert remote.velocity(back, lin_range=(-0.6, 1.0), ang_range=(-1.0, 1.0)) == (1.0, 0.5)
    with pytest.raises(ValueError, match="unknown buttons"):
        remote.Remote(frozenset({"Z"})).encode()
    assert remote.decode(os.urandom(3)).buttons == frozenset()  # too short: nothing pressed


def test_metadata_of_another_robot_is_refused_in_one_line():
    with pytest.raises(ValueError, match=r"joints \['arm_joint_1'\] are not G1 motors"):
        codec.motor_slots(["left_hip_pitch_joint", "arm_joint_1"])


def test_the_bridge_refuses_bad_options_in_one_line():
    from locomanip.deploy.robot.bridge import BridgeArgs

    cases = {"scene": ("moon", "scene='moon'; allowed"), "drop": (1.0, "drop=1.0; allowed: 0 <= drop < 1"),
             "remote": ("Z@1", "remote button 'Z'; allowed"), "fault": ("fire@2", "fault='fire'; allowed: limit@<t>"),
             "payload": ("4kg", "payload='4kg'; expected <kg>@<seconds>"), "grasp": (2.0, "grasp=2.0 needs a cart scene"),
             "pause": ("a:b", "pause='a:b'; expected <t0>:<t1> in seconds")}  # fmt: skip
    for key, (value, message) in cases.items():
        with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)").replace(".", r"\.")):
            BridgeArgs(**{key: value})


def test_the_cart_numbers_over_dds_follow_the_scenarios_definitions():
    """From the bridge's log: x0 at the grasp (2 s), the drive from the cart's first motion
    faster than 0.05 m/s, its displacement 10 s into the drive and at the end."""
    from locomanip.deploy.sim2sim import _cart_numbers

    t = np.arange(0, 20, 0.02)
    x = np.where(t < 5.0, 1.0, 1.0 + 0.3 * (t - 5.0))  # still until 5 s, then 0.3 m/s
    hand_z = np.full((len(t), 2), 0.95)
    out = _cart_numbers(t, x, hand_z)
    assert out["moving_since_s"] == pytest.approx(5.0, abs=0.03)
    assert out["cart_displacement_10s_m"] == pytest.approx(3.0, abs=0.02)
    assert out["cart_displacement_m"] == pytest.approx(0.3 * (t[-1] - 5.0), abs=1e-9)
    from locomanip.robot import cart

    assert out["hand_height_error_m"] == pytest.approx(abs(0.95 - cart.BAR_HEIGHT_M))
