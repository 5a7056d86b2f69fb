//! The layer's statistics on speech, silence and noise; determinism; causality.

use super::*;

/// The fox clip (5.1 s of TTS) as 16 kHz samples.
fn fox() -> Vec<f32> {
    let path = crate::shipped::workspace_dir().join("tests/data/speech/espeak_fox_16k.wav");
    crate::AudioClip::load(path)
        .map(|c| c.samples().to_vec())
        .unwrap_or_default()
}

/// Blinks (closure crossing 0.5 upward) and their durations (closure above 0.05), seconds.
pub(crate) fn blinks(frames: &[MotionFrame], fps: f32) -> Vec<f32> {
    let mut out = Vec::new();
    let mut start = None;
    for (t, f) in frames.iter().enumerate() {
        match (start, f.blink[0] > 0.05) {
            (None, true) => start = Some(t),
            (Some(s), false) => {
                if frames[s..t].iter().any(|f| f.blink[0] > 0.5) {
                    out.push((t - s) as f32 / fps);
                }
                start = None;
            }
            _ => {}
        }
    }
    out
}

#[test]
fn the_same_seed_gives_the_same_motion_and_another_seed_other_motion() {
    let audio = fox();
    assert!(!audio.is_empty());
    let n = audio.len() * 60 / 16_000;
    let a = face_motion(&audio, 60.0, n, MotionConfig::default());
    let b = face_motion(&audio, 60.0, n, MotionConfig::default());
    assert_eq!(a, b);
    let c = face_motion(
        &audio,
        60.0,
        n,
        MotionConfig {
            seed: 9,
            ..MotionConfig::default()
        },
    );
    assert_ne!(a, c);
    assert_eq!(a.len(), n);
}

#[test]
fn chunks_do_not_change_the_motion_and_it_is_causal() {
    let audio = fox();
    let n = audio.len() * 60 / 16_000;
    let whole = face_motion(&audio, 60.0, n, MotionConfig::default());
    let mut g = MotionGenerator::new(MotionConfig::default(), 60.0);
    let mut pieces = Vec::new();
    for chunk in audio.chunks(777) {
        pieces.extend(g.push(chunk));
    }
    pieces.truncate(n);
    assert_eq!(pieces, whole[..pieces.len()]);
    // Frame t depends on no audio after t / fps: changing the clip's second half leaves the first
    // half's motion alone.
    let mut changed = audio.clone();
    let half = changed.len() / 2;
    changed[half..].iter_mut().for_each(|v| *v *= -0.3);
    let other = face_motion(&changed, 60.0, n, MotionConfig::default());
    let t_half = half * 60 / 16_000;
    assert_eq!(other[..t_half], whole[..t_half]);
}

#[test]
fn off_is_still_and_amount_scales() {
    let audio = fox();
    let n = audio.len() * 60 / 16_000;
    let off = face_motion(&audio, 60.0, n, MotionConfig::OFF);
    assert!(off.iter().all(|f| *f == MotionFrame::default()));
    let one = face_motion(&audio, 60.0, n, MotionConfig::default());
    let half = face_motion(
        &audio,
        60.0,
        n,
        MotionConfig {
            amount: 0.5,
            ..MotionConfig::default()
        },
    );
    for (a, b) in one.iter().zip(&half) {
        for k in 0..3 {
            assert!((a.head[k] * 0.5 - b.head[k]).abs() < 1e-6);
        }
    }
}

#[test]
fn silence_and_room_noise_rest_the_head_and_still_blink() {
    // 60 s of digital silence and of room noise (-50 dBFS) after a second of the fox clip.
    let speech = &fox()[..16_000];
    let mut s = 7u32;
    for noise_amplitude in [0.0f32, 0.0045] {
        let mut audio = speech.to_vec();
        audio.extend((0..60 * 16_000).map(|_| {
            s = s.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            noise_amplitude * ((s >> 8) as f32 / (1u32 << 23) as f32 - 1.0)
        }));
        let n = audio.len() * 60 / 16_000;
        let frames = face_motion(&audio, 60.0, n, MotionConfig::default());
        // From 3 s into the silence the head is at rest.
        let rest = frames[4 * 60..]
            .iter()
            .map(|f| f.head.iter().map(|a| a.abs()).fold(0.0f32, f32::max))
            .fold(0.0f32, f32::max);
        assert!(
            rest.to_degrees() < 0.3,
            "noise {noise_amplitude}: head at {:.2}°",
            rest.to_degrees()
        );
        assert!(frames[4 * 60..].iter().all(|f| f.brow < 0.01));
        let per_minute = blinks(&frames[60..], 60.0).len() as f32;
        assert!(
            (8.0..=25.0).contains(&per_minute),
            "noise {noise_amplitude}: {per_minute} blinks a minute idle"
        );
    }
}

#[test]
fn speech_moves_the_head_a_few_degrees_smoothly() {
    let audio = fox();
    let n = audio.len() * 60 / 16_000;
    let frames = face_motion(&audio, 60.0, n, MotionConfig::default());
    let largest = frames
        .iter()
        .map(|f| f.head.iter().map(|a| a.abs()).fold(0.0f32, f32::max))
        .fold(0.0f32, f32::max)
        .to_degrees();
    assert!(
        (1.0..=8.0).contains(&largest),
        "largest head angle {largest:.2}°"
    );
    // Smooth: the angular acceleration stays small (degrees per frame², at 60 fps).
    let jerk = frames
        .windows(3)
        .flat_map(|w| (0..3).map(move |k| (w[2].head[k] - 2.0 * w[1].head[k] + w[0].head[k]).abs()))
        .fold(0.0f32, f32::max)
        .to_degrees();
    // A nod's acceleration reaches ~1000°/s² (0.28° per frame² at 60 fps); a step would be degrees.
    eprintln!(
        "measured: largest head angle {largest:.2}°, second difference {jerk:.3}° per frame²"
    );
    assert!(jerk < 0.3, "second difference up to {jerk:.3}° per frame²");
    assert!(
        frames.iter().any(|f| f.brow > 0.1),
        "the brows rise on some accent"
    );
}

#[test]
fn blinks_on_real_speech_have_human_rates_and_durations() {
    let dir = crate::shipped::workspace_dir().join("../shared/data/real_speech");
    let Ok(entries) = std::fs::read_dir(&dir) else {
        return crate::testing::not_run(
            "blink statistics on real speech",
            &format!("{} is absent", dir.display()),
        );
    };
    let mut clips: Vec<_> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "flac" || x == "wav"))
        .collect();
    clips.sort();
    assert!(!clips.is_empty());
    let (mut count, mut secs, mut durations) = (0usize, 0.0f32, Vec::new());
    for clip in &clips {
        let audio = crate::AudioClip::load(clip).unwrap_or_else(|e| panic!("{e}"));
        let n = audio.samples().len() * 60 / 16_000;
        // Twenty seeds: enough blinks for a rate.
        for seed in 0..20 {
            let frames = face_motion(
                audio.samples(),
                60.0,
                n,
                MotionConfig {
                    seed,
                    ..MotionConfig::default()
                },
            );
            let b = blinks(&frames, 60.0);
            count += b.len();
            secs += n as f32 / 60.0;
            durations.extend(b);
        }
    }
    let per_minute = count as f32 * 60.0 / secs;
    let (shortest, longest) = durations
        .iter()
        .fold((f32::MAX, 0.0f32), |(a, b), &d| (a.min(d), b.max(d)));
    eprintln!("measured: {count} blinks in {secs:.1} s (20 seeds × {} clips): {per_minute:.1} a minute, {shortest:.3}–{longest:.3} s", clips.len());
    assert!(
        (10.0..=25.0).contains(&per_minute),
        "{per_minute} blinks a minute"
    );
    assert!(
        shortest >= 0.1 && longest <= 0.4,
        "durations {shortest}–{longest} s"
    );
}

#[test]
fn the_eyes_fixate_with_saccades_and_sometimes_look_away() {
    let audio = fox();
    let speech: Vec<f32> = (0..12).flat_map(|_| audio.iter().copied()).collect(); // 61 s
    let n = speech.len() * 60 / 16_000;
    let frames = face_motion(&speech, 60.0, n, MotionConfig::default());
    // A saccade: the gaze moving more than 0.1° in a frame; a look-away: more than 5° off centre.
    let moving: Vec<bool> = frames
        .windows(2)
        .map(|w| (0..2).any(|k| (w[1].gaze[k] - w[0].gaze[k]).abs().to_degrees() > 0.1))
        .collect();
    let saccades = moving.windows(2).filter(|w| w[1] && !w[0]).count();
    let away = frames
        .iter()
        .filter(|f| f.gaze[0].abs().to_degrees() > 5.0)
        .count() as f32
        / n as f32;
    eprintln!(
        "measured: {saccades} saccades in 61 s, {:.1} % of the time looking away",
        away * 100.0
    );
    assert!(
        (20..=120).contains(&saccades),
        "{saccades} saccades a minute"
    );
    assert!(away > 0.0 && away < 0.25, "looking away {away}");
    // Between saccades the eyes hold still (fixations): most frames do not move.
    let still = moving.iter().filter(|m| !**m).count() as f32 / moving.len() as f32;
    assert!(still > 0.8, "still {still}");
}
