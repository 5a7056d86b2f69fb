//! `WhisperEncoder`: the Whisper tiny.en audio encoder in Rust — log-mel → 2 convs (GELU, the second
//! stride 2) → sinusoidal positions → 4 pre-LN transformer blocks → LayerNorm: 384-d at 50 fps.
//!
//! Clips are encoded at their own length (the position table is sliced, as whisper.cpp's
//! `audio_ctx`), so a 3 s clip costs 3 s of compute, not Whisper's padded 30 s. Clips longer than
//! the encoder window ([`EncoderWindow`], 5 s by default) are encoded in overlapping windows that are
//! cross-faded linearly.
//!
//! Why a window far shorter than Whisper's 30 s: the encoder's output at a frame depends on how much
//! audio it attends to, and the network was trained on 3–5 s clips, each encoded whole. A 25 s clip
//! encoded whole gives features the network never saw (its openness correlation on real speech fell
//! from 0.55 to 0.34). Training features (`gdp features`) and inference use the same window, so the
//! network sees the same context in both; docs/results.md has the measurements behind the default.

use std::path::Path;

use ndarray::{s, Array1, Array2, ArrayView2, Axis};
use rayon::prelude::*;
use serde::Deserialize;

use crate::audio::AudioClip;
use crate::error::{GdpError, Result};
use crate::nn::{activation::Activation, attention::attention, Conv1d, LayerNorm, Linear};
use crate::weights::Weights;

use super::{mel::MelSpectrogram, FrontEnd, SpeechFeatures};

const LAYER_NORM_EPS: f32 = 1e-5;
/// Mel frames per second (hop 160 at 16 kHz).
const MEL_FPS: f32 = 100.0;

/// How long clips are cut for the encoder: a clip of up to `window_mel` mel frames (100 a second)
/// is one window; a longer one is cut into the fewest windows of one length, at most `window_mel`,
/// that overlap their neighbours by `overlap_mel` (give or take the two frames that keep starts
/// even), spread evenly from the clip's start to its end, the overlaps cross-faded linearly. The
/// encoder's work is then the clip plus one overlap per seam: for the default (windows up to 6 s,
/// 1 s overlaps) at most 1.21 times the clip's length (a 6.01 s clip: two 3.5 s windows, 1.17),
/// where fixed 5 s windows cost up to twice it (a 5.01 s clip: two 5 s windows).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EncoderWindow {
    pub window_mel: usize,
    pub overlap_mel: usize,
}

impl EncoderWindow {
    /// The default: windows up to 6 s overlapping by 1 s (issue 29's tiling; docs/results.md).
    pub const DEFAULT: Self = Self {
        window_mel: 600,
        overlap_mel: 100,
    };

    /// A window of up to `window_s` seconds overlapping the next by `overlap_s` (rounded to even
    /// mel frames, so encoder frames align); errors unless 0 < overlap < window ≤ 30 s.
    pub fn from_secs(window_s: f32, overlap_s: f32) -> Result<Self> {
        let even = |s: f32| 2 * ((s * MEL_FPS / 2.0).round().max(0.0) as usize);
        let w = Self {
            window_mel: even(window_s),
            overlap_mel: even(overlap_s),
        };
        if !(window_s.is_finite() && overlap_s.is_finite())
            || w.overlap_mel == 0
            || w.overlap_mel >= w.window_mel
            || w.window_mel > 3000
        {
            return Err(GdpError::Features {
                source_name: "whisper encoder window".into(),
                msg: format!("window {window_s} s with overlap {overlap_s} s: need 0 < overlap < window <= 30 s"),
            });
        }
        Ok(w)
    }

    pub fn window_secs(&self) -> f32 {
        self.window_mel as f32 / MEL_FPS
    }

    pub fn overlap_secs(&self) -> f32 {
        self.overlap_mel as f32 / MEL_FPS
    }

    /// How many windows a clip of `t_mel` frames is cut into.
    fn count(&self, t_mel: usize) -> usize {
        if t_mel <= self.window_mel {
            1
        } else {
            (t_mel - self.overlap_mel).div_ceil(self.window_mel - self.overlap_mel)
        }
    }

    /// The length in mel frames of each window over `t_mel` frames (even, at most `window_mel`;
    /// the clip's own length when it fits one window).
    pub fn length(&self, t_mel: usize) -> usize {
        let n = self.count(t_mel);
        if n == 1 {
            return t_mel;
        }
        let length = (t_mel + (n - 1) * self.overlap_mel).div_ceil(n);
        (length + (length & 1)).min(self.window_mel)
    }

    /// First mel frame of each window over `t_mel` frames: `count` windows of [`Self::length`]
    /// spread evenly from 0 to the clip's end, each start rounded up to an even frame (a last
    /// window may then reach one frame past the clip, which it does not have).
    pub fn starts(&self, t_mel: usize) -> Vec<usize> {
        let n = self.count(t_mel);
        if n == 1 {
            return vec![0];
        }
        let span = t_mel - self.length(t_mel);
        (0..n)
            .map(|k| {
                let start = (k * span).div_ceil(n - 1);
                start + (start & 1)
            })
            .collect()
    }
}

#[derive(Debug, Clone, Deserialize)]
struct WhisperConfig {
    /// The front-end name a model trained on these weights records (`whisper-base`); files
    /// without one are tiny.en's (converted before the name was written).
    #[serde(default = "tiny_en")]
    name: String,
    n_mels: usize,
    d_model: usize,
    n_heads: usize,
    n_layers: usize,
    /// Encoder positions: 1500 = 30 s.
    n_ctx: usize,
}

fn tiny_en() -> String {
    WhisperEncoder::TINY_EN.into()
}

#[derive(Debug, Clone)]
struct Block {
    attn_norm: LayerNorm,
    /// The fused input projection of the file (`linear_0`, queries, keys and values) as two
    /// layers, so that the last block computes queries only for the rows asked for.
    queries: Linear,
    keys_values: Linear,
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
    window: EncoderWindow,
    /// The stream window these weights were fine-tuned for (`stream_window` metadata, a
    /// `whisper-tiny.en-stream-c…-h…-r…` name; `training/gdp_train/stream_encoder`), if any.
    stream_window: Option<String>,
}

fn layer_norm(w: &Weights, prefix: &str, d: usize) -> Result<LayerNorm> {
    Ok(LayerNorm {
        gamma: w.vector(&format!("{prefix}.gamma"), d)?,
        beta: w.vector(&format!("{prefix}.beta"), d)?,
        eps: LAYER_NORM_EPS,
    })
}

/// A block's dense layer; its products run in bf16 on AMX tiles where the CPU has them (see
/// `nn::amx`: 5× the f32 throughput there, the features within ~1e-2 of f32).
fn linear(w: &Weights, prefix: &str, out: usize, inp: usize) -> Result<Linear> {
    let (weight, bias) = linear_tensors(w, prefix, out, inp)?;
    Ok(weight.into_dense(bias))
}

/// [`linear`]'s layer as two, its outputs `..at` and `at..` (rows of PyTorch's `[out, in]`
/// weight), read from the file once.
fn split_linear(
    w: &Weights,
    prefix: &str,
    out: usize,
    inp: usize,
    at: usize,
) -> Result<(Linear, Linear)> {
    let (weight, bias) = linear_tensors(w, prefix, out, inp)?;
    let (first, second) = weight.split_rows(at);
    Ok((
        first.into_dense(bias.slice(s![..at]).to_owned()),
        second.into_dense(bias.slice_move(s![at..])),
    ))
}

/// PyTorch's `weight` `[out, in]` of a dense layer: its f16 rows where the file holds them
/// (Whisper's weights ship as f16; on the `avx2-f16` and `avx512` kernel paths they are multiplied
/// there, never copied), else converted to f32.
enum TorchWeight {
    F16 {
        rows: crate::weights::F16Values,
        out: usize,
        inp: usize,
    },
    F32(Array2<f32>),
}

impl TorchWeight {
    /// Rows `..at` and `at..`; the f16 rows and the f32 second part keep the loaded memory.
    fn split_rows(self, at: usize) -> (Self, Self) {
        match self {
            TorchWeight::F16 { rows, out, inp } => (
                TorchWeight::F16 {
                    rows: rows.sub(0..at * inp),
                    out: at,
                    inp,
                },
                TorchWeight::F16 {
                    rows: rows.sub(at * inp..out * inp),
                    out: out - at,
                    inp,
                },
            ),
            TorchWeight::F32(m) => (
                TorchWeight::F32(m.slice(s![..at, ..]).to_owned()),
                TorchWeight::F32(m.slice_move(s![at.., ..])),
            ),
        }
    }

    fn into_dense(self, bias: Array1<f32>) -> Linear {
        match self {
            TorchWeight::F16 { rows, out, inp } => {
                Linear::from_torch_f16(rows, out, inp, Some(bias))
            }
            TorchWeight::F32(weight) => Linear::from_torch(weight, Some(bias)),
        }
        .with_bf16_tiles()
    }
}

/// PyTorch's `weight` `[out, in]` and `bias` `[out]` of the layer at `prefix`.
fn linear_tensors(
    w: &Weights,
    prefix: &str,
    out: usize,
    inp: usize,
) -> Result<(TorchWeight, Array1<f32>)> {
    let name = format!("{prefix}.weight");
    let weight = match w.f16_values(&name, &[out, inp])? {
        Some(rows) => TorchWeight::F16 { rows, out, inp },
        None => TorchWeight::F32(w.matrix(&name, out, inp)?),
    };
    Ok((weight, w.vector(&format!("{prefix}.bias"), out)?))
}

impl WhisperEncoder {
    /// The front-end names of the Whisper encoders `training/gdp_train/whisper_convert.py` makes:
    /// English-only tiny.en (4 layers of width 384, shipped) and multilingual base (6 of 512).
    pub const TINY_EN: &'static str = "whisper-tiny.en";
    pub const BASE: &'static str = "whisper-base";

    /// Loads `assets/models/whisper-tiny.en-encoder.safetensors` (see `training/gdp_train/whisper_convert.py`).
    /// On a CPU with AMX the convolutions' and dense layers' products run in bf16 on its tiles
    /// (`nn::amx`, on the `amx` kernel path; [`WhisperEncoder::in_f32`] or `GDP_KERNELS=avx512` keeps
    /// them in f32).
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let w = Weights::open(path)?;
        let bad = |msg: String| GdpError::Weights {
            path: w.path().to_path_buf(),
            msg,
        };
        let json = w.metadata().remove("whisper_config").ok_or_else(|| {
            bad("no `whisper_config` metadata: not a converted Whisper encoder".into())
        })?;
        let config: WhisperConfig =
            serde_json::from_str(&json).map_err(|e| bad(format!("whisper_config: {e}")))?;
        let stream_window = w.metadata().remove("stream_window");
        let d = config.d_model;
        if config.n_heads == 0 || !d.is_multiple_of(config.n_heads) {
            return Err(bad(format!(
                "d_model {d} does not split into {} heads",
                config.n_heads
            )));
        }
        let conv = |name: &str, c_in: usize, stride: usize| -> Result<Conv1d> {
            let (name, dims) = (format!("encoder.{name}"), [d, c_in, 3]);
            let bias = w.vector(&format!("{name}.bias"), d)?;
            let weight = format!("{name}.weight");
            let conv = match w.f16_values(&weight, &dims)? {
                Some(values) => Conv1d::from_torch_f16(values, dims, bias, stride, 1),
                None => Conv1d::from_torch(w.tensor3(&weight, dims)?.view(), bias, stride, 1),
            };
            Ok(conv.with_bf16_tiles())
        };
        // The layers are loaded in parallel (weights not held as f16 in place are converted).
        let blocks = (0..config.n_layers)
            .into_par_iter()
            .map(|l| {
                let p = format!("encoder.layer_{l}");
                let (queries, keys_values) =
                    split_linear(&w, &format!("{p}.self_attention.linear_0"), 3 * d, d, d)?;
                Ok(Block {
                    attn_norm: layer_norm(&w, &format!("{p}.self_attention.layer_norm"), d)?,
                    queries,
                    keys_values,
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
            window: EncoderWindow::DEFAULT,
            stream_window,
        })
    }

    /// The front-end name of the stream window these weights were fine-tuned for (e.g.
    /// `whisper-tiny.en-stream-c500-h40-r20`), or `None` for Whisper's own weights.
    pub fn stream_window(&self) -> Option<&str> {
        self.stream_window.as_deref()
    }

    /// The same encoder with every product in f32 (see [`WhisperEncoder::load`]: bf16 on AMX tiles
    /// where the CPU has them).
    pub fn in_f32(mut self) -> Self {
        self.conv1.drop_bf16_tiles();
        self.conv2.drop_bf16_tiles();
        for b in &mut self.blocks {
            for layer in [
                &mut b.queries,
                &mut b.keys_values,
                &mut b.attn_out,
                &mut b.ffn_in,
                &mut b.ffn_out,
            ] {
                layer.drop_bf16_tiles();
            }
        }
        self
    }

    /// Whether the dense layers' products run in bf16 on AMX tiles.
    pub fn uses_bf16_tiles(&self) -> bool {
        self.blocks.iter().any(|b| b.queries.has_bf16_tiles())
    }

    /// The same encoder cutting clips into `window` (see [`EncoderWindow`]).
    pub fn with_window(mut self, window: EncoderWindow) -> Self {
        self.window = window;
        self
    }

    pub fn window(&self) -> EncoderWindow {
        self.window
    }

    /// Longest mel input of one encoder pass (3000 frames = 30 s).
    pub fn max_mel_frames(&self) -> usize {
        2 * self.config.n_ctx
    }

    /// Whisper's log-mel of a clip, `[T_mel, n_mels]` at 100 fps.
    pub fn log_mel(&self, clip: &AudioClip) -> Array2<f32> {
        self.mel.whisper_log_mel(clip.samples())
    }

    /// log10 mel `[T_mel, n_mels]` of `samples` (16 kHz) before normalisation ([`super::mel::whisper_normalise`]).
    pub fn log10_mel(&self, samples: &[f32]) -> Array2<f32> {
        self.mel.log10_mel(samples)
    }

    /// Rows `frames` of [`WhisperEncoder::log10_mel`], computed from those frames alone (a
    /// stream reuses the rest from the pass before).
    pub fn log10_mel_frames(&self, samples: &[f32], frames: std::ops::Range<usize>) -> Array2<f32> {
        self.mel.log10_mel_frames(samples, frames)
    }

    /// Samples between mel frames (160: 100 frames a second).
    pub fn mel_hop(&self) -> usize {
        self.mel.hop()
    }

    /// One encoder pass: mel `[T_mel, n_mels]` (T_mel ≤ 3000) → `[⌈T_mel / 2⌉, d_model]`.
    pub fn encode_mel(&self, mel: ArrayView2<f32>) -> Result<Array2<f32>> {
        self.encode_mel_from(mel, 0)
    }

    /// [`WhisperEncoder::encode_mel`]'s rows `first_row..` only (`[⌈T_mel / 2⌉ − first_row,
    /// d_model]`, at least one row): every row still attends over the whole pass, but the last
    /// block's queries, attention output, feed-forward and the final norm are computed only for the
    /// rows asked for. A stream reads a few of each pass's rows; the rest of the last block is a
    /// tenth of the pass.
    pub fn encode_mel_from(&self, mel: ArrayView2<f32>, first_row: usize) -> Result<Array2<f32>> {
        self.check_mel(mel)?;
        let stem = self.stem_rows(mel, 0..mel.nrows().div_ceil(2));
        self.encode_stem_from(stem, first_row)
    }

    fn check_mel(&self, mel: ArrayView2<f32>) -> Result<()> {
        let t_mel = mel.nrows();
        if t_mel == 0 || t_mel > self.max_mel_frames() || mel.ncols() != self.config.n_mels {
            return Err(GdpError::Features {
                source_name: "whisper encoder".into(),
                msg: format!(
                    "mel input is {:?}; one pass takes 1..={} frames of {} bands",
                    mel.dim(),
                    self.max_mel_frames(),
                    self.config.n_mels
                ),
            });
        }
        Ok(())
    }

    /// Rows `rows` of the convolution stem's output (conv1 and conv2, each with GELU; before the
    /// positions) for mel `[T_mel, n_mels]`, `[rows.len(), d_model]`, computed from only the mel
    /// frames they read: row j reads mel frames 2j − 2 ..= 2j + 2 (the zero padding at the input's
    /// ends included). The same values as the whole stem's rows; a stream reuses the rest of a
    /// pass's stem from the pass before ([`crate::stream`]). Errors as [`WhisperEncoder::encode_mel`].
    pub fn stem(&self, mel: ArrayView2<f32>, rows: std::ops::Range<usize>) -> Result<Array2<f32>> {
        self.check_mel(mel)?;
        if rows.start >= rows.end || rows.end > mel.nrows().div_ceil(2) {
            return Err(GdpError::Features {
                source_name: "whisper encoder".into(),
                msg: format!("stem rows {rows:?} of a {}-frame mel", mel.nrows()),
            });
        }
        Ok(self.stem_rows(mel, rows))
    }

    /// [`WhisperEncoder::stem`] on checked arguments.
    fn stem_rows(&self, mel: ArrayView2<f32>, rows: std::ops::Range<usize>) -> Array2<f32> {
        let t_mel = mel.nrows();
        // conv2 (stride 2) row j reads conv1 rows 2j − 1 ..= 2j + 1; starting the conv1 rows on an
        // even one keeps conv2's stride aligned (the one row before `rows` that it adds is dropped).
        let c0 = (2 * rows.start).saturating_sub(2);
        let c1 = (2 * rows.end).min(t_mel);
        // conv1 (stride 1) row i reads mel rows i − 1 ..= i + 1.
        let (m0, m1) = (c0.saturating_sub(1), (c1 + 1).min(t_mel));
        let x = mel.slice(s![m0..m1, ..]).insert_axis(Axis(0));
        let h = self.conv1.forward(x, Activation::Gelu);
        let h = h.slice(s![.., c0 - m0..c1 - m0, ..]);
        let h = self.conv2.forward(h, Activation::Gelu);
        let skip = rows.start - c0 / 2;
        h.index_axis_move(Axis(0), 0)
            .slice_move(s![skip..skip + rows.len(), ..])
    }

    /// The blocks and the final norm over a pass's stem rows `[T, d_model]` (1 ≤ T ≤ 1500; the
    /// positions added here), rows `first_row..` of the output (see
    /// [`WhisperEncoder::encode_mel_from`]).
    pub fn encode_stem_from(&self, stem: Array2<f32>, first_row: usize) -> Result<Array2<f32>> {
        if stem.nrows() == 0
            || stem.nrows() > self.config.n_ctx
            || stem.ncols() != self.config.d_model
        {
            return Err(GdpError::Features {
                source_name: "whisper encoder".into(),
                msg: format!(
                    "stem rows are {:?}; one pass takes 1..={} rows of {} channels",
                    stem.dim(),
                    self.config.n_ctx,
                    self.config.d_model
                ),
            });
        }
        let mut x = stem;
        x += &self.positions.slice(s![..x.nrows(), ..]);
        let first_row = first_row.min(x.nrows() - 1);
        for (b, block) in self.blocks.iter().enumerate() {
            let mut h = x.clone();
            block.attn_norm.apply(h.view_mut());
            let kv = block.keys_values.forward(h.view(), Activation::Identity);
            // The last block's queries: only the rows asked for (the keys and values are all rows).
            if b + 1 == self.blocks.len() && first_row > 0 {
                x = x.slice_move(s![first_row.., ..]);
                h = h.slice_move(s![first_row.., ..]);
            }
            let q = block.queries.forward(h.view(), Activation::Identity);
            let attended = attention(q.view(), kv.view(), self.config.n_heads);
            x += &block
                .attn_out
                .forward(attended.view(), Activation::Identity);
            let mut h = x.clone();
            block.ffn_norm.apply(h.view_mut());
            let inner = block.ffn_in.forward(h.view(), Activation::Gelu);
            x += &block.ffn_out.forward(inner.view(), Activation::Identity);
        }
        self.final_norm.apply(x.view_mut());
        Ok(x)
    }

    /// Any length of mel: one pass up to the window, beyond it overlapping windows (see
    /// [`EncoderWindow::starts`]) whose overlaps are cross-faded linearly. Window starts are even mel
    /// frames, so encoder frames align.
    pub fn encode_long_mel(&self, mel: ArrayView2<f32>) -> Result<Array2<f32>> {
        let (t_mel, length) = (mel.nrows(), self.window.length(mel.nrows()));
        if t_mel <= self.window.window_mel {
            return self.encode_mel(mel);
        }
        let starts = self.window.starts(t_mel);
        let total = t_mel.div_ceil(2);
        let mut sum = Array2::<f32>::zeros((total, self.config.d_model));
        let mut weight = Array1::<f32>::zeros(total);
        // Windows are encoded side by side, as many at once as the pool has threads (one window's
        // layers are sequential and leave a second core partly idle), then cross-faded in order.
        let group = rayon::current_num_threads().max(1);
        let encoded = starts.chunks(group).flat_map(|starts| {
            let feats: Vec<Result<Array2<f32>>> = starts
                .par_iter()
                .map(|&start| {
                    self.encode_mel(mel.slice(s![start..(start + length).min(t_mel), ..]))
                })
                .collect();
            feats
        });
        for (c, (&start, feats)) in starts.iter().zip(encoded).enumerate() {
            let feats = feats?;
            let first = start / 2;
            // Overlaps (in encoder frames) with the previous and the next chunk.
            let fade_in = if c > 0 {
                (starts[c - 1] + length).min(t_mel) / 2 - first
            } else {
                0
            };
            let fade_out = starts
                .get(c + 1)
                .map_or(0, |&n| (first + feats.nrows()).saturating_sub(n / 2));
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
        &self.config.name
    }

    fn dim(&self) -> usize {
        self.config.d_model
    }

    fn features(&self, clip: &AudioClip) -> Result<SpeechFeatures> {
        let mel = self.log_mel(clip);
        let feats = self.encode_long_mel(mel.view())?;
        SpeechFeatures::new(
            feats,
            self.mel.fps() / 2.0,
            clip.source.display().to_string(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::EncoderWindow;

    #[test]
    fn starts_match_the_table_the_trainers_twin_is_held_to() {
        // tests/data/encoder_window_starts.json: bench_ct2.window_starts is held to it too.
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../tests/data/encoder_window_starts.json");
        let table: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).expect("the table"))
                .expect("JSON");
        let cases = table["cases"].as_array().expect("cases");
        assert!(cases.len() >= 50);
        for c in cases {
            let n = |k: &str| c[k].as_u64().expect("a count") as usize;
            let window = EncoderWindow {
                window_mel: n("window_mel"),
                overlap_mel: n("overlap_mel"),
            };
            let want: Vec<usize> = c["starts"]
                .as_array()
                .expect("starts")
                .iter()
                .map(|s| s.as_u64().expect("a frame") as usize)
                .collect();
            assert_eq!(window.starts(n("t_mel")), want, "{c}");
            assert_eq!(window.length(n("t_mel")), n("length"), "{c}");
        }
    }

    #[test]
    fn windows_cover_the_clip_on_even_starts_overlap_and_cost_at_most_1_21_times_it() {
        for (window_s, overlap_s) in [(6.0, 1.0), (5.0, 1.0), (4.0, 0.5), (30.0, 5.0), (2.0, 1.9)] {
            let w = EncoderWindow::from_secs(window_s, overlap_s).unwrap();
            for t_mel in (1usize..2000).chain([4321, 60_000, 60_001]) {
                let (starts, length) = (w.starts(t_mel), w.length(t_mel));
                let case = format!("{t_mel} frames, window {window_s} s: {starts:?} of {length}");
                assert_eq!(starts[0], 0, "{case}");
                assert!(
                    length <= w.window_mel.max(t_mel.min(w.window_mel)),
                    "{case}"
                );
                assert!(starts.iter().all(|s| s % 2 == 0), "{case}");
                // Neighbours overlap by the overlap, less at most the two frames of even starts.
                assert!(
                    starts
                        .windows(2)
                        .all(|p| p[0] < p[1] && p[0] + length >= p[1] + w.overlap_mel - 2),
                    "gaps, repeats or short overlaps: {case}"
                );
                let last = *starts.last().unwrap();
                assert!(last + length >= t_mel, "not covered: {case}");
                assert!(last + length <= t_mel + 1, "past the clip: {case}");
                // The encoder's work: the clip and an overlap per seam (and up to two frames a
                // window of rounding to even lengths).
                let work = starts.len() * length;
                let bound = t_mel + (starts.len() - 1) * w.overlap_mel + 2 * starts.len();
                assert!(work <= bound, "{work} frames of work: {case}");
            }
        }
        // The default never encodes more than 1.21 times the clip (1.2 and the rounding; issue
        // 29 asks for at most 1.3).
        let d = EncoderWindow::DEFAULT;
        let mut worst = 0.0f64;
        for t_mel in 1..30_000usize {
            let work = d.starts(t_mel).len() * d.length(t_mel);
            worst = worst.max(work as f64 / t_mel as f64);
        }
        eprintln!("measured: the default's largest work / clip length over 1..300 s: {worst:.4}");
        assert!(worst <= 1.21, "{worst}");
    }

    #[test]
    fn bad_windows_are_errors() {
        for (w, o) in [
            (5.0, 0.0),
            (5.0, 5.0),
            (31.0, 1.0),
            (f32::NAN, 1.0),
            (5.0, -1.0),
        ] {
            assert!(
                EncoderWindow::from_secs(w, o).is_err(),
                "window {w} s, overlap {o} s"
            );
        }
        assert_eq!(
            EncoderWindow::from_secs(6.0, 1.0).unwrap(),
            EncoderWindow::DEFAULT
        );
    }
}
