"""Lip sync per language: each model (in its default style) and the teacher on each score set of
`corpus.estimated_timing` (one per language, phones timed by synthesis or, for Mandarin, by
Whisper), pooled over the set's clips, as one markdown table.

    python -m gdp_train.language_table --model tiny.en=../assets/models/gdpnet-default.safetensors \\
        --model base=../data/tables-many-base/d.safetensors \\
        --set en=../data/real-val-est --set de=../data/ml-de --set fr=../data/ml-fr --json ../data/languages.json

Shapes: a row per (language, model or "teacher"), as gdp_train.evaluate's "all" rows.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from .evaluate import lipsync_scores


def named_path(text: str) -> tuple[str, Path]:
    name, sep, path = text.partition("=")
    if not sep or not name or not path:
        raise argparse.ArgumentTypeError(f"{text!r}: write NAME=PATH")
    return name, Path(path)


def language_rows(models: list[tuple[str, Path]], sets: list[tuple[str, Path]]) -> list[dict]:
    """Each model's and the teacher's pooled row on each set (the teacher once per set)."""
    rows = []
    for language, corpus in sets:
        for k, (name, model) in enumerate(models):
            for r in lipsync_scores(model, corpus, splits=("real",)):
                if r["clip"] != "all" or r["source"] != "real" or (r["who"] == "teacher" and k > 0):
                    continue
                rows.append({"language": language, "model": name if r["who"] == "model" else "teacher", **r})
    return rows


def markdown(rows: list[dict]) -> str:
    lines = [
        "| language | model | closure on p/b/m | median gap at p/b/m | opening on open vowels | openness r (worst clip) |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['language']} | {r['model']} | {r['closure_rate']:.0%} of {r['bilabials']} | {r['median_gap_mm']:.2f} mm | "
            f"{r['open_vowel_gap_mm']:.2f} mm | {r['openness_correlation']:.2f} ({r['worst_correlation']:.2f}) |"
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", type=named_path, action="append", required=True, help="NAME=model.safetensors")
    ap.add_argument("--set", type=named_path, action="append", required=True, help="LANGUAGE=score set folder")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    rows = language_rows(args.model, args.set)
    print(markdown(rows))
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
