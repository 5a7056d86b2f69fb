//! Rig weights sent live over the VMC protocol (OSC over UDP), which VTuber tools receive
//! (VSeeFace, VMagicMirror, Warudo, VNyan, EVMC4U in Unity): a "perfect sync" avatar has a
//! blendshape clip per ARKit name, and the weights drive them as a face tracker's would.
//!
//! Each frame is one OSC bundle, so that a receiver applies its weights together: `/VMC/Ext/OK 1`
//! (a model is loaded), `/VMC/Ext/T` (seconds of speech), `/VMC/Ext/Blend/Val name value` per
//! weight, then `/VMC/Ext/Blend/Apply`; with the motion layer, also its eye and brow shapes the rig
//! lacks (eyeLook…) and `/VMC/Ext/Bone/Pos` for the `Head`, `LeftEye` and `RightEye` bones
//! (position 0, the rotation as a quaternion in Unity's left-handed frame, which VMC uses: ours
//! mirrored in z, so x and y of the quaternion change sign). UDP from an unbound local port, to
//! the receiver's (39539 by VMC's convention).

use std::net::SocketAddr;

use super::osc::{encode_bundle, OscArg, OscMessage, IMMEDIATELY};
use super::udp_target::UdpTarget;
use crate::error::Result;
use crate::motion::MotionFrame;
use crate::rig::arkit::pascal_case;

/// The port VMC receivers listen on unless set otherwise.
pub const DEFAULT_PORT: u16 = 39539;

/// How the blendshapes are named in the messages: receivers match them to the avatar's clips,
/// some ignoring case (EVMC4U) and some not.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum VmcNames {
    /// ARKit's own spelling: `jawOpen`.
    #[default]
    Arkit,
    /// Capitalised, as many perfect-sync VRM clips are named: `JawOpen`.
    Pascal,
}

/// The bundle for one frame: `names[k]` takes `weights[k]` (extra weights or names are left out);
/// with `motion`, the bones and the shapes it drives that `names` lacks (named in `spelling`).
pub fn frame_bundle(
    names: &[String],
    time_secs: f64,
    weights: &[f32],
    motion: Option<(&MotionFrame, VmcNames)>,
) -> Vec<u8> {
    let mut messages = Vec::with_capacity(names.len() + 3);
    messages.push(OscMessage::new("/VMC/Ext/OK", vec![OscArg::Int(1)]));
    messages.push(OscMessage::new(
        "/VMC/Ext/T",
        vec![OscArg::Float(time_secs as f32)],
    ));
    messages.extend(names.iter().zip(weights).map(|(name, &w)| {
        OscMessage::new(
            "/VMC/Ext/Blend/Val",
            vec![OscArg::Str(name.clone()), OscArg::Float(w)],
        )
    }));
    if let Some((m, spelling)) = motion {
        for (name, v) in crate::motion::arkit::curves(m) {
            let name = spelling.write(name);
            if !names.contains(&name) {
                messages.push(OscMessage::new(
                    "/VMC/Ext/Blend/Val",
                    vec![OscArg::Str(name), OscArg::Float(v)],
                ));
            }
        }
        let head = glam::Quat::from_mat3(&crate::motion::apply::head_rotation(m));
        let eyes = glam::Quat::from_euler(glam::EulerRot::YXZ, m.gaze[0], m.gaze[1], 0.0);
        for (bone, q) in [("Head", head), ("LeftEye", eyes), ("RightEye", eyes)] {
            let mut args = vec![OscArg::Str(bone.into())];
            args.extend([0.0, 0.0, 0.0, -q.x, -q.y, q.z, q.w].map(OscArg::Float));
            messages.push(OscMessage::new("/VMC/Ext/Bone/Pos", args));
        }
    }
    messages.push(OscMessage::new("/VMC/Ext/Blend/Apply", vec![]));
    encode_bundle(IMMEDIATELY, &messages)
}

impl VmcNames {
    /// `arkit_name` in this spelling.
    pub fn write(self, arkit_name: &str) -> String {
        match self {
            VmcNames::Arkit => arkit_name.to_string(),
            VmcNames::Pascal => pascal_case(arkit_name),
        }
    }
}

/// Sends frames to one VMC receiver.
#[derive(Debug)]
pub struct VmcSender {
    target: UdpTarget,
    names: Vec<String>,
    spelling: VmcNames,
}

impl VmcSender {
    /// A sender to `target` (`host:port`, or `host` for [`DEFAULT_PORT`]) for weights named
    /// `arkit_names` (ARKit's spelling), written as `spelling` says.
    pub fn new(target: &str, arkit_names: &[String], spelling: VmcNames) -> Result<Self> {
        let target = UdpTarget::new("VMC receiver", target, DEFAULT_PORT)?;
        let names = arkit_names.iter().map(|n| spelling.write(n)).collect();
        Ok(Self {
            target,
            names,
            spelling,
        })
    }

    /// Where the frames go.
    pub fn target(&self) -> SocketAddr {
        self.target.addr()
    }

    /// The blendshape names as sent.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Sends one frame (a datagram; nothing waits for the receiver, which may not be listening).
    pub fn send(
        &self,
        time_secs: f64,
        weights: &[f32],
        motion: Option<&MotionFrame>,
    ) -> Result<()> {
        self.target.send(&frame_bundle(
            &self.names,
            time_secs,
            weights,
            motion.map(|m| (m, self.spelling)),
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_sent_in_the_spelling_asked_for() {
        let names = vec!["jawOpen".to_string()];
        let s = VmcSender::new("127.0.0.1", &names, VmcNames::Arkit).unwrap();
        assert_eq!(s.target(), "127.0.0.1:39539".parse().unwrap());
        assert_eq!(s.names(), ["jawOpen"]);
        let s = VmcSender::new("127.0.0.1:40000", &names, VmcNames::Pascal).unwrap();
        assert_eq!(s.names(), ["JawOpen"]);
    }
}
