"""Per-subject errors of a trained model on a corpus split (the paper's Table 2 metrics):
mean vertex error in mm (eq. 11) and lip vertex error (max over lip vertices of the L2 distance,
averaged over frames; true mm, where FaceFormer-family papers report its square).

    python -m gdp_train.evaluate --corpus ../data/corpus-mediapipe --model ../assets/models/gdpnet-default.safetensors
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from . import lipsync
from .metrics import lip_vertex_error_mm, vertex_distances
from .data import Corpus, window_index
from .model import load_gdpnet, one_style


def predict(model, seq, style: int) -> np.ndarray:
    """[T, N, 3] displacements the model makes for one sequence conditioned on training subject `style`."""
    n = len(seq.features)
    windows = torch.from_numpy(seq.features[window_index(n, model.cfg.window_frames, model.cfg.past_frames)])
    with torch.inference_mode():
        return model(windows, one_style(style, n, model.cfg.num_subjects)).numpy().reshape(n, -1, 3)


def errors(model, seqs, style: int, lips: np.ndarray) -> tuple[float, float, int]:
    """(mean vertex error, lip vertex error, frames) of `seqs` conditioned on training subject `style`."""
    mve = lve = 0.0
    frames = 0
    for s in seqs:
        n = len(s.features)
        err = vertex_distances(predict(model, s, style), s.displacements)
        mve += float(err.mean()) * n
        lve += lip_vertex_error_mm(err, lips) * n
        frames += n
    return mve / frames, lve / frames, frames


def still_errors(seqs, lips: np.ndarray) -> tuple[float, float]:
    """The still face (zero displacement): a floor every model must beat."""
    mve = lve = 0.0
    frames = 0
    for s in seqs:
        d = vertex_distances(np.zeros_like(s.displacements), s.displacements)
        mve += float(d.mean()) * len(d)
        lve += lip_vertex_error_mm(d, lips) * len(d)
        frames += len(d)
    return mve / frames, lve / frames


def evaluate(
    model_path: Path,
    corpus_dir: Path,
    splits=("val", "test"),
    noise: str = "none",
    region: str = "mouth",
    encoder_window: tuple[float, float] | None = None,
) -> list[dict]:
    """Per unseen subject: errors conditioned on training subject 0 (as VOCA evaluates) and under the
    training style that fits the subject best; `noise` degrades the audio first (gdp --noise);
    `region` picks the vertices of a weights-only (ICT) corpus and must match the model's."""
    model = load_gdpnet(str(model_path))
    cfg = model.cfg
    corpus = Corpus(
        corpus_dir, cfg.front_end, cfg.feature_fps, region=region, noise=noise, encoder_window=encoder_window
    )
    lips = corpus.lip_vertices()
    rows = []
    for split in splits:
        seqs = corpus.sequences(split)
        for name in sorted({s.name for s in seqs}):
            mine = [s for s in seqs if s.name == name]
            per_style = [errors(model, mine, k, lips) for k in range(cfg.num_subjects)]
            best = min(range(cfg.num_subjects), key=lambda k: per_style[k][0])
            still = still_errors(mine, lips)
            rows.append(
                {
                    "split": split,
                    "subject": name,
                    "noise": noise,
                    "frames": per_style[0][2],
                    "mean_vertex_mm": per_style[0][0],
                    "lip_vertex_mm": per_style[0][1],
                    "best_style": cfg.subject_names[best],
                    "best_mean_vertex_mm": per_style[best][0],
                    "best_lip_vertex_mm": per_style[best][1],
                    "still_mean_vertex_mm": still[0],
                    "still_lip_vertex_mm": still[1],
                }
            )
    return rows


def voice_source(source: str) -> str:
    """The kind of voice: the TTS engine ("flite", "festival", "espeak"), "neural" or "real"."""
    return source.split(":")[0]


def centre_gaps(model, corpus: Corpus, seq, styles: list[int]) -> dict[tuple[str, int | None], np.ndarray]:
    """The inner-lip centre gap [T] (mm) of one sequence as the model animates it in each style of
    `styles`, keyed ("model", style), and of the teacher's own targets, keyed ("teacher", None)."""
    upper, lower = corpus.centre_pair()
    rest = corpus.subject_rest(seq.name)
    gaps = {
        ("model", style): lipsync.centre_gap_mm(rest + predict(model, seq, style), upper, lower) for style in styles
    }
    teacher = seq.displacements.reshape(len(seq.displacements), -1, 3)
    gaps[("teacher", None)] = lipsync.centre_gap_mm(rest + teacher, upper, lower)
    return gaps


def lipsync_scores(
    model_path: Path,
    corpus_dir: Path,
    splits=("val", "test"),
    styles: list[int] | None = None,
    region: str = "mouth",
    encoder_window: tuple[float, float] | None = None,
) -> list[dict]:
    """Lip sync (gdp_train.lipsync) of a model conditioned on each training subject of `styles` (None:
    the model's default style, what `gdp animate` shows when no --style is given), and of the
    teacher's own targets (the ceiling), per split and voice source, and per clip of a "real" split
    (and per speaker where its subjects.json names them, as the held-out voices of
    corpus.many_voices do). Each row names its `style` (the subject index; None for the teacher).
    Sequences need a phones.tsv; the model and corpus are loaded once for every style."""
    from .corpus.alignments import read_phones_tsv

    model = load_gdpnet(str(model_path))
    cfg = model.cfg
    styles = [cfg.default_style_index] if styles is None else list(styles)
    corpus = Corpus(corpus_dir, cfg.front_end, cfg.feature_fps, region=region, encoder_window=encoder_window)
    speakers = {
        (s["name"], c["sequence"]): c["speaker"]
        for s in corpus.meta["subjects"]
        for c in s.get("clips", [])
        if "speaker" in c
    }
    pools: dict[tuple, dict[str, lipsync.LipSync]] = {}
    for split in splits:
        for seq in corpus.sequences(split):
            phones = read_phones_tsv(seq.folder / "phones.tsv")
            gaps = centre_gaps(model, corpus, seq, styles)
            scores = {who: lipsync.score(gap, phones, corpus.fps) for who, gap in gaps.items()}
            keys = [(split, voice_source(seq.source), "all")]
            if split == "real":
                keys.append((split, "real", seq.folder.name))
            if (seq.name, seq.folder.name) in speakers:
                keys.append((split, "speaker", speakers[(seq.name, seq.folder.name)]))
            for key in keys:
                pool = pools.setdefault(key, {})
                for who, sc in scores.items():
                    pool[who] = pool.get(who, lipsync.EMPTY) + sc
    return [
        {"split": sp, "source": src, "clip": clip, "who": who, "style": style, **sc.row()}
        for (sp, src, clip), pool in pools.items()
        for (who, style), sc in pool.items()
    ]


def lipsync_markdown(rows: list[dict]) -> str:
    head = (
        "| split | voices | clip | closure on p/b/m: model / teacher | median gap at p/b/m (mm): model / teacher | "
        "opening on open vowels (mm): model / teacher | openness correlation: model / teacher | rest gap in pauses (mm): model / teacher |"
        "\n|---|---|---|---|---|---|---|---|"
    )
    lines = [head]
    by_key: dict[tuple, dict] = {}
    for r in rows:
        by_key.setdefault((r["split"], r["source"], r["clip"]), {})[r["who"]] = r
    for (sp, src, clip), pair in by_key.items():
        m, t = pair["model"], pair["teacher"]
        lines.append(
            f"| {sp} | {src} | {clip} | {m['closure_rate']:.0%} / {t['closure_rate']:.0%} of {m['bilabials']} | "
            f"{m['median_gap_mm']:.2f} / {t['median_gap_mm']:.2f} | {m['open_vowel_gap_mm']:.2f} / {t['open_vowel_gap_mm']:.2f} | "
            f"{m['openness_correlation']:.2f} / {t['openness_correlation']:.2f} | {m['rest_gap_mm']:.2f} / {t['rest_gap_mm']:.2f} |"
        )
    speakers = {
        k[2]: pair
        for k, pair in by_key.items()
        if k[1] == "speaker" and np.isfinite(pair["model"]["openness_correlation"])
    }
    worst = {
        who: lipsync.worst_speaker({s: pair[who]["openness_correlation"] for s, pair in speakers.items()})
        for who in ("model", "teacher")
    }
    if worst["model"] and worst["teacher"]:
        (m_name, m_r), (t_name, t_r) = worst["model"], worst["teacher"]
        lines.append(
            f"\nworst speaker's openness correlation over {len(speakers)} speakers: model {m_r:.2f} ({m_name}), "
            f"teacher {t_r:.2f} ({t_name})"
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--corpus", type=Path, required=True)
    ap.add_argument("--model", type=Path, required=True)
    ap.add_argument("--region", default="mouth", choices=["mouth", "face"], help="vertices of an ICT corpus")
    ap.add_argument("--json", type=Path)
    ap.add_argument(
        "--noise", default="none", help="comma-separated gdp --noise specs, e.g. none,gaussian:20,babble:10"
    )
    ap.add_argument("--splits", default="val,test", help="comma-separated splits (a real-speech corpus has 'real')")
    ap.add_argument(
        "--lipsync",
        action="store_true",
        help="score lip sync (closure on p/b/m, openness correlation) in the model's default style instead",
    )
    ap.add_argument(
        "--encoder-window",
        type=lambda t: tuple(float(x) for x in t.split(",")),
        help="WINDOW,OVERLAP seconds of the Whisper encoder (default: gdp's), to measure it",
    )
    args = ap.parse_args()
    splits = tuple(args.splits.split(","))
    if args.lipsync:
        rows = lipsync_scores(args.model, args.corpus, splits, region=args.region, encoder_window=args.encoder_window)
        print(lipsync_markdown(rows))
        if args.json:
            args.json.write_text(json.dumps(rows, indent=1))
        return
    rows = [
        r
        for noise in args.noise.split(",")
        for r in evaluate(
            args.model, args.corpus, splits, noise=noise, region=args.region, encoder_window=args.encoder_window
        )
    ]
    print(
        "| split | subject | noise | frames | as S00: mean / lip (mm) | best style | best style: mean / lip (mm) | still face: mean / lip (mm) |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(
            f"| {r['split']} | {r['subject']} | {r['noise']} | {r['frames']} | {r['mean_vertex_mm']:.3f} / {r['lip_vertex_mm']:.3f} | {r['best_style']} | "
            f"{r['best_mean_vertex_mm']:.3f} / {r['best_lip_vertex_mm']:.3f} | {r['still_mean_vertex_mm']:.3f} / {r['still_lip_vertex_mm']:.3f} |"
        )
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
