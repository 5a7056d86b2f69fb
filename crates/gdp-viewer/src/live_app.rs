//! `LiveApp`: the window for `--mic` and `--stream`: the newest streamed frame of the face (with its
//! eyes and teeth, or the `--character`), and a panel with the source, the look-ahead and the rate
//! at which frames arrive.

use std::sync::Arc;
use std::time::Instant;

use eframe::egui;
use gdp_core::Template;

use crate::character_view::CharacterView;
use crate::live::Live;
use crate::playback::AudioOut;
use crate::render::{FaceGeometry, MeshRenderer, OrbitCamera, Uniforms};

pub struct LiveApp {
    live: Live,
    scene: Option<CharacterView>,
    template: Template,
    geometry: FaceGeometry,
    camera: OrbitCamera,
    adapter: String,
    gamma_in_shader: bool,
    started: Instant,
    /// A file's audio, started once the look-ahead has passed.
    delayed_audio: Option<AudioOut>,
    audio_note: String,
}

impl LiveApp {
    pub fn new(
        cc: &eframe::CreationContext<'_>,
        live: Live,
        scene: Option<CharacterView>,
        template: Template,
        audio: Option<gdp_core::AudioClip>,
    ) -> anyhow::Result<Self> {
        let rs = cc
            .wgpu_render_state
            .as_ref()
            .ok_or_else(|| anyhow::anyhow!("eframe started without wgpu"))?;
        let (geometry, (lo, hi)) = match &scene {
            Some(c) => (c.geometry(), c.bounds()),
            None => {
                let points = template.vertices.iter().map(|p| glam::Vec3::from(*p));
                let lo = points
                    .clone()
                    .fold(glam::Vec3::splat(f32::INFINITY), glam::Vec3::min);
                let hi = points.fold(glam::Vec3::splat(f32::NEG_INFINITY), glam::Vec3::max);
                (
                    FaceGeometry::new(&template.triangles, template.num_vertices()),
                    (lo, hi),
                )
            }
        };
        rs.renderer
            .write()
            .callback_resources
            .insert(MeshRenderer::new(&rs.device, rs.target_format, &geometry));
        let (delayed_audio, audio_note) = match audio.as_ref().map(AudioOut::open) {
            Some(Ok(a)) => (
                Some(a),
                format!(
                    "audio: delayed by the look-ahead ({:.0} ms)",
                    live.lookahead_ms
                ),
            ),
            Some(Err(e)) => {
                eprintln!("no audio output ({e}); playing silently");
                (None, "audio: no output device, silent".into())
            }
            None => (None, "audio: the microphone (not played back)".into()),
        };
        Ok(Self {
            live,
            scene,
            template,
            geometry,
            camera: OrbitCamera::framing(lo, hi),
            adapter: crate::gpu::describe(&rs.adapter.get_info()),
            gamma_in_shader: !rs.target_format.is_srgb(),
            started: Instant::now(),
            delayed_audio,
            audio_note,
        })
    }

    fn panel_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("GDPnet live");
        ui.label(&self.live.note);
        ui.label(format!("look-ahead {:.0} ms", self.live.lookahead_ms));
        for receiver in &self.live.sending_to {
            ui.label(format!("sending to the {receiver}"));
        }
        if let Some(f) = &self.live.latest {
            ui.label(format!(
                "frame {} at {:.2} s of speech",
                f.index, f.time_secs
            ));
            if let Some(fps) = self.live.arrival_fps() {
                ui.label(format!("{fps:.1} frames/s arriving"));
            }
        } else {
            ui.label("waiting for the first frame…");
        }
        if let Some(e) = &self.live.error {
            ui.colored_label(egui::Color32::LIGHT_RED, format!("error: {e}"));
        }
        ui.separator();
        ui.label(egui::RichText::new(&self.audio_note).small());
        ui.label(egui::RichText::new(format!("GPU: {}", self.adapter)).small());
        ui.label(egui::RichText::new("drag: orbit · scroll: zoom · double-click: reset").small());
    }

    fn view_ui(&mut self, ui: &mut egui::Ui) {
        let (rect, response) =
            ui.allocate_exact_size(ui.available_size(), egui::Sense::click_and_drag());
        if response.dragged() {
            let d = response.drag_delta();
            self.camera.drag(d.x, d.y);
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                self.camera.zoom(scroll);
            }
        }
        if response.double_clicked() {
            self.camera.reset();
        }
        let (face, weights, motion): (&[[f32; 3]], &[f32], _) = match &self.live.latest {
            Some(f) => (&f.vertices, &f.weights, f.motion.as_ref()),
            None => (&self.template.vertices, &[], None),
        };
        let geometry_vertices = match &self.scene {
            Some(c) => self
                .geometry
                .vertices(&c.compose(face, weights, motion), Some(&c.colors)),
            None => self.geometry.vertices(face, None),
        };
        let uniforms = Uniforms::new(
            &self.camera,
            rect.width() / rect.height().max(1.0),
            self.gamma_in_shader,
        );
        ui.painter().add(egui_wgpu::Callback::new_paint_callback(
            rect,
            crate::app::FaceCallback {
                vertices: Arc::new(geometry_vertices),
                uniforms,
                wireframe: false,
            },
        ));
    }
}

impl eframe::App for LiveApp {
    fn clear_color(&self, _visuals: &egui::Visuals) -> [f32; 4] {
        crate::render::VIEW_BACKGROUND.to_normalized_gamma_f32()
    }

    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.live.poll();
        if let Some(audio) = &self.delayed_audio {
            if self.started.elapsed().as_secs_f64() * 1e3 >= self.live.lookahead_ms
                && audio.is_paused()
            {
                audio.play();
            }
        }
        egui::Panel::left("live")
            .resizable(false)
            .exact_size(300.0)
            .show(ui, |ui| self.panel_ui(ui));
        egui::CentralPanel::default()
            .frame(egui::Frame::NONE)
            .show(ui, |ui| self.view_ui(ui));
        ui.ctx().request_repaint();
    }
}
