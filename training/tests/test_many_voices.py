"""Real training voices by speaker (corpus.speakers), the stream encoder's share of them
(stream_encoder.audio_set.training_voices) and FLAC input (audio_io.read_audio_mono)."""

import subprocess
from pathlib import Path

import numpy as np
import pytest

from gdp_train.audio_io import read_audio_mono, read_wav_mono
from gdp_train.corpus.speakers import held_out_speakers, list_clips
from gdp_train.stream_encoder.audio_set import training_voices

ROOT = Path(__file__).resolve().parents[2]
TRAIN = ROOT.parent / "shared/data/real_speech_train"


def touch(folder: Path, names: list[str]) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for n in names:
        (folder / n).write_bytes(b"")


def test_speakers_are_named_per_folder_and_held_out_by_rule(tmp_path):
    touch(
        tmp_path / "librispeech",
        [f"{s}-100-000{k}.flac" for s in ("367", "1688", "3005", "533") for k in range(3)]
        + [f"{s}-7-0000.flac" for s in range(100, 180)],
    )
    touch(tmp_path / "speechocean762", [f"0{s:04d}0001.flac" for s in range(1, 21)])
    (tmp_path / "speechocean762/spk2age").write_text(
        "".join(f"{s:04d}\t{8 if s <= 10 else 30}\n" for s in range(1, 21))
    )
    (tmp_path / "speechocean762/spk2gender").write_text(
        "".join(f"{s:04d}\t{'f' if s % 2 else 'm'}\n" for s in range(1, 21))
    )
    touch(tmp_path / "vctk", ["p227_001.flac", "p227_002.flac", "p225_001.flac"])
    (tmp_path / "vctk/speaker-info.txt").write_text(
        "ID  AGE  GENDER  ACCENTS  REGION\n227  38  M    English    Cumbria\n225  23  F    English    Southern  England\n"
    )
    touch(
        tmp_path / "cmu_arctic", ["cmu_arctic_us_axb_a0004.flac", "cmu_arctic_us_aew_a0001.flac", "arctic_a0010.flac"]
    )
    touch(tmp_path / "ljspeech", ["LJ001-0001.wav", "LJ001-0001.lab"])
    clips = list_clips(tmp_path)
    assert len(clips) == 12 + 80 + 20 + 3 + 3 + 1  # the .lab is not a clip
    by = {c.audio.name: c for c in clips}
    assert by["367-100-0001.flac"].speaker == "librispeech/367"
    assert (by["000030001.flac"].speaker, by["000030001.flac"].age, by["000030001.flac"].gender) == (
        "speechocean762/0003",
        "child",
        "f",
    )
    assert (by["p227_002.flac"].gender, by["p227_002.flac"].accent) == ("m", "English Cumbria")
    assert by["arctic_a0010.flac"].speaker == "cmu_arctic/unnamed" and by["LJ001-0001.wav"].speaker == "ljspeech/lj"
    held = held_out_speakers(clips)
    # By speaker: every clip of a held-out speaker is held out, and no speaker is on both sides.
    assert {"librispeech/367", "librispeech/1688", "librispeech/3005", "vctk/p227", "cmu_arctic/axb"} <= held
    assert not held & {"librispeech/533", "vctk/p225", "ljspeech/lj", "cmu_arctic/aew"}
    ocean = sorted(s for s in held if s.startswith("speechocean762/"))
    assert ocean == [f"speechocean762/{s:04d}" for s in (1, 2, 3, 4, 5, 6, 7, 8, 11, 12, 13, 14, 15, 16, 17, 18)]
    assert (
        sum(
            s.startswith("librispeech/") and s not in {"librispeech/367", "librispeech/1688", "librispeech/3005"}
            for s in held
        )
        == 3
    )
    assert held_out_speakers(list(reversed(clips))) == held  # the rule, not the listing order


def test_the_stream_encoder_takes_training_speakers_one_clip_each_in_turn(tmp_path):
    touch(tmp_path / "vctk", ["p227_001.flac", "p227_002.flac", "p225_001.flac", "p225_002.flac", "p226_001.flac"])
    touch(tmp_path / "cmu_arctic", ["cmu_arctic_us_axb_a0004.flac", "cmu_arctic_us_aew_a0001.flac"])
    every = training_voices(tmp_path, 100, seed=0)
    names = [p.name for p in every]
    # Never a held-out speaker (p227, axb); every training speaker's first clip before any second one.
    assert sorted(names) == ["cmu_arctic_us_aew_a0001.flac", "p225_001.flac", "p225_002.flac", "p226_001.flac"]
    assert names[-1] == "p225_002.flac"
    assert [p.name for p in training_voices(tmp_path, 2, seed=0)] == names[:2]
    assert training_voices(tmp_path, 100, seed=0) == every  # the same order for the same seed
    with pytest.raises(SystemExit, match="no recordings of training speakers"):
        training_voices(tmp_path / "vctk", 10, seed=0)


def test_the_shared_training_voices_hold_out_enough_speakers():
    if not TRAIN.is_dir():
        pytest.skip(f"{TRAIN} is absent (../shared beside the checkout): cannot check the real held-out split")
    clips = list_clips(TRAIN)
    held = held_out_speakers(clips)
    speakers = {c.speaker: c for c in clips if c.speaker in held}
    assert len(speakers) >= 25
    assert {c.age for c in speakers.values()} >= {"child", "adult"} and {c.gender for c in speakers.values()} >= {
        "f",
        "m",
    }
    assert {c.folder for c in speakers.values()} >= {"librispeech", "speechocean762", "vctk", "cmu_arctic"}
    # The validation set takes all of them (corpus.many_voices --val-out), whatever a clip list names.
    assert (len(speakers), sum(c.speaker in held for c in clips)) == (32, 125)


def test_flac_reads_like_its_wav(tmp_path):
    wav = ROOT / "tests/data/speech/espeak_fox_16k.wav"
    flac = ROOT / "tests/data/speech/espeak_fox_16k.flac"
    a, rate_a = read_wav_mono(wav)
    b, rate_b = read_audio_mono(flac)
    assert rate_a == rate_b == 16000 and len(a) == len(b) and np.abs(a - b).max() < 1e-6
    broken = tmp_path / "broken.flac"
    broken.write_bytes(b"fLaC not really")
    with pytest.raises(ValueError, match="broken.flac"):
        read_audio_mono(broken)


def test_rest_clips_are_silence_or_quiet_room_noise_with_a_rest_target(tmp_path):
    from gdp_train.corpus.rests import LEVELS_DBFS, make_clips

    clips = make_clips(tmp_path, 8, seed=3)
    assert [kind for *_, kind in clips].count("digital silence") == 2
    for wav, phones, kind in clips:
        x, rate = read_wav_mono(wav)
        assert rate == 16000 and phones == [("pau", 0.0, phones[0][2])] and abs(len(x) / rate - phones[0][2]) < 1e-3
        rms_dbfs = 20 * np.log10(max(np.sqrt(np.mean(x.astype(np.float64) ** 2)), 1e-12))
        if kind == "digital silence":
            assert not x.any()
        else:
            assert LEVELS_DBFS[0] - 1.5 <= rms_dbfs <= LEVELS_DBFS[1] + 1.5, (kind, rms_dbfs)
    assert [w.read_bytes() for w, *_ in make_clips(tmp_path / "again", 8, seed=3)] == [
        w.read_bytes() for w, *_ in clips
    ]


def test_recognizer_route_covers_the_clip_with_phones():
    from gdp_train.corpus.rig import load_mediapipe
    from gdp_train.recognizer_route import recognize_phones, route_gap

    x, rate = read_wav_mono(ROOT / "tests/data/speech/espeak_fox_16k.wav")
    phones = recognize_phones(x)
    assert phones[0][1] < 0.05 and abs(phones[-1][2] - len(x) / rate) < 1e-6
    assert all(s < e for _, s, e in phones) and all(abs(a[2] - b[1]) < 0.011 for a, b in zip(phones, phones[1:]))
    assert sum(p != "pau" for p, _, _ in phones) > 20  # a 4.7 s sentence, recognised as speech
    gap = route_gap(ROOT / "tests/data/speech/espeak_fox_16k.wav", 200, load_mediapipe())
    assert gap.shape == (200,) and np.isfinite(gap).all() and gap.max() > 3.0  # the mouth opens somewhere


def test_rhubarb_shapes_hold_until_the_next_one():
    from gdp_train.rhubarb_route import shapes_to_openness

    o = shapes_to_openness("0.00\tX\n0.10\tD\n0.20\tA\n0.30\tX\n", 24, fps=60.0)
    assert o[:6].max() == 0.0 and (o[6:12] == 1.0).all() and (o[12:] == 0.0).all()
    with pytest.raises(ValueError, match="shape 'Q'"):
        shapes_to_openness("0.00\tQ\n", 10)


def test_words_outside_the_dictionary_are_spelled_by_espeak(tmp_path):
    from gdp_train.audio_io import resample_fft, write_wav
    from gdp_train.corpus.pronounce import espeak_arpabet, ipa_to_arpabet
    from gdp_train.corpus.timing_check import pocketsphinx_align

    assert ipa_to_arpabet("w_ˈɜː_k_h_aʊ_s") == ["w", "er", "k", "hh", "aw", "s"]
    assert ipa_to_arpabet("n_ˈɔːɹ_θ_æ_ŋ_ɚ") == ["n", "ao", "r", "th", "ae", "ng", "er"]
    assert ipa_to_arpabet("tʃ_ˈɜː_tʃ") == ["ch", "er", "ch"]
    with pytest.raises(ValueError, match="no ARPAbet for 'ʘ'"):
        ipa_to_arpabet("ʘ_a")
    assert espeak_arpabet("workhouse") == ["w", "er", "k", "hh", "aw", "s"]
    raw = tmp_path / "raw.wav"
    subprocess.run(["espeak-ng", "-v", "en-us", "-w", str(raw), "they sent him to the workhouse"], check=True)
    x, rate = read_wav_mono(raw)
    wav = tmp_path / "clip.wav"
    write_wav(wav, resample_fft(x, rate, 16000), 16000)
    with pytest.raises(RuntimeError, match="workhouse"):
        pocketsphinx_align(wav, "they sent him to the workhouse")
    phones = [p for p, _, _ in pocketsphinx_align(wav, "they sent him to the workhouse", spell_unknown=True)]
    assert phones[-4:-1] == ["hh", "aw", "s"] or phones[-3:] == ["hh", "aw", "s"], phones


def test_many_voices_puts_held_out_speakers_in_validation_only(smoke, tmp_path):
    import json
    import shutil

    from gdp_train.audio_io import resample_fft, write_wav
    from gdp_train.corpus import tts
    from gdp_train.corpus.layout import read_subjects
    from gdp_train.corpus.many_voices import align_all, report
    from gdp_train.corpus.real_speech import write_real_corpus
    from gdp_train.corpus.real_voices import add_aligned

    # Two VCTK-named speakers, one of them held out by the rule (p227), each one FLAC clip at 22.05 kHz.
    root = tmp_path / "train"
    (root / "vctk").mkdir(parents=True)
    text = "The quick brown fox jumps over the lazy dog, then speaks to a mouse."
    tts.synthesize("flite:slt", text, tmp_path / "fox.wav")
    x, _ = read_wav_mono(tmp_path / "fox.wav")
    write_wav(tmp_path / "fox22k.wav", resample_fft(x, 16000, 22050), 22050)
    for name in ("p227_001", "p225_001"):
        subprocess.run(
            ["ffmpeg", "-v", "error", "-y", "-i", str(tmp_path / "fox22k.wav"), str(root / "vctk" / f"{name}.flac")],
            check=True,
        )
        (root / "vctk" / f"{name}.lab").write_text(text)
    (root / "vctk" / "unaligned_001.flac").write_bytes(b"not audio")
    clips = list_clips(root)
    held = held_out_speakers(clips)
    assert held == {"vctk/p227"}
    aligned, skipped = align_all(clips, tmp_path / "cache", workers=1, held=held)
    assert [c.speaker for c, _, _ in aligned] == ["vctk/p225", "vctk/p227"] and [c.audio.name for c, _ in skipped] == [
        "unaligned_001.flac"
    ]
    rep = report(aligned, skipped, held)
    assert {(r["split"], r["clips"], r["skipped"]) for r in rep["rows"]} == {("train", 1, 1), ("val", 1, 0)}
    assert rep["validation_speakers"] == 1 and rep["rows"][0]["bilabials"] > 0
    # Cached: a second pass aligns nothing again (the cache holds transcript and phones).
    assert (tmp_path / "cache" / "vctk" / "p227_001.phones.tsv").exists()

    corpus = tmp_path / "corpus"
    shutil.copytree(smoke, corpus)
    add_aligned(corpus, [(c.audio, t, p, c.speaker in held) for c, t, p in aligned], 1, "real_speech_train")
    assert (corpus / "S00/sequences/real_p225_001/audio.flac").exists() and not (
        corpus / "S00/sequences/real_p227_001"
    ).exists()
    assert (corpus / "S01/sequences/real_p227_001/source.txt").read_text().strip() == "real:real_speech_train"
    val = tmp_path / "val"
    write_real_corpus(
        val, [(c.audio, p, {"speaker": c.speaker, "text": t}) for c, t, p in aligned if c.speaker in held]
    )
    entry = read_subjects(val)["subjects"][0]["clips"][0]
    assert entry["speaker"] == "vctk/p227" and "text" not in entry
    assert (val / "real/sequences/000/text.txt").read_text().strip() == text
    assert json.loads((val / "subjects.json").read_text())["subjects"][0]["split"] == "real"


def test_a_clip_list_selects_its_clips_and_names_what_is_missing(tmp_path):
    from gdp_train.corpus.many_voices import read_clip_list, select_clips

    touch(tmp_path / "vctk", ["p227_001.flac", "p227_002.flac", "p225_001.flac"])
    clips = list_clips(tmp_path)
    listed = tmp_path / "clips.txt"
    listed.write_text("# the corpus's clips\np225_001.flac\n\np227_002.flac  # held out\n")
    assert read_clip_list(listed) == ["p225_001.flac", "p227_002.flac"]
    assert [c.audio.name for c in select_clips(clips, read_clip_list(listed), "clips.txt")] == [
        "p225_001.flac",
        "p227_002.flac",
    ]
    with pytest.raises(ValueError, match=r"clips.txt: 1 listed clips are not in the data \(first: p999_001.flac\)"):
        select_clips(clips, ["p225_001.flac", "p999_001.flac"], "clips.txt")


def test_the_validation_set_takes_every_held_out_clip_whatever_the_list_names(tmp_path):
    from gdp_train.corpus.many_voices import clips_for_outputs

    touch(tmp_path / "vctk", ["p227_001.flac", "p227_002.flac", "p225_001.flac", "p225_002.flac"])
    clips = list_clips(tmp_path)
    held = held_out_speakers(clips)
    assert held == {"vctk/p227"}
    names = ["p225_001.flac", "p227_002.flac"]
    aligned, corpus = clips_for_outputs(clips, held, names, "clips.txt", validation=True)
    assert sorted(c.audio.name for c in aligned) == ["p225_001.flac", "p227_001.flac", "p227_002.flac"]
    assert sorted(a.name for a in corpus) == names
    aligned, corpus = clips_for_outputs(clips, held, names, "clips.txt", validation=False)
    assert sorted(c.audio.name for c in aligned) == names and corpus == {c.audio for c in aligned}
    aligned, corpus = clips_for_outputs(clips, held, None, "clips.txt", validation=True)
    assert len(aligned) == 4 and corpus == {c.audio for c in clips}
    with pytest.raises(ValueError, match="clips.txt: 1 listed clips"):
        clips_for_outputs(clips, held, ["p999_001.flac"], "clips.txt", validation=True)


def test_the_committed_clip_list_names_only_shared_recordings():
    from gdp_train.corpus.many_voices import read_clip_list, select_clips

    if not TRAIN.exists():
        pytest.skip(f"not run: {TRAIN} is absent")
    names = read_clip_list(ROOT / "training/configs/corpus-many-clips.txt")
    assert len(names) == len(set(names)) == 765
    assert len(select_clips(list_clips(TRAIN), names, "corpus-many-clips.txt")) == 765
