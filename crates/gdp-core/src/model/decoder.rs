//! The decoder: two tanh FC layers, each optionally followed by a squeeze-excitation gate
//! (paper eq. 2–3), then the linear PCA-initialised output layer to 3N displacements.

use ndarray::{Array2, ArrayView2, ArrayViewMut2};

use crate::error::Result;
use crate::nn::{activation::Activation, Linear};
use crate::weights::Weights;

use super::config::GdpNetConfig;

/// `x̃ = x ⊙ sigmoid(W2 · relu(W1 · x))`, W1: C/2×C, W2: C×C/2, no biases.
///
/// The paper's text swaps the names of the two nonlinearities; we use the standard SE order
/// (ReLU inside, sigmoid outside), which is the only one whose output is a gate in (0, 1).
#[derive(Debug, Clone)]
pub struct SqueezeExcitation {
    squeeze: Linear,
    excite: Linear,
}

impl SqueezeExcitation {
    fn load(w: &Weights, prefix: &str, channels: usize) -> Result<Self> {
        let reduced = channels / 2;
        Ok(Self {
            squeeze: Linear::from_torch(
                w.matrix(&format!("{prefix}.squeeze.weight"), reduced, channels)?,
                None,
            ),
            excite: Linear::from_torch(
                w.matrix(&format!("{prefix}.excite.weight"), channels, reduced)?,
                None,
            ),
        })
    }

    fn apply(&self, x: &mut Array2<f32>) {
        let hidden = self.squeeze.forward(x.view(), Activation::Relu);
        let gate = self.excite.forward(hidden.view(), Activation::Sigmoid);
        *x *= &gate;
    }
}

#[derive(Debug, Clone)]
struct DecoderLayer {
    fc: Linear,
    gate: Option<SqueezeExcitation>,
}

#[derive(Debug, Clone)]
pub struct Decoder {
    layers: Vec<DecoderLayer>,
    output: Linear,
}

impl Decoder {
    pub fn load(w: &Weights, cfg: &GdpNetConfig) -> Result<Self> {
        let mut layers = Vec::new();
        let mut width = cfg.latent_dim;
        for (i, &out) in cfg.decoder_hidden.iter().enumerate() {
            let p = format!("decoder.layers.{i}");
            let fc = Linear::from_torch(
                w.matrix(&format!("{p}.fc.weight"), out, width)?,
                Some(w.vector(&format!("{p}.fc.bias"), out)?),
            );
            let gate = if cfg.attention {
                Some(SqueezeExcitation::load(w, &format!("{p}.gate"), out)?)
            } else {
                None
            };
            layers.push(DecoderLayer { fc, gate });
            width = out;
        }
        let n3 = 3 * cfg.num_vertices;
        let output = Linear::from_torch(
            w.matrix("output.weight", n3, width)?,
            Some(w.vector("output.bias", n3)?),
        );
        Ok(Self { layers, output })
    }

    /// Latent `[B, latent]` → displacements written into `out` `[B, 3N]` (vertex-major: x0 y0 z0
    /// x1 …), so the largest tensor of the network lands in its final place without a copy.
    pub fn forward_into(&self, latent: ArrayView2<f32>, out: ArrayViewMut2<f32>) {
        let mut x = latent.to_owned();
        for layer in &self.layers {
            x = layer.fc.forward(x.view(), Activation::Tanh);
            if let Some(gate) = &layer.gate {
                gate.apply(&mut x);
            }
        }
        self.output
            .forward_into(x.view(), Activation::Identity, out);
    }
}
