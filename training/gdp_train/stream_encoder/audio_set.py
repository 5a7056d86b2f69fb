"""The speech the streaming encoder is fine-tuned on, and its targets: 16 kHz WAVs (one folder per
clip, `<name>/audio.wav`) and, beside each, the offline encoder's features of the whole clip (`gdp features`, the default encoder windows: what
the offline model reads), the teacher the stream's windows are trained to match.

    python -m gdp_train.stream_encoder.audio_set --out ../data/stream-encoder-audio \
        --real ../../shared/data/real_speech_train/ljspeech ../data/sphinx-testdata

Real recordings (public domain LJ Speech, pocketsphinx-testdata) are written as they are and in
`--copies` perturbed copies (speed 0.9-1.1, gain, faint noise); TTS sentences (flite, espeak-ng,
festival voices, random speaking rates) add phonetic variety. `--many-voices DATA` adds up to
`--many-voices-clips` recordings of real_speech_train's *training* speakers (never a held-out one,
`corpus.speakers`), one speaker at a time in turn (speakers in a fixed shuffled order) so that
every voice comes before any voice's second clip, each as it is and in one perturbed copy: a model
trained on many voices is streamed on many voices. `--val-real` real clips (the first ones,
unperturbed) and every 20th sentence are held out. Writes train.txt / val.txt (one WAV per
line, relative to `--out`) and, beside each validation WAV, its phones (`phones.tsv`: the TTS
engine's own timing, or pocketsphinx's forced alignment of a real clip's `.lab` transcript where
its dictionary has every word), so that
training can keep only checkpoints that still close the lips on p/b/m.
"""

from __future__ import annotations

import argparse
import random
from pathlib import Path

import numpy as np

from ..audio_io import read_audio_16k, read_wav_mono, resample_fft, write_wav
from ..corpus.alignments import write_phones_tsv
from ..corpus.real_voices import align
from ..corpus.sentences import make_sentences
from ..corpus.speakers import held_out_speakers, list_clips
from ..corpus.tts import VOICE_SETS, synthesize
from ..features import ensure_features

RATE = 16_000
OFFLINE_FRONT_END = "whisper-tiny.en"
PHONES = "phones.tsv"


def perturb(audio: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Speed (pitch with it) 0.9-1.1x, gain -12..+6 dB, white noise 35-50 dB below the speech."""
    speed = rng.uniform(0.9, 1.1)
    x = resample_fft(audio, RATE, int(round(RATE / speed)))
    x = x * 10 ** (rng.uniform(-12, 6) / 20)
    rms = float(np.sqrt(np.mean(x**2))) + 1e-9
    x = x + rng.normal(0, rms * 10 ** (-rng.uniform(35, 50) / 20), len(x))
    peak = np.abs(x).max()
    return (x / peak * 0.99 if peak > 0.99 else x).astype(np.float32)


def write_clip(folder: Path, audio: np.ndarray) -> Path:
    """`folder/audio.wav` (the feature cache goes beside it, one per folder)."""
    folder.mkdir(parents=True, exist_ok=True)
    write_wav(folder / "audio.wav", audio)
    return folder / "audio.wav"


def real_clips(folders: list[Path]) -> list[Path]:
    clips = sorted(p for f in folders for p in f.glob("*.wav"))
    if not clips:
        raise SystemExit(f"no .wav files in {', '.join(map(str, folders))}")
    return clips


def training_voices(data: Path, count: int, seed: int) -> list[Path]:
    """Up to `count` recordings of `data`'s (real_speech_train's) training speakers, taking each
    speaker's clips in turn (first clips of every speaker, then second clips, ...), the speakers in an
    order shuffled by `seed` (sorted by name, a cut would drop whole folders)."""
    clips = list_clips(data)
    held = held_out_speakers(clips)
    by_speaker: dict[str, list[Path]] = {}
    for c in clips:
        if c.speaker not in held:
            by_speaker.setdefault(c.speaker, []).append(c.audio)
    if not by_speaker:
        raise SystemExit(f"{data}: no recordings of training speakers")
    speakers = sorted(by_speaker)
    random.Random(seed).shuffle(speakers)
    rounds = max(len(v) for v in by_speaker.values())
    turns = [by_speaker[s][r] for r in range(rounds) for s in speakers if r < len(by_speaker[s])]
    return turns[:count]


def build(
    out: Path,
    real: list[Path],
    copies: int,
    val_real: int,
    tts_sentences: int,
    seed: int,
    many_voices: list[Path] = (),
) -> tuple[list[Path], list[Path]]:
    rng = np.random.default_rng(seed)
    out.mkdir(parents=True, exist_ok=True)
    train, val = [], []
    for i, src in enumerate(real_clips(real)):
        audio, rate = read_wav_mono(src)
        audio = resample_fft(audio, rate, RATE)
        name = f"{src.parent.name}_{src.stem}"
        (val if i < val_real else train).append(write_clip(out / name, audio))
        if i < val_real and not (out / name / PHONES).exists():
            try:
                write_phones_tsv(out / name / PHONES, align(src, out / name / "alignment")[1])
            except RuntimeError as e:  # a word outside pocketsphinx's dictionary
                print(f"{src}: no phones (pocketsphinx: {e}); its lip sync is not validated")
        if i >= val_real:
            train += [write_clip(out / f"{name}_p{c}", perturb(audio, rng)) for c in range(copies)]
    for src in many_voices:
        audio = read_audio_16k(src)
        name = f"voices_{src.parent.name}_{src.stem}"
        train += [write_clip(out / name, audio), write_clip(out / f"{name}_p0", perturb(audio, rng))]
    voices = [v for vs in VOICE_SETS.values() for v in vs]
    pick = random.Random(seed)
    for i, text in enumerate(make_sentences(tts_sentences, seed)):
        wav = out / f"tts_{i:04d}" / "audio.wav"
        wav.parent.mkdir(exist_ok=True)
        stretch, held_out = pick.uniform(0.8, 1.25), i % 20 == 0
        if not wav.exists() or (held_out and not (wav.parent / PHONES).exists()):
            phones = synthesize(voices[i % len(voices)], text, wav, stretch=stretch)
            if held_out:
                write_phones_tsv(wav.parent / PHONES, phones)
        (val if held_out else train).append(wav)
    ensure_features(train + val, OFFLINE_FRONT_END)
    (out / "train.txt").write_text("".join(f"{p.relative_to(out)}\n" for p in train))
    (out / "val.txt").write_text("".join(f"{p.relative_to(out)}\n" for p in val))
    return train, val


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--real", type=Path, nargs="+", required=True, help="folders of real recordings (.wav)")
    ap.add_argument("--copies", type=int, default=6, help="perturbed copies of each training recording")
    ap.add_argument("--val-real", type=int, default=4, help="real recordings held out for validation")
    ap.add_argument("--tts-sentences", type=int, default=400)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--many-voices", type=Path, help="real_speech_train: add its training speakers' recordings")
    ap.add_argument("--many-voices-clips", type=int, default=400)
    a = ap.parse_args()
    voices = training_voices(a.many_voices, a.many_voices_clips, a.seed) if a.many_voices else []
    train, val = build(a.out, a.real, a.copies, a.val_real, a.tts_sentences, a.seed, voices)
    print(f"{len(train)} training and {len(val)} validation clips in {a.out}")


if __name__ == "__main__":
    main()
