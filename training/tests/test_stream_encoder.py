"""The streaming encoder's trainer (`gdp_train.stream_encoder`): its PyTorch Whisper encoder is the
Rust one, its twin of the stream makes the frames `gdp stream` makes, and a short run tunes only
what `--tune` names and writes weights `gdp stream` loads, with the window they were tuned for."""

import subprocess
import sys

import numpy as np
import pytest
import torch

from gdp_train.audio_io import pcm16, read_wav_mono, write_wav
from gdp_train.features import ROOT, gdp_binary
from gdp_train.model import load_gdpnet, one_style
from gdp_train.stream_encoder import audio_set
from gdp_train.stream_encoder import windows as stream_windows_module
from gdp_train.stream_encoder.whisper_encoder import WhisperEncoder
from gdp_train.whisper_mel import log10_mel, normalise
from gdp_train.stream_encoder.windows import GdpNetWindowing, StreamWindow, stream_windows

FOX = ROOT / "tests/data/speech/espeak_fox_16k.wav"
WHISPER = ROOT / "assets/models/whisper-tiny.en-encoder.safetensors"
MODEL = ROOT / "assets/models/gdpnet-default.safetensors"
TEMPLATE = ROOT / "assets/face/mediapipe_face.obj"


def fox() -> np.ndarray:
    audio, rate = read_wav_mono(FOX)
    assert rate == 16_000
    return audio.astype(np.float32)


def test_the_torch_encoder_is_the_rust_one(tmp_path, f32_kernel_path):
    clip = tmp_path / "fox4s.wav"
    write_wav(clip, fox()[: 4 * 16_000])  # under the 5 s window: one pass in Rust too
    out = tmp_path / "f.npy"
    subprocess.run(
        [str(gdp_binary()), "features", str(clip), "-o", str(out)], check=True, capture_output=True, env=f32_kernel_path
    )
    audio = torch.from_numpy(read_wav_mono(clip)[0].astype(np.float32))
    log = log10_mel(audio)
    with torch.no_grad():
        mine = WhisperEncoder.load(WHISPER)(normalise(log, log.max())[None])[0].numpy()
    theirs = np.load(out)
    assert mine.shape == theirs.shape
    assert np.abs(mine - theirs).mean() < 1e-3, np.abs(mine - theirs).mean()


def twin_frames(net, window: StreamWindow) -> np.ndarray:
    """[T, N, 3] displacements of the twin of the stream, in the model's default style (as `gdp stream`
    animates when no style is asked for)."""
    cfg = net.cfg
    windows = stream_windows(
        WhisperEncoder.load(WHISPER),
        torch.from_numpy(fox()),
        window,
        GdpNetWindowing(cfg.window_frames, cfg.past_frames, cfg.fps, cfg.feature_fps),
    )
    style = one_style(cfg.default_style_index, len(windows), cfg.num_subjects)
    with torch.no_grad():
        return net(windows, style).numpy().reshape(len(windows), -1, 3)


@pytest.mark.parametrize("hop_s, right_s", [(0.06, 0.0), (0.04, 0.02)])  # the shipped window, and the one before
def test_the_twin_streams_what_gdp_stream_does(tmp_path, hop_s, right_s, f32_kernel_path, monkeypatch):
    window = StreamWindow.from_name(f"whisper-tiny.en-stream-c1000-h{round(hop_s * 1000)}-r{round(right_s * 1000)}")
    net = load_gdpnet(str(MODEL))
    twin = twin_frames(net, window)
    monkeypatch.setattr(stream_windows_module, "PASS_BLEND", 0.0)
    twin_unblended = twin_frames(net, window)
    out = tmp_path / "stream.npy"
    pcm = pcm16(fox()).tobytes()  # the clip's own samples, as the twin reads them
    subprocess.run(
        [
            str(gdp_binary()),
            "stream",
            "--whisper",
            str(WHISPER),
            "--out",
            str(out),
            "--stream-context-s",
            "1",
            "--stream-hop-s",
            str(hop_s),
            "--stream-right-s",
            str(right_s),
        ],
        input=pcm,
        capture_output=True,
        check=True,
        env=f32_kernel_path,
    )
    rust = np.load(out)
    rest = np.array(
        [[float(x) for x in line.split()[1:4]] for line in TEMPLATE.read_text().splitlines() if line.startswith("v ")]
    )
    assert rust.shape == twin.shape
    # The twin is the stream to float precision. Measured (Zen 5, the default model, S07, every f32
    # kernel path): mean under 0.000005 mm, max 0.00003-0.00007 mm. Each of two defects this test
    # had put 0.002-0.035 mm there: PCM made by truncating x * 32767 (every sample one step nearer
    # zero than the clip's own), and the whole clip's mel for the stream's running peak (the
    # stream's is its passes' mels, edges and all; 0.002-0.007 mm at the stream's start). Without
    # the blend the twin is 0.03-0.04 mm off on average (max 1.3-1.9 mm), so the twin's copy of
    # PASS_BLEND is tested too.
    gap = np.linalg.norm(rust - (rest + twin), axis=-1)
    gap_unblended = np.linalg.norm(rust - (rest + twin_unblended), axis=-1)
    print(
        f"twin vs gdp stream: mean {gap.mean():.5f} mm, max {gap.max():.5f} mm; "
        f"without PASS_BLEND: mean {gap_unblended.mean():.4f} mm, max {gap_unblended.max():.4f} mm"
    )
    assert gap.mean() < 0.0001 and gap.max() < 0.0005, (gap.mean(), gap.max())
    assert gap_unblended.mean() > 0.01, gap_unblended.mean()


def test_a_short_run_writes_weights_gdp_stream_loads(tmp_path):
    real = tmp_path / "real"
    real.mkdir()
    write_wav(real / "fox.wav", fox())
    audio = tmp_path / "audio"
    trained, held_out = audio_set.build(audio, [real], copies=1, val_real=0, tts_sentences=2, seed=0)
    assert len(trained) == 3 and len(held_out) == 1  # fox, its perturbed copy, one sentence; one sentence
    out = tmp_path / "enc.safetensors"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "gdp_train.stream_encoder.train",
            "--audio",
            str(audio),
            "--out",
            str(out),
            "--window",
            "whisper-tiny.en-stream-c500-h40-r20",
            "--steps",
            "2",
            "--validate-every",
            "1",
            "--batch",
            "2",
            "--threads",
            "1",
            "--tune",
            "blocks.3,final_norm",
        ],
        check=True,
        cwd=ROOT / "training",
    )
    tuned, base = WhisperEncoder.load(out), WhisperEncoder.load(WHISPER)
    assert tuned.source_metadata["stream_window"] == "whisper-tiny.en-stream-c500-h40-r20"
    # --tune: only the last block and the final norm move (after two steps, not every f16 weight has).
    moved = {name for name, p in tuned.state_dict().items() if not torch.equal(p, base.state_dict()[name])}
    assert moved and all(name.startswith(("blocks.3.", "final_norm.")) for name in moved), moved
    pcm = pcm16(fox()).tobytes()
    done = subprocess.run(
        [str(gdp_binary()), "stream", "--whisper", str(out)], input=pcm, capture_output=True, check=True
    )
    assert b"500 ms of context, 40 ms hops, 20 ms of right context" in done.stderr, done.stderr
    wrong = subprocess.run(
        [str(gdp_binary()), "stream", "--whisper", str(out), "--stream-hop-s", "0.06"], input=pcm, capture_output=True
    )
    assert wrong.returncode != 0 and b"cannot stream" in wrong.stderr, wrong.stderr
