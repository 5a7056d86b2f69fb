//! The speech encoder: four stride-2 convolutions over the window, optionally densely connected
//! (paper eq. 1), then FC 128 tanh → FC 64, the latent code r.

use ndarray::{concatenate, s, Array2, Array3, ArrayView3, Axis};

use crate::error::Result;
use crate::nn::{activation::Activation, Conv1d, Linear};
use crate::weights::Weights;

use super::config::GdpNetConfig;

#[derive(Debug, Clone)]
pub struct Encoder {
    conv_layers: Vec<Conv1d>,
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
    pub fn load(w: &Weights, cfg: &GdpNetConfig) -> Result<Self> {
        let mut conv_layers = Vec::with_capacity(4);
        for (l, &filters) in cfg.conv_filters.iter().enumerate() {
            let p = format!("encoder.conv_layers.{l}");
            let weight = w.tensor3(&format!("{p}.weight"), [filters, cfg.conv_in_channels(l), 3])?;
            let bias = w.vector(&format!("{p}.bias"), filters)?;
            conv_layers.push(Conv1d::from_torch(weight.view(), bias, 2, 1));
        }
        let flat = cfg.conv_flat_len() + cfg.num_subjects();
        let fc_hidden = Linear::from_torch(
            w.matrix("encoder.fc_hidden.weight", cfg.encoder_hidden, flat)?,
            Some(w.vector("encoder.fc_hidden.bias", cfg.encoder_hidden)?),
        );
        let fc_latent = Linear::from_torch(
            w.matrix("encoder.fc_latent.weight", cfg.latent_dim, cfg.encoder_hidden)?,
            Some(w.vector("encoder.fc_latent.bias", cfg.latent_dim)?),
        );
        Ok(Self { conv_layers, fc_hidden, fc_latent, dense: cfg.dense })
    }

    /// `x0` `[B, W, D + S]` (normalised features with the style tiled over time), `style_rows`
    /// `[B, S]` → latent r `[B, latent]`.
    pub fn forward(&self, x0: Array3<f32>, style_rows: &Array2<f32>) -> Array2<f32> {
        // `levels` holds every map the next layer may read, all at the current length.
        let mut levels: Vec<Array3<f32>> = vec![x0];
        for conv in &self.conv_layers {
            let input = if self.dense {
                let views: Vec<ArrayView3<f32>> = levels.iter().map(|m| m.view()).collect();
                concatenate(Axis(2), &views).expect("levels share batch and length")
            } else {
                levels.pop().expect("at least one level")
            };
            let out = conv.forward(input.view(), Activation::Relu);
            if self.dense {
                levels = levels.iter().map(avg_pool2).collect();
            } else {
                levels.clear();
            }
            levels.push(out);
        }
        let last = levels.pop().expect("the last conv output");
        let (batch, len, channels) = last.dim();
        // PyTorch flattens `[B, C, L]`: element (c, l) goes to column c·L + l.
        let flat = last.permuted_axes([0, 2, 1]).as_standard_layout().into_owned();
        let flat = flat.into_shape_with_order((batch, channels * len)).expect("contiguous");
        let tagged = concatenate(Axis(1), &[flat.view(), style_rows.view()]).expect("same batch");
        let hidden = self.fc_hidden.forward(tagged.view(), Activation::Tanh);
        self.fc_latent.forward(hidden.view(), Activation::Identity)
    }
}
