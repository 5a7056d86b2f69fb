"""Phone alignments of real recordings -> ARPAbet timelines for the teacher: Praat TextGrids (long
and short text formats; MFA's IPA phone set or ARPAbet) and pocketsphinx alignment .tsv files.

Shapes: -> [(arpabet_phone, start_s, end_s)], silence as "pau".
"""

from __future__ import annotations

import re
from pathlib import Path

# MFA's English IPA phones -> ARPAbet (length marks, palatalisation and aspiration dropped first).
IPA_TO_ARPABET = {
    "ɑ": "aa",
    "ɒ": "aa",
    "a": "aa",
    "æ": "ae",
    "ʌ": "ah",
    "ə": "ax",
    "ɐ": "ah",
    "ɔ": "ao",
    "aw": "aw",
    "aj": "ay",
    "ɛ": "eh",
    "ɝ": "er",
    "ɚ": "er",
    "ej": "ey",
    "e": "ey",
    "ɪ": "ih",
    "i": "iy",
    "ow": "ow",
    "o": "ow",
    "ɔj": "oy",
    "ʊ": "uh",
    "u": "uw",
    "ʉ": "uw",
    "b": "b",
    "tʃ": "ch",
    "d": "d",
    "ð": "dh",
    "f": "f",
    "ɡ": "g",
    "g": "g",
    "h": "hh",
    "dʒ": "jh",
    "k": "k",
    "c": "k",
    "l": "l",
    "ɫ": "l",
    "m": "m",
    "n": "n",
    "ŋ": "ng",
    "p": "p",
    "ɹ": "r",
    "r": "r",
    "s": "s",
    "ʃ": "sh",
    "t": "t",
    "θ": "th",
    "v": "v",
    "w": "w",
    "j": "y",
    "z": "z",
    "ʒ": "zh",
    "ɾ": "d",
    "ʔ": "t",
    "m̩": "m",
    "n̩": "n",
    "ɫ̩": "l",
    "ɟ": "g",
    "ç": "hh",
    "spn": "pau",
    "sil": "pau",
    "": "pau",
    "sp": "pau",
}
MODIFIERS = "ːʲʰʷ̃"


def ipa_to_arpabet(phone: str) -> str:
    p = phone.strip()
    if re.fullmatch(r"[A-Z]+[012]?", p):
        return p.lower().rstrip("012")  # ARPAbet (upper case, optional stress digit)
    for m in MODIFIERS:
        p = p.replace(m, "")
    if p in IPA_TO_ARPABET:
        return IPA_TO_ARPABET[p]
    raise ValueError(f"no ARPAbet phone for {phone!r}")


def read_textgrid(path: Path, tier: str = "phones") -> list[tuple[str, float, float]]:
    """The intervals of `tier` in a long- or short-format TextGrid."""
    text = path.read_text(encoding="utf-8")
    if "intervals [" in text:  # long format
        blocks = re.split(r"\n\s*item \[\d+\]:", text)
        for b in blocks:
            if re.search(r'name = "%s"' % re.escape(tier), b):
                ivs = re.findall(r'xmin = ([\d.]+)\s+xmax = ([\d.]+)\s+text = "(.*)"', b)
                return [(ipa_to_arpabet(t), float(a), float(e)) for a, e, t in ivs]
        raise ValueError(f"{path}: no tier named {tier!r}")
    # Short format: after each tier header come: "IntervalTier", "name", xmin, xmax, count, then triples.
    tokens = re.findall(r'"[^"]*"|[-\d.]+', text.split("<exists>", 1)[-1])
    i = 0
    while i < len(tokens):
        if tokens[i] == '"IntervalTier"':
            name = tokens[i + 1].strip('"')
            count = int(float(tokens[i + 4]))
            triples = tokens[i + 5 : i + 5 + 3 * count]
            if name == tier:
                return [
                    (ipa_to_arpabet(triples[k + 2].strip('"')), float(triples[k]), float(triples[k + 1]))
                    for k in range(0, len(triples), 3)
                ]
            i += 5 + 3 * count
        else:
            i += 1
    raise ValueError(f"{path}: no tier named {tier!r}")


def read_pocketsphinx_tsv(path: Path) -> list[tuple[str, float, float]]:
    """`#word<TAB>phone<TAB>start_s<TAB>end_s` lines (SIL = silence)."""
    out = []
    for line in path.read_text().splitlines():
        if not line.strip() or line.startswith("#"):
            continue
        _, phone, start, end = line.split("\t")
        out.append(("pau" if phone.upper() in ("SIL", "+SPN+", "+NSN+") else phone.lower(), float(start), float(end)))
    return out


def write_phones_tsv(path: Path, phones: list[tuple[str, float, float]]) -> None:
    """The corpus's phones.tsv: a header, then phone, start_s, end_s per line."""
    path.write_text("phone\tstart_s\tend_s\n" + "".join(f"{p}\t{s:.3f}\t{e:.3f}\n" for p, s, e in phones))


def read_phones_tsv(path: Path) -> list[tuple[str, float, float]]:
    rows = [line.split("\t") for line in path.read_text().splitlines()[1:] if line.strip()]
    return [(p, float(s), float(e)) for p, s, e in rows]
