//! `GdpNetConfig`: every size and switch of the network, stored as JSON in the weights' metadata
//! under the key `gdpnet_config`.

use serde::{Deserialize, Serialize};

use crate::error::{GdpError, Result};
use crate::style::Style;

/// The training-only identity constraint between the latent r and the MGCN code r̂ (paper eq. 4–7).
/// Recorded so a file says how it was trained; inference is the same for all three.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Constraint {
    #[default]
    None,
    Hsic,
    Huber,
}

/// Sizes and switches of GDPnet. Paper symbols in brackets.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GdpNetConfig {
    /// Speech frames in the window centred on each animation frame (W); a multiple of 16 so the four
    /// stride-2 convolutions and the 2× average pools of the dense connections divide it exactly.
    pub window_frames: usize,
    /// Speech feature channels (D) (384 for Whisper tiny.en, 29 for DeepSpeech).
    pub feature_dim: usize,
    /// Training subject names; their count is the one-hot length (S).
    pub subject_names: Vec<String>,
    /// Mesh vertices (N); the output layer predicts 3N displacements.
    pub num_vertices: usize,
    /// Animation frame rate.
    pub fps: f32,
    /// Frame rate of the speech features the model was trained on.
    pub feature_fps: f32,
    /// The front-end the model was trained with (`whisper-tiny.en`, `mfcc`, `precomputed`).
    pub front_end: String,
    /// Filters of the four encoder convolutions (VOCA: 32, 32, 64, 64).
    pub conv_filters: Vec<usize>,
    /// Width of the encoder's tanh FC layer (128).
    pub encoder_hidden: usize,
    /// Latent code r (64).
    pub latent_dim: usize,
    /// Widths of the decoder's tanh FC layers (128, 50); the last is the PCA output basis size.
    pub decoder_hidden: Vec<usize>,
    /// Dense connections between the convolutions (eq. 1).
    pub dense: bool,
    /// Squeeze-excitation gates after each decoder layer (eq. 2–3).
    pub attention: bool,
    /// How r was tied to the MGCN code during training.
    #[serde(default)]
    pub constraint: Constraint,
    /// Epsilon of the input batch-norm.
    pub batch_norm_eps: f32,
    /// Animation frames after the animated one that its window reads. The paper centres the window
    /// on the frame; we read that as t − W/2 .. t + W/2 − 1, so W/2 − 1 future frames (the value
    /// when absent, as in files written before this field). A model meant for streaming may read
    /// fewer: each frame fewer is 1/fps less look-ahead, the window reaching further into the past.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window_future_frames: Option<usize>,
    /// The speaking style `gdp` uses when none is asked for (the spec `default`): a subject name,
    /// index or blend as [`crate::Style::parse`] reads them, chosen by the trainer on voices held
    /// out by speaker (`gdp_train.default_style`). Absent, as in files written before the field:
    /// subject 0, as VOCA evaluates.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub default_style: Option<String>,
}

impl GdpNetConfig {
    pub const METADATA_KEY: &'static str = "gdpnet_config";

    /// The style spec that names [`Self::default_style`] wherever a style is asked for.
    pub const DEFAULT_STYLE: &'static str = "default";

    /// The spec of the style used when none is asked for (see `default_style`).
    pub fn default_style_spec(&self) -> &str {
        self.default_style.as_deref().unwrap_or("0")
    }

    /// A command-line style spec against the subjects ([`Style::parse`]); `default` is
    /// [`Self::default_style_spec`].
    pub fn style(&self, spec: &str) -> Result<Style> {
        let spec = match spec.trim() {
            Self::DEFAULT_STYLE => self.default_style_spec(),
            other => other,
        };
        Style::parse(spec, &self.subject_names)
    }

    pub fn num_subjects(&self) -> usize {
        self.subject_names.len()
    }

    /// Frames after the animated one in its window (see `window_future_frames`).
    pub fn future_frames(&self) -> usize {
        self.window_future_frames
            .unwrap_or(self.window_frames / 2 - 1)
    }

    /// Frames before the animated one in its window: W − 1 − future.
    pub fn past_frames(&self) -> usize {
        self.window_frames - 1 - self.future_frames()
    }

    pub fn from_json(json: &str) -> Result<Self> {
        let cfg: Self = serde_json::from_str(json).map_err(|e| GdpError::Config(format!("{e}")))?;
        cfg.validate()?;
        Ok(cfg)
    }

    pub fn validate(&self) -> Result<()> {
        let fail = |m: String| Err(GdpError::Config(m));
        if self.window_frames == 0 || !self.window_frames.is_multiple_of(16) {
            return fail(format!(
                "window_frames must be a positive multiple of 16, got {}",
                self.window_frames
            ));
        }
        if self
            .window_future_frames
            .is_some_and(|f| f >= self.window_frames)
        {
            return fail(format!(
                "window_future_frames must be below window_frames ({}), got {}",
                self.window_frames,
                self.future_frames()
            ));
        }
        if self.conv_filters.len() != 4 {
            return fail(format!(
                "conv_filters must list 4 layers, got {}",
                self.conv_filters.len()
            ));
        }
        if self.decoder_hidden.len() != 2 {
            return fail(format!(
                "decoder_hidden must list 2 layers, got {}",
                self.decoder_hidden.len()
            ));
        }
        let sizes = [
            self.feature_dim,
            self.num_subjects(),
            self.num_vertices,
            self.encoder_hidden,
            self.latent_dim,
        ];
        if sizes.contains(&0)
            || self.conv_filters.contains(&0)
            || self.decoder_hidden.iter().any(|&d| d < 2)
        {
            return fail(
                "feature_dim, subjects, num_vertices and all layer widths must be positive".into(),
            );
        }
        if self.subject_names.iter().any(|n| n == Self::DEFAULT_STYLE) {
            return fail(format!(
                "a subject may not be called `{}`: the name means the model's default style",
                Self::DEFAULT_STYLE
            ));
        }
        if let Some(spec) = &self.default_style {
            Style::parse(spec, &self.subject_names)
                .map_err(|e| GdpError::Config(format!("default_style `{spec}`: {e}")))?;
        }
        if !(self.fps > 0.0 && self.feature_fps > 0.0) {
            return fail(format!(
                "fps ({}) and feature_fps ({}) must be positive",
                self.fps, self.feature_fps
            ));
        }
        Ok(())
    }

    /// Input channels of conv layer `l`: the style-tagged features, plus with dense connections all
    /// earlier conv outputs.
    pub fn conv_in_channels(&self, layer: usize) -> usize {
        let base = self.feature_dim + self.num_subjects();
        if self.dense {
            base + self.conv_filters[..layer].iter().sum::<usize>()
        } else if layer == 0 {
            base
        } else {
            self.conv_filters[layer - 1]
        }
    }

    /// Length of the flattened encoder output before the style is appended again.
    pub fn conv_flat_len(&self) -> usize {
        self.conv_filters[3] * (self.window_frames / 16)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config(default_style: Option<&str>) -> serde_json::Value {
        let mut json = serde_json::json!({
            "window_frames": 16, "feature_dim": 4, "subject_names": ["S00", "S01", "S02"],
            "num_vertices": 3, "fps": 60.0, "feature_fps": 50.0, "front_end": "mfcc",
            "conv_filters": [2, 2, 2, 2], "encoder_hidden": 4, "latent_dim": 4,
            "decoder_hidden": [4, 3], "dense": true, "attention": true, "batch_norm_eps": 1e-5,
        });
        if let Some(spec) = default_style {
            json["default_style"] = spec.into();
        }
        json
    }

    fn parse(json: serde_json::Value) -> Result<GdpNetConfig> {
        GdpNetConfig::from_json(&json.to_string())
    }

    #[test]
    fn default_means_subject_zero_when_the_model_names_no_style() {
        let cfg = parse(config(None)).unwrap();
        assert_eq!(cfg.style("default").unwrap(), Style::one_hot(0, 3).unwrap());
        assert!(!serde_json::to_string(&cfg)
            .unwrap()
            .contains("default_style"));
    }

    #[test]
    fn default_means_the_named_style_and_other_specs_are_unchanged() {
        let cfg = parse(config(Some("S02"))).unwrap();
        assert_eq!(
            cfg.style(" default ").unwrap(),
            Style::one_hot(2, 3).unwrap()
        );
        assert_eq!(cfg.style("S01").unwrap(), Style::one_hot(1, 3).unwrap());
        assert_eq!(cfg.style("0").unwrap(), Style::one_hot(0, 3).unwrap());
        let blend = parse(config(Some("S00=0.5,S02=0.5"))).unwrap();
        assert_eq!(
            blend.style("default").unwrap(),
            Style::blend(vec![0.5, 0.0, 0.5]).unwrap()
        );
    }

    #[test]
    fn a_default_style_the_subjects_lack_is_refused_at_load_by_name() {
        let err = parse(config(Some("S09"))).unwrap_err().to_string();
        assert!(
            err.contains("default_style `S09`") && err.contains("unknown subject `S09`"),
            "{err}"
        );
        let mut named_default = config(None);
        named_default["subject_names"] = serde_json::json!(["S00", "default"]);
        let err = parse(named_default).unwrap_err().to_string();
        assert!(err.contains("may not be called `default`"), "{err}");
    }
}
