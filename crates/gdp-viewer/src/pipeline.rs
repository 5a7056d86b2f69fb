//! `Pipeline`: everything between the clip and the animation the viewer shows — the model, its
//! front-end, the template, and the noise injector — so the window and the headless paths share it.

use std::time::Instant;

use anyhow::{bail, Context, Result};
use gdp_core::audio::{Noise, NoiseInjector};
use gdp_core::cli::{InputArgs, SpeechInput};
use gdp_core::features::{front_end_by_name, FrontEnd};
use gdp_core::motion::apply::apply_to_animation;
use gdp_core::motion::{face_motion, MotionConfig, MotionFrame};
use gdp_core::shipped::Shipped;
use gdp_core::{Animation, AudioClip, GdpNet, SpeechFeatures, Style, Template};

/// Seed of the injected noise: the same noise every run, so changes on screen come from the settings.
const NOISE_SEED: u64 = 7;

/// A finished animation and what it cost.
pub struct Animated {
    /// The network's face, without the motion layer.
    pub animation: Animation,
    /// The motion layer's frames (a frame per animation frame; empty when it is off), from the
    /// clean clip, so that noise changes the mouth only.
    pub motion: Vec<MotionFrame>,
    /// The (possibly degraded) clip the features came from, for playback; none for precomputed features.
    pub clip: Option<AudioClip>,
    pub front_end_secs: f64,
    pub network_secs: f64,
}

pub struct Pipeline {
    pub net: GdpNet,
    pub template: Template,
    pub clip: Option<AudioClip>,
    front_end: Option<Box<dyn FrontEnd>>,
    precomputed: Option<SpeechFeatures>,
    babble: Option<AudioClip>,
}

impl Pipeline {
    pub fn load(input: &InputArgs) -> Result<Self> {
        let net = GdpNet::load(input.net.model_path()?)?;
        let template = Template::load(input.net.template_path()?)?;
        template.check_vertex_count(net.config().num_vertices)?;
        let (clip, precomputed) = match input.speech_input()? {
            SpeechInput::Clip(clip) => (Some(clip), None),
            SpeechInput::Features { features, clip } => (clip, Some(features)),
        };
        let front_end = match precomputed {
            Some(_) => None,
            None => Some(front_end_by_name(
                &net.config().front_end,
                &input.whisper.offline_path()?,
                input.encoder_window.window()?,
            )?),
        };
        let babble_path = Shipped::Babble.path();
        let babble = babble_path
            .exists()
            .then(|| AudioClip::load(&babble_path))
            .transpose()?;
        Ok(Self {
            net,
            template,
            clip,
            front_end,
            precomputed,
            babble,
        })
    }

    /// Whether the clip's audio can be degraded (not with precomputed features).
    pub fn supports_noise(&self) -> bool {
        self.front_end.is_some() && self.clip.is_some()
    }

    pub fn has_babble(&self) -> bool {
        self.babble.is_some()
    }

    /// The clip after `noise` (the clean clip for `Noise::None`).
    fn noisy_clip(&self, noise: Noise, seed: u64) -> Result<Option<AudioClip>> {
        let Some(clip) = &self.clip else {
            return Ok(None);
        };
        let mut injector = NoiseInjector::new(noise, seed);
        if let Some(b) = &self.babble {
            injector = injector.with_babble(b);
        }
        Ok(Some(injector.apply(clip)?))
    }

    /// Runs the front-end on the (noisy) clip and the network in `style`, and the motion layer.
    pub fn animate(&self, style: &Style, noise: Noise, motion: MotionConfig) -> Result<Animated> {
        let t0 = Instant::now();
        let (features, clip) = match (&self.precomputed, &self.front_end) {
            (Some(f), _) => (f.clone(), None),
            (None, Some(fe)) => {
                let clip = self.noisy_clip(noise, NOISE_SEED)?.context("no clip")?;
                (fe.features(&clip)?, Some(clip))
            }
            (None, None) => bail!("no speech input"),
        };
        let front_end_secs = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let animation = self
            .net
            .animate_template(&features, style, &self.template)?;
        let motion = if motion.enabled {
            let samples = self.clip.as_ref().map_or(&[][..], |c| c.samples());
            face_motion(samples, animation.fps, animation.num_frames(), motion)
        } else {
            Vec::new()
        };
        Ok(Animated {
            animation,
            motion,
            clip,
            front_end_secs,
            network_secs: t1.elapsed().as_secs_f64(),
        })
    }
}

/// `animation` with `motion` in its vertices (the head's turn about the neck of its first frame),
/// for scenes drawn from the vertices alone (a template other than the shipped face).
pub fn with_motion_in_vertices(animation: &Animation, motion: &[MotionFrame]) -> Animation {
    let mut moved = animation.clone();
    if let Some(first) = animation.frames.outer_iter().next() {
        let rest: Vec<[f32; 3]> = first.outer_iter().map(|v| [v[0], v[1], v[2]]).collect();
        apply_to_animation(&mut moved, &rest, motion, None);
    }
    moved
}
