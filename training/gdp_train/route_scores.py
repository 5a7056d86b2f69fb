"""Scores a lip-sync route that is not the network (a phone recognizer into the teacher, Rhubarb) on a
real-speech-layout corpus, with the metric of gdp_train.lipsync against each clip's reference phones
(phones.tsv), pooled over the corpus ("all") and per speaker where subjects.json names them.

Shapes: a route maps (audio path, frame count T) -> gap [T] (mm, or any scale where 0 is closed lips).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Callable

import numpy as np

from . import lipsync
from .corpus.alignments import read_phones_tsv
from .corpus.layout import read_subjects

Route = Callable[[Path, int], np.ndarray]


def score_route(corpus: Path, route: Route) -> dict[str, lipsync.LipSync]:
    meta = read_subjects(corpus)
    fps = float(meta["fps"])
    pools: dict[str, lipsync.LipSync] = {}
    for subject in meta["subjects"]:
        for clip in subject.get("clips", []):
            folder = corpus / subject["name"] / "sequences" / clip["sequence"]
            sc = lipsync.score(
                route(next(folder.glob("audio.*")), clip["frames"]), read_phones_tsv(folder / "phones.tsv"), fps
            )
            for key in ["all"] + ([clip["speaker"]] if "speaker" in clip else []):
                pools[key] = pools.get(key, lipsync.EMPTY) + sc
    return pools


def print_route(
    name: str, pools: dict[str, lipsync.LipSync], json_path: Path | None = None, gaps_in_mm: bool = True
) -> None:
    """One markdown row: closure, gaps (when the route's scale is mm), openness r and its worst speaker."""
    rows = {k: v.row() for k, v in pools.items()}
    worst_one = lipsync.worst_speaker({k: v.openness_correlation for k, v in pools.items() if k != "all"})
    a = rows["all"]
    mm = (lambda v: f"{v:.2f}") if gaps_in_mm else (lambda v: "–")
    worst = f"{worst_one[1]:.2f}" if worst_one else "–"
    print(
        "| route | p/b/m | closure | median gap at p/b/m (mm) | opening on open vowels (mm) | openness r (worst speaker) | rest gap (mm) |"
    )
    print("|---|---|---|---|---|---|---|")
    print(
        f"| {name} | {a['bilabials']} | {a['closure_rate']:.0%} | {mm(a['median_gap_mm'])} | {mm(a['open_vowel_gap_mm'])} | "
        f"{a['openness_correlation']:.2f} ({worst}) | {mm(a['rest_gap_mm'])} |"
    )
    if json_path:
        json_path.write_text(json.dumps(rows, indent=1))
