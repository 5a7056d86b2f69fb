"""Generates the VOCASET-shaped synthetic corpus, deterministically from a seed, on the MediaPipe
rig (shipped) or on ICT-FaceKit (given by path; the corpus is then written outside the repository).

    python -m gdp_train.corpus.generate --out ../data/corpus-mediapipe --seed 0     # 12 subjects x 40 sentences
    python -m gdp_train.corpus.generate --out /tmp/smoke --smoke                    # 2 subjects x 2 sentences
    python -m gdp_train.corpus.generate --out ../data/corpus-ict --rig ict --ict ../../shared/data/ict_facekit

Layout (DESIGN.md section 5): subjects.json; per subject template.npy [N, 3] (mm) and
sequences/<id>/{audio.wav, verts.npy [T, N, 3] float32 @ 60 fps, weights.npy [T, K], phones.tsv}.
Subjects are voice x speaking style x identity; the split is 8 train / 2 val / 2 test subjects, and
the val and test subjects speak sentences no training subject speaks. On ICT-FaceKit (26,719
vertices) verts.npy would take ~37 GB for the full corpus, so only weights.npy and the subject's
template are stored: vertices are template + weights @ deltas, rebuilt by `data.py`.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from . import sentences, teacher, tts
from .alignments import write_phones_tsv
from .rig import Rig, ict_identity, load_ict, load_mediapipe
from .layout import write_subjects

SPLITS = ["train"] * 8 + ["val"] * 2 + ["test"] * 2
MIN_SECS, MAX_SECS = 3.0, 5.0


def subject_specs(seed: int, count: int, voice_sets: list[str] = ["flite"]) -> list[dict]:
    rng = np.random.default_rng(seed)
    ict_rng = np.random.default_rng([seed, 1])
    voices = [v for name in voice_sets for v in tts.VOICE_SETS[name]]
    specs = []
    for i in range(count):
        specs.append(
            {
                "name": f"S{i:02d}",
                "voice": voices[i % len(voices)],
                "stretch": float(rng.uniform(0.9, 1.15)),
                "style": {
                    "gain": float(rng.uniform(0.75, 1.25)),
                    "jaw_vs_lip": float(rng.uniform(0.2, 0.8)),
                    "asymmetry": float(rng.uniform(-0.2, 0.2)),
                    "smile_bias": float(rng.uniform(0.0, 0.25)),
                    "offset_s": float(rng.uniform(-0.02, 0.02)),
                    "anticipation_s": float(rng.uniform(0.02, 0.1)),
                },
                "identity": {
                    "width": float(rng.uniform(0.93, 1.07)),
                    "height": float(rng.uniform(0.94, 1.06)),
                    "depth": float(rng.uniform(0.95, 1.05)),
                    "jaw": float(rng.uniform(0.95, 1.06)),
                    # A stream of its own, so adding ICT identities left the MediaPipe corpus unchanged.
                    "ict_coefficients": [float(c) for c in ict_rng.uniform(-1.0, 1.0, 10)],
                },
                "split": SPLITS[i] if count == 12 else ("train" if i < max(1, count - 1) else "val"),
            }
        )
    return specs


def identity_template(rig: Rig, identity: dict, ict: Path | None = None) -> np.ndarray:
    """A distinct face: on ICT-FaceKit one of its identity-space faces; on the MediaPipe face an
    anisotropic scaling about the mouth and a longer or shorter lower face."""
    if ict is not None:
        return ict_identity(ict, np.array(identity["ict_coefficients"]))
    v = rig.neutral.astype(np.float64).copy()
    centre = v[rig.lower_lip].mean(axis=0)
    v = centre + (v - centre) * np.array([identity["width"], identity["height"], identity["depth"]])
    below = v[:, 1] < centre[1]
    v[below, 1] = centre[1] + (v[below, 1] - centre[1]) * identity["jaw"]
    return v.astype(np.float32)


def write_sequence(folder: Path, rig: Rig, template: np.ndarray, spec: dict, text: str, store_verts: bool) -> int:
    folder.mkdir(parents=True, exist_ok=True)
    phones = tts.synthesize(spec["voice"], text, folder / "audio.wav", spec["stretch"])
    duration = phones[-1][2]
    if not MIN_SECS <= duration <= MAX_SECS:
        # Keep every clip 3-5 s (VOCASET's range) by re-speaking outliers a little faster or slower.
        target = min(max(duration, MIN_SECS + 0.2), MAX_SECS - 0.2)
        phones = tts.synthesize(spec["voice"], text, folder / "audio.wav", spec["stretch"] * target / duration)
    n = write_teacher_targets(folder, rig, template, phones, teacher.Style(**spec["style"]), store_verts)
    (folder / "text.txt").write_text(text + "\n")
    return n


def write_teacher_targets(
    folder: Path,
    rig: Rig,
    template: np.ndarray,
    phones: list[tuple[str, float, float]],
    style: teacher.Style,
    store_verts: bool,
) -> int:
    """The teacher's targets for one sequence: weights.npy [T, K], phones.tsv, and (`store_verts`)
    verts.npy [T, N, 3], the rig's deltas on the subject's own face `template`; returns T."""
    n = teacher.frame_count(phones[-1][2])
    w = teacher.weights(phones, n, rig.shape_names, style, rig.closure_coefficients())
    if store_verts:
        np.save(folder / "verts.npy", rig.weights_to_vertices(w, neutral=template))
    np.save(folder / "weights.npy", w)
    write_phones_tsv(folder / "phones.tsv", phones)
    return n


def generate(
    out: Path, seed: int, subjects: int, per_subject: int, ict: Path | None = None, voice_sets: list[str] = ["flite"]
) -> dict:
    rig = load_ict(ict) if ict is not None else load_mediapipe()
    specs = subject_specs(seed, subjects, voice_sets)
    # Training subjects share one sentence pool; val and test subjects get disjoint ones.
    pool = sentences.make_sentences(per_subject * 3, seed)
    pools = {"train": pool[:per_subject], "val": pool[per_subject : 2 * per_subject], "test": pool[2 * per_subject :]}
    out.mkdir(parents=True, exist_ok=True)
    started, frames, total = time.time(), 0, subjects * per_subject
    done = 0
    for spec in specs:
        folder = out / spec["name"]
        template = identity_template(rig, spec["identity"], ict)
        folder.mkdir(parents=True, exist_ok=True)
        np.save(folder / "template.npy", template)
        for j, text in enumerate(pools[spec["split"]]):
            frames += write_sequence(
                folder / "sequences" / f"{j:03d}", rig, template, spec, text, store_verts=ict is None
            )
            done += 1
            elapsed = time.time() - started
            print(
                f"\r{done}/{total} sequences, {frames} frames, {elapsed:.0f} s, ~{elapsed / done * (total - done):.0f} s left",
                end="",
                flush=True,
            )
    print()
    meta = {
        "rig": rig.name,
        "rig_path": str(ict.resolve()) if ict is not None else None,
        "fps": teacher.FPS,
        "seed": seed,
        "shape_names": rig.shape_names,
        "num_vertices": rig.num_vertices,
        "subjects": specs,
        "frames": frames,
        "seconds": round(time.time() - started, 1),
    }
    return write_subjects(out, meta)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--smoke", action="store_true", help="2 subjects x 2 sentences, for tests")
    ap.add_argument("--subjects", type=int, default=12)
    ap.add_argument("--sentences", type=int, default=40)
    ap.add_argument("--rig", choices=["mediapipe", "ict"], default="mediapipe")
    ap.add_argument("--ict", type=Path, help="folder of ICT-FaceKit's npz files (for --rig ict)")
    ap.add_argument(
        "--voices",
        default="flite",
        help="voice sets, comma-separated: flite (4 voices; the shipped model's corpus), festival (2), espeak (2)",
    )
    args = ap.parse_args()
    if args.rig == "ict" and args.ict is None:
        ap.error("--rig ict needs --ict FOLDER (ICT-FaceKit is not part of the repository)")
    subjects, per = (2, 2) if args.smoke else (args.subjects, args.sentences)
    voice_sets = args.voices.split(",")
    if unknown := [v for v in voice_sets if v not in tts.VOICE_SETS]:
        ap.error(f"unknown voice sets {unknown}; choose from {', '.join(tts.VOICE_SETS)}")
    meta = generate(args.out, args.seed, subjects, per, args.ict if args.rig == "ict" else None, voice_sets)
    print(f"{args.out}: {len(meta['subjects'])} subjects, {meta['frames']} frames in {meta['seconds']} s")


if __name__ == "__main__":
    main()
