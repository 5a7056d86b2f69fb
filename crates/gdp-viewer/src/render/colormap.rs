//! The compare view's colour map: per-vertex distance between two animations as colour.

/// Distance (mm) at the red end of the compare colour map.
pub const COMPARE_MAX_MM: f32 = 2.0;

/// Blue → green → yellow → red for x in [0, 1].
pub fn colormap(x: f32) -> [f32; 3] {
    let x = x.clamp(0.0, 1.0);
    let stops = [
        [0.18, 0.30, 0.75],
        [0.20, 0.70, 0.45],
        [0.95, 0.85, 0.25],
        [0.85, 0.15, 0.10],
    ];
    let pos = x * 3.0;
    let i = (pos.floor() as usize).min(2);
    let f = pos - i as f32;
    let (a, b) = (stops[i], stops[i + 1]);
    [
        a[0] + (b[0] - a[0]) * f,
        a[1] + (b[1] - a[1]) * f,
        a[2] + (b[2] - a[2]) * f,
    ]
}
