//! `ViewerApp`: the window — the talking face in a wgpu paint callback beside the control panel.
//! Style and noise changes re-run the front-end and the network on a worker thread; the new
//! animation is swapped in when ready, so the UI never freezes.

use std::borrow::Cow;
use std::sync::mpsc::{channel, Receiver};
use std::sync::Arc;
use std::time::Instant;

use eframe::egui;
use gdp_core::audio::Noise;
use gdp_core::{Animation, Style};

use crate::character_view::CharacterView;
use crate::panel;
use crate::pipeline::with_motion_in_vertices;
use crate::pipeline::{Animated, Pipeline};
use crate::playback::{AudioOut, Playback};
use crate::render::colormap::{colormap, COMPARE_MAX_MM};
use crate::render::framing::{bounds, frame_points};
use crate::render::{FaceGeometry, MeshRenderer, OrbitCamera, Uniforms};
use crate::state::{NoiseChoice, Readout, ViewState};
use gdp_core::motion::MotionConfig;

/// A background run: the animation for the chosen noise, and the clean one to compare with when the
/// style changed (a noise change alone keeps the clean animation already held).
struct Job {
    result: Receiver<anyhow::Result<(Animated, Option<Animation>)>>,
    started: Instant,
    style: Vec<f32>,
    noise: Noise,
}

pub struct ViewerApp {
    pub pipeline: Arc<Pipeline>,
    pub animation: Arc<Animation>,
    pub clean: Arc<Animation>,
    /// The style weights `clean` was computed with.
    clean_style: Vec<f32>,
    geometry: FaceGeometry,
    /// The scene drawn: `--character`, or the default face with its eyes and teeth; `None` for a
    /// template that is not the shipped face (then the animation's mesh alone).
    character: Option<CharacterView>,
    character_name: Option<String>,
    /// What the user controls (the panel and the keys edit it).
    pub state: ViewState,
    pub adapter: String,
    pub audio_note: String,
    pub status: String,
    pub last_inference: String,
    pub frame_ms: f32,
    job: Option<Job>,
    last_frame: Instant,
    /// `--measure-fps N`: frames still to show, and when counting began.
    measure: Option<(usize, usize, Option<Instant>)>,
    gamma_in_shader: bool,
}

impl ViewerApp {
    /// The window's state; playing from the start, or paused at `paused_at` seconds.
    pub fn new(
        cc: &eframe::CreationContext<'_>,
        pipeline: Pipeline,
        style: Style,
        first: Animated,
        motion: MotionConfig,
        paused_at: Option<f64>,
        mut character: Option<CharacterView>,
    ) -> anyhow::Result<Self> {
        let rs = cc
            .wgpu_render_state
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("eframe started without wgpu"))?;
        let (geometry, (lo, hi)) = match &mut character {
            Some(c) => {
                c.retarget(&first.animation, &first.motion)?;
                (c.geometry(), c.bounds())
            }
            None => (
                FaceGeometry::new(&first.animation.triangles, first.animation.num_vertices()),
                bounds(&first.animation),
            ),
        };
        rs.renderer
            .write()
            .callback_resources
            .insert(MeshRenderer::new(&rs.device, rs.target_format, &geometry));
        let info = rs.adapter.get_info();
        let (audio, audio_note) = match &pipeline.clip {
            Some(clip) => match AudioOut::open(clip) {
                Ok(a) => (Some(a), "audio: playing on the default output".to_string()),
                Err(e) => {
                    eprintln!("no audio output ({e}); playing silently");
                    (None, "audio: no output device, silent".to_string())
                }
            },
            None => (None, "audio: none (precomputed features)".to_string()),
        };
        let animation = Arc::new(match &character {
            Some(_) => first.animation,
            None => with_motion_in_vertices(&first.animation, &first.motion),
        });
        let last_inference = format!(
            "front-end {:.0} ms, network {:.0} ms",
            first.front_end_secs * 1e3,
            first.network_secs * 1e3
        );
        let mut playback = Playback::new(animation.duration_secs(), audio);
        match paused_at {
            Some(secs) => playback.seek(secs),
            None => playback.set_playing(true),
        }
        Ok(Self {
            pipeline: Arc::new(pipeline),
            clean: Arc::clone(&animation),
            clean_style: style.weights().to_vec(),
            animation,
            geometry,
            character_name: character
                .as_ref()
                .filter(|c| c.face_range().is_none())
                .and_then(|c| c.character.path.file_name())
                .map(|n| n.to_string_lossy().into_owned()),
            character,
            state: ViewState {
                style_weights: style.weights().to_vec(),
                noise: NoiseChoice::default(),
                motion,
                compare: false,
                wireframe: false,
                camera: OrbitCamera::framing(lo, hi),
                playback,
                needs_update: false,
            },
            adapter: crate::gpu::describe(&info),
            audio_note,
            status: String::new(),
            last_inference,
            frame_ms: 0.0,
            job: None,
            last_frame: Instant::now(),
            measure: None,
            gamma_in_shader: !rs.target_format.is_srgb(),
        })
    }

    /// With `Some(n)`: count `n` frames once playing, print `fps=…` and close the window.
    pub fn measuring_fps(mut self, frames: Option<usize>) -> Self {
        self.measure = frames.map(|n| (n.max(1), 0, None));
        self
    }

    /// Counts one shown frame; closes the window after the last.
    fn count_frame(&mut self, ctx: &egui::Context, now: Instant) {
        let Some((total, shown, started)) = &mut self.measure else {
            return;
        };
        // The first frames include start-up (shader compilation); count from the second.
        let Some(t0) = *started else {
            *started = Some(now);
            return;
        };
        *shown += 1;
        if *shown >= *total {
            let fps = *shown as f64 / now.duration_since(t0).as_secs_f64();
            println!("fps={fps:.1}");
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
            self.measure = None;
        }
    }

    fn start_job(&mut self) {
        let style = match Style::blend(self.state.style_weights.clone()) {
            Ok(s) => s,
            Err(e) => {
                self.status = e.to_string();
                return;
            }
        };
        let noise = self.state.noise.to_noise();
        let motion = self.state.motion;
        let need_clean = noise != Noise::None && self.state.style_weights != self.clean_style;
        let pipeline = Arc::clone(&self.pipeline);
        let (tx, rx) = channel();
        let job_style = self.state.style_weights.clone();
        std::thread::spawn(move || {
            let result = pipeline.animate(&style, noise, motion).and_then(|noisy| {
                let clean = if need_clean {
                    Some(pipeline.animate(&style, Noise::None, motion)?.animation)
                } else {
                    None
                };
                Ok((noisy, clean))
            });
            // The receiver is gone only when a newer job replaced this one or the window closed:
            // then nobody wants this result, and dropping it is right.
            tx.send(result).ok();
        });
        self.job = Some(Job {
            result: rx,
            started: Instant::now(),
            style: job_style,
            noise,
        });
        self.state.needs_update = false;
        self.status = "computing…".into();
    }

    fn poll_job(&mut self) {
        let Some(job) = &self.job else { return };
        let Ok(result) = job.result.try_recv() else {
            return;
        };
        let wall = job.started.elapsed().as_secs_f64();
        let (style, noise) = (job.style.clone(), job.noise);
        self.job = None;
        match result {
            Ok((animated, clean)) => {
                self.last_inference = format!(
                    "front-end {:.0} ms, network {:.0} ms ({:.0} ms total)",
                    animated.front_end_secs * 1e3,
                    animated.network_secs * 1e3,
                    wall * 1e3
                );
                if let Some(c) = &mut self.character {
                    if let Err(e) = c.retarget(&animated.animation, &animated.motion) {
                        self.status = format!("error: {e:#}");
                        return;
                    }
                }
                self.animation = Arc::new(match &self.character {
                    Some(_) => animated.animation,
                    None => with_motion_in_vertices(&animated.animation, &animated.motion),
                });
                if noise == Noise::None {
                    self.clean = Arc::clone(&self.animation);
                    self.clean_style = style;
                } else if let Some(clean) = clean {
                    self.clean = Arc::new(clean);
                    self.clean_style = style;
                }
                let position = self.state.playback.position_secs();
                if let (Some(audio), Some(clip)) = (&mut self.state.playback.audio, &animated.clip)
                {
                    audio.replace(clip, position);
                }
                self.status.clear();
            }
            Err(e) => self.status = format!("error: {e:#}"),
        }
    }

    /// Per-vertex colours: the clean-vs-noisy distance as a colour map (blue 0 → red ≥ 2 mm).
    fn compare_colors(&self, frame: usize) -> Option<Vec<[f32; 3]>> {
        if !self.state.compare {
            return None;
        }
        let a = self
            .animation
            .frames
            .index_axis(ndarray::Axis(0), frame.min(self.animation.num_frames() - 1));
        let b = self
            .clean
            .frames
            .index_axis(ndarray::Axis(0), frame.min(self.clean.num_frames() - 1));
        Some(
            a.outer_iter()
                .zip(b.outer_iter())
                .map(|(p, q)| {
                    let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2))
                        .sqrt();
                    colormap(d / COMPARE_MAX_MM)
                })
                .collect(),
        )
    }

    fn view_ui(&mut self, ui: &mut egui::Ui) {
        let (rect, response) =
            ui.allocate_exact_size(ui.available_size(), egui::Sense::click_and_drag());
        if response.dragged() {
            let d = response.drag_delta();
            self.state.camera.drag(d.x, d.y);
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.state.camera.zoom(scroll);
            }
        }
        if response.double_clicked() {
            self.state.camera.reset();
        }
        let t = self.state.playback.position_secs();
        let frame = ((t * self.animation.fps as f64) as usize).min(self.animation.num_frames() - 1);
        let (positions, colors) = match &self.character {
            Some(c) => (
                c.frame(frame, &self.animation),
                Some(c.colors_with(self.compare_colors(frame))),
            ),
            None => (
                frame_points(&self.animation, frame),
                self.compare_colors(frame).map(Cow::Owned),
            ),
        };
        let vertices = Arc::new(self.geometry.vertices(&positions, colors.as_deref()));
        let uniforms = Uniforms::new(
            &self.state.camera,
            rect.width() / rect.height().max(1.0),
            self.gamma_in_shader,
        );
        ui.painter().add(egui_wgpu::Callback::new_paint_callback(
            rect,
            FaceCallback {
                vertices,
                uniforms,
                wireframe: self.state.wireframe,
            },
        ));
    }

    fn keys_ui(&mut self, ctx: &egui::Context) {
        ctx.input(|i| {
            if i.key_pressed(egui::Key::Space) {
                let playing = !self.state.playback.playing;
                self.state.playback.set_playing(playing);
            }
            if i.key_pressed(egui::Key::R) {
                self.state.camera.reset();
            }
            if i.key_pressed(egui::Key::W) {
                self.state.wireframe = !self.state.wireframe;
            }
            if i.key_pressed(egui::Key::C) {
                self.state.compare = !self.state.compare;
            }
            if i.key_pressed(egui::Key::L) {
                self.state.playback.looping = !self.state.playback.looping;
            }
            let step = if i.key_pressed(egui::Key::ArrowRight) {
                1.0
            } else if i.key_pressed(egui::Key::ArrowLeft) {
                -1.0
            } else {
                0.0
            };
            if step != 0.0 {
                let t = self.state.playback.position_secs() + step;
                self.state.playback.seek(t);
            }
        });
    }
}

/// Hands one frame to the long-lived `MeshRenderer` held in egui-wgpu's callback resources.
pub struct FaceCallback {
    pub vertices: Arc<Vec<crate::render::geometry::Vertex>>,
    pub uniforms: Uniforms,
    pub wireframe: bool,
}

impl egui_wgpu::CallbackTrait for FaceCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        _screen: &egui_wgpu::ScreenDescriptor,
        _encoder: &mut wgpu::CommandEncoder,
        resources: &mut egui_wgpu::CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(r) = resources.get_mut::<MeshRenderer>() {
            r.update(device, queue, &self.vertices, &self.uniforms);
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(r) = resources.get::<MeshRenderer>() {
            r.draw(pass, self.wireframe);
        }
    }
}

impl eframe::App for ViewerApp {
    fn clear_color(&self, _visuals: &egui::Visuals) -> [f32; 4] {
        crate::render::VIEW_BACKGROUND.to_normalized_gamma_f32()
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let now = Instant::now();
        self.frame_ms = self.frame_ms * 0.9 + (now - self.last_frame).as_secs_f32() * 1e3 * 0.1;
        self.last_frame = now;
        let ctx = ui.ctx().clone();
        self.poll_job();
        if self.state.needs_update && self.job.is_none() {
            self.start_job();
        }
        self.keys_ui(&ctx);
        self.state.playback.tick(now);
        let info = Readout {
            subject_names: &self.pipeline.net.config().subject_names,
            supports_noise: self.pipeline.supports_noise(),
            has_babble: self.pipeline.has_babble(),
            character: self.character_name.as_deref(),
            frame_ms: self.frame_ms,
            last_inference: &self.last_inference,
            adapter: &self.adapter,
            audio_note: &self.audio_note,
            status: &self.status,
        };
        let state = &mut self.state;
        egui::Panel::left("controls")
            .resizable(false)
            .exact_size(300.0)
            .show(ui, |ui| panel::controls_ui(state, &info, ui));
        egui::CentralPanel::default()
            .frame(egui::Frame::NONE)
            .show(ui, |ui| self.view_ui(ui));
        let measuring = self.measure.is_some();
        self.count_frame(&ctx, now);
        if self.state.playback.playing || self.job.is_some() || measuring {
            ctx.request_repaint();
        }
    }
}
