"""Streamed lip sync against offline, as the user's binary makes both: each clip of a real-speech-layout
corpus through `gdp stream` (its 16-bit PCM on stdin, as a live source gives it; the look-ahead the
stream states) and through `gdp animate` (the whole clip), both recorded as meshes of the shipped face
and scored by gdp_train.route_scores against the clip's reference phones, pooled and per speaker;
with the mean vertex distance of the stream from offline.

    python -m gdp_train.stream_route --corpus ../data/real-val --gdp ../target/release/gdp \\
        [--model M --whisper W --stream-whisper S --stream-context-s SECS] [--json out.json]

Shapes: a recording [T, N, 3] (the template's units, mm for the shipped face) -> gap [T] (mm).
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import tempfile
from pathlib import Path

import numpy as np

from . import lipsync
from .audio_io import pcm16, read_audio_mono
from .corpus.rig import load_mediapipe
from .route_scores import print_route, score_route


def frames_to(recording: np.ndarray, n_frames: int) -> np.ndarray:
    """[T, N, 3] -> [n_frames, N, 3]: cut, or held on its last frame (a clip's reference frame count
    and the binary's can differ by the rounding of the last frame)."""
    if len(recording) >= n_frames:
        return recording[:n_frames]
    return np.concatenate([recording, np.repeat(recording[-1:], n_frames - len(recording), axis=0)])


class Recorder:
    """The two ways of animating a clip with one binary and one model, each kept as a recording, and
    the look-ahead the stream reported."""

    def __init__(
        self,
        gdp: Path,
        model: Path | None = None,
        whisper: Path | None = None,
        stream_whisper: Path | None = None,
        env: dict | None = None,
        stream_window: list[str] = (),
    ):
        self.gdp = gdp
        self.env = env
        self.common = ["--model", str(model)] if model else []
        self.offline_whisper = ["--whisper", str(whisper)] if whisper else []
        self.stream_args = (["--whisper", str(stream_whisper)] if stream_whisper else []) + list(stream_window)
        self.recordings: dict[str, dict[Path, np.ndarray]] = {"offline": {}, "stream": {}}
        self.lookahead_ms: list[int] = []
        self.upper, self.lower = load_mediapipe().centre_pair

    def _run(self, args: list[str], out: Path, stdin: bytes | None = None) -> tuple[np.ndarray, str]:
        cmd = [str(self.gdp), *args, *self.common]
        done = subprocess.run(cmd, input=stdin, capture_output=True, env=self.env)
        if done.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)}: {done.stderr.decode(errors='replace').strip()}")
        return np.load(out), done.stderr.decode(errors="replace")

    def offline(self, audio: Path, n_frames: int | None = None) -> np.ndarray:
        """[T] the inner-lip gap (mm) of `gdp animate`'s face, `n_frames` long if given."""
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "offline.npy"
            rec, _ = self._run(["animate", str(audio), "--out", str(out), *self.offline_whisper], out)
        return self._keep("offline", audio, rec, n_frames)

    def stream(self, audio: Path, n_frames: int | None = None) -> np.ndarray:
        """[T] the inner-lip gap (mm) of `gdp stream`'s face, the clip's samples on its stdin."""
        samples, rate = read_audio_mono(audio)
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "stream.npy"
            args = ["stream", "--rate", str(rate), "--out", str(out), *self.stream_args]
            rec, log = self._run(args, out, stdin=pcm16(samples).tobytes())
        lookahead = re.search(r"look-ahead (\d+) ms", log)
        if not lookahead:
            raise RuntimeError(f"gdp stream on {audio} did not state its look-ahead: {log.strip()}")
        self.lookahead_ms.append(int(lookahead.group(1)))
        return self._keep("stream", audio, rec, n_frames)

    def _keep(self, how: str, audio: Path, recording: np.ndarray, n_frames: int | None) -> np.ndarray:
        if n_frames is not None:
            recording = frames_to(recording, n_frames)
        self.recordings[how][audio] = recording
        return lipsync.centre_gap_mm(recording, self.upper, self.lower)

    def distances_mm(self) -> dict[Path, np.ndarray]:
        """Per clip recorded both ways (same frame count), [T] the stream's mean vertex distance from
        offline per frame."""
        stream = self.recordings["stream"]
        return {
            audio: np.linalg.norm(stream[audio] - off, axis=-1).mean(axis=-1)
            for audio, off in self.recordings["offline"].items()
        }

    def offline_motion_mm(self) -> dict[Path, float]:
        """Per clip recorded offline, how much its face moves: the mean distance (mm) of its frames'
        vertices from the clip's mean face (what a distance from offline is measured against)."""
        return {
            audio: float(np.linalg.norm(off - off.mean(axis=0), axis=-1).mean())
            for audio, off in self.recordings["offline"].items()
        }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--corpus", type=Path, required=True, help="a real-speech-layout corpus (phones.tsv per clip)")
    ap.add_argument("--gdp", type=Path, required=True, help="the gdp binary (a release build)")
    ap.add_argument("--model", type=Path, help="model weights (default: the shipped model)")
    ap.add_argument("--whisper", type=Path, help="the offline encoder (default: the shipped one)")
    ap.add_argument("--stream-whisper", type=Path, help="the streaming encoder (default: the shipped one)")
    for flag in ("--stream-context-s", "--stream-hop-s", "--stream-right-s"):
        ap.add_argument(flag, help=f"gdp stream's {flag} (default: its own)")
    ap.add_argument("--json", type=Path, help="both routes' rows, pooled and per speaker, and the distance")
    args = ap.parse_args()
    window = [
        f"--stream-{k}-s={v}" for k in ("context", "hop", "right") if (v := getattr(args, f"stream_{k}_s")) is not None
    ]
    rec = Recorder(args.gdp, args.model, args.whisper, args.stream_whisper, stream_window=window)
    offline = score_route(args.corpus, rec.offline)
    stream = score_route(args.corpus, rec.stream)
    print_route("offline (`gdp animate`)", offline)
    print_route("stream (`gdp stream`)", stream)
    distance = float(np.concatenate(list(rec.distances_mm().values())).mean())
    frames = [len(off) for off in rec.recordings["offline"].values()]
    motion = float(np.average(list(rec.offline_motion_mm().values()), weights=frames))
    print(
        f"\nmean vertex distance of the stream from offline: {distance:.3f} mm ({distance / motion:.2f} of the offline "
        f"face's own motion, {motion:.3f} mm); look-ahead up to {max(rec.lookahead_ms)} ms"
    )
    if args.json:
        rows = {
            how: {k: v.row() for k, v in pools.items()} for how, pools in (("offline", offline), ("stream", stream))
        }
        extra = {"mean_distance_mm": distance, "offline_motion_mm": motion, "lookahead_ms": max(rec.lookahead_ms)}
        args.json.write_text(json.dumps({**rows, **extra}, indent=1))


if __name__ == "__main__":
    main()
