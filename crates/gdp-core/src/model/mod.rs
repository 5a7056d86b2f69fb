//! `GdpNet`: speech windows + speaking style → per-vertex displacements.
//!
//! ```text
//! windows [B, W, D] ─batch-norm─┬─ ⧺ style [B, W, S] ─ 4 × conv(3×1, /2) ─ flatten ⧺ style ─ FC tanh ─ FC → r [B, 64]
//! r ─ (FC tanh ─ SE gate) × 2 ─ FC (PCA basis) → displacements [B, 3N]
//! ```

pub mod config;
pub mod decoder;
pub mod encoder;
pub mod windows;

use std::path::Path;

use ndarray::{s, Array2, ArrayView2, ArrayView3};

use crate::animation::Animation;
use crate::error::{GdpError, Result};
use crate::features::SpeechFeatures;
use crate::mesh::Template;
use crate::nn::hot_workers::with_hot_workers;
use crate::nn::{few_rows, ChannelAffine};
use crate::style::Style;
use crate::weights::Weights;
use windows::window_rows;

pub use config::{Constraint, GdpNetConfig};
use decoder::Decoder;
use encoder::Encoder;

/// Animation frames processed together; bounds working memory independently of the clip length.
pub const DEFAULT_BATCH_FRAMES: usize = 256;

/// The loaded network, ready for inference.
#[derive(Debug, Clone)]
pub struct GdpNet {
    config: GdpNetConfig,
    encoder: Encoder,
    decoder: Decoder,
}

impl GdpNet {
    /// Loads a safetensors file written by `training/` (config in its metadata).
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        Self::from_weights(&Weights::open(path)?)
    }

    pub fn from_weights(w: &Weights) -> Result<Self> {
        let json = w
            .metadata()
            .remove(GdpNetConfig::METADATA_KEY)
            .ok_or_else(|| GdpError::Weights {
                path: w.path().to_path_buf(),
                msg: format!(
                    "no `{}` entry in the metadata: not a GDPnet model",
                    GdpNetConfig::METADATA_KEY
                ),
            })?;
        let config = GdpNetConfig::from_json(&json).map_err(|e| GdpError::Weights {
            path: w.path().to_path_buf(),
            msg: e.to_string(),
        })?;
        let d = config.feature_dim;
        let input_norm = ChannelAffine::from_batch_norm(
            &w.vector("input_norm.weight", d)?,
            &w.vector("input_norm.bias", d)?,
            &w.vector("input_norm.running_mean", d)?,
            &w.vector("input_norm.running_var", d)?,
            config.batch_norm_eps,
        );
        let encoder = Encoder::load(w, &config, &input_norm)?;
        let decoder = Decoder::load(w, &config)?;
        Ok(Self {
            config,
            encoder,
            decoder,
        })
    }

    pub fn config(&self) -> &GdpNetConfig {
        &self.config
    }

    /// Frames (each its own W-row window) that go through the network together with the same bits
    /// as one at a time: as many as the kernel path's packed products take rows for (8 with AVX2, 2
    /// with AVX-512); one where the products go to the `gemm` crate, whose bits depend on the rows.
    pub fn bit_stable_batch_frames(&self) -> usize {
        (crate::nn::panels::max_rows() / self.config.window_frames).max(1)
    }

    /// Resolves a command-line style spec against this model's subjects (see [`Style::parse`]);
    /// `default` is the model's own default style ([`GdpNetConfig::default_style`]).
    pub fn style(&self, spec: &str) -> Result<Style> {
        self.config.style(spec)
    }

    /// Windows `[B, W, D]` → displacements `[B, 3N]`.
    pub fn forward_windows(&self, windows: ArrayView3<f32>, style: &Style) -> Result<Array2<f32>> {
        let mut out = Array2::zeros((windows.dim().0, 3 * self.config.num_vertices));
        self.forward_windows_into(windows, style, &mut out)?;
        Ok(out)
    }

    fn forward_windows_into(
        &self,
        windows: ArrayView3<f32>,
        style: &Style,
        out: &mut Array2<f32>,
    ) -> Result<()> {
        let cfg = &self.config;
        let (batch, w, d) = windows.dim();
        if (w, d) != (cfg.window_frames, cfg.feature_dim) {
            return Err(GdpError::Features {
                source_name: "windows".into(),
                msg: format!(
                    "windows are {w}×{d}, the model expects {}×{}",
                    cfg.window_frames, cfg.feature_dim
                ),
            });
        }
        let rows = windows
            .as_standard_layout()
            .into_owned()
            .into_shape_with_order((batch * w, d))
            .expect("contiguous");
        self.forward_rows(rows.view(), batch, w, style, out)
    }

    /// The network on `batch` windows over feature rows `[R, D]`, window b starting at row b·stride.
    fn forward_rows(
        &self,
        rows: ArrayView2<f32>,
        batch: usize,
        stride: usize,
        style: &Style,
        out: &mut Array2<f32>,
    ) -> Result<()> {
        style.check_len(self.config.num_subjects())?;
        let latent = self.encoder.forward(rows, batch, stride, style.weights());
        self.decoder.forward_into(latent.view(), out.view_mut());
        Ok(())
    }

    /// Displacements `[count, 3N]` of `count` consecutive frames, from the `count + W − 1` feature
    /// rows (at the model's fps) under their windows, laid out as [`windows::window_rows`] does.
    pub fn forward_window_rows(
        &self,
        rows: ArrayView2<f32>,
        count: usize,
        style: &Style,
    ) -> Result<Array2<f32>> {
        let expected = [
            count + self.config.window_frames - 1,
            self.config.feature_dim,
        ];
        if count == 0 || rows.dim() != (expected[0], expected[1]) {
            return Err(GdpError::Features {
                source_name: "window rows".into(),
                msg: format!(
                    "got {:?} for {count} frames, expected {expected:?}",
                    rows.dim()
                ),
            });
        }
        let mut out = Array2::zeros((count, 3 * self.config.num_vertices));
        self.forward_rows(rows, count, 1, style, &mut out)?;
        Ok(out)
    }

    /// Displacements `[T, 3N]` for every animation frame of `features` (resampled to the model's
    /// fps), computed in batches of `batch_frames` so working memory does not grow with the clip.
    pub fn animate(&self, features: &SpeechFeatures, style: &Style) -> Result<Array2<f32>> {
        let frames = self.animation_features(features)?;
        let mut out = Array2::zeros((frames.num_frames(), 3 * self.config.num_vertices));
        self.animate_blocks(&frames, style, DEFAULT_BATCH_FRAMES, |first, block| {
            out.slice_mut(s![first..first + block.nrows(), ..])
                .assign(block);
        })?;
        Ok(out)
    }

    /// The features resampled to the animation frame rate, checked against the model's D.
    pub fn animation_features(&self, features: &SpeechFeatures) -> Result<SpeechFeatures> {
        if features.dim() != self.config.feature_dim {
            return Err(GdpError::Features {
                source_name: features.source_name.clone(),
                msg: format!(
                    "{} channels per frame, but the model was trained on {} ({} front-end)",
                    features.dim(),
                    self.config.feature_dim,
                    self.config.front_end
                ),
            });
        }
        features.resample(self.config.fps)
    }

    /// Streams displacements block by block: `on_block(first_frame, [B, 3N])`. `frames` must
    /// already be at the model's fps (see [`GdpNet::animation_features`]). With blocks of at most
    /// [`few_rows::MAX_ROWS`] frames the pool's other workers busy-wait for the whole call
    /// ([`crate::nn::hot_workers`]), so keep `on_block` quick: no blocking I/O or waits in it.
    pub fn animate_blocks(
        &self,
        frames: &SpeechFeatures,
        style: &Style,
        batch_frames: usize,
        on_block: impl FnMut(usize, &Array2<f32>),
    ) -> Result<()> {
        let total = frames.num_frames();
        let batch_frames = batch_frames.max(1);
        // Small blocks split only their largest product over the threads, tens of µs of work
        // back to back with serial work: keep the other workers spinning through the loop, so
        // each split starts at once instead of waiting for a sleeping worker (see hot_workers).
        if batch_frames <= few_rows::MAX_ROWS && total > batch_frames {
            with_hot_workers(|| self.animate_blocks_in_turn(frames, style, batch_frames, on_block))
        } else {
            self.animate_blocks_in_turn(frames, style, batch_frames, on_block)
        }
    }

    fn animate_blocks_in_turn(
        &self,
        frames: &SpeechFeatures,
        style: &Style,
        batch_frames: usize,
        mut on_block: impl FnMut(usize, &Array2<f32>),
    ) -> Result<()> {
        let total = frames.num_frames();
        let mut block = Array2::zeros((0, 3 * self.config.num_vertices));
        let mut first = 0;
        while first < total {
            let count = batch_frames.min(total - first);
            // The sliding windows of frames first..first+count share these count + W − 1 rows.
            let rows = window_rows(
                frames.frames.view(),
                first,
                count,
                self.config.window_frames,
                self.config.past_frames(),
            );
            if block.nrows() != count {
                block = Array2::zeros((count, 3 * self.config.num_vertices));
            }
            self.forward_rows(rows.view(), count, 1, style, &mut block)?;
            on_block(first, &block);
            first += count;
        }
        Ok(())
    }

    /// The template animated by `features` in `style`.
    pub fn animate_template(
        &self,
        features: &SpeechFeatures,
        style: &Style,
        template: &Template,
    ) -> Result<Animation> {
        template.check_vertex_count(self.config.num_vertices)?;
        let displacements = self.animate(features, style)?;
        Animation::from_displacements(template, displacements, self.config.fps)
    }
}
