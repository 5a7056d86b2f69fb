"""Speech with exact phone timing from Debian's flite (`-psdur` prints phone:end_s for every phone).

    synthesize("flite:slt", "hello there", out_wav) -> [(phone, start_s, end_s)]
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

FLITE_VOICES = ["slt", "rms", "awb", "kal16"]


def parse_psdur(text: str) -> list[tuple[str, float, float]]:
    """'pau:0.164 hh:0.255 ...' -> [(phone, start, end)]."""
    phones, start = [], 0.0
    for token in text.split():
        if ":" not in token:
            continue
        phone, end = token.rsplit(":", 1)
        end_s = float(end)
        phones.append((phone, start, end_s))
        start = end_s
    if not phones:
        raise ValueError(f"flite printed no phone timings: {text[:200]!r}")
    return phones


def synthesize(voice: str, text: str, out_wav: Path, stretch: float = 1.0) -> list[tuple[str, float, float]]:
    engine, _, name = voice.partition(":")
    if engine != "flite":
        raise ValueError(f"unsupported TTS voice {voice!r}; use flite:{'|'.join(FLITE_VOICES)}")
    if shutil.which("flite") is None:
        raise FileNotFoundError("flite is not installed (Debian: apt install flite)")
    cmd = ["flite", "-voice", name, "-psdur", "--setf", f"duration_stretch={stretch}", "-t", text, "-o", str(out_wav)]
    res = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return parse_psdur(res.stdout)
