//! `Streamer`: speech pushed in as it arrives, face frames out as soon as they are final, with a
//! fixed, stated look-ahead ([`StreamConfig::lookahead_secs`]).
//!
//! ```text
//! PCM 16 kHz ─(every hop: the window [hop − context, hop + right])→ front-end → features of the hop @ 50 fps
//!   ─(linear, one frame ahead)→ @ 60 fps ─(GdpNet's W-frame windows)→ displacements ─(solve)→ rig weights
//! ```
//!
//! Every step is a function of absolute sample and frame positions, never of how the audio was cut
//! into chunks: pushing one sample at a time or three seconds at a time gives the same frames.
//! Memory is bounded: only the context the next steps read is kept.

pub mod config;
pub mod features;

pub use config::StreamConfig;
pub use features::{FeatureStream, StreamFrontEnd, StreamingWhisper};

use ndarray::{Array2, ArrayView2};

use crate::error::{GdpError, Result};
use crate::features::whisper::EncoderWindow;
use crate::features::{front_end_by_name, WhisperEncoder};
use crate::mesh::Template;
use crate::rig::{BlendshapeSolver, Rig, SolverConfig};
use crate::{GdpNet, Style};
use config::FEATURE_FPS;
use std::path::Path;
use std::sync::Arc;

/// One animation frame, final.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamFrame {
    pub index: usize,
    /// `index / fps`: when in the speech this frame is.
    pub time_secs: f64,
    /// `[N]` positions.
    pub vertices: Vec<[f32; 3]>,
    /// The rig's weights (empty without a solver), in the solver's target order.
    pub weights: Vec<f32>,
}

/// Rows at absolute indices, the oldest dropped once no step reads them.
#[derive(Debug, Clone, Default)]
struct RowBuffer {
    data: Vec<f32>,
    dim: usize,
    /// Absolute index of the first row held.
    offset: usize,
    /// Rows made so far (absolute count).
    len: usize,
}

impl RowBuffer {
    fn new(dim: usize) -> Self {
        Self {
            dim,
            ..Self::default()
        }
    }

    fn push(&mut self, row: &[f32]) {
        self.data.extend_from_slice(row);
        self.len += 1;
    }

    fn row(&self, index: usize) -> &[f32] {
        let i = index - self.offset;
        &self.data[i * self.dim..(i + 1) * self.dim]
    }

    /// Drops rows before `index`.
    fn forget_before(&mut self, index: usize) {
        let index = index.clamp(self.offset, self.len);
        self.data.drain(..(index - self.offset) * self.dim);
        self.offset = index;
    }
}

pub struct Streamer {
    net: GdpNet,
    features_in: FeatureStream,
    template: Template,
    style: Style,
    solver: Option<BlendshapeSolver>,
    config: StreamConfig,
    finished: bool,
    /// Front-end frames (50 fps) made final.
    features: RowBuffer,
    /// Features at the animation rate.
    animation_features: RowBuffer,
    next_frame: usize,
    previous_weights: Option<Vec<f32>>,
}

impl Streamer {
    /// A stream animating `template` with `net` in `style`; with a `solver`, frames carry rig weights.
    pub fn new(
        net: GdpNet,
        front_end: StreamFrontEnd,
        template: Template,
        style: Style,
        solver: Option<BlendshapeSolver>,
        config: StreamConfig,
    ) -> Result<Self> {
        template.check_vertex_count(net.config().num_vertices)?;
        style.check_len(net.config().num_subjects())?;
        if front_end.dim() != net.config().feature_dim {
            return Err(GdpError::Config(format!(
                "the front-end gives {} channels, the model reads {}",
                front_end.dim(),
                net.config().feature_dim
            )));
        }
        let dim = front_end.dim();
        Ok(Self {
            net,
            features_in: FeatureStream::new(front_end, config),
            template,
            style,
            solver,
            config,
            finished: false,
            features: RowBuffer::new(dim),
            animation_features: RowBuffer::new(dim),
            next_frame: 0,
            previous_weights: None,
        })
    }

    /// A stream from files: the model, Whisper's weights (for a Whisper model), the template, and a
    /// rig whose neutral is the template (frames then carry its weights; a rig that does not fit the
    /// template is left out). `style` as [`GdpNet::style`] reads it. `config` is the window; `None`
    /// takes the one a streaming model was trained on (its front-end's name says it), or
    /// [`StreamConfig::DEFAULT`] for a model trained on offline features.
    pub fn load(
        model: &Path,
        whisper: &Path,
        template: &Path,
        rig: Option<&Path>,
        style: &str,
        config: Option<StreamConfig>,
    ) -> Result<Self> {
        let net = GdpNet::load(model)?;
        let front_end_name = net.config().front_end.as_str();
        let (front_end, config) = match StreamingWhisper::config_from_name(front_end_name) {
            // A model trained on streamed features: its window is part of it.
            Some(trained) if config.is_some_and(|c| c != trained) => {
                return Err(GdpError::Config(format!(
                    "{}: the model was trained on features streamed with {trained:?} ({front_end_name}); it cannot stream with {:?}",
                    model.display(),
                    config.expect("given")
                )))
            }
            Some(trained) => (StreamFrontEnd::Whisper(Arc::new(WhisperEncoder::load(whisper)?)), trained),
            None if front_end_name == "whisper-tiny.en" => (
                StreamFrontEnd::Whisper(Arc::new(WhisperEncoder::load(whisper)?)),
                config.unwrap_or_default(),
            ),
            None => (
                StreamFrontEnd::Clipwise(Arc::from(front_end_by_name(front_end_name, whisper, EncoderWindow::DEFAULT)?)),
                config.unwrap_or_default(),
            ),
        };
        let template = Template::load(template)?;
        let solver = match rig {
            Some(path) => {
                let rig = Rig::load(path)?.in_millimetres();
                rig.fits(&template, 0.01)
                    .then(|| BlendshapeSolver::new(&rig, SolverConfig::default()))
                    .transpose()?
            }
            None => None,
        };
        let style = net.style(style)?;
        Self::new(net, front_end, template, style, solver, config)
    }

    /// The names of the weights frames carry (the rig's targets; empty without a rig).
    pub fn weight_names(&self) -> Vec<String> {
        self.solver
            .as_ref()
            .map(|s| s.names().to_vec())
            .unwrap_or_default()
    }

    pub fn template(&self) -> &Template {
        &self.template
    }

    /// The algorithmic look-ahead (see [`StreamConfig::lookahead_secs`]), in milliseconds.
    pub fn lookahead_ms(&self) -> f64 {
        self.config
            .lookahead_secs(self.net.config().future_frames(), self.fps())
            * 1e3
    }

    pub fn fps(&self) -> f64 {
        self.net.config().fps as f64
    }

    pub fn config(&self) -> StreamConfig {
        self.config
    }

    /// Samples held now (bounded by the context, whatever the stream's length).
    pub fn buffered_samples(&self) -> usize {
        self.features_in.buffered_samples()
    }

    /// Adds 16 kHz mono samples; returns the frames that became final.
    pub fn push(&mut self, samples: &[f32]) -> Result<Vec<StreamFrame>> {
        let rows = self.features_in.push(samples)?;
        self.advance(rows)
    }

    /// Ends the stream: the frames still owed, the end of the audio standing in for the future.
    pub fn finish(&mut self) -> Result<Vec<StreamFrame>> {
        if self.finished {
            return Ok(Vec::new());
        }
        let rows = self.features_in.finish()?;
        self.finished = true;
        self.advance(rows)
    }

    fn advance(&mut self, rows: Array2<f32>) -> Result<Vec<StreamFrame>> {
        for row in rows.outer_iter() {
            self.features.push(row.as_slice().expect("row-major rows"));
        }
        self.resample_ready();
        let frames = self.animate_ready()?;
        // Forget what no later step reads.
        let step = FEATURE_FPS / self.fps();
        self.features
            .forget_before((self.animation_features.len as f64 * step).floor() as usize);
        self.animation_features.forget_before(
            self.next_frame
                .saturating_sub(self.net.config().past_frames()),
        );
        Ok(frames)
    }

    /// 50 → 60 fps, exactly as `SpeechFeatures::resample`: frame j at time j / fps, linear between
    /// the two feature frames around it (the last repeated past the end).
    fn resample_ready(&mut self) {
        let fps = self.fps();
        let step = FEATURE_FPS as f32 as f64 / fps as f32 as f64;
        let total_out = self
            .features_in
            .total_features()
            .map(|n| ((n as f64 * fps / FEATURE_FPS).round() as usize).max(1));
        loop {
            let j = self.animation_features.len;
            let n_in = self.features.len;
            let mut pos = j as f64 * step;
            match total_out {
                Some(t) if j >= t => return,
                Some(_) => pos = pos.min((n_in - 1) as f64),
                None if pos.floor() as usize + 1 >= n_in => return,
                None => {}
            }
            let lo = pos.floor() as usize;
            let hi = (lo + 1).min(n_in - 1);
            let frac = (pos - lo as f64) as f32;
            let row: Vec<f32> = self
                .features
                .row(lo)
                .iter()
                .zip(self.features.row(hi))
                .map(|(a, b)| a * (1.0 - frac) + b * frac)
                .collect();
            self.animation_features.push(&row);
        }
    }

    /// GdpNet for every frame whose window has arrived, then the rig solve.
    fn animate_ready(&mut self) -> Result<Vec<StreamFrame>> {
        let w = self.net.config().window_frames;
        let (past, future) = (
            self.net.config().past_frames(),
            self.net.config().future_frames(),
        );
        let available = self.animation_features.len;
        let ready = if self.finished {
            available
        } else {
            available.saturating_sub(future)
        };
        let mut out = Vec::new();
        while self.next_frame < ready {
            let first = self.next_frame;
            let count = (ready - first).min(crate::model::DEFAULT_BATCH_FRAMES);
            let dim = self.animation_features.dim;
            let mut rows = Array2::zeros((count + w - 1, dim));
            for (r, mut row) in rows.outer_iter_mut().enumerate() {
                let index = (first + r).saturating_sub(past).min(available - 1);
                row.assign(&ndarray::ArrayView1::from(
                    self.animation_features.row(index),
                ));
            }
            let displacements = self
                .net
                .forward_window_rows(rows.view(), count, &self.style)?;
            for (k, d) in displacements.outer_iter().enumerate() {
                let vertices: Vec<[f32; 3]> = self
                    .template
                    .vertices
                    .iter()
                    .enumerate()
                    .map(|(v, p)| [p[0] + d[3 * v], p[1] + d[3 * v + 1], p[2] + d[3 * v + 2]])
                    .collect();
                let weights = match &self.solver {
                    Some(solver) => {
                        let flat: Vec<f32> = vertices.iter().flatten().copied().collect();
                        let frame =
                            ArrayView2::from_shape((vertices.len(), 3), &flat).expect("[N, 3]");
                        let w = solver.solve_frame(frame, self.previous_weights.as_deref())?;
                        self.previous_weights = Some(w.clone());
                        w
                    }
                    None => Vec::new(),
                };
                let index = first + k;
                out.push(StreamFrame {
                    index,
                    time_secs: index as f64 / self.fps(),
                    vertices,
                    weights,
                });
            }
            self.next_frame += count;
        }
        Ok(out)
    }
}
