"""The CRC the G1 checks on every ``unitree_hg`` LowCmd (and writes on every LowState).

The robot's firmware computes a CRC-32 with polynomial 0x04C11DB7, initial value 0xFFFFFFFF,
no bit reflection and no final XOR, over the message's C struct image (little-endian, 4-byte
aligned) read as 32-bit words, most significant bit first, leaving out the last word (the
``crc`` field itself). Feeding each word's bits MSB first is the same as feeding its four
bytes in big-endian order to the standard CRC-32/MPEG-2; ``crc32_words_bitwise`` is the word
loop as the vendor states it, which the tests hold the fast one against.
"""

from __future__ import annotations

import struct
import zlib

import numpy as np

POLY = 0x04C11DB7
NUM_MOTORS = 35  # motor slots of a unitree_hg message (the G1 29-DoF uses 0..28)

# the C struct images (unitree_hg.msg.dds_): LowCmd_ 1004 bytes, LowState_ 2092 bytes
LOWCMD_FORMAT = "<2B2x" + "B3x5fI" * NUM_MOTORS + "5I"
LOWSTATE_FORMAT = "<2I2B2xI" + "13fh2x" + "B3x4f2hf7I" * NUM_MOTORS + "40B5I"


# CRC-32/MPEG-2 is the bit-reflected twin of zlib's CRC-32: reflect every input byte, run zlib's
# (C speed) with its initial and final inversions undone, and reflect the result
_REFLECT = bytes(int(f"{b:08b}"[::-1], 2) for b in range(256))


def crc32_mpeg2(data: bytes) -> int:
    """CRC-32/MPEG-2 of ``data`` (poly 0x04C11DB7, init 0xFFFFFFFF, no reflection, no xor-out)."""
    inner = ~zlib.crc32(bytes(data).translate(_REFLECT), 0) & 0xFFFFFFFF
    return int(f"{inner:032b}"[::-1], 2)


def crc32_image(image: bytes) -> int:
    """The CRC of a struct image (its last 4 bytes, the crc field, left out)."""
    n = (len(image) // 4 - 1) * 4
    words = np.frombuffer(image[:n], dtype="<u4")
    return crc32_mpeg2(words.astype(">u4").tobytes())  # each word's bytes, most significant first


def crc32_words_bitwise(words) -> int:
    """The vendor's word-by-word loop (reference for the tests; slow)."""
    crc = 0xFFFFFFFF
    for w in words:
        bit = 1 << 31
        for _ in range(32):
            crc = ((crc << 1) & 0xFFFFFFFF) ^ (POLY if crc & 0x80000000 else 0)
            if w & bit:
                crc ^= POLY
            bit >>= 1
    return crc


def lowcmd_image(mode_pr: int, mode_machine: int, mode, q, dq, tau, kp, kd, reserve=(0, 0, 0, 0), crc: int = 0) -> bytes:
    """LowCmd_'s struct image from per-motor arrays of length ``NUM_MOTORS``."""
    values: list = [int(mode_pr), int(mode_machine)]
    for i in range(NUM_MOTORS):
        values += [int(mode[i]), float(q[i]), float(dq[i]), float(tau[i]), float(kp[i]), float(kd[i]), 0]
    values += [int(r) for r in reserve] + [int(crc)]
    return struct.pack(LOWCMD_FORMAT, *values)


def lowcmd_crc(msg) -> int:
    """The CRC of a LowCmd_ message (cyclonedds object or anything with its fields)."""
    m = msg.motor_cmd
    return crc32_image(lowcmd_image(msg.mode_pr, msg.mode_machine, [c.mode for c in m], [c.q for c in m],
                                    [c.dq for c in m], [c.tau for c in m], [c.kp for c in m], [c.kd for c in m],
                                    msg.reserve))  # fmt: skip


def lowstate_crc(msg) -> int:
    """The CRC of a LowState_ message."""
    imu = msg.imu_state
    values: list = [*msg.version, msg.mode_pr, msg.mode_machine, msg.tick, *imu.quaternion, *imu.gyroscope,
                    *imu.accelerometer, *imu.rpy, imu.temperature]  # fmt: skip
    for s in msg.motor_state:
        values += [s.mode, s.q, s.dq, s.ddq, s.tau_est, *s.temperature, s.vol, *s.sensor, s.motorstate, *s.reserve]
    values += [*msg.wireless_remote, *msg.reserve, 0]
    return crc32_image(struct.pack(LOWSTATE_FORMAT, *values))
