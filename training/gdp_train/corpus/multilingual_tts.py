"""Speech in other languages for training: espeak-ng's voices saying word sequences of German, French,
Spanish, Portuguese and Japanese, their phones (IPA phoneme events, `tts_alignment.synthesize_ipa`)
driven through the teacher in the corpus's training styles, a share of the sentences in the
validation subjects' instead, as corpus.real_voices adds recordings.

The words come from the PyPI package `faker` (MIT): its lorem word lists (de_DE, fr_FR, es_ES, ja_JP)
and, for Portuguese, which has none, the words of its pt_BR job titles; a sentence is 6 to 12 words
drawn with the seed. Nothing here is read from ../shared (its multilingual clips are a score set).

    python -m gdp_train.corpus.multilingual_tts --corpus ../data/corpus-many --languages de,fr,es,pt,ja \\
        --sentences 60 --seed 0

Shapes: as corpus.real_voices (verts.npy [T, N, 3], weights.npy [T, K], phones.tsv per sequence).
"""

from __future__ import annotations

import argparse
import importlib
import random
import re
import tempfile
from pathlib import Path

from ..audio_io import write_wav
from .phonemize import ESPEAK_VOICES
from .real_voices import add_aligned
from .tts_alignment import spoken_text, synthesize_ipa

WORD_SOURCES = {
    "de": ("faker.providers.lorem.de_DE", "word_list"),
    "fr": ("faker.providers.lorem.fr_FR", "word_list"),
    "es": ("faker.providers.lorem.es_ES", "word_list"),
    "pt": ("faker.providers.job.pt_BR", "jobs"),
    "ja": ("faker.providers.lorem.ja_JP", "word_list"),
}
LANGUAGES = tuple(WORD_SOURCES)
STRETCH = (0.85, 1.2)  # espeak-ng's speaking rate, 175 words a minute divided by this


def word_pool(language: str) -> list[str]:
    """The distinct words of `language`'s faker list, in its order (letters only)."""
    if language not in WORD_SOURCES:
        raise ValueError(f"language {language!r}: words come for {', '.join(LANGUAGES)}")
    module, attr = WORD_SOURCES[language]
    entries = getattr(importlib.import_module(module).Provider, attr)
    words = [w for e in entries for w in re.split(r"[\s,;:()/-]+", e) if w and all(c.isalpha() for c in w)]
    return list(dict.fromkeys(words))


def sentences(language: str, count: int, seed: int) -> list[str]:
    rng = random.Random(f"{seed}:{language}")
    pool = word_pool(language)
    joiner = "" if language == "ja" else " "
    return [joiner.join(rng.choice(pool) for _ in range(rng.randint(6, 12))) for _ in range(count)]


def add_languages(corpus: Path, languages: list[str], count: int, seed: int, styles_per_clip: int, val_share: float):
    rng = random.Random(seed)
    with tempfile.TemporaryDirectory() as tmp:
        for language in languages:
            voice = ESPEAK_VOICES[language]
            clips = []
            for k, text in enumerate(sentences(language, count, seed)):
                audio, phones = synthesize_ipa(voice, spoken_text(text, language), rng.uniform(*STRETCH))
                wav = Path(tmp) / f"{language}_{k:03d}.wav"
                write_wav(wav, audio)
                clips.append((wav, text, phones, rng.random() < val_share))
            add_aligned(corpus, clips, styles_per_clip, f"espeak-{language}", source=f"espeak:{voice}")
            print(f"{corpus}: {len(clips)} {language} sentences ({sum(c[3] for c in clips)} to validation)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--corpus", type=Path, required=True, help="a generated corpus to add the sentences to")
    ap.add_argument("--languages", default=",".join(LANGUAGES), help=f"comma list of {', '.join(LANGUAGES)}")
    ap.add_argument("--sentences", type=int, default=60, help="per language")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--styles-per-clip", type=int, default=2)
    ap.add_argument("--val-share", type=float, default=0.1, help="share of sentences spoken by validation subjects")
    args = ap.parse_args()
    languages = [x for x in args.languages.split(",") if x]
    unknown = [x for x in languages if x not in WORD_SOURCES]
    if unknown:
        raise SystemExit(f"--languages: no words for {', '.join(unknown)}; use {', '.join(LANGUAGES)}")
    add_languages(args.corpus, languages, args.sentences, args.seed, args.styles_per_clip, args.val_share)


if __name__ == "__main__":
    main()
