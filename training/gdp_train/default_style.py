"""Chooses a model's default speaking style, the one `gdp` animates with when no --style is given, on
voices held out by speaker, and writes it into the model's config (`default_style`).

    python -m gdp_train.default_style --model ../data/tables-many/d.safetensors \
        --val ../data/real-val --rest ../data/rest-test --write

Every training style is scored with gdp_train.lipsync on the validation set (a real-speech layout with
speakers, as corpus.many_voices --val-out writes it: closure on p/b/m, opening on open vowels, openness
correlation, the worst speaker's) and on clips of silence and room noise (corpus.rests: the lip gap
where nothing is said). The rule: among the styles whose mouth rests in silence (gap <= 0.5 mm, the
lip-sync issue's bound), the highest closure rate + openness correlation; when none rests, the style
with the smallest gap in silence. Subject 0 is what VOCA evaluates and what files without the field
use; it is one random draw of the corpus generator's styles, not the best articulated one.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from .evaluate import lipsync_scores
from .lipsync import worst_speaker
from .model import load_gdpnet, save_gdpnet

REST_BOUND_MM = 0.5


def score_styles(model: Path, val: Path, rest: Path | None) -> dict[str, dict]:
    """Every training style's lip sync, by subject name: the pooled validation row, its worst
    speaker, and the gap in silence (NaN without `rest`)."""
    names = load_gdpnet(str(model)).cfg.subject_names
    styles = list(range(len(names)))
    val_rows = [r for r in lipsync_scores(model, val, ("real",), styles=styles) if r["who"] == "model"]
    rest_rows = [] if rest is None else lipsync_scores(model, rest, ("real",), styles=styles)
    scores = {}
    for style, name in enumerate(names):
        rows = [r for r in val_rows if r["style"] == style]
        pooled = next(r for r in rows if r["source"] == "real" and r["clip"] == "all")
        worst = worst_speaker({r["clip"]: r["openness_correlation"] for r in rows if r["source"] == "speaker"})
        silence = next(
            (r["rest_gap_mm"] for r in rest_rows if r["who"] == "model" and r["style"] == style and r["clip"] == "all"),
            math.nan,
        )
        scores[name] = {
            "closure_rate": pooled["closure_rate"],
            "median_gap_mm": pooled["median_gap_mm"],
            "open_vowel_gap_mm": pooled["open_vowel_gap_mm"],
            "openness_correlation": pooled["openness_correlation"],
            "worst_speaker": worst[0] if worst else None,
            "worst_speaker_correlation": worst[1] if worst else math.nan,
            "rest_gap_mm": pooled["rest_gap_mm"],
            "silence_gap_mm": silence,
        }
    return scores


def choose(rows: dict[str, dict], rest_bound_mm: float = REST_BOUND_MM) -> str:
    """The module docstring's rule over {style name: score_styles row}."""
    if not rows:
        raise ValueError("no styles to choose from")
    resting = {k: r for k, r in rows.items() if not r["silence_gap_mm"] > rest_bound_mm}  # nan: not measured
    if resting:
        return max(resting, key=lambda k: resting[k]["closure_rate"] + resting[k]["openness_correlation"])
    return min(rows, key=lambda k: rows[k]["silence_gap_mm"])


def write_default_style(model_path: Path, name: str) -> None:
    """Rewrites the model file with `default_style = name` in its config (weights unchanged)."""
    model = load_gdpnet(str(model_path))
    if name not in model.cfg.subject_names:
        raise ValueError(f"{model_path}: no training subject {name!r} (it has {model.cfg.subject_names})")
    model.cfg.default_style = name
    tmp = model_path.with_suffix(".tmp")
    save_gdpnet(model, str(tmp))
    tmp.replace(model_path)


def markdown(rows: dict[str, dict], chosen: str) -> str:
    lines = [
        "| style | closure p/b/m | gap at p/b/m | opening on open vowels | openness r (worst speaker) | rest gap in pauses | silence |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, r in rows.items():
        mark = f"**{name}** (chosen)" if name == chosen else name
        lines.append(
            f"| {mark} | {r['closure_rate']:.1%} | {r['median_gap_mm']:.2f} mm | {r['open_vowel_gap_mm']:.2f} mm | "
            f"{r['openness_correlation']:.3f} ({r['worst_speaker_correlation']:.2f}) | {r['rest_gap_mm']:.2f} mm | "
            f"{r['silence_gap_mm']:.2f} mm |"
        )
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", type=Path, required=True)
    ap.add_argument("--val", type=Path, required=True, help="validation voices (corpus.many_voices --val-out)")
    ap.add_argument("--rest", type=Path, help="silence and room-noise clips (corpus.rests --out)")
    ap.add_argument("--write", action="store_true", help="write the chosen style into the model's config")
    ap.add_argument("--json", type=Path, help="write every style's scores as JSON")
    args = ap.parse_args()
    rows = score_styles(args.model, args.val, args.rest)
    for name, row in rows.items():
        print(f"{name}: {json.dumps(row)}", flush=True)
    chosen = choose(rows)
    print(markdown(rows, chosen))
    if args.json:
        args.json.write_text(json.dumps({"chosen": chosen, "styles": rows}, indent=1))
    if args.write:
        write_default_style(args.model, chosen)
        print(f"{args.model}: default_style = {chosen}")


if __name__ == "__main__":
    main()
