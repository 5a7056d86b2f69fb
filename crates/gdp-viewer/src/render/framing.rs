//! What the camera and the renderer take from an animation: the framing bounds and one frame's points.

use gdp_core::Animation;

/// Bounds of the first frame (the face near rest): the camera frames it once and does not move
/// during the clip.
pub fn bounds(animation: &Animation) -> (glam::Vec3, glam::Vec3) {
    let mut lo = glam::Vec3::splat(f32::INFINITY);
    let mut hi = glam::Vec3::splat(f32::NEG_INFINITY);
    for v in animation
        .frames
        .index_axis(ndarray::Axis(0), 0)
        .outer_iter()
    {
        let p = glam::Vec3::new(v[0], v[1], v[2]);
        lo = lo.min(p);
        hi = hi.max(p);
    }
    (lo, hi)
}

/// Positions of frame `t` as `[N]` points.
pub fn frame_points(animation: &Animation, t: usize) -> Vec<[f32; 3]> {
    animation
        .frames
        .index_axis(ndarray::Axis(0), t)
        .outer_iter()
        .map(|v| [v[0], v[1], v[2]])
        .collect()
}
