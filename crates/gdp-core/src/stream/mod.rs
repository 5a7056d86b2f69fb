//! `Streamer`: speech pushed in as it arrives, face frames out as soon as they are final, with a
//! fixed, stated look-ahead ([`StreamConfig::lookahead_secs`]).
//!
//! ```text
//! PCM 16 kHz ─(every hop: the last context + hop + right frames of audio)→ front-end → one pass of rows @ 50 fps
//!   ─(each frame: its window's rows from the first pass reaching `right` past them, linear 50 → 60 fps)
//!   → GdpNet's W-frame window → displacements ─(solve)→ rig weights
//! ```
//!
//! A frame's window rows come from the freshest pass that was due for it, so each frame sees its
//! features encoded with as much of the future as the look-ahead allows (an earlier design kept
//! each feature row from the pass that first made it, and the offline model streamed so missed
//! closures of the lips on real speech; docs/results.md, "Streaming"); they are blended with the
//! pass before's where it has them, the more the earlier the frame falls in its pass's hop
//! ([`PASS_BLEND`]): frames switch passes every hop, and without it the face jumps there (the lip
//! gap's frame-to-frame second difference twice offline's).
//!
//! Every step is a function of absolute sample and frame positions, never of how the audio was cut
//! into chunks: pushing one sample at a time or three seconds at a time gives the same frames.
//! Memory is bounded: only the audio of the last pass and the next hop is kept.

pub mod config;
pub mod features;
mod mel_cache;
mod row_cache;
mod stem_cache;

pub use config::StreamConfig;
pub use features::{EncoderPass, PassStream, StreamFrontEnd};

use ndarray::{Array2, Array3, ArrayView2};

use crate::error::{GdpError, Result};
use crate::features::whisper::EncoderWindow;
use crate::features::{front_end_by_name, WhisperEncoder};
use crate::features::{resample_position, resample_step};
use crate::mesh::Template;
use crate::model::windows::{fill_window_rows, fill_windows, window_row_frame};
use crate::model::GdpNet;
use crate::motion::apply::MotionApplier;
use crate::motion::arkit::curves;
use crate::motion::{MotionConfig, MotionFrame, MotionGenerator};
use crate::rig::arkit::arkit_name;
use crate::rig::{BlendshapeSolver, Rig, SolverConfig};
use crate::shipped::Shipped;
use crate::style::Style;
use config::{last_feature_read, FEATURE_FPS};
use std::collections::VecDeque;
use std::path::Path;
use std::sync::Arc;

/// How much of the pass before a frame's window rows take (where that pass has them), for the first
/// frame made from a pass, falling linearly to none for a frame whose newest row is the pass's
/// last. 0.5 halves the stream's frame-to-frame jumps beyond offline's (lip gap: 0.26 → 0.23 mm on
/// the trainer's validation clips, offline 0.20) for 0.0006 mm more distance from the offline
/// animation and the same lip closures; 1 smooths a little more for 0.004 mm.
pub const PASS_BLEND: f64 = 0.5;

/// Threads a stream's work runs on unless [`Streamer::with_threads`] says otherwise. A pass is
/// ~10 ms of products, too little to split well: on a 2-core AVX2 CPU two threads gave the same
/// latency (p50 and p99 within 3 ms) and no less CPU per second of speech (about the same paced,
/// 1–4 points more back to back; `gdp bench-stream`, docs/results.md, "Streaming"). On the
/// caller's pool instead (rayon's global one, all cores), `gdp stream --realtime` took a fifth
/// more CPU than on one thread of its own (7 interleaved runs on the 26.7 s recording, medians).
pub const DEFAULT_THREADS: usize = 1;

/// One animation frame, final.
#[derive(Debug, Clone, PartialEq)]
pub struct StreamFrame {
    pub index: usize,
    /// `index / fps`: when in the speech this frame is.
    pub time_secs: f64,
    /// `[N]` positions: the network's face, without the motion layer (see [`Streamer::moved`]).
    pub vertices: Vec<[f32; 3]>,
    /// The rig's weights (empty without a solver), in the solver's target order; the shapes the
    /// motion layer drives (eyes, brows) take its values.
    pub weights: Vec<f32>,
    /// The motion layer's frame (`None` when it is off): in `weights` already; the head's and
    /// eyes' rotations and the eyeLook curves are here only.
    pub motion: Option<MotionFrame>,
}

/// The motion layer of a stream: frames made as the audio comes, applied as the frames are.
struct StreamMotion {
    generator: MotionGenerator,
    /// Motion frames from `first` on, not yet used.
    ready: VecDeque<MotionFrame>,
    first: usize,
    applier: MotionApplier,
    /// For each rig weight, the motion curve that sets it.
    weight_curves: Vec<Option<usize>>,
}

impl StreamMotion {
    /// Motion frame `index` (frames before it are dropped). Past the audio's end (only when the
    /// stream finishes), silence stands in.
    fn frame(&mut self, index: usize) -> MotionFrame {
        while self.first + self.ready.len() <= index {
            let have = self.first + self.ready.len();
            let more = self.generator.finish_to(have + 1);
            self.ready.extend(more);
        }
        while self.first < index {
            self.ready.pop_front();
            self.first += 1;
        }
        self.ready.front().copied().unwrap_or_default()
    }
}

pub struct Streamer {
    net: GdpNet,
    passes: PassStream,
    template: Template,
    style: Style,
    solver: Option<BlendshapeSolver>,
    config: StreamConfig,
    /// `finish` has run (and succeeded); the pass stream's own flag is set even when it fails.
    finished: bool,
    next_frame: usize,
    previous_weights: Option<Vec<f32>>,
    /// The last pass animated from, for [`PASS_BLEND`].
    previous_pass: Option<EncoderPass>,
    /// The stream's own threads ([`DEFAULT_THREADS`]), whatever pool the caller runs in.
    pool: Arc<rayon::ThreadPool>,
    motion: Option<StreamMotion>,
}

fn thread_pool(threads: usize) -> Result<Arc<rayon::ThreadPool>> {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.max(1))
        .thread_name(|i| format!("gdp-stream-{i}"))
        .build()
        .map(Arc::new)
        .map_err(|e| GdpError::Threads(format!("the stream's {threads} threads: {e}")))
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
        Ok(Self {
            net,
            passes: PassStream::new(front_end, config),
            template,
            style,
            solver,
            config,
            finished: false,
            next_frame: 0,
            previous_weights: None,
            previous_pass: None,
            pool: thread_pool(DEFAULT_THREADS)?,
            motion: None,
        })
    }

    /// `frame`'s vertices with its motion put on them (the rig's eye and brow shapes, the head's
    /// turn), as `gdp animate` writes a mesh; the vertices as they are without the layer.
    pub fn moved(&self, frame: &StreamFrame) -> Vec<[f32; 3]> {
        let mut vertices = frame.vertices.clone();
        if let (Some(m), Some(motion)) = (&self.motion, &frame.motion) {
            let n = vertices.len();
            if let Ok(view) =
                ndarray::ArrayViewMut2::from_shape((n, 3), vertices.as_flattened_mut())
            {
                m.applier.apply(view, motion);
            }
        }
        vertices
    }

    /// The same stream with the motion layer (blinks, gaze, brows, head) on its frames, causally:
    /// each frame's motion from the audio up to its time, no look-ahead of its own. `rig` (the
    /// template's, as the solver's) gives the eye and brow shapes for the vertices.
    pub fn with_motion(mut self, config: MotionConfig, rig: Option<&Rig>) -> Self {
        self.motion = config.enabled.then(|| {
            let defaults = curves(&MotionFrame::default());
            let weight_curves = self
                .weight_names()
                .iter()
                .map(|n| {
                    let n = arkit_name(n)?;
                    defaults.iter().position(|(c, _)| *c == n)
                })
                .collect();
            StreamMotion {
                generator: MotionGenerator::new(config, self.fps() as f32),
                ready: VecDeque::new(),
                first: 0,
                applier: MotionApplier::new(&self.template.vertices, rig),
                weight_curves,
            }
        });
        self
    }

    /// The same stream on `threads` threads of its own (at least one; the frames are the same).
    pub fn with_threads(mut self, threads: usize) -> Result<Self> {
        self.pool = thread_pool(threads)?;
        Ok(self)
    }

    /// Threads the stream's work runs on.
    pub fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    /// A stream from files: the model, the template, and a rig whose neutral is the template
    /// (frames then carry its weights; a rig that does not fit the template is left out). `style`
    /// as [`GdpNet::style`] reads it.
    ///
    /// `whisper`: the encoder's weights for a Whisper model; `None` takes the shipped streaming
    /// encoder ([`Shipped::StreamWhisper`]: Whisper's fine-tuned so that the default model's frames
    /// from its passes match its offline animation; `training/gdp_train/stream_encoder`).
    /// `config`: the window; `None` takes the one the encoder was fine-tuned for (its metadata),
    /// else [`StreamConfig::DEFAULT`]; another window than a fine-tuned encoder's is an error.
    pub fn load(
        model: &Path,
        whisper: Option<&Path>,
        template: &Path,
        rig: Option<&Path>,
        style: &str,
        config: Option<StreamConfig>,
    ) -> Result<Self> {
        let net = GdpNet::load(model)?;
        let front_end_name = net.config().front_end.as_str();
        let (front_end, config) = if front_end_name == WhisperEncoder::TINY_EN {
            let path = Shipped::StreamWhisper.or_default(whisper.map(Path::to_path_buf))?;
            let encoder = WhisperEncoder::load(&path)?;
            let config = Self::encoder_window(&path, &encoder, config)?;
            (StreamFrontEnd::Whisper(Arc::new(encoder)), config)
        } else {
            let whisper = Shipped::Whisper.or_default(whisper.map(Path::to_path_buf))?;
            (
                StreamFrontEnd::Clipwise(Arc::from(front_end_by_name(
                    front_end_name,
                    &whisper,
                    EncoderWindow::DEFAULT,
                )?)),
                config.unwrap_or_default(),
            )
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

    /// The window for an encoder loaded from `path`: the one it was fine-tuned to stream with (an
    /// error if `asked` is another), else `asked`, else [`StreamConfig::DEFAULT`].
    fn encoder_window(
        path: &Path,
        encoder: &WhisperEncoder,
        asked: Option<StreamConfig>,
    ) -> Result<StreamConfig> {
        let Some(name) = encoder.stream_window() else {
            return Ok(asked.unwrap_or_default());
        };
        let tuned = StreamConfig::from_name(name).ok_or_else(|| GdpError::Weights {
            path: path.to_path_buf(),
            msg: format!("stream_window `{name}` is not a stream window (whisper-tiny.en-stream-c<ms>-h<ms>-r<ms>)"),
        })?;
        match asked {
            Some(c) if c != tuned => Err(GdpError::Setting(format!(
                "{}: the encoder was fine-tuned to stream with {tuned:?} ({name}); it cannot stream with {c:?} (pass Whisper's own weights with --whisper for another window)",
                path.display()
            ))),
            _ => Ok(tuned),
        }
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
        self.passes.buffered_samples()
    }

    /// Adds 16 kHz mono samples; returns the frames that became final.
    pub fn push(&mut self, samples: &[f32]) -> Result<Vec<StreamFrame>> {
        self.passes.push(samples)?;
        if let Some(m) = &mut self.motion {
            let frames = m.generator.push(samples);
            m.ready.extend(frames);
        }
        if !self.passes.pass_due() {
            return Ok(Vec::new());
        }
        let pool = Arc::clone(&self.pool);
        pool.install(|| self.animate_due_passes())
    }

    /// Ends the stream: the frames still owed, the end of the audio standing in for the future.
    pub fn finish(&mut self) -> Result<Vec<StreamFrame>> {
        let pool = Arc::clone(&self.pool);
        pool.install(|| self.finish_here())
    }

    /// The frames of every pass whose audio has arrived, on the calling thread.
    fn animate_due_passes(&mut self) -> Result<Vec<StreamFrame>> {
        let mut frames = Vec::new();
        while let Some(pass) = self.passes.next_pass(self.first_row_read())? {
            let previous = self.previous_pass.take();
            frames.extend(self.animate_from(&pass, previous.as_ref())?);
            self.previous_pass = Some(pass);
        }
        Ok(frames)
    }

    /// [`Streamer::finish`] on the calling thread.
    fn finish_here(&mut self) -> Result<Vec<StreamFrame>> {
        if self.finished {
            return Ok(Vec::new());
        }
        self.passes.finish()?;
        let last = self.passes.last_pass(self.first_row_read())?;
        self.finished = true;
        self.previous_pass = None;
        self.animate_from(&last, None)
    }

    /// The first feature frame the next frame's window reads (no later frame reads an earlier
    /// one), so the only rows a pass needs are from there on.
    fn first_row_read(&self) -> usize {
        self.feature_position(self.row_frame(self.next_frame, 0)).0
    }

    /// Where animation frame `frame` falls in the features: (the feature frame before, the one
    /// after, the fraction between), exactly as `SpeechFeatures::resample` (clamped to the
    /// stream, the last repeated past its end).
    fn feature_position(&self, frame: usize) -> (usize, usize, f32) {
        let step = resample_step(FEATURE_FPS as f32, self.net.config().fps);
        resample_position(frame, step, self.total_frames().map(|(n_feat, _)| n_feat))
    }

    /// What places a window's rows (`model::windows`): the model's past frames, and the stream's
    /// frames once it has ended.
    fn window_clamp(&self) -> (usize, Option<usize>) {
        (
            self.net.config().past_frames(),
            self.total_frames().map(|(_, n_frames)| n_frames),
        )
    }

    /// The frame row `r` of frame `first`'s windows holds, clamped to the stream.
    fn row_frame(&self, first: usize, r: usize) -> usize {
        let (past, n_frames) = self.window_clamp();
        window_row_frame(first, r, past, n_frames)
    }

    /// Animation frames in the whole stream, once it has ended (as many as `gdp animate` makes).
    fn total_frames(&self) -> Option<(usize, usize)> {
        self.passes.total_features().map(|n| {
            let frames = ((n as f64 * self.fps() / FEATURE_FPS).round() as usize).max(1);
            (n, frames)
        })
    }

    /// The window rows (at the animation rate, frames `first − past ..= last + future`, clamped to
    /// the stream) from one pass: linear between the two feature frames around each, exactly as
    /// `SpeechFeatures::resample` (the last repeated past the end).
    fn window_rows(&self, pass: &EncoderPass, first: usize, count: usize) -> Array2<f32> {
        let w = self.net.config().window_frames;
        let mut rows = Array2::zeros((count + w - 1, pass.rows.ncols()));
        let (past, n_frames) = self.window_clamp();
        fill_window_rows(rows.view_mut(), first, past, n_frames, |frame, row| {
            let (lo, hi, frac) = self.feature_position(frame);
            interpolate_into(row, pass, lo, hi, frac);
        });
        rows
    }

    /// The windows `[count, W, D]` of frames `first..first + count` from `pass`, each row that
    /// `previous` (the pass one hop before) also has blended with its: [`PASS_BLEND`] times how
    /// early in the hop the frame falls (1 for a frame whose newest row the pass before just
    /// missed, 0 for one whose newest row is this pass's last). Each frame blends its own share,
    /// so its window is its own.
    fn blended_windows(
        &self,
        pass: &EncoderPass,
        previous: &EncoderPass,
        first: usize,
        count: usize,
    ) -> Array3<f32> {
        let w = self.net.config().window_frames;
        let mut windows = Array3::zeros((count, w, pass.rows.ncols()));
        let mut before = ndarray::Array1::zeros(pass.rows.ncols());
        let last_read = (pass.end - self.config.right_frames) as f64 - 1.0;
        let weights: Vec<f32> = (first..first + count)
            .map(|t| {
                let (lo, _, frac) = self.feature_position(self.row_frame(t, w - 1));
                let newest = lo as f64 + frac as f64;
                let early = ((last_read - newest) / self.config.hop_frames as f64).clamp(0.0, 1.0);
                (PASS_BLEND * early) as f32
            })
            .collect();
        let (past, n_frames) = self.window_clamp();
        fill_windows(
            windows.view_mut(),
            first,
            past,
            n_frames,
            |b, frame, mut row| {
                let (lo, hi, frac) = self.feature_position(frame);
                interpolate_into(row.view_mut(), pass, lo, hi, frac);
                if hi < previous.end {
                    interpolate_into(before.view_mut(), previous, lo, hi, frac);
                    let weight = weights[b];
                    ndarray::Zip::from(&mut row)
                        .and(&before)
                        .for_each(|o, &p| *o = (1.0 - weight) * *o + weight * p);
                }
            },
        );
        windows
    }

    /// GdpNet for every frame `pass` is the one due for (all the rest, for the stream's last
    /// pass), then the rig solve; `previous` is the pass before, blended in where it applies.
    fn animate_from(
        &mut self,
        pass: &EncoderPass,
        previous: Option<&EncoderPass>,
    ) -> Result<Vec<StreamFrame>> {
        // The stream's last pass and those after a pass without its whole context are not blended.
        let previous = previous.filter(|p| {
            !pass.last
                && p.end + self.config.hop_frames == pass.end
                && p.end >= self.config.window_frames()
        });
        let mut ready = self.next_frame;
        match self.total_frames() {
            Some((_, n_frames)) if pass.last => ready = n_frames,
            _ => {
                let future = self.net.config().future_frames();
                while self
                    .config
                    .pass_end(last_feature_read(ready, future, self.fps()))
                    <= pass.end
                {
                    ready += 1;
                }
            }
        }
        let mut out = Vec::new();
        while self.next_frame < ready {
            let first = self.next_frame;
            let (displacements, count) = match previous {
                Some(previous) => {
                    let count = (ready - first).min(self.net.bit_stable_batch_frames());
                    let windows = self.blended_windows(pass, previous, first, count);
                    (
                        self.net.forward_windows(windows.view(), &self.style)?,
                        count,
                    )
                }
                None => {
                    let count = (ready - first).min(crate::model::DEFAULT_BATCH_FRAMES);
                    let rows = self.window_rows(pass, first, count);
                    let d = self
                        .net
                        .forward_window_rows(rows.view(), count, &self.style)?;
                    (d, count)
                }
            };
            for (k, d) in displacements.outer_iter().enumerate() {
                let vertices = self.template.displaced(d);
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
                let mut weights = weights;
                let motion = self.motion.as_mut().map(|m| {
                    let frame = m.frame(index);
                    let values = curves(&frame);
                    for (w, c) in weights.iter_mut().zip(&m.weight_curves) {
                        if let Some(c) = c {
                            *w = values[*c].1;
                        }
                    }
                    frame
                });
                out.push(StreamFrame {
                    index,
                    time_secs: index as f64 / self.fps(),
                    vertices,
                    weights,
                    motion,
                });
            }
            self.next_frame += count;
        }
        Ok(out)
    }
}

/// `out` = `pass`'s rows `lo` and `hi` mixed `frac` of the way (linear, as `SpeechFeatures::resample`).
fn interpolate_into(
    out: ndarray::ArrayViewMut1<f32>,
    pass: &EncoderPass,
    lo: usize,
    hi: usize,
    frac: f32,
) {
    let (a, b) = (pass.row(lo), pass.row(hi));
    ndarray::Zip::from(out)
        .and(&a)
        .and(&b)
        .for_each(|o, &a, &b| *o = a * (1.0 - frac) + b * frac);
}
