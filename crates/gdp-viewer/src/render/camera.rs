//! `OrbitCamera`: yaw/pitch/distance around a target; drag to orbit, scroll to zoom.

use glam::{Mat4, Vec3};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    pub target: Vec3,
    pub distance_mm: f32,
    pub yaw_rad: f32,
    pub pitch_rad: f32,
    pub fov_y_rad: f32,
    home: (Vec3, f32),
}

impl OrbitCamera {
    /// Frames a mesh with the given bounds, looking at its front (+z).
    pub fn framing(min: Vec3, max: Vec3) -> Self {
        let target = (min + max) * 0.5;
        let fov_y_rad = 30f32.to_radians();
        let radius = (max - min).length() * 0.5;
        let distance_mm = radius / (fov_y_rad * 0.5).tan() * 0.9;
        Self {
            target,
            distance_mm,
            yaw_rad: 0.0,
            pitch_rad: 0.0,
            fov_y_rad,
            home: (target, distance_mm),
        }
    }

    pub fn reset(&mut self) {
        (self.target, self.distance_mm) = self.home;
        self.yaw_rad = 0.0;
        self.pitch_rad = 0.0;
    }

    /// Orbits by a drag of `dx`, `dy` pixels.
    pub fn drag(&mut self, dx: f32, dy: f32) {
        self.yaw_rad -= dx * 0.01;
        self.pitch_rad = (self.pitch_rad + dy * 0.01).clamp(-1.4, 1.4);
    }

    /// Zooms by scroll `amount` (positive = closer).
    pub fn zoom(&mut self, amount: f32) {
        let home = self.home.1;
        self.distance_mm =
            (self.distance_mm * (-amount * 0.002).exp()).clamp(home * 0.2, home * 5.0);
    }

    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw_rad.sin_cos();
        let (sp, cp) = self.pitch_rad.sin_cos();
        self.target + self.distance_mm * Vec3::new(cp * sy, sp, cp * cy)
    }

    /// World → clip (wgpu depth range 0..1).
    pub fn view_proj(&self, aspect: f32) -> Mat4 {
        let view = glam::camera::rh::view::look_at_mat4(self.eye(), self.target, Vec3::Y);
        let near = self.distance_mm * 0.05;
        let proj = glam::camera::rh::proj::directx::perspective(
            self.fov_y_rad,
            aspect.max(1e-3),
            near,
            self.distance_mm * 10.0,
        );
        proj * view
    }
}
