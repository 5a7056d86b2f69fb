//! Command-line options shared by the `gdp` CLI and `gdp-viewer` (feature `cli`, which pulls in clap;
//! library users without it get no clap dependency).

use std::path::{Path, PathBuf};

use crate::audio::AudioClip;
use crate::error::{GdpError, Result};
use crate::features::precomputed::Precomputed;
use crate::features::whisper::EncoderWindow;
use crate::features::{FrontEnd, SpeechFeatures};
use crate::live::vmc::VmcNames;
use crate::shipped::Shipped;

/// How the Whisper encoder cuts long clips (see `EncoderWindow`): training features and inference
/// must use the same window, so change it only to measure.
#[derive(Debug, Clone, clap::Args)]
pub struct EncoderWindowArgs {
    /// Whisper encoder window in seconds (the training clips' context).
    #[arg(long, default_value_t = EncoderWindow::DEFAULT.window_secs())]
    pub whisper_window_s: f32,
    /// Overlap of consecutive encoder windows in seconds (cross-faded).
    #[arg(long, default_value_t = EncoderWindow::DEFAULT.overlap_secs())]
    pub whisper_overlap_s: f32,
}

impl EncoderWindowArgs {
    pub fn window(&self) -> Result<EncoderWindow> {
        EncoderWindow::from_secs(self.whisper_window_s, self.whisper_overlap_s)
    }
}

/// Where the speech and the model come from.
#[derive(Debug, Clone, clap::Args)]
pub struct InputArgs {
    /// Speech clip: WAV (8/16/24/32-bit PCM or 32-bit float), FLAC, MP3, M4A/AAC or Ogg Vorbis; any
    /// rate 8–192 kHz, any channels.
    pub clip: Option<PathBuf>,
    /// Precomputed speech features, a [T, D] float .npy (e.g. DeepSpeech), instead of (or checked against) the clip.
    #[arg(long)]
    pub features: Option<PathBuf>,
    /// Frame rate of --features.
    #[arg(long, default_value_t = 50.0)]
    pub features_fps: f32,
    #[command(flatten)]
    pub net: ModelArgs,
    #[command(flatten)]
    pub whisper: WhisperArgs,
    #[command(flatten)]
    pub encoder_window: EncoderWindowArgs,
}

/// The network and the face it moves (`--model`, `--template`), for every command that runs one.
#[derive(Debug, Clone, clap::Args)]
pub struct ModelArgs {
    /// Model weights (.safetensors). Default: assets/models/gdpnet-default.safetensors.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Neutral face mesh (.obj or .ply) with the model's vertex count. Default: assets/face/mediapipe_face.obj.
    #[arg(long)]
    pub template: Option<PathBuf>,
}

impl ModelArgs {
    pub fn model_path(&self) -> Result<PathBuf> {
        Shipped::Model.or_default(self.model.clone())
    }

    pub fn template_path(&self) -> Result<PathBuf> {
        Shipped::Template.or_default(self.template.clone())
    }
}

/// `--whisper`: the Whisper encoder's weights, whose default (tiny.en's) depends on whether the
/// speech is whole (a clip) or arrives as it is spoken (a stream).
#[derive(Debug, Clone, clap::Args)]
pub struct WhisperArgs {
    /// Whisper encoder weights, of the model the front-end names (a model trained on
    /// `whisper-base` needs that encoder's, from `python -m gdp_train.whisper_convert --model
    /// whisper-base --out F`). Default: assets/models/whisper-tiny.en-encoder.safetensors for a
    /// clip; when streaming (`gdp stream`, the viewer's --stream and --mic) the streaming encoder
    /// assets/models/whisper-tiny.en-stream-encoder.safetensors, fine-tuned for the default model and
    /// its window (Whisper's own weights stream with any window).
    #[arg(long)]
    pub whisper: Option<PathBuf>,
}

impl WhisperArgs {
    /// The weights for a whole clip.
    pub fn offline_path(&self) -> Result<PathBuf> {
        Shipped::Whisper.or_default(self.whisper.clone())
    }

    /// The weights asked for when streaming; `None` leaves the choice to `Streamer::load` (the
    /// shipped streaming encoder).
    pub fn streaming(&self) -> Option<&Path> {
        self.whisper.as_deref()
    }
}

/// `--style`, for every command that animates.
#[derive(Debug, Clone, clap::Args)]
pub struct StyleArgs {
    /// Speaking style: a subject name (S00–S07 for the shipped model; `gdp info` lists a model's),
    /// its index, a blend `S01=0.5,S04=0.5`, or `default`: the style the model names as its default
    /// (`gdp info` shows it; subject 0 when it names none).
    #[arg(long, default_value = "default")]
    pub style: String,
}

/// What the user gave to speak: a clip for the model's front-end, or features from a file (checked
/// against the clip when both are given).
pub enum SpeechInput {
    Clip(AudioClip),
    Features {
        features: SpeechFeatures,
        clip: Option<AudioClip>,
    },
}

impl InputArgs {
    /// Loads the clip and/or the precomputed features the options name.
    pub fn speech_input(&self) -> Result<SpeechInput> {
        let clip = self.clip.as_ref().map(AudioClip::load).transpose()?;
        match (&self.features, clip) {
            (Some(f), Some(clip)) => Ok(SpeechInput::Features {
                features: Precomputed::load(f, self.features_fps)?.features(&clip)?,
                clip: Some(clip),
            }),
            (Some(f), None) => Ok(SpeechInput::Features {
                features: Precomputed::load(f, self.features_fps)?
                    .features_without_audio()
                    .clone(),
                clip: None,
            }),
            (None, Some(clip)) => Ok(SpeechInput::Clip(clip)),
            (None, None) => Err(GdpError::Features {
                source_name: "command line".into(),
                msg: "give a speech clip (WAV, FLAC, MP3, M4A or Ogg) or --features F.npy".into(),
            }),
        }
    }
}

/// The streaming window (see `gdp_core::stream::StreamConfig`): how much speech each encoder pass
/// sees. More right context or longer hops: closer to the offline animation, more look-ahead. Left
/// out, the window is the one the streaming encoder was fine-tuned for (`StreamConfig::DEFAULT` for
/// the shipped one), which then takes no other; Whisper's own weights (`--whisper`) take any.
#[derive(clap::Args, Debug, Clone)]
pub struct StreamWindowArgs {
    /// Seconds of past speech each encoder pass sees [default: 1.0].
    #[arg(long)]
    pub stream_context_s: Option<f64>,
    /// Seconds between encoder passes [default: 0.06].
    #[arg(long)]
    pub stream_hop_s: Option<f64>,
    /// Seconds of speech a pass must reach past the last a frame reads, adding to the look-ahead [default: 0.0].
    #[arg(long)]
    pub stream_right_s: Option<f64>,
}

impl StreamWindowArgs {
    /// The window asked for, `None` when no option was given; an option left out takes the
    /// default window's value.
    pub fn config(&self) -> Result<Option<crate::stream::StreamConfig>> {
        let d = crate::stream::StreamConfig::DEFAULT;
        let secs = |frames: usize| frames as f64 / crate::stream::config::FEATURE_FPS;
        if self.stream_context_s.is_none()
            && self.stream_hop_s.is_none()
            && self.stream_right_s.is_none()
        {
            return Ok(None);
        }
        crate::stream::StreamConfig::from_secs(
            self.stream_context_s.unwrap_or(secs(d.context_frames)),
            self.stream_hop_s.unwrap_or(secs(d.hop_frames)),
            self.stream_right_s.unwrap_or(secs(d.right_frames)),
        )
        .map(Some)
    }
}

/// Live receivers of a stream's frames (see `gdp_core::live::receivers`).
#[derive(clap::Args, Debug, Clone)]
pub struct LiveReceiverArgs {
    /// Also send each frame's weights to a VMC receiver (VSeeFace, VMagicMirror, Warudo, VNyan, …)
    /// at HOST[:PORT] (port 39539 unless given), as OSC over UDP: one bundle of
    /// /VMC/Ext/Blend/Val per weight and /VMC/Ext/Blend/Apply.
    #[arg(long, value_name = "HOST[:PORT]")]
    pub vmc: Option<String>,
    /// How --vmc names the blendshapes: ARKit's spelling (jawOpen) or capitalised (JawOpen), to
    /// match the avatar's perfect-sync clips.
    #[arg(long, value_enum, default_value = "arkit")]
    pub vmc_names: VmcNames,
    /// Also send each frame's ARKit weights to Unreal Engine's Live Link at HOST[:PORT] (port 11111
    /// unless given), as Epic's Live Link Face app does: add a "Live Link Face" source there.
    #[arg(long, value_name = "HOST[:PORT]")]
    pub live_link: Option<String>,
    /// The Live Link subject name the frames arrive as.
    #[arg(long, default_value = "GDPnet")]
    pub live_link_subject: String,
}

/// `--vmc-names` values (clap stays in this module: the library's enum does not derive it).
impl clap::ValueEnum for VmcNames {
    fn value_variants<'a>() -> &'a [Self] {
        &[VmcNames::Arkit, VmcNames::Pascal]
    }

    fn to_possible_value(&self) -> Option<clap::builder::PossibleValue> {
        Some(match self {
            VmcNames::Arkit => {
                clap::builder::PossibleValue::new("arkit").help("ARKit's own spelling: jawOpen")
            }
            VmcNames::Pascal => clap::builder::PossibleValue::new("pascal")
                .help("Capitalised, as many perfect-sync VRM clips are named: JawOpen"),
        })
    }
}

impl LiveReceiverArgs {
    pub fn spec(&self) -> crate::live::LiveReceiverSpec {
        crate::live::LiveReceiverSpec {
            vmc: self.vmc.clone().map(|t| (t, self.vmc_names)),
            live_link: self
                .live_link
                .clone()
                .map(|t| (t, self.live_link_subject.clone())),
        }
    }
}

/// The motion layer (`gdp_core::motion`): blinks, gaze, brows and head motion from the speech.
#[derive(clap::Args, Debug, Clone)]
pub struct MotionArgs {
    /// Leave all but the mouth still: no blinks, gaze, brow or head motion.
    #[arg(long)]
    pub no_motion: bool,
    /// How much the motion layer moves the face: 0 still, 1 natural, up to 2 lively.
    #[arg(long, default_value_t = 1.0)]
    pub motion_amount: f32,
    /// Seed of the motion layer's blinks and glances: the same seed gives the same motion.
    #[arg(long, default_value_t = 0)]
    pub motion_seed: u64,
    /// Put the motion layer into .npy and OBJ meshes too (and `gdp stream --out`'s recording): by
    /// default they hold the network's face, to measure and compare; rigs, curves, live receivers
    /// and the viewer always carry it.
    #[arg(long)]
    pub mesh_motion: bool,
}

impl MotionArgs {
    pub fn config(&self) -> Result<crate::motion::MotionConfig> {
        if !(0.0..=2.0).contains(&self.motion_amount) {
            return Err(GdpError::Setting(format!(
                "--motion-amount {} is not 0–2",
                self.motion_amount
            )));
        }
        Ok(crate::motion::MotionConfig {
            enabled: !self.no_motion,
            amount: self.motion_amount,
            seed: self.motion_seed,
        })
    }
}
