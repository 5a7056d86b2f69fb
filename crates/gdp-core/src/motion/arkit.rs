//! The layer's frames as ARKit curves and as Live Link Face's head and eye angles.
//!
//! Gaze: looking to the face's left turns the left eye out and the right eye in; a curve is 1 at
//! 30° (ARKit's eyeLook curves are not calibrated in degrees; 30° is about the range an iPhone
//! reports as 1). Head and eye angles are written in radians (Epic does not document the unit of
//! Live Link Face's HeadYaw…RightEyeRoll; ARKit's transforms are in radians).

use super::MotionFrame;

/// Degrees at which an eyeLook curve reaches 1.
const EYE_LOOK_FULL_DEG: f32 = 30.0;

/// The ARKit curves the layer drives, by name, for one frame.
pub fn curves(f: &MotionFrame) -> [(&'static str, f32); 13] {
    let look = |angle: f32| (angle.to_degrees() / EYE_LOOK_FULL_DEG).clamp(0.0, 1.0);
    let [yaw, pitch] = f.gaze;
    [
        ("eyeBlinkLeft", f.blink[0]),
        ("eyeBlinkRight", f.blink[1]),
        ("eyeLookOutLeft", look(yaw)),
        ("eyeLookInLeft", look(-yaw)),
        ("eyeLookInRight", look(yaw)),
        ("eyeLookOutRight", look(-yaw)),
        ("eyeLookDownLeft", look(pitch)),
        ("eyeLookDownRight", look(pitch)),
        ("eyeLookUpLeft", look(-pitch)),
        ("eyeLookUpRight", look(-pitch)),
        ("browInnerUp", f.brow),
        ("browOuterUpLeft", 0.6 * f.brow),
        ("browOuterUpRight", 0.6 * f.brow),
    ]
}

/// Live Link Face's nine head and eye columns, in its order: HeadYaw, HeadPitch, HeadRoll, then
/// yaw, pitch and roll of the left and the right eye (radians).
pub fn head_and_eye_angles(f: &MotionFrame) -> [f32; 9] {
    let [hy, hp, hr] = f.head;
    let [ey, ep] = f.gaze;
    [hy, hp, hr, ey, ep, 0.0, ey, ep, 0.0]
}

/// `solved`'s columns for the shapes the layer drives (by ARKit name, in any spelling) set to the
/// layer's values, a frame per row: the layer owns the eyes and brows, the network the mouth.
pub fn override_solved(solved: &mut crate::rig::SolvedWeights, motion: &[MotionFrame]) {
    for (k, name) in solved.names.iter().enumerate() {
        let Some(name) = crate::rig::arkit::arkit_name(name) else {
            continue;
        };
        let Some(c) = curves(&MotionFrame::default())
            .iter()
            .position(|(n, _)| *n == name)
        else {
            continue;
        };
        for (t, m) in motion.iter().enumerate().take(solved.weights.nrows()) {
            solved.weights[[t, k]] = curves(m)[c].1;
        }
    }
}
