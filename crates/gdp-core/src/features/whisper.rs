//! `WhisperEncoder`: the Whisper tiny.en audio encoder in Rust — log-mel → 2 convs (GELU, the second
//! stride 2) → sinusoidal positions → 4 pre-LN transformer blocks → LayerNorm: 384-d at 50 fps.
//!
//! Clips are encoded at their own length (the position table is sliced, as whisper.cpp's
//! `audio_ctx`), so a 3 s clip costs 3 s of compute, not Whisper's padded 30 s. Clips longer than
//! the 30 s context are encoded in overlapping chunks that are cross-faded linearly.

use std::path::Path;

use ndarray::{s, Array1, Array2, ArrayView2, Axis};
use serde::Deserialize;

use crate::audio::AudioClip;
use crate::error::{GdpError, Result};
use crate::nn::{activation::Activation, attention::self_attention, Conv1d, LayerNorm, Linear};
use crate::weights::Weights;

use super::{mel::MelSpectrogram, FrontEnd, SpeechFeatures};

/// Mel frames of one chunk's overlap with the next (5 s) for clips beyond the 30 s context.
const CHUNK_OVERLAP_MEL: usize = 500;
const LAYER_NORM_EPS: f32 = 1e-5;

#[derive(Debug, Clone, Deserialize)]
struct WhisperConfig {
    n_mels: usize,
    d_model: usize,
    n_heads: usize,
    n_layers: usize,
    /// Encoder positions: 1500 = 30 s.
    n_ctx: usize,
}

#[derive(Debug, Clone)]
struct Block {
    attn_norm: LayerNorm,
    qkv: Linear,
    attn_out: Linear,
    ffn_norm: LayerNorm,
    ffn_in: Linear,
    ffn_out: Linear,
}

#[derive(Debug, Clone)]
pub struct WhisperEncoder {
    config: WhisperConfig,
    mel: MelSpectrogram,
    conv1: Conv1d,
    conv2: Conv1d,
    /// `[n_ctx, d_model]`
    positions: Array2<f32>,
    blocks: Vec<Block>,
    final_norm: LayerNorm,
}

fn layer_norm(w: &Weights, prefix: &str, d: usize) -> Result<LayerNorm> {
    Ok(LayerNorm { gamma: w.vector(&format!("{prefix}.gamma"), d)?, beta: w.vector(&format!("{prefix}.beta"), d)?, eps: LAYER_NORM_EPS })
}

fn linear(w: &Weights, prefix: &str, out: usize, inp: usize) -> Result<Linear> {
    Ok(Linear::from_torch(w.matrix(&format!("{prefix}.weight"), out, inp)?, Some(w.vector(&format!("{prefix}.bias"), out)?)))
}

impl WhisperEncoder {
    /// Loads `assets/models/whisper-tiny.en-encoder.safetensors` (see `training/gdp_train/whisper_convert.py`).
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let w = Weights::open(path)?;
        let bad = |msg: String| GdpError::Weights { path: w.path().to_path_buf(), msg };
        let json = w.metadata().remove("whisper_config").ok_or_else(|| bad("no `whisper_config` metadata: not a converted Whisper encoder".into()))?;
        let config: WhisperConfig = serde_json::from_str(&json).map_err(|e| bad(format!("whisper_config: {e}")))?;
        let d = config.d_model;
        if config.n_heads == 0 || d % config.n_heads != 0 {
            return Err(bad(format!("d_model {d} does not split into {} heads", config.n_heads)));
        }
        let conv = |name: &str, c_in: usize, stride: usize| -> Result<Conv1d> {
            let weight = w.tensor3(&format!("encoder.{name}.weight"), [d, c_in, 3])?;
            Ok(Conv1d::from_torch(weight.view(), w.vector(&format!("encoder.{name}.bias"), d)?, stride, 1))
        };
        let blocks = (0..config.n_layers)
            .map(|l| {
                let p = format!("encoder.layer_{l}");
                Ok(Block {
                    attn_norm: layer_norm(&w, &format!("{p}.self_attention.layer_norm"), d)?,
                    qkv: linear(&w, &format!("{p}.self_attention.linear_0"), 3 * d, d)?,
                    attn_out: linear(&w, &format!("{p}.self_attention.linear_1"), d, d)?,
                    ffn_norm: layer_norm(&w, &format!("{p}.ffn.layer_norm"), d)?,
                    ffn_in: linear(&w, &format!("{p}.ffn.linear_0"), 4 * d, d)?,
                    ffn_out: linear(&w, &format!("{p}.ffn.linear_1"), d, 4 * d)?,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            mel: MelSpectrogram::new(config.n_mels, super::mel::WHISPER_HOP),
            conv1: conv("conv1", config.n_mels, 1)?,
            conv2: conv("conv2", d, 2)?,
            positions: w.matrix("encoder.position_encodings.encodings", config.n_ctx, d)?,
            blocks,
            final_norm: layer_norm(&w, "encoder.layer_norm", d)?,
            config,
        })
    }

    /// Longest mel input of one encoder pass (3000 frames = 30 s).
    pub fn max_mel_frames(&self) -> usize {
        2 * self.config.n_ctx
    }

    /// Whisper's log-mel of a clip, `[T_mel, n_mels]` at 100 fps.
    pub fn log_mel(&self, clip: &AudioClip) -> Array2<f32> {
        self.mel.whisper_log_mel(clip.samples())
    }

    /// One encoder pass: mel `[T_mel, n_mels]` (T_mel ≤ 3000) → `[⌈T_mel / 2⌉, d_model]`.
    pub fn encode_mel(&self, mel: ArrayView2<f32>) -> Result<Array2<f32>> {
        let t_mel = mel.nrows();
        if t_mel == 0 || t_mel > self.max_mel_frames() || mel.ncols() != self.config.n_mels {
            return Err(GdpError::Features {
                source_name: "whisper encoder".into(),
                msg: format!("mel input is {:?}; one pass takes 1..={} frames of {} bands", mel.dim(), self.max_mel_frames(), self.config.n_mels),
            });
        }
        let x = mel.insert_axis(Axis(0));
        let h = self.conv1.forward(x, Activation::Gelu);
        let h = self.conv2.forward(h.view(), Activation::Gelu);
        let mut x = h.index_axis_move(Axis(0), 0);
        x += &self.positions.slice(s![..x.nrows(), ..]);
        for block in &self.blocks {
            let mut h = x.clone();
            block.attn_norm.apply(h.view_mut());
            let qkv = block.qkv.forward(h.view(), Activation::Identity);
            let attended = self_attention(qkv.view(), self.config.n_heads);
            x += &block.attn_out.forward(attended.view(), Activation::Identity);
            let mut h = x.clone();
            block.ffn_norm.apply(h.view_mut());
            let inner = block.ffn_in.forward(h.view(), Activation::Gelu);
            x += &block.ffn_out.forward(inner.view(), Activation::Identity);
        }
        self.final_norm.apply(x.view_mut());
        Ok(x)
    }

    /// Any length of mel: one pass up to 30 s, beyond that 30 s chunks every 25 s (the last one
    /// shorter), each overlap of 5 s cross-faded linearly. Chunk starts are even mel frames, so
    /// encoder frames align.
    pub fn encode_long_mel(&self, mel: ArrayView2<f32>) -> Result<Array2<f32>> {
        let (t_mel, max) = (mel.nrows(), self.max_mel_frames());
        if t_mel <= max {
            return self.encode_mel(mel);
        }
        let mut starts = vec![0usize];
        while starts[starts.len() - 1] + max < t_mel {
            starts.push(starts[starts.len() - 1] + max - CHUNK_OVERLAP_MEL);
        }
        let total = t_mel.div_ceil(2);
        let mut sum = Array2::<f32>::zeros((total, self.config.d_model));
        let mut weight = Array1::<f32>::zeros(total);
        for (c, &start) in starts.iter().enumerate() {
            let end = (start + max).min(t_mel);
            let feats = self.encode_mel(mel.slice(s![start..end, ..]))?;
            let first = start / 2;
            // Overlaps (in encoder frames) with the previous and the next chunk.
            let fade_in = if c > 0 { (starts[c - 1] + max).min(t_mel) / 2 - first } else { 0 };
            let fade_out = starts.get(c + 1).map_or(0, |&n| (first + feats.nrows()).saturating_sub(n / 2));
            for (j, row) in feats.outer_iter().enumerate() {
                let mut w = 1.0f32;
                if j < fade_in {
                    w = w.min((j as f32 + 0.5) / fade_in as f32);
                }
                if fade_out > 0 && j >= feats.nrows() - fade_out {
                    w = w.min(((feats.nrows() - j) as f32 - 0.5) / fade_out as f32);
                }
                sum.row_mut(first + j).scaled_add(w, &row);
                weight[first + j] += w;
            }
        }
        for (mut row, &w) in sum.outer_iter_mut().zip(&weight) {
            row /= w;
        }
        Ok(sum)
    }
}

impl FrontEnd for WhisperEncoder {
    fn name(&self) -> &str {
        "whisper-tiny.en"
    }

    fn dim(&self) -> usize {
        self.config.d_model
    }

    fn features(&self, clip: &AudioClip) -> Result<SpeechFeatures> {
        let mel = self.log_mel(clip);
        let feats = self.encode_long_mel(mel.view())?;
        SpeechFeatures::new(feats, self.mel.fps() / 2.0, clip.source.display().to_string())
    }
}
