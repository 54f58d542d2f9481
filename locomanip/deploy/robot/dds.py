"""DDS plumbing for the robot controller and the MuJoCo bridge (cyclonedds).

``participant(domain, interface)`` joins a DDS domain on one network interface: the robot's
Ethernet port (e.g. ``enp3s0``, where the G1 is at 192.168.123.161) or ``lo``, the isolated
loopback that sim2sim and the tests use (no multicast, only 127.0.0.1 as a peer, so nothing
leaves the machine). Readers keep the newest sample only and writers send best effort, as
real-time control data should: an old state is worth less than none.
"""

from __future__ import annotations

import os
import socket

LOOPBACK = "lo"


def interfaces() -> list[str]:
    return [name for _, name in socket.if_nameindex()]


def config_xml(interface: str) -> str:
    """The cyclonedds configuration of one interface (loopback: unicast to 127.0.0.1 only)."""
    if interface == LOOPBACK:
        return ("<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
                "<AllowMulticast>false</AllowMulticast></General><Discovery><Peers><Peer address=\"127.0.0.1\"/>"
                "</Peers><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>32</MaxAutoParticipantIndex>"
                "</Discovery></Domain></CycloneDDS>")  # fmt: skip
    return (f"<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"{interface}\"/>"
            "</Interfaces></General></Domain></CycloneDDS>")  # fmt: skip


def participant(domain: int, interface: str = LOOPBACK):
    """A DomainParticipant on ``interface``; an unknown interface is refused in one line."""
    if not 0 <= int(domain) <= 232:
        raise ValueError(f"robot: domain={domain!r}; allowed: 0..232 (the G1 uses 0)")
    have = interfaces()
    if interface not in have:
        raise ValueError(f"robot: interface={interface!r} is not a network interface here; allowed: {have}")
    os.environ["CYCLONEDDS_URI"] = config_xml(interface)  # read when the domain is created, below
    from cyclonedds.domain import DomainParticipant

    return DomainParticipant(int(domain))


def _qos():
    from cyclonedds.core import Policy, Qos

    return Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(1))


class Writer:
    def __init__(self, dp, topic: str, kind) -> None:
        from cyclonedds.pub import DataWriter
        from cyclonedds.topic import Topic

        self.writer = DataWriter(dp, Topic(dp, topic, kind), qos=_qos())

    def write(self, msg) -> None:
        self.writer.write(msg)


class Reader:
    """``latest()``: the newest sample since the last call, or None."""

    def __init__(self, dp, topic: str, kind) -> None:
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic

        self.reader = DataReader(dp, Topic(dp, topic, kind), qos=_qos())
        self.kind = kind

    def latest(self):
        # a writer leaving (its process ends) arrives as an invalid sample, without data
        got = [m for m in self.reader.take(N=16) if isinstance(m, self.kind)]
        return got[-1] if got else None
