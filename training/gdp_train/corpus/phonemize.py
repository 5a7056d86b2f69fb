"""The teacher's phones for each word of a transcript in English, German, French, Spanish, Portuguese,
Japanese or Mandarin, with no recording: where pocketsphinx (English only) cannot help.

- English and the Romance and Germanic languages: espeak-ng's phonemizer (`--ipa --sep=_`) on the whole
  transcript, so that its allophones follow their context (Spanish /b/ between vowels is [β]); when
  espeak-ng joins words (French "tout le monde" -> one group) the clip's words are phonemized one by one.
- Japanese: the words and their kana readings from MeCab with UniDic-lite (fugashi), read by espeak-ng's
  Japanese voice (it reads kana, not kanji).
- Mandarin: each character's pinyin (pypinyin), its initial and final mapped below (espeak-ng's Debian
  build reads hanzi as English letter names).

IPA segments map to the teacher's ARPAbet set by `alignments.ipa_to_arpabet` and, for sounds English
lacks, by `EXTRA_IPA` below: how we read each is the nearest English mouth shape, but the bilabial
approximant [β], which the teacher shapes as lips that approach without sealing (`bh`).

Shapes: words: list[str] -> list[list[str]] (ARPAbet-like phones per word).
"""

from __future__ import annotations

import functools
import re
import subprocess
import unicodedata

from .alignments import IPA_TO_ARPABET, MODIFIERS

ESPEAK_VOICES = {"en": "en-us", "de": "de", "fr": "fr", "es": "es-419", "pt": "pt-br", "ja": "ja"}
LANGUAGES = (*ESPEAK_VOICES, "zh")

EXTRA_IPA = {
    "y": "uw",  # French u, German ü: rounded lips
    "ʏ": "uh",
    "ø": "ow",
    "œ": "ao",
    "ɜ": "er",
    "ɨ": "ih",
    "ᵻ": "ih",
    "ɯ": "uh",
    "ɤ": "ah",
    "ɵ": "uh",
    "ɘ": "ax",
    "ä": "aa",
    "ʁ": "r",
    "ʀ": "r",
    "x": "hh",
    "χ": "hh",
    "ɸ": "f",  # Japanese fu: lips close to each other; the teacher has no closer shape that does not seal
    "β": "bh",
    "ɣ": "g",
    "ɲ": "n",
    "ɴ": "ng",
    "ʎ": "l",
    "ɕ": "sh",
    "ʑ": "zh",
    "ʂ": "sh",
    "ʐ": "zh",
    "ɭ": "l",
    "ɻ": "r",
    "ɥ": "w",
    "ʋ": "v",
    "ʝ": "y",
    "ɰ": "w",
    "ɽ": "d",
    "??": "uh",  # espeak-ng's German [ʊɐ] of "wurde", "durch", which its IPA table cannot name
}
DIPHTHONGS = {"aɪ": "ay", "ai": "ay", "aʊ": "aw", "au": "aw", "ɔʏ": "oy", "ɔɪ": "oy", "oi": "oy", "eɪ": "ey"}
DIPHTHONGS.update({"ei": "ey", "oʊ": "ow", "ou": "ow", "əʊ": "ow", "tʃ": "ch", "dʒ": "jh"})
SEGMENT_PHONES = {**IPA_TO_ARPABET, **EXTRA_IPA, **DIPHTHONGS}
DIACRITICS = MODIFIERS + "-ᵝˈˌ\u200d\u0361\u035c.̞̝̟̠̪̥̩̯̆ˑ"


def ipa_segment_phones(segment: str) -> list[str]:
    """Teacher phones of one espeak-ng IPA segment (a phone, a diphthong or an affricate like [ts], [pf]):
    the whole segment when it is known, else its longest known pieces from the left."""
    s = unicodedata.normalize("NFC", "".join(c for c in unicodedata.normalize("NFD", segment) if c not in DIACRITICS))
    out, k = [], 0
    while k < len(s):
        for n in (3, 2, 1):
            piece = s[k : k + n]
            if len(piece) == n and piece in SEGMENT_PHONES:
                if SEGMENT_PHONES[piece] != "pau":
                    out.append(SEGMENT_PHONES[piece])
                k += n
                break
        else:
            raise ValueError(f"no teacher phone for the IPA {s[k]!r} (in {segment!r})")
    return out


@functools.lru_cache(maxsize=4096)
def _espeak_ipa(text: str, voice: str) -> str:
    try:
        run = subprocess.run(
            ["espeak-ng", "-q", "--ipa", "--sep=_", "-v", voice, text], capture_output=True, text=True, check=True
        )
    except FileNotFoundError as e:
        raise FileNotFoundError("espeak-ng is not installed (Debian: apt install espeak-ng)") from e
    return run.stdout


def drop_language_switches(ipa: str) -> str:
    """espeak-ng's IPA without the markers of words it reads as another language's (a name: `(en)`);
    their phones are kept."""
    return re.sub(r"\([a-z-]+\)", "", ipa)


def _groups(ipa: str) -> list[list[str]]:
    """espeak-ng's IPA output -> its word groups, each a list of teacher phones."""
    ipa = drop_language_switches(ipa)
    groups = []
    for group in ipa.split():
        phones = [p for seg in group.split("_") if seg for p in ipa_segment_phones(seg)]
        if phones:
            groups.append(phones)
    return groups


def espeak_word_phones(words: list[str], voice: str) -> list[list[str]]:
    whole = _groups(_espeak_ipa(" ".join(words), voice))
    if len(whole) == len(words):
        return whole
    out = []
    for w in words:
        groups = _groups(_espeak_ipa(w, voice))
        out.append([p for g in groups for p in g])
    return out


PINYIN_INITIALS = {
    "zh": ["jh"],
    "ch": ["ch"],
    "sh": ["sh"],
    "b": ["b"],
    "p": ["p"],
    "m": ["m"],
    "f": ["f"],
    "d": ["d"],
    "t": ["t"],
    "n": ["n"],
    "l": ["l"],
    "g": ["g"],
    "k": ["k"],
    "h": ["hh"],
    "j": ["jh"],
    "q": ["ch"],
    "x": ["sh"],
    "r": ["r"],
    "z": ["z"],
    "c": ["s"],
    "s": ["s"],
    "y": ["y"],
    "w": ["w"],
}
PINYIN_FINALS = {
    "a": ["aa"],
    "o": ["ao"],
    "e": ["ah"],
    "i": ["iy"],
    "u": ["uw"],
    "v": ["uw"],
    "ai": ["ay"],
    "ei": ["ey"],
    "ao": ["aw"],
    "ou": ["ow"],
    "an": ["aa", "n"],
    "en": ["ah", "n"],
    "ang": ["aa", "ng"],
    "eng": ["ah", "ng"],
    "ong": ["uh", "ng"],
    "er": ["er"],
    "ia": ["y", "aa"],
    "ie": ["y", "eh"],
    "iao": ["y", "aw"],
    "iu": ["y", "ow"],
    "ian": ["y", "eh", "n"],
    "in": ["iy", "n"],
    "iang": ["y", "aa", "ng"],
    "ing": ["iy", "ng"],
    "iong": ["y", "uh", "ng"],
    "ua": ["w", "aa"],
    "uo": ["w", "ao"],
    "uai": ["w", "ay"],
    "ui": ["w", "ey"],
    "uan": ["w", "aa", "n"],
    "un": ["w", "ah", "n"],
    "uang": ["w", "aa", "ng"],
    "ve": ["y", "eh"],
    "van": ["y", "eh", "n"],
    "vn": ["y", "n"],
}


def pinyin_phones(syllable: str) -> list[str]:
    """Teacher phones of one toneless pinyin syllable (ü written v)."""
    s = syllable.lower().rstrip("012345")
    initial = next((i for i in ("zh", "ch", "sh") if s.startswith(i)), s[:1] if s[:1] in PINYIN_INITIALS else "")
    final = s[len(initial) :]
    if initial in ("j", "q", "x", "y") and final.startswith("u"):
        final = "v" + final[1:]  # ju, qu, xu, yu are ü
    if initial == "y" and final[:1] in ("i", "v"):
        initial = ""  # yi, yin, ying, yu, yuan: the i or ü is the vowel
    if initial == "w" and final == "u":
        initial = ""
    if final not in PINYIN_FINALS:
        raise ValueError(f"pinyin {syllable!r}: no final {final!r}")
    return [*PINYIN_INITIALS.get(initial, []), *PINYIN_FINALS[final]]


def mandarin_word_phones(words: list[str]) -> list[list[str]]:
    from pypinyin import Style, lazy_pinyin

    return [[p for syl in lazy_pinyin(w, style=Style.NORMAL, v_to_u=False) for p in pinyin_phones(syl)] for w in words]


def japanese_words(text: str) -> tuple[list[str], list[str]]:
    """(words, katakana readings) of Japanese text by MeCab with UniDic-lite; punctuation dropped."""
    import fugashi

    words, readings = [], []
    for token in fugashi.Tagger()(text):
        reading = token.feature.pron or token.feature.kana
        if token.feature.pos1 in ("補助記号", "空白") or not reading or reading == "*":
            continue
        words.append(token.surface)
        readings.append(reading)
    return words, readings


def transcript_words(text: str, language: str) -> list[str]:
    """The words Whisper aligns: MeCab's for Japanese, characters for Mandarin, else space-separated
    words with punctuation stripped."""
    if language == "ja":
        return japanese_words(text)[0]
    if language == "zh":
        return [c for c in text if not c.isspace() and c.isalnum()]
    return [w for w in (re.sub(r"[^\w'-]", "", t) for t in text.split()) if w]


def word_phones(text: str, language: str) -> tuple[list[str], list[list[str]]]:
    """(words, teacher phones of each word) of a transcript in `language` (one of LANGUAGES)."""
    if language not in LANGUAGES:
        raise ValueError(f"language {language!r}: phones are made for {', '.join(LANGUAGES)}")
    if language == "zh":
        words = transcript_words(text, language)
        return words, mandarin_word_phones(words)
    if language == "ja":
        words, readings = japanese_words(text)
        return words, [espeak_word_phones([r], ESPEAK_VOICES["ja"])[0] if r else [] for r in readings]
    words = transcript_words(text, language)
    return words, espeak_word_phones(words, ESPEAK_VOICES[language])
