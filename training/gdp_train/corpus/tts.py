"""Speech with exact phone timing from Debian's TTS engines, every phone set mapped to ARPAbet:

- flite (`-psdur` prints phone:end_s for every phone): voices slt, rms, awb, kal16;
- festival (`utt.save.segs` writes end times and phones): us-slt-hts, kallpc16k;
- espeak-ng through libespeak-ng's phoneme events (ctypes; `espeakINITIALIZE_PHONEME_EVENTS`):
  en-us, en (British); espeak's phoneme mnemonics are mapped to ARPAbet below.

    synthesize("flite:slt", "hello there", out_wav) -> [(phone, start_s, end_s)]

Every voice writes 16 kHz mono 16-bit WAV (festival resampled by its own `utt.wave.resample`;
espeak-ng's 22,050 Hz by `audio_io.resample_fft`, the trainer's one resampler).
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from ..audio_io import from_pcm16, resample_fft, write_wav

FLITE_VOICES = ["slt", "rms", "awb", "kal16"]
FESTIVAL_VOICES = {"us-slt-hts": "voice_cmu_us_slt_arctic_hts", "kallpc16k": "voice_kal_diphone"}
ESPEAK_VOICES = ["en-us", "en"]  # "en" is espeak-ng's British English
VOICE_SETS = {
    "flite": [f"flite:{v}" for v in FLITE_VOICES],
    "festival": [f"festival:{v}" for v in FESTIVAL_VOICES],
    "espeak": [f"espeak:{v}" for v in ESPEAK_VOICES],
}
RATE = 16000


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


def parse_segs(text: str) -> list[tuple[str, float, float]]:
    """Festival's .segs: a header up to '#', then 'end_s 100 phone' lines."""
    body = text.split("#", 1)[-1]
    phones, start = [], 0.0
    for line in body.splitlines():
        parts = line.split()
        if len(parts) == 3:
            end = float(parts[0])
            phones.append((parts[2], start, end))
            start = end
    if not phones:
        raise ValueError("festival wrote no segments")
    return phones


def _require(program: str, package: str) -> None:
    if shutil.which(program) is None:
        raise FileNotFoundError(f"{program} is not installed (Debian: apt install {package})")


def _flite(name: str, text: str, out_wav: Path, stretch: float):
    _require("flite", "flite")
    cmd = ["flite", "-voice", name, "-psdur", "--setf", f"duration_stretch={stretch}", "-t", text, "-o", str(out_wav)]
    return parse_psdur(subprocess.run(cmd, capture_output=True, text=True, check=True).stdout)


def _festival(name: str, text: str, out_wav: Path, stretch: float):
    _require("festival", "festival festvox-us-slt-hts festvox-kallpc16k")
    if name not in FESTIVAL_VOICES:
        raise ValueError(f"unknown festival voice {name!r}; have {', '.join(FESTIVAL_VOICES)}")
    safe = text.replace("\\", " ").replace('"', " ")
    with tempfile.TemporaryDirectory() as tmp:
        segs = Path(tmp) / "u.segs"
        script = Path(tmp) / "u.scm"
        script.write_text(
            f"({FESTIVAL_VOICES[name]})\n(Parameter.set 'Duration_Stretch {stretch})\n"
            f'(set! u (Utterance Text "{safe}"))\n(utt.synth u)\n(utt.wave.resample u {RATE})\n'
            f'(utt.save.wave u "{out_wav}" \'riff)\n(utt.save.segs u "{segs}")\n'
        )
        subprocess.run(["festival", "-b", str(script)], capture_output=True, check=True)
        return parse_segs(segs.read_text())


# espeak-ng (en) phoneme mnemonics -> ARPAbet.
ESPEAK_TO_ARPABET = {
    "a": "ae",
    "aa": "ae",
    "a#": "ax",
    "A:": "aa",
    "A@": "aa",
    "A": "aa",
    "0": "aa",
    "@": "ax",
    "@2": "ax",
    "@5": "ax",
    "3:": "er",
    "3": "er",
    "@L": "l",
    "E": "eh",
    "E2": "eh",
    "e@": "eh",
    "eI": "ey",
    "i:": "iy",
    "i": "iy",
    "i@": "iy",
    "i@3": "iy",
    "I": "ih",
    "I2": "ih",
    "I#": "ih",
    "O:": "ao",
    "O": "ao",
    "O@": "ao",
    "o@": "ao",
    "oU": "ow",
    "oU#": "ow",
    "OI": "oy",
    "U": "uh",
    "U@": "uh",
    "u:": "uw",
    "u": "uw",
    "V": "ah",
    "aI": "ay",
    "aI@": "ay",
    "aI3": "ay",
    "aU": "aw",
    "aU@": "aw",
    "p": "p",
    "b": "b",
    "t": "t",
    "t#": "t",
    "d": "d",
    "k": "k",
    "g": "g",
    "f": "f",
    "v": "v",
    "T": "th",
    "D": "dh",
    "s": "s",
    "z": "z",
    "S": "sh",
    "Z": "zh",
    "tS": "ch",
    "dZ": "jh",
    "h": "hh",
    "m": "m",
    "n": "n",
    "n-": "n",
    "N": "ng",
    "l": "l",
    "l-": "l",
    "r": "r",
    "r-": "r",
    "j": "y",
    "w": "w",
    "?": "t",
    "x": "hh",
    "_": "pau",
    "_:": "pau",
    "_!": "pau",
    "": "pau",
    "m-": "m",
    "z#": "z",
    "w#": "w",
    "I@": "ih",
    "O2": "ao",
    "t2": "t",
}


def espeak_to_arpabet(phoneme: str) -> str:
    p = phoneme.replace("'", "").replace(",", "").replace(";", "").strip()
    if p in ESPEAK_TO_ARPABET:
        return ESPEAK_TO_ARPABET[p]
    raise ValueError(f"no ARPAbet phone for espeak phoneme {phoneme!r}")


class _EspeakEvent(ctypes.Structure):
    _fields_ = [
        ("type", ctypes.c_int),
        ("unique_identifier", ctypes.c_uint),
        ("text_position", ctypes.c_int),
        ("length", ctypes.c_int),
        ("audio_position", ctypes.c_int),
        ("sample", ctypes.c_int),
        ("user_data", ctypes.c_void_p),
        ("id", ctypes.c_char * 8),
    ]


_ESPEAK = None
EVENT_PHONEME, EVENT_END = 7, 5
# Phoneme events in IPA instead of espeak-ng's mnemonics (espeakINITIALIZE_PHONEME_IPA): fixed for
# the process at the first synthesis, so only a process of its own sets it (corpus.tts_alignment).
PHONEME_IPA = False


def _espeak_lib():
    global _ESPEAK
    if _ESPEAK is None:
        try:
            lib = ctypes.CDLL("libespeak-ng.so.1")
        except OSError as e:
            raise FileNotFoundError("libespeak-ng is not installed (Debian: apt install espeak-ng)") from e
        # AUDIO_OUTPUT_SYNCHRONOUS = 2, espeakINITIALIZE_PHONEME_EVENTS = 1 (| PHONEME_IPA = 2)
        rate = lib.espeak_Initialize(2, 500, None, 3 if PHONEME_IPA else 1)
        if rate <= 0:
            raise RuntimeError("espeak_Initialize failed")
        _ESPEAK = (lib, rate)
    return _ESPEAK


def espeak_events(
    name: str, text: str, stretch: float = 1.0
) -> tuple[np.ndarray, list[tuple[str, float, float]], float]:
    """espeak-ng voice `name` speaking `text`: 16 kHz samples [S], its phoneme events (mnemonic, or
    IPA where PHONEME_IPA, start_s, end_s), each lasting until the next, and its length in seconds."""
    lib, rate = _espeak_lib()
    samples: list[np.ndarray] = []
    starts: list[tuple[str, float]] = []

    @ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(ctypes.c_short), ctypes.c_int, ctypes.POINTER(_EspeakEvent))
    def callback(wav, n, events):
        if n > 0:
            samples.append(np.ctypeslib.as_array(wav, shape=(n,)).copy())
        i = 0
        while events[i].type != 0:
            e = events[i]
            if e.type == EVENT_PHONEME:
                starts.append((e.id.decode("utf-8" if PHONEME_IPA else "ascii", "replace"), e.audio_position / 1000.0))
            i += 1
        return 0

    lib.espeak_SetSynthCallback(callback)
    if lib.espeak_SetVoiceByName(name.encode()) != 0:
        raise ValueError(f"espeak-ng has no voice {name!r}")
    lib.espeak_SetParameter(1, int(175 / stretch), 0)  # espeakRATE, words per minute
    data = text.encode()
    if lib.espeak_Synth(data, len(data) + 1, 0, 1, 0, 0, None, None) != 0:
        raise RuntimeError(f"espeak_Synth failed on {text!r}")
    lib.espeak_Synchronize()
    audio = from_pcm16(np.concatenate(samples)) if samples else np.zeros(1, np.float32)
    total = len(audio) / rate
    events = [(ph, start, starts[k + 1][1] if k + 1 < len(starts) else total) for k, (ph, start) in enumerate(starts)]
    return resample_fft(audio, rate, RATE), [e for e in events if e[2] > e[1]], total


def _espeak(name: str, text: str, out_wav: Path, stretch: float):
    audio, events, total = espeak_events(name, text, stretch)
    write_wav(out_wav, audio, RATE)
    phones = [(espeak_to_arpabet(ph), start, end) for ph, start, end in events]
    if not phones or phones[0][1] > 0:
        phones.insert(0, ("pau", 0.0, phones[0][1] if phones else total))
    if phones[-1][2] < total:
        phones.append(("pau", phones[-1][2], total))
    return phones


ENGINES = {"flite": _flite, "festival": _festival, "espeak": _espeak}


def synthesize(voice: str, text: str, out_wav: Path, stretch: float = 1.0) -> list[tuple[str, float, float]]:
    """Writes `out_wav` (16 kHz mono) and returns its ARPAbet phones [(phone, start_s, end_s)]."""
    engine, _, name = voice.partition(":")
    if engine not in ENGINES:
        raise ValueError(
            f"unsupported TTS voice {voice!r}; use one of {', '.join(v for vs in VOICE_SETS.values() for v in vs)}"
        )
    return ENGINES[engine](name, text, out_wav, stretch)
