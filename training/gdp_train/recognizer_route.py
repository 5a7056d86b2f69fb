"""The baseline the network must beat: recognize phones from the audio alone (pocketsphinx's phone
recognizer, en-us acoustic model and phone language model, no transcript) and drive the teacher with
them, the way Rhubarb Lip Sync's audio-only mode works. The aligned-transcript route (forced alignment
of the known text -> teacher) is the "teacher" column of `gdp_train.evaluate --lipsync` on a corpus
whose phones come from pocketsphinx alignment, as the held-out voices of corpus.many_voices do.

    python -m gdp_train.recognizer_route --corpus ../data/real-val

Scored by gdp_train.route_scores against each clip's reference phones.

Shapes: audio [S] @ 16 kHz -> phones [(arpabet, start_s, end_s)] -> gap [T] (mm).
"""

from __future__ import annotations

import argparse
import os
from functools import partial
from pathlib import Path

import numpy as np

from . import lipsync
from .audio_io import pcm16, read_audio_16k
from .corpus import teacher
from .corpus.rig import load_mediapipe
from .corpus.timing_check import as_teacher_phone
from .route_scores import print_route, score_route

RATE = 16000
FRAME_S = 0.01  # pocketsphinx's frame


def recognize_phones(audio_16k: np.ndarray) -> list[tuple[str, float, float]]:
    """Phones of 16 kHz speech by pocketsphinx's allphone search (no words, no transcript);
    its silences and fillers read as "pau"."""
    import pocketsphinx
    from pocketsphinx import Decoder

    phone_lm = os.path.join(pocketsphinx.get_model_path(), "en-us", "en-us-phone.lm.bin")
    # lw/pip/beams: pocketsphinx's documented allphone settings (its phoneme recognition tutorial).
    d = Decoder(
        allphone=phone_lm, lw=2.0, pip=0.3, beam=1e-20, pbeam=1e-20, samprate=RATE, bestpath=False, loglevel="FATAL"
    )
    raw = pcm16(audio_16k).tobytes()
    d.start_utt()
    d.process_raw(raw, full_utt=True)
    d.end_utt()
    phones = []
    for seg in d.seg():
        phones.append((as_teacher_phone(seg.word.lower()), seg.start_frame * FRAME_S, (seg.end_frame + 1) * FRAME_S))
    end = len(audio_16k) / RATE
    if not phones:
        return [("pau", 0.0, end)]
    if phones[-1][2] < end:
        phones.append(("pau", phones[-1][2], end))
    return phones


def route_gap(audio: Path, n_frames: int, rig) -> np.ndarray:
    """[T]: the teacher's centre-lip gap (mm) on the phones recognized in `audio`, neutral style."""
    phones = recognize_phones(read_audio_16k(audio))
    w = teacher.weights(phones, n_frames, rig.shape_names, closure=rig.closure_coefficients())
    return lipsync.centre_gap_mm(rig.weights_to_vertices(w), *rig.centre_pair)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument(
        "--corpus",
        type=Path,
        required=True,
        help="a real-speech-layout corpus (corpus.real_speech, corpus.many_voices)",
    )
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    print_route("recognizer -> teacher", score_route(args.corpus, partial(route_gap, rig=load_mediapipe())), args.json)


if __name__ == "__main__":
    main()
