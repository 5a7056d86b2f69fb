"""Sentences made by our code for phone coverage: a small lexicon that covers every ARPAbet phone
(bilabials, labiodentals, rounded and open vowels), arranged by a seeded template grammar."""

from __future__ import annotations

import random

SUBJECTS = [
    "the farmer",
    "my brother",
    "a young boy",
    "the old woman",
    "her father",
    "the teacher",
    "a pale moon",
    "the baker",
    "our mayor",
    "the pilot",
    "a vivid bird",
    "the judge",
    "his mother",
    "the shy pupil",
]
VERBS = [
    "bought",
    "moved",
    "fixed",
    "opened",
    "pushed",
    "watched",
    "carried",
    "measured",
    "polished",
    "viewed",
    "chose",
    "threw",
    "found",
    "bumped",
    "judged",
    "loved",
    "pulled",
    "shaped",
    "washed",
    "typed",
]
OBJECTS = [
    "a blue boat",
    "the huge map",
    "five brown boxes",
    "my warm shoes",
    "the paper moon",
    "a cheap fridge",
    "the heavy oven",
    "two ripe plums",
    "a thin rope",
    "the wooden bowl",
    "four bright coins",
    "the new phone",
    "a woolen jumper",
    "the big umbrella",
    "seven purple beads",
    "the muddy path",
]
TAILS = [
    "before noon",
    "at the zoo",
    "by the pool",
    "with much joy",
    "near the beach",
    "in the morning",
    "over the bridge",
    "after the show",
    "beyond the valley",
    "every autumn",
    "for a few hours",
    "on a boat",
]


def make_sentences(count: int, seed: int) -> list[str]:
    """`count` distinct sentences of roughly 3-5 s of speech."""
    rng = random.Random(seed)
    out: list[str] = []
    seen = set()
    while len(out) < count:
        parts = [rng.choice(SUBJECTS), rng.choice(VERBS), rng.choice(OBJECTS), rng.choice(TAILS)]
        if rng.random() < 0.5:
            parts.append("and " + rng.choice(VERBS) + " " + rng.choice(OBJECTS))
        s = " ".join(parts).capitalize() + "."
        if s not in seen:
            seen.add(s)
            out.append(s)
    return out
