//! The control panel: speaking style, noise injection, playback, view options and timings. It edits
//! the `ViewState` and shows the `Readout`; it knows nothing of the app.

use eframe::egui;

use crate::render::colormap::{colormap, COMPARE_MAX_MM};
use crate::state::{NoiseKind, Readout, ViewState};

pub fn controls_ui(state: &mut ViewState, info: &Readout, ui: &mut egui::Ui) {
    ui.heading("GDPnet viewer");
    ui.separator();
    style_ui(state, info, ui);
    ui.separator();
    noise_ui(state, info, ui);
    ui.separator();
    motion_ui(state, ui);
    ui.separator();
    playback_ui(state, ui);
    ui.separator();
    view_ui(state, ui);
    ui.separator();
    ui.label(
        egui::RichText::new(format!(
            "frame {:.1} ms ({:.0} fps)",
            info.frame_ms,
            1000.0 / info.frame_ms.max(0.1)
        ))
        .monospace(),
    );
    ui.label(egui::RichText::new(info.last_inference).monospace());
    ui.label(egui::RichText::new(format!("GPU: {}", info.adapter)).small());
    ui.label(egui::RichText::new(info.audio_note).small());
    if !info.status.is_empty() {
        ui.colored_label(egui::Color32::from_rgb(230, 180, 90), info.status);
    }
}

fn style_ui(state: &mut ViewState, info: &Readout, ui: &mut egui::Ui) {
    ui.strong("Speaking style");
    let names = info.subject_names;
    let dominant = state
        .style_weights
        .iter()
        .enumerate()
        .fold(
            0,
            |b, (i, &w)| if w > state.style_weights[b] { i } else { b },
        );
    let mut pick = dominant;
    egui::ComboBox::from_id_salt("subject")
        .selected_text(&names[dominant])
        .show_ui(ui, |ui| {
            for (i, n) in names.iter().enumerate() {
                ui.selectable_value(&mut pick, i, n);
            }
        });
    if pick != dominant {
        state
            .style_weights
            .iter_mut()
            .enumerate()
            .for_each(|(i, w)| *w = if i == pick { 1.0 } else { 0.0 });
        state.needs_update = true;
    }
    egui::CollapsingHeader::new("blend subjects").show(ui, |ui| {
        let mut changed = None;
        for (i, n) in names.iter().enumerate() {
            let mut w = state.style_weights[i];
            if ui
                .add(egui::Slider::new(&mut w, 0.0..=1.0).text(n))
                .changed()
            {
                changed = Some((i, w));
            }
        }
        if let Some((i, w)) = changed {
            // Keep the blend convex: the other weights share the rest in proportion.
            let rest: f32 = state
                .style_weights
                .iter()
                .enumerate()
                .filter(|(j, _)| *j != i)
                .map(|(_, v)| v)
                .sum();
            let n = state.style_weights.len() as f32;
            for (j, v) in state.style_weights.iter_mut().enumerate() {
                *v = if j == i {
                    w
                } else if rest > 1e-6 {
                    *v / rest * (1.0 - w)
                } else {
                    (1.0 - w) / (n - 1.0)
                };
            }
            state.needs_update = true;
        }
    });
}

fn noise_ui(state: &mut ViewState, info: &Readout, ui: &mut egui::Ui) {
    ui.strong("Noise injection");
    if !info.supports_noise {
        ui.label("(needs audio input, not precomputed features)");
        return;
    }
    let before = state.noise;
    ui.horizontal_wrapped(|ui| {
        ui.selectable_value(&mut state.noise.kind, NoiseKind::None, "none");
        ui.selectable_value(&mut state.noise.kind, NoiseKind::Gaussian, "gaussian");
        ui.add_enabled_ui(info.has_babble, |ui| {
            ui.selectable_value(&mut state.noise.kind, NoiseKind::Babble, "babble")
        });
        ui.selectable_value(&mut state.noise.kind, NoiseKind::Outliers, "outliers");
    });
    match state.noise.kind {
        NoiseKind::Gaussian | NoiseKind::Babble => {
            ui.add(egui::Slider::new(&mut state.noise.snr_db, -5.0..=30.0).text("SNR dB"));
        }
        NoiseKind::Outliers => {
            ui.add(
                egui::Slider::new(&mut state.noise.outliers_per_sec, 0.0..=40.0).text("events / s"),
            );
        }
        NoiseKind::None => {}
    }
    // One background run at a time: a drag queues at most one more with the latest value.
    if state.noise != before {
        state.needs_update = true;
    }
    if let Some(name) = info.character {
        ui.label(format!(
            "showing {name}: compare colours are for the default face"
        ));
        state.compare = false;
        return;
    }
    ui.checkbox(
        &mut state.compare,
        "compare: colour = distance to the clean animation",
    );
    if state.compare {
        let (rect, _) =
            ui.allocate_exact_size(egui::vec2(ui.available_width(), 10.0), egui::Sense::hover());
        for k in 0..32 {
            let x0 = rect.left() + rect.width() * k as f32 / 32.0;
            let c = colormap(k as f32 / 31.0);
            let color = egui::Color32::from_rgb(
                (c[0] * 255.0) as u8,
                (c[1] * 255.0) as u8,
                (c[2] * 255.0) as u8,
            );
            ui.painter().rect_filled(
                egui::Rect::from_min_size(
                    egui::pos2(x0, rect.top()),
                    egui::vec2(rect.width() / 32.0 + 1.0, 10.0),
                ),
                0.0,
                color,
            );
        }
        ui.label(format!("0 mm … ≥ {COMPARE_MAX_MM} mm"));
    }
}

fn playback_ui(state: &mut ViewState, ui: &mut egui::Ui) {
    ui.strong("Playback");
    ui.horizontal(|ui| {
        let label = if state.playback.playing {
            "Pause"
        } else {
            "Play"
        };
        if ui.button(label).clicked() {
            let playing = !state.playback.playing;
            state.playback.set_playing(playing);
        }
        ui.checkbox(&mut state.playback.looping, "loop");
    });
    let mut t = state.playback.position_secs() as f32;
    let duration = state.playback.duration_secs() as f32;
    if ui
        .add(egui::Slider::new(&mut t, 0.0..=duration).text("s"))
        .changed()
    {
        state.playback.seek(t as f64);
    }
    let mut speed = state.playback.speed();
    if ui
        .add(egui::Slider::new(&mut speed, 0.25..=2.0).text("speed"))
        .changed()
    {
        state.playback.set_speed(speed);
    }
}

fn view_ui(state: &mut ViewState, ui: &mut egui::Ui) {
    ui.strong("View");
    ui.horizontal(|ui| {
        ui.checkbox(&mut state.wireframe, "wireframe");
        if ui.button("reset camera").clicked() {
            state.camera.reset();
        }
    });
    ui.label(egui::RichText::new("drag: orbit · scroll: zoom · double-click / R: reset\nSpace: play · Left/Right: seek 1 s · W wireframe · C compare · L loop").small());
}

/// The motion layer: on or off, how much, and the seed of its blinks and glances.
fn motion_ui(state: &mut ViewState, ui: &mut egui::Ui) {
    ui.strong("A face that lives");
    let before = state.motion;
    ui.checkbox(&mut state.motion.enabled, "blinks, gaze, brows, head");
    ui.add_enabled_ui(state.motion.enabled, |ui| {
        ui.add(egui::Slider::new(&mut state.motion.amount, 0.0..=2.0).text("amount"));
        ui.horizontal(|ui| {
            ui.label("seed");
            ui.add(egui::DragValue::new(&mut state.motion.seed).range(0..=9999));
        });
    });
    if state.motion != before {
        state.needs_update = true;
    }
}
