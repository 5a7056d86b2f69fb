//! The speech encoder: four stride-2 3×1 convolutions over the W-frame window, optionally densely
//! connected (paper eq. 1), then FC 128 tanh → FC 64, the latent code r.
//!
//! Every part of the network that reads the window itself (the first convolution and, with dense
//! connections, the pooled copies of the window that every later convolution reads) is linear in
//! the speech frames. Neighbouring animation frames' windows overlap in all but one frame, so we
//! multiply each speech frame by those weights once (`frame_products`, one GEMM `[R, D] × [D, K]`
//! with the input batch-norm folded in) and assemble each window's convolution from the rows it
//! covers. That replaces materialising `[B, W, D + S]` windows and an 8×-redundant im2col, and gives
//! exactly the same sums as the windowed convolution the PyTorch model runs.

use ndarray::{concatenate, s, Array1, Array2, Array3, ArrayView2, ArrayView3, Axis};
use rayon::prelude::*;

use crate::error::Result;
use crate::nn::{activation::Activation, ChannelAffine, Conv1d, Linear, Weight};
use crate::weights::Weights;

use super::config::GdpNetConfig;

/// The window-reading part of one conv layer (taps × output channels).
#[derive(Debug, Clone)]
struct WindowTaps {
    /// First column of this layer's taps in the frame-product matrix; tap k starts at `col + k·C`.
    col: usize,
    /// `[3, C]` per-tap constant from the batch-norm shift.
    shift_terms: Array2<f32>,
    /// `[3, S, C]` per-tap weights of the style channels.
    style_weights: Array3<f32>,
}

#[derive(Debug, Clone)]
struct ConvLayer {
    filters: usize,
    bias: Array1<f32>,
    /// Taps over the (pooled) window: layer 0 always, later layers with dense connections.
    window: Option<WindowTaps>,
    /// Convolution over the earlier conv outputs (layers ≥ 1), bias-free.
    maps: Option<Conv1d>,
}

#[derive(Debug, Clone)]
pub struct Encoder {
    window_frames: usize,
    /// `[D, K]`: batch-norm scale folded into every window-reading tap, all layers side by side.
    frame_weights: Weight,
    layers: Vec<ConvLayer>,
    fc_hidden: Linear,
    fc_latent: Linear,
    dense: bool,
}

/// Halves the time axis by averaging neighbouring frames: `[B, L, C]` → `[B, L/2, C]`
/// (the "Down Sample" of the paper's Fig. 2; L is even by construction).
fn avg_pool2(x: &Array3<f32>) -> Array3<f32> {
    let even = x.slice(s![.., 0..;2, ..]);
    let odd = x.slice(s![.., 1..;2, ..]);
    (&even + &odd) * 0.5
}

impl Encoder {
    pub fn load(w: &Weights, cfg: &GdpNetConfig, input_norm: &ChannelAffine) -> Result<Self> {
        let (d, s_len) = (cfg.feature_dim, cfg.num_subjects());
        let window_taps_total: usize = cfg
            .conv_filters
            .iter()
            .enumerate()
            .filter(|(l, _)| *l == 0 || cfg.dense)
            .map(|(_, f)| 3 * f)
            .sum();
        let mut frame_weights = Array2::zeros((d, window_taps_total));
        let mut layers = Vec::with_capacity(4);
        let mut col = 0;
        for (l, &filters) in cfg.conv_filters.iter().enumerate() {
            let p = format!("encoder.conv_layers.{l}");
            let c_in = cfg.conv_in_channels(l);
            let weight = w.tensor3(&format!("{p}.weight"), [filters, c_in, 3])?;
            let bias = w.vector(&format!("{p}.bias"), filters)?;
            let reads_window = l == 0 || cfg.dense;
            let window = reads_window.then(|| {
                let mut shift_terms = Array2::zeros((3, filters));
                let mut style_weights = Array3::zeros((3, s_len, filters));
                for k in 0..3 {
                    for o in 0..filters {
                        for c in 0..d {
                            let wv = weight[[o, c, k]];
                            frame_weights[[c, col + k * filters + o]] = input_norm.scale[c] * wv;
                            shift_terms[[k, o]] += input_norm.shift[c] * wv;
                        }
                        for j in 0..s_len {
                            style_weights[[k, j, o]] = weight[[o, d + j, k]];
                        }
                    }
                }
                let taps = WindowTaps {
                    col,
                    shift_terms,
                    style_weights,
                };
                col += 3 * filters;
                taps
            });
            let first_map_channel = if reads_window { d + s_len } else { 0 };
            let maps = (l > 0).then(|| {
                let part = weight.slice(s![.., first_map_channel.., ..]);
                Conv1d::from_torch(part, Array1::zeros(filters), 2, 1)
            });
            layers.push(ConvLayer {
                filters,
                bias,
                window,
                maps,
            });
        }
        let flat = cfg.conv_flat_len() + cfg.num_subjects();
        let fc_hidden = Linear::from_torch(
            w.matrix("encoder.fc_hidden.weight", cfg.encoder_hidden, flat)?,
            Some(w.vector("encoder.fc_hidden.bias", cfg.encoder_hidden)?),
        );
        let fc_latent = Linear::from_torch(
            w.matrix(
                "encoder.fc_latent.weight",
                cfg.latent_dim,
                cfg.encoder_hidden,
            )?,
            Some(w.vector("encoder.fc_latent.bias", cfg.latent_dim)?),
        );
        Ok(Self {
            window_frames: cfg.window_frames,
            frame_weights: Weight::new(frame_weights),
            layers,
            fc_hidden,
            fc_latent,
            dense: cfg.dense,
        })
    }

    /// Latent codes `[B, latent]` for `batch` windows over the raw feature rows `rows` `[R, D]`:
    /// window b covers rows `b·stride .. b·stride + W` (stride 1 for the sliding windows of a clip,
    /// stride W for independent windows stacked end to end). `style` is `[S]`.
    pub fn forward(
        &self,
        rows: ArrayView2<f32>,
        batch: usize,
        stride: usize,
        style: &[f32],
    ) -> Array2<f32> {
        let mut products = Array2::zeros((rows.nrows(), self.frame_weights.dims().1));
        self.frame_weights
            .matmul_into(rows, None, Activation::Identity, products.view_mut());
        let style_row = ndarray::ArrayView1::from(style);

        // Earlier conv outputs, all at the current length (dense), or just the last one.
        let mut maps: Vec<Array3<f32>> = Vec::new();
        for (l, layer) in self.layers.iter().enumerate() {
            let pool = 1usize << l;
            let len_out = (self.window_frames >> l) / 2;
            let mut out = match &layer.maps {
                Some(conv) => {
                    let views: Vec<ArrayView3<f32>> = maps.iter().map(|m| m.view()).collect();
                    let input = concatenate(Axis(2), &views).expect("maps share batch and length");
                    conv.forward(input.view(), Activation::Identity)
                }
                None => Array3::zeros((batch, len_out, layer.filters)),
            };
            let constant_per_tap: Option<Array2<f32>> = layer.window.as_ref().map(|taps| {
                let mut c = taps.shift_terms.clone();
                for k in 0..3 {
                    let sw = taps.style_weights.index_axis(Axis(0), k);
                    c.row_mut(k).scaled_add(1.0, &style_row.dot(&sw));
                }
                c
            });
            let products = &products;
            out.axis_iter_mut(Axis(0))
                .into_par_iter()
                .enumerate()
                .for_each(|(b, mut per_window)| {
                    for (i, mut acc) in per_window.outer_iter_mut().enumerate() {
                        acc += &layer.bias;
                        if let (Some(taps), Some(constant)) = (&layer.window, &constant_per_tap) {
                            // Output i reads window-level positions 2i−1, 2i, 2i+1 of the map pooled by
                            // `pool`; position −1 is the convolution's zero padding.
                            for k in 0..3 {
                                let Some(pos) = (2 * i + k).checked_sub(1) else {
                                    continue;
                                };
                                acc += &constant.row(k);
                                let (c0, c1) = (
                                    taps.col + k * layer.filters,
                                    taps.col + (k + 1) * layer.filters,
                                );
                                let scale = 1.0 / pool as f32;
                                for m in 0..pool {
                                    acc.scaled_add(
                                        scale,
                                        &products.slice(s![b * stride + pos * pool + m, c0..c1]),
                                    );
                                }
                            }
                        }
                        acc.mapv_inplace(|v| v.max(0.0));
                    }
                });
            if self.dense {
                maps = maps.iter().map(avg_pool2).collect();
            } else {
                maps.clear();
            }
            maps.push(out);
        }
        let last = maps.pop().expect("the last conv output");
        let (_, len, channels) = last.dim();
        // PyTorch flattens `[B, C, L]`: element (c, l) goes to column c·L + l.
        let flat = last
            .permuted_axes([0, 2, 1])
            .as_standard_layout()
            .into_owned();
        let flat = flat
            .into_shape_with_order((batch, channels * len))
            .expect("contiguous");
        let style_rows = style_row
            .broadcast((batch, style.len()))
            .expect("broadcast");
        let tagged = concatenate(Axis(1), &[flat.view(), style_rows]).expect("same batch");
        let hidden = self.fc_hidden.forward(tagged.view(), Activation::Tanh);
        self.fc_latent.forward(hidden.view(), Activation::Identity)
    }
}
