//! The control panel: speaking style, noise injection, playback, view options and timings.

use eframe::egui;
use gdp_core::audio::Noise;

use crate::app::{colormap, ViewerApp};

/// Distance (mm) at the red end of the compare colour map.
pub const COMPARE_MAX_MM: f32 = 2.0;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoiseKind {
    None,
    Gaussian,
    Babble,
    Outliers,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseChoice {
    pub kind: NoiseKind,
    pub snr_db: f32,
    pub outliers_per_sec: f32,
}

impl Default for NoiseChoice {
    fn default() -> Self {
        Self { kind: NoiseKind::None, snr_db: 10.0, outliers_per_sec: 8.0 }
    }
}

impl NoiseChoice {
    pub fn to_noise(self) -> Noise {
        match self.kind {
            NoiseKind::None => Noise::None,
            NoiseKind::Gaussian => Noise::Gaussian { snr_db: self.snr_db },
            NoiseKind::Babble => Noise::Babble { snr_db: self.snr_db },
            NoiseKind::Outliers => Noise::Outliers { per_sec: self.outliers_per_sec },
        }
    }
}

pub fn controls_ui(app: &mut ViewerApp, ui: &mut egui::Ui) {
    ui.heading("GDPnet viewer");
    ui.separator();
    style_ui(app, ui);
    ui.separator();
    noise_ui(app, ui);
    ui.separator();
    playback_ui(app, ui);
    ui.separator();
    view_ui(app, ui);
    ui.separator();
    ui.label(egui::RichText::new(format!("frame {:.1} ms ({:.0} fps)", app.frame_ms, 1000.0 / app.frame_ms.max(0.1))).monospace());
    ui.label(egui::RichText::new(&app.last_inference).monospace());
    ui.label(egui::RichText::new(format!("GPU: {}", app.adapter)).small());
    ui.label(egui::RichText::new(&app.audio_note).small());
    if !app.status.is_empty() {
        ui.colored_label(egui::Color32::from_rgb(230, 180, 90), &app.status);
    }
}

fn style_ui(app: &mut ViewerApp, ui: &mut egui::Ui) {
    ui.strong("Speaking style");
    let names = app.pipeline.net.config().subject_names.clone();
    let dominant = app.style_weights.iter().enumerate().fold(0, |b, (i, &w)| if w > app.style_weights[b] { i } else { b });
    let mut pick = dominant;
    egui::ComboBox::from_id_salt("subject").selected_text(&names[dominant]).show_ui(ui, |ui| {
        for (i, n) in names.iter().enumerate() {
            ui.selectable_value(&mut pick, i, n);
        }
    });
    if pick != dominant {
        app.style_weights.iter_mut().enumerate().for_each(|(i, w)| *w = if i == pick { 1.0 } else { 0.0 });
        app.request_update();
    }
    egui::CollapsingHeader::new("blend subjects").show(ui, |ui| {
        let mut changed = None;
        for (i, n) in names.iter().enumerate() {
            let mut w = app.style_weights[i];
            if ui.add(egui::Slider::new(&mut w, 0.0..=1.0).text(n)).changed() {
                changed = Some((i, w));
            }
        }
        if let Some((i, w)) = changed {
            // Keep the blend convex: the other weights share the rest in proportion.
            let rest: f32 = app.style_weights.iter().enumerate().filter(|(j, _)| *j != i).map(|(_, v)| v).sum();
            let n = app.style_weights.len() as f32;
            for (j, v) in app.style_weights.iter_mut().enumerate() {
                *v = if j == i { w } else if rest > 1e-6 { *v / rest * (1.0 - w) } else { (1.0 - w) / (n - 1.0) };
            }
            app.request_update();
        }
    });
}

fn noise_ui(app: &mut ViewerApp, ui: &mut egui::Ui) {
    ui.strong("Noise injection");
    if !app.pipeline.supports_noise() {
        ui.label("(needs audio input, not precomputed features)");
        return;
    }
    let before = app.noise;
    ui.horizontal_wrapped(|ui| {
        ui.selectable_value(&mut app.noise.kind, NoiseKind::None, "none");
        ui.selectable_value(&mut app.noise.kind, NoiseKind::Gaussian, "gaussian");
        ui.add_enabled_ui(app.pipeline.has_babble(), |ui| ui.selectable_value(&mut app.noise.kind, NoiseKind::Babble, "babble"));
        ui.selectable_value(&mut app.noise.kind, NoiseKind::Outliers, "outliers");
    });
    match app.noise.kind {
        NoiseKind::Gaussian | NoiseKind::Babble => {
            ui.add(egui::Slider::new(&mut app.noise.snr_db, -5.0..=30.0).text("SNR dB"));
        }
        NoiseKind::Outliers => {
            ui.add(egui::Slider::new(&mut app.noise.outliers_per_sec, 0.0..=40.0).text("events / s"));
        }
        NoiseKind::None => {}
    }
    // One background run at a time: a drag queues at most one more with the latest value.
    if app.noise != before {
        app.request_update();
    }
    ui.checkbox(&mut app.compare, "compare: colour = distance to the clean animation");
    if app.compare {
        let (rect, _) = ui.allocate_exact_size(egui::vec2(ui.available_width(), 10.0), egui::Sense::hover());
        for k in 0..32 {
            let x0 = rect.left() + rect.width() * k as f32 / 32.0;
            let c = colormap(k as f32 / 31.0);
            let color = egui::Color32::from_rgb((c[0] * 255.0) as u8, (c[1] * 255.0) as u8, (c[2] * 255.0) as u8);
            ui.painter().rect_filled(egui::Rect::from_min_size(egui::pos2(x0, rect.top()), egui::vec2(rect.width() / 32.0 + 1.0, 10.0)), 0.0, color);
        }
        ui.label(format!("0 mm … ≥ {COMPARE_MAX_MM} mm"));
    }
}

fn playback_ui(app: &mut ViewerApp, ui: &mut egui::Ui) {
    ui.strong("Playback");
    ui.horizontal(|ui| {
        let label = if app.playback.playing { "Pause" } else { "Play" };
        if ui.button(label).clicked() {
            let playing = !app.playback.playing;
            app.playback.set_playing(playing);
        }
        ui.checkbox(&mut app.playback.looping, "loop");
    });
    let mut t = app.playback.position_secs() as f32;
    let duration = app.playback.duration_secs() as f32;
    if ui.add(egui::Slider::new(&mut t, 0.0..=duration).text("s")).changed() {
        app.playback.seek(t as f64);
    }
    let mut speed = app.playback.speed();
    if ui.add(egui::Slider::new(&mut speed, 0.25..=2.0).text("speed")).changed() {
        app.playback.set_speed(speed);
    }
}

fn view_ui(app: &mut ViewerApp, ui: &mut egui::Ui) {
    ui.strong("View");
    ui.horizontal(|ui| {
        ui.checkbox(&mut app.wireframe, "wireframe");
        if ui.button("reset camera").clicked() {
            app.camera.reset();
        }
    });
    ui.label(egui::RichText::new("drag: orbit · scroll: zoom · double-click / R: reset\nSpace: play · Left/Right: seek 1 s · W wireframe · C compare · L loop").small());
}
