"""Pronunciations of words pocketsphinx's dictionary (cmudict) lacks: names, rare and compound words
("northanger", "workhouse") that Whisper writes and forced alignment then refuses. espeak-ng (Debian,
already the corpus's TTS voice) spells them in IPA; each IPA phone maps to its cmudict ARPAbet
symbol. Stress and length marks are dropped (cmudict's acoustic model has no stress).

Shapes: word -> ARPAbet phones, e.g. "workhouse" -> ["w", "er", "k", "hh", "aw", "s"].
"""

from __future__ import annotations

import subprocess
import unicodedata

# IPA (espeak-ng en-us, marks removed) -> ARPAbet. Longest match first, so diphthongs and affricates
# win over their parts; r-coloured vowels split into vowel + R as cmudict writes them ("ɔɹ" -> ao r).
IPA_TO_ARPABET = {
    "aɪ": ["ay"],
    "aʊ": ["aw"],
    "eɪ": ["ey"],
    "oʊ": ["ow"],
    "ɔɪ": ["oy"],
    "tʃ": ["ch"],
    "dʒ": ["jh"],
    "ɑ": ["aa"],
    "ɒ": ["aa"],
    "a": ["aa"],
    "æ": ["ae"],
    "ʌ": ["ah"],
    "ə": ["ah"],
    "ɐ": ["ah"],
    "ɔ": ["ao"],
    "ɛ": ["eh"],
    "e": ["eh"],
    "ɜ": ["er"],
    "ɚ": ["er"],
    "ɝ": ["er"],
    "ɪ": ["ih"],
    "ᵻ": ["ih"],
    "i": ["iy"],
    "ʊ": ["uh"],
    "u": ["uw"],
    "o": ["ow"],
    "p": ["p"],
    "b": ["b"],
    "t": ["t"],
    "d": ["d"],
    "k": ["k"],
    "ɡ": ["g"],
    "g": ["g"],
    "f": ["f"],
    "v": ["v"],
    "θ": ["th"],
    "ð": ["dh"],
    "s": ["s"],
    "z": ["z"],
    "ʃ": ["sh"],
    "ʒ": ["zh"],
    "h": ["hh"],
    "m": ["m"],
    "n": ["n"],
    "ŋ": ["ng"],
    "l": ["l"],
    "ɫ": ["l"],
    "ɹ": ["r"],
    "r": ["r"],
    "w": ["w"],
    "j": ["y"],
    "ɾ": ["t"],
    "ʔ": ["t"],
    "x": ["k"],
}
MARKS = set("ˈˌːˑ‿")


def ipa_to_arpabet(ipa: str) -> list[str]:
    """ARPAbet of one word's IPA (phones separated by "_" or not); ValueError on a symbol it lacks."""
    text = "".join(c for c in unicodedata.normalize("NFD", ipa) if c not in MARKS and not unicodedata.combining(c))
    text = text.replace("_", "").replace(" ", "")
    out, k = [], 0
    longest = max(len(s) for s in IPA_TO_ARPABET)
    while k < len(text):
        for size in range(min(longest, len(text) - k), 0, -1):
            if text[k : k + size] in IPA_TO_ARPABET:
                out += IPA_TO_ARPABET[text[k : k + size]]
                k += size
                break
        else:
            raise ValueError(f"IPA {ipa!r}: no ARPAbet for {text[k]!r}")
    return out


def espeak_arpabet(word: str, voice: str = "en-us") -> list[str]:
    """espeak-ng's pronunciation of `word` in ARPAbet."""
    done = subprocess.run(["espeak-ng", "-q", "-v", voice, "--ipa", "--sep=_", word], capture_output=True, text=True)
    if done.returncode != 0 or not done.stdout.strip():
        raise ValueError(f"espeak-ng could not pronounce {word!r}: {done.stderr.strip()}")
    return ipa_to_arpabet(done.stdout.strip())
