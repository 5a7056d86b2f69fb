"""Real voices in the training corpus: real recordings -> transcript (the clip's .lab, else Whisper
tiny.en) -> pocketsphinx forced alignment -> the teacher's targets in training subjects' styles, added
to a generated corpus as extra sequences of those subjects (`sequences/real_<clip>`, with
source.txt = "real:<dataset>"). The network keeps its styles; what it gains is real voices speaking
in them. A few clips go to the validation subjects instead, so model selection sees real voices too.

    python -m gdp_train.corpus.real_voices --corpus ../data/corpus-real \\
        --data ../../shared/data/real_speech_train/ljspeech --styles-per-clip 8 --val-clips 4

The recordings are copied into the corpus (outside the repository) at their own sample rate: the
network's features come from the Rust front-end, which resamples as it does at inference. Never add
../shared/data/real_speech here: it is the real-speech score.

Shapes: per sequence verts.npy [T, N, 3] (MediaPipe rig), weights.npy [T, K], phones.tsv.
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

import numpy as np

from ..audio_io import read_audio_mono, resample_fft, write_wav
from . import teacher
from .alignments import read_phones_tsv, write_phones_tsv
from .generate import write_teacher_targets
from .layout import read_subjects, sequence_source, write_subjects
from .rig import load_ict, load_mediapipe
from .timing_check import as_teacher_phone, pocketsphinx_align
from .transcribe import RATE, transcribe


def align(audio: Path, cache: Path, spell_unknown: bool = False) -> tuple[str, list[tuple[str, float, float]]]:
    """(transcript, phones) of one recording; both cached under `cache` (Whisper is slow, so its
    transcript is kept even when the alignment fails). `spell_unknown`: see pocketsphinx_align."""
    text_cache, phones_cache = cache / f"{audio.stem}.txt", cache / f"{audio.stem}.phones.tsv"
    if text_cache.exists() and phones_cache.exists():
        return text_cache.read_text().strip(), read_phones_tsv(phones_cache)
    x, rate = read_audio_mono(audio)
    x16 = resample_fft(x, rate, RATE)
    lab = audio.with_suffix(".lab")
    if lab.exists():
        text = lab.read_text().strip()
    elif text_cache.exists():
        text = text_cache.read_text().strip()
    else:
        text = transcribe(x16)
        cache.mkdir(parents=True, exist_ok=True)
        text_cache.write_text(text + "\n")
    with tempfile.TemporaryDirectory() as tmp:
        wav = Path(tmp) / "clip16k.wav"
        write_wav(wav, x16, RATE)
        phones = pocketsphinx_align(wav, text, spell_unknown)
    # pocketsphinx reads "sil" for pauses; the teacher calls them "pau". Fill the span to the clip's end.
    phones = [(as_teacher_phone(p), s, e) for p, s, e in phones]
    end = len(x) / rate
    if phones and phones[-1][2] < end - 1e-3:
        phones.append(("pau", phones[-1][2], end))
    cache.mkdir(parents=True, exist_ok=True)
    text_cache.write_text(text + "\n")
    write_phones_tsv(phones_cache, phones)
    return text, phones


def add_aligned(
    corpus: Path,
    clips: list[tuple[Path, str, list, bool]],
    styles_per_clip: int,
    dataset: str,
    skipped: list[str] = (),
    source: str | None = None,
) -> dict:
    """Adds aligned recordings (audio, transcript, phones, held_out) to `corpus`: each training clip in
    `styles_per_clip` training subjects' styles, each held-out clip in one validation subject's style
    (round robin), so model selection hears voices training never did. Sequences are named
    `<kind>_<clip>` and say `source` (default "real:<dataset>") in source.txt, kind its part before ":"."""
    source = source or f"real:{dataset}"
    kind = source.split(":")[0]
    meta = read_subjects(corpus)
    rig = load_ict(Path(meta["rig_path"])) if meta.get("rig_path") else load_mediapipe()
    subjects = {s["name"]: s for s in meta["subjects"]}
    train = [s["name"] for s in meta["subjects"] if s["split"] == "train"]
    val = [s["name"] for s in meta["subjects"] if s["split"] == "val"]
    if styles_per_clip > len(train):
        raise ValueError(f"{corpus}: --styles-per-clip {styles_per_clip} but only {len(train)} training subjects")
    if any(held for *_, held in clips) and not val:
        raise ValueError(f"{corpus}: clips are held out for validation but the corpus has no validation subjects")
    templates = {name: np.load(corpus / name / "template.npy") for name in train + val}
    added, seconds, n_val = [], 0.0, 0
    for k, (audio, text, phones, held_out) in enumerate(clips):
        if held_out:
            names = [val[n_val % len(val)]]
            n_val += 1
        else:
            names = [train[(k + j) % len(train)] for j in range(styles_per_clip)]
        n = teacher.frame_count(phones[-1][2])
        seconds += n / teacher.FPS
        for name in names:
            folder = corpus / name / "sequences" / f"{kind}_{audio.stem}"
            folder.mkdir(parents=True, exist_ok=True)
            for old in folder.glob("audio.*"):
                old.unlink()
            shutil.copyfile(audio, folder / f"audio{audio.suffix.lower()}")
            write_teacher_targets(
                folder,
                rig,
                templates[name],
                phones,
                teacher.Style(**subjects[name]["style"]),
                store_verts=meta.get("rig_path") is None,
            )
            (folder / "text.txt").write_text(text + "\n")
            (folder / "source.txt").write_text(source + "\n")
        added.append({"clip": audio.name, "subjects": names, "seconds": round(n / teacher.FPS, 2)})
        print(f"{audio.name}: {n / teacher.FPS:.1f} s -> {', '.join(names)}", flush=True)
    meta.setdefault("real_voices", {})[dataset] = {
        "clips": added,
        "skipped": list(skipped),
        "seconds": round(seconds, 1),
        "styles_per_clip": styles_per_clip,
    }
    return write_subjects(corpus, meta)


def add_real_voices(corpus: Path, data: Path, styles_per_clip: int, val_clips: int, dataset: str) -> dict:
    """Every recording of the folder `data` (.wav or .flac, optional .lab); its last `val_clips` clips
    go to the validation subjects."""
    audios = sorted(a for a in data.iterdir() if a.suffix.lower() in (".wav", ".flac"))
    if not audios:
        raise FileNotFoundError(f"{data}: no .wav or .flac recordings")
    clips, skipped = [], []
    for k, audio in enumerate(audios):
        try:
            text, phones = align(audio, corpus / "alignments" / dataset)
        except (RuntimeError, ValueError) as e:
            skipped.append(f"{audio.name}: {e}")
            print(f"skipping {audio.name}: {e}")
            continue
        clips.append((audio, text, phones, val_clips > 0 and k >= len(audios) - val_clips))
    meta = add_aligned(corpus, clips, styles_per_clip, dataset, skipped)
    meta["real_voices"][dataset]["data"] = str(data.resolve())
    return write_subjects(corpus, meta)


def summary(corpus: Path) -> list[dict]:
    """Hours of speech per voice source and split (each sequence counted once per subject that speaks it)."""

    meta = read_subjects(corpus)
    fps = float(meta["fps"])
    rows: dict[tuple[str, str], dict] = {}
    for s in meta["subjects"]:
        for folder in sorted((corpus / s["name"] / "sequences").iterdir()):
            phones = read_phones_tsv(folder / "phones.tsv")
            key = (s["split"], sequence_source(s, folder))
            row = rows.setdefault(key, {"split": key[0], "source": key[1], "sequences": 0, "seconds": 0.0})
            row["sequences"] += 1
            row["seconds"] += teacher.frame_count(phones[-1][2]) / fps
    return list(rows.values())


def summary_markdown(corpus: Path) -> str:
    """`summary` as a markdown table: minutes of speech per split and voice source."""
    lines = ["| split | voices | sequences | minutes |", "|---|---|---|---|"]
    lines += [f"| {r['split']} | {r['source']} | {r['sequences']} | {r['seconds'] / 60:.1f} |" for r in summary(corpus)]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--corpus", type=Path, required=True, help="a corpus made by gdp_train.corpus.generate")
    ap.add_argument("--data", type=Path, required=True, help="folder of real recordings (.wav or .flac, optional .lab)")
    ap.add_argument("--dataset", default=None, help="name in source.txt (default: the folder's name)")
    ap.add_argument("--styles-per-clip", type=int, default=8, help="training subjects each clip is spoken in")
    ap.add_argument("--val-clips", type=int, default=4, help="clips given to the validation subjects instead")
    args = ap.parse_args()
    add_real_voices(args.corpus, args.data, args.styles_per_clip, args.val_clips, args.dataset or args.data.name)
    print(summary_markdown(args.corpus))


if __name__ == "__main__":
    main()
