"""Many real voices: every recording of ../shared/data/real_speech_train aligned (transcript: the clip's
.lab, else Whisper tiny.en; pocketsphinx forced alignment, with espeak-ng's pronunciation of words its
dictionary lacks; both cached), split by speaker
(corpus.speakers: the held-out validation speakers), and written out as

- training sequences of a generated corpus (`--corpus`): each training clip in `--styles-per-clip`
  training subjects' styles, each held-out clip in one validation subject's style, so that the
  checkpoint chosen by validation error has heard voices training did not;
- a validation set in the real-speech layout (`--val-out`: one subject "real", the neutral style, each
  clip's speaker, gender, age and accent in subjects.json), scored by
  `python -m gdp_train.evaluate --corpus VAL --model M --splits real --lipsync` per clip and per speaker.

    python -m gdp_train.corpus.many_voices --data ../../shared/data/real_speech_train \\
        --alignments ../data/alignments-real-train --val-out ../data/real-val \\
        --corpus ../data/corpus-many --styles-per-clip 2 --workers 2

`--clips FILE` takes only the recordings a list names into the corpus (one file name a line, `#`
comments), so a corpus can be made again from the same clips whatever the alignment cache holds by
then; the list of the corpus behind the many-voices models is `training/configs/corpus-many-clips.txt`.
The validation set (`--val-out`) is every clip of the held-out speakers whatever the list names: it
is the rule's, so every build of it is the same set (a list written from one corpus named 108 of the
held-out speakers' 125 clips, and a set built from it lost 3 speakers and 92 of 420 p/b/m).

Clips that pocketsphinx cannot align (or Whisper cannot transcribe: longer than 30 s) are skipped with
the reason; the report counts them per folder. Never point --data at ../shared/data/real_speech: it is
the final score.

Shapes: as corpus.real_voices (verts.npy [T, N, 3], weights.npy [T, K], phones.tsv per sequence).
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from .real_speech import write_real_corpus
from .real_voices import add_aligned, align
from .speakers import Clip, held_out_speakers, list_clips
from .teacher import BILABIALS, normalise_phone


def _align_one(job: tuple[Path, Path, bool]) -> tuple[str, list | str]:
    audio, cache, cached_only = job
    if cached_only and not (cache / f"{audio.stem}.phones.tsv").exists():
        return "", f"{audio.name}: not in the alignment cache (--cached-only)"
    try:
        return align(audio, cache, spell_unknown=True)
    except (RuntimeError, ValueError) as e:
        return "", f"{audio.name}: {e}"


def align_all(
    clips: list[Clip], cache: Path, workers: int, held: set[str] = frozenset(), cached_only: bool = False
) -> tuple[list[tuple[Clip, str, list]], list[tuple[Clip, str]]]:
    """(clip, transcript, phones) of every clip that aligns, and (clip, reason) of those that do not.
    The held-out speakers' clips go first, then those with a transcript (Whisper is the slow part)."""
    order = sorted(range(len(clips)), key=lambda k: (clips[k].speaker not in held, not clips[k].transcript.exists(), k))
    jobs = [(clips[k].audio, cache / clips[k].folder, cached_only) for k in order]
    with ProcessPoolExecutor(max_workers=max(1, workers)) as pool:
        done = list(pool.map(_align_one, jobs, chunksize=4))
    results = [None] * len(clips)
    for k, r in zip(order, done):
        results[k] = r
    aligned, skipped = [], []
    for clip, (text, phones) in zip(clips, results):
        if isinstance(phones, str):
            skipped.append((clip, phones))
        else:
            aligned.append((clip, text, phones))
    return aligned, skipped


def read_clip_list(path: Path) -> list[str]:
    """The file names of a clip list (one a line; blank lines and `#` comments skipped)."""
    lines = (line.split("#", 1)[0].strip() for line in path.read_text(encoding="utf-8").splitlines())
    return [line for line in lines if line]


def select_clips(clips: list[Clip], names: list[str], source: str) -> list[Clip]:
    """The clips `names` names, in the listing's order; a name no clip has is an error naming `source`."""
    by_name = {c.audio.name: c for c in clips}
    missing = [n for n in names if n not in by_name]
    if missing:
        raise ValueError(f"{source}: {len(missing)} listed clips are not in the data (first: {', '.join(missing[:5])})")
    wanted = set(names)
    return [c for c in clips if c.audio.name in wanted]


def clips_for_outputs(
    clips: list[Clip], held: set[str], names: list[str] | None, source: str, validation: bool
) -> tuple[list[Clip], set[Path]]:
    """The clips to align, and which of them go into the corpus: those `names` lists (all when None),
    and, with `validation`, every clip of a held-out speaker besides, whatever the list names."""
    listed = clips if names is None else select_clips(clips, names, source)
    corpus = {c.audio for c in listed}
    wanted = corpus | ({c.audio for c in clips if c.speaker in held} if validation else set())
    return [c for c in clips if c.audio in wanted], corpus


def bilabial_count(phones: list) -> int:
    return sum(normalise_phone(p) in BILABIALS for p, _, _ in phones)


def skip_reasons(skipped: list[tuple[Clip, str]]) -> list[str]:
    """Each clip that did not align as "<folder>/<clip>: <reason>", as the report and the corpus keep it."""
    return [f"{c.folder}/{reason}" for c, reason in skipped]


def report(aligned: list[tuple[Clip, str, list]], skipped: list[tuple[Clip, str]], held: set[str]) -> dict:
    """Per split and folder: clips, speakers, minutes, p/b/m; the validation speakers' make-up."""
    rows: dict[tuple[str, str], dict] = {}

    def row(clip: Clip) -> dict:
        split = "val" if clip.speaker in held else "train"
        return rows.setdefault(
            (split, clip.folder),
            {
                "split": split,
                "folder": clip.folder,
                "clips": 0,
                "speakers": set(),
                "seconds": 0.0,
                "bilabials": 0,
                "skipped": 0,
            },
        )

    for clip, _, phones in aligned:
        r = row(clip)
        r["clips"] += 1
        r["speakers"].add(clip.speaker)
        r["seconds"] += phones[-1][2]
        r["bilabials"] += bilabial_count(phones)
    for clip, _ in skipped:
        row(clip)["skipped"] += 1
    val_speakers = {c.speaker: c for c, _, _ in aligned if c.speaker in held}
    make_up: dict[str, int] = {}
    for c in val_speakers.values():
        key = f"{ {'f': 'female', 'm': 'male'}.get(c.gender, 'gender unlisted') }, {c.age if c.age != '?' else 'age unlisted'}"
        make_up[key] = make_up.get(key, 0) + 1
    return {
        "rows": [
            {
                **{k: v for k, v in r.items() if k != "seconds"},
                "speakers": len(r["speakers"]),
                "minutes": round(r["seconds"] / 60, 2),
            }
            for r in rows.values()
        ],
        "skipped": skip_reasons(skipped),
        "validation_speakers": len(val_speakers),
        "validation_make_up": make_up,
        "validation_accents": sorted({c.accent for c in val_speakers.values()}),
    }


def report_markdown(rep: dict) -> str:
    lines = ["| split | folder | clips | speakers | minutes | p/b/m | skipped |", "|---|---|---|---|---|---|---|"]
    for r in sorted(rep["rows"], key=lambda r: (r["split"] != "train", r["folder"])):
        lines.append(
            f"| {r['split']} | {r['folder']} | {r['clips']} | {r['speakers']} | {r['minutes']:.1f} | {r['bilabials']} | {r['skipped']} |"
        )
    lines.append(
        f"\nvalidation: {rep['validation_speakers']} speakers ({', '.join(f'{v} {k}' for k, v in sorted(rep['validation_make_up'].items()))}); "
        f"accents: {', '.join(rep['validation_accents'])}"
    )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--data", type=Path, required=True, help="../shared/data/real_speech_train")
    ap.add_argument("--alignments", type=Path, required=True, help="cache of transcripts and phone alignments")
    ap.add_argument("--val-out", type=Path, help="write the held-out speakers' validation set here")
    ap.add_argument(
        "--corpus", type=Path, help="add the clips to this generated corpus (training and validation subjects)"
    )
    ap.add_argument("--styles-per-clip", type=int, default=2, help="training subjects each training clip is spoken in")
    ap.add_argument("--workers", type=int, default=2, help="alignment processes")
    ap.add_argument("--clips", type=Path, help="only the recordings this list names (see above)")
    ap.add_argument(
        "--cached-only",
        action="store_true",
        help="use the clips already aligned in the cache, skip the rest (said per clip)",
    )
    args = ap.parse_args()
    if args.data.resolve().name == "real_speech":
        raise SystemExit(f"{args.data}: that is the real-speech score set; train and validate on real_speech_train")
    clips = list_clips(args.data)
    if not clips:
        raise SystemExit(f"{args.data}: no .wav or .flac recordings in its folders")
    held = held_out_speakers(clips)  # by rule over every clip of the folder, whatever --clips takes
    names = read_clip_list(args.clips) if args.clips else None
    try:
        clips, in_corpus = clips_for_outputs(clips, held, names, str(args.clips), args.val_out is not None)
    except ValueError as e:
        raise SystemExit(str(e)) from e
    aligned, skipped = align_all(clips, args.alignments, args.workers, held, args.cached_only)
    rep = report(aligned, skipped, held)
    for s in rep["skipped"]:
        print(f"skipping {s}")
    print(report_markdown(rep))
    (args.alignments / "report.json").write_text(json.dumps(rep, indent=1))
    if args.val_out:
        write_real_corpus(
            args.val_out,
            [
                (
                    c.audio,
                    phones,
                    {"speaker": c.speaker, "gender": c.gender, "age": c.age, "accent": c.accent, "text": text},
                )
                for c, text, phones in aligned
                if c.speaker in held
            ],
        )
        print(f"{args.val_out}: {sum(c.speaker in held for c, _, _ in aligned)} validation clips")
    if args.corpus:
        chosen = [(c.audio, text, phones, c.speaker in held) for c, text, phones in aligned if c.audio in in_corpus]
        not_aligned = skip_reasons([(c, reason) for c, reason in skipped if c.audio in in_corpus])
        add_aligned(args.corpus, chosen, args.styles_per_clip, "real_speech_train", not_aligned)
        print(f"{args.corpus}: added {len(chosen)} clips")


if __name__ == "__main__":
    main()
