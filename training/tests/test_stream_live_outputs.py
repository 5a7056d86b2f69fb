"""`gdp stream --vmc --live-link`, received as the tools receive it, by implementations that are not
ours: python-osc reads the VMC bundles (as VSeeFace, Warudo, VNyan, EVMC4U would: /VMC/Ext/Blend/Val
per weight, then /VMC/Ext/Blend/Apply) and PyLiveLinkFace the Live Link Face packets (as Unreal's
Live Link Face source would); each frame must carry the weights of its JSON line."""

import json
import math
import socket
import subprocess
import threading

from pylivelinkface import FaceBlendShape, PyLiveLinkFace
from pythonosc.osc_bundle import OscBundle
from pythonosc.osc_message import OscMessage

from gdp_train.audio_io import pcm16, read_wav_mono
from gdp_train.features import ROOT, gdp_binary

FOX = ROOT / "tests/data/speech/espeak_fox_16k.wav"


class Receiver:
    """A UDP socket on 127.0.0.1 whose datagrams a thread collects as they come (left in the
    socket, a stream's datagrams would overflow its buffer)."""

    def __init__(self):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.datagrams: list[bytes] = []
        self.stop = threading.Event()
        self.thread = threading.Thread(target=self._run)
        self.thread.start()

    @property
    def address(self) -> str:
        return f"127.0.0.1:{self.sock.getsockname()[1]}"

    def _run(self):
        while not self.stop.is_set():
            try:
                self.datagrams.append(self.sock.recv(65536))
            except socket.timeout:
                continue

    def close(self) -> list[bytes]:
        self.stop.set()
        self.thread.join()
        self.sock.close()
        return self.datagrams


# The motion layer's shapes the shipped rig lacks, as --vmc-names pascal writes them.
MOTION_ONLY = {
    "EyeLookOutLeft",
    "EyeLookInLeft",
    "EyeLookInRight",
    "EyeLookOutRight",
    "EyeLookDownLeft",
    "EyeLookDownRight",
    "EyeLookUpLeft",
    "EyeLookUpRight",
    "BrowOuterUpLeft",
    "BrowOuterUpRight",
}


def camel(name: str) -> str:
    return name[0].lower() + name[1:]


def test_each_frame_reaches_vmc_and_live_link_receivers_with_its_weights():
    audio, rate = read_wav_mono(FOX)
    assert rate == 16_000
    pcm = pcm16(audio).tobytes()
    vmc, live_link = Receiver(), Receiver()
    try:
        done = subprocess.run(
            [
                str(gdp_binary()),
                "stream",
                "--vmc",
                vmc.address,
                "--vmc-names",
                "pascal",
                "--live-link",
                live_link.address,
                "--live-link-subject",
                "Speaker",
            ],
            input=pcm,
            capture_output=True,
            check=True,
        )
    finally:
        vmc_datagrams, live_link_datagrams = vmc.close(), live_link.close()
    assert b"to the VMC receiver 127.0.0.1:" in done.stderr and b"to the Live Link 127.0.0.1:" in done.stderr, (
        done.stderr
    )
    lines = [json.loads(line) for line in done.stdout.decode().splitlines()]
    assert len(lines) > 250, len(lines)
    assert len(vmc_datagrams) == len(live_link_datagrams) == len(lines), (
        len(vmc_datagrams),
        len(live_link_datagrams),
        len(lines),
    )
    jaw, turns = [], []
    for line, datagram in zip(lines, vmc_datagrams):
        assert OscBundle.dgram_is_bundle(datagram)
        messages = [m for m in OscBundle(datagram)]
        assert all(isinstance(m, OscMessage) for m in messages)
        assert [m.address for m in messages[:2]] == ["/VMC/Ext/OK", "/VMC/Ext/T"]
        assert messages[0].params == [1]
        assert abs(messages[1].params[0] - line["time"]) < 1e-3
        assert messages[-1].address == "/VMC/Ext/Blend/Apply" and messages[-1].params == []
        body = messages[2:-1]
        assert {m.address for m in body} == {"/VMC/Ext/Blend/Val", "/VMC/Ext/Bone/Pos"}
        blends = {m.params[0]: m.params[1] for m in body if m.address == "/VMC/Ext/Blend/Val"}
        want = {name[0].upper() + name[1:]: w for name, w in line["weights"].items()}
        # The rig's weights, and the motion layer's shapes the rig lacks (eye looks, outer brows).
        assert set(want) <= set(blends) and set(blends) - set(want) == MOTION_ONLY, set(blends) - set(want)
        assert max(abs(blends[k] - want[k]) for k in want) <= 1e-5
        jaw.append(blends["JawOpen"])
        bones = {m.params[0]: m.params[1:] for m in body if m.address == "/VMC/Ext/Bone/Pos"}
        assert sorted(bones) == ["Head", "LeftEye", "RightEye"]
        # The head bone turns by the frame's head angles (small: the quaternion's angle is their norm).
        qx, qy, qz, qw = bones["Head"][3:]
        angle = 2 * math.asin(min(1.0, math.sqrt(qx * qx + qy * qy + qz * qz)))  # (precise for small turns)
        assert abs(angle - math.sqrt(sum(a * a for a in line["head"]))) <= 0.05 * angle + 1e-4, (angle, line["head"])
        turns.append(angle)
    # The mouth moves: speech opens the jaw, and not in every frame alike; the head turns.
    assert max(jaw) > 0.1 and min(jaw) < 0.5 * max(jaw), (min(jaw), max(jaw))
    assert math.radians(0.5) < max(turns) < math.radians(8), max(turns)
    for line, datagram in zip(lines, live_link_datagrams):
        found, face = PyLiveLinkFace.decode(datagram)
        assert found and face.name == "Speaker" and face.fps == 60 and face._frames == line["frame"]
        curves = {camel(shape.name): face.get_blendshape(shape) for shape in FaceBlendShape}
        # The shipped face rig's shapes are all ARKit's (19 of the 52); the motion layer's eye and
        # brow curves and its head and eye rotations (radians) fill their slots; the rest stay 0.
        assert all(abs(curves[name] - w) <= 1e-5 for name, w in line["weights"].items()), line
        for name, angle in [
            ("headYaw", line["head"][0]),
            ("headPitch", line["head"][1]),
            ("headRoll", line["head"][2]),
            ("leftEyeYaw", line["gaze"][0]),
            ("leftEyePitch", line["gaze"][1]),
            ("rightEyeYaw", line["gaze"][0]),
            ("rightEyePitch", line["gaze"][1]),
        ]:
            assert abs(curves[name] - angle) <= 1e-5, (name, curves[name], angle)
        driven = (
            set(line["weights"])
            | {camel(n) for n in MOTION_ONLY}
            | {"headYaw", "headPitch", "headRoll", "leftEyeYaw", "leftEyePitch", "rightEyeYaw", "rightEyePitch"}
        )
        assert all(v == 0.0 for name, v in curves.items() if name not in driven), line
