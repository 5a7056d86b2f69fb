"""Where the lips fail to meet: every p/b/m the closure score counts as open, with its context, and
the closure rate by phone length, by the phone after it and by how far from the phone's span the lips
are allowed to close. What a viewer would look at, and whether a miss is the face's or the timing's
(a closure a few frames beside the phone is the timing's: a pocketsphinx alignment, or the estimated
timings of `corpus.estimated_timing`).

    python -m gdp_train.closure_misses --model ../assets/models/gdpnet-default.safetensors --corpus ../data/real-val

Shapes: a model animates each sequence [T, N, 3]; its inner-lip centre gap [T] is judged at each p/b/m
(`lipsync.bilabials`).
"""

from __future__ import annotations

import argparse
import json
import math
from dataclasses import asdict
from pathlib import Path

from . import lipsync
from .corpus.alignments import read_phones_tsv
from .data import Corpus
from .evaluate import centre_gaps
from .model import load_gdpnet

EXTRA_FRAMES = (0, 2, 4, 7)  # the score's own span (the phone ±1 frame), then ±3, ±5, ±8 frames
LENGTH_BINS_S = (0.035, 0.05, 0.08, 0.12)


def closures(model_path: Path, corpus_dir: Path, split: str = "real") -> list[dict]:
    """Each judged p/b/m of `split` (clips with an open vowel), the model in its default style: its
    clip, transcript, `lipsync.Bilabial` fields and whether the lips meet within each EXTRA_FRAMES."""
    model = load_gdpnet(str(model_path))
    corpus = Corpus(corpus_dir, model.cfg.front_end, model.cfg.feature_fps)
    style = model.cfg.default_style_index
    rows = []
    for seq in corpus.sequences(split):
        phones = read_phones_tsv(seq.folder / "phones.tsv")
        gap = centre_gaps(model, corpus, seq, [style])[("model", style)]
        text_file = seq.folder / "text.txt"
        text = text_file.read_text().strip() if text_file.exists() else ""
        widened = [lipsync.bilabials(gap, phones, corpus.fps, k) for k in EXTRA_FRAMES]
        for judged in zip(*widened):
            first = judged[0]
            if math.isnan(first.threshold_mm):  # no open vowel: not judged
                continue
            rows.append(
                {
                    "clip": seq.folder.name,
                    "text": text,
                    **asdict(first),
                    "closed": first.closed,
                    "closed_within": {str(k + 1): b.closed for k, b in zip(EXTRA_FRAMES, judged)},
                }
            )
    return rows


def _rate(rows: list[dict], key=lambda r: r["closed"]) -> str:
    closed = sum(bool(key(r)) for r in rows)
    return f"{closed}/{len(rows)} ({closed / len(rows):.1%})" if rows else "–"


def report(rows: list[dict]) -> str:
    """Markdown: closure by tolerance, by length and by the phone after, then every miss."""
    lines = ["| lips meet within | closure |", "|---|---|"]
    for k in EXTRA_FRAMES:
        lines.append(f"| the phone ±{k + 1} frames | {_rate(rows, lambda r, k=k: r['closed_within'][str(k + 1)])} |")
    lines += ["", "| p/b/m length | closure |", "|---|---|"]
    edges = (0.0, *LENGTH_BINS_S, float("inf"))
    for lo, hi in zip(edges, edges[1:]):
        inside = [r for r in rows if lo - 1e-9 <= r["end_s"] - r["start_s"] < hi - 1e-9]
        label = f"{lo * 1000:.0f} ms or more" if math.isinf(hi) else f"{lo * 1000:.0f}–{hi * 1000:.0f} ms"
        lines.append(f"| {label} | {_rate(inside)} |")
    afters = sorted({r["after"] for r in rows})
    lines += ["", "| phone after | closure |", "|---|---|"]
    for a in afters:
        lines.append(f"| {a or '(end)'} | {_rate([r for r in rows if r['after'] == a])} |")
    lines += ["", "| clip | at | context | length | gap / threshold | meets within ±8 frames | transcript |"]
    lines.append("|---|---|---|---|---|---|---|")
    for r in rows:
        if r["closed"]:
            continue
        lines.append(
            f"| {r['clip']} | {r['start_s']:.2f} s | {r['before']} [{r['phone']}] {r['after']} | "
            f"{(r['end_s'] - r['start_s']) * 1000:.0f} ms | {r['gap_mm']:.2f} / {r['threshold_mm']:.2f} mm | "
            f"{'yes' if r['closed_within'][str(EXTRA_FRAMES[-1] + 1)] else 'no'} | {r['text'][:60]} |"
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", type=Path, required=True)
    ap.add_argument("--corpus", type=Path, required=True, help="a score set in the real-speech layout")
    ap.add_argument("--split", default="real")
    ap.add_argument("--json", type=Path, help="write every judged p/b/m here")
    args = ap.parse_args()
    rows = closures(args.model, args.corpus, args.split)
    print(report(rows))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
