//! Rig weights sent live to Unreal Engine's Live Link, as Epic's Live Link Face app sends an
//! iPhone's ARKit tracking (UDP, port 11111 by default): in Unreal, a "Live Link Face" source, and
//! the subject drives a MetaHuman or any face with ARKit curves.
//!
//! One datagram per frame. Epic does not publish the format; this is how we read Unreal's
//! `AppleARKitFaceSupport` receiver and the packets the app sends, every number in network byte
//! order: a version byte (6); the device ID and the subject name, each an int32 length and that
//! many UTF-8 bytes; the frame time (int32 frame number, float32 sub-frame); the frame rate
//! (int32 numerator, int32 denominator); a count byte (61) and as many float32 values, the 52
//! ARKit blendshapes in [`ARKIT_NAMES`] order then the head's and both eyes' yaw, pitch and roll
//! (the motion layer's, in radians; 0 without it).

use std::hash::{BuildHasher, Hasher};
use std::net::SocketAddr;

use super::udp_target::UdpTarget;
use crate::error::Result;
use crate::motion::MotionFrame;
use crate::rig::arkit::{arkit_name, ARKIT_NAMES};

/// The port Unreal's Live Link Face source listens on unless set otherwise.
pub const DEFAULT_PORT: u16 = 11111;

const VERSION: u8 = 6;
/// The 52 blendshapes and 9 head and eye rotations.
pub const CURVES: usize = 61;

/// One frame's datagram. `frame` is its number at `fps` frames per second.
pub fn frame_packet(
    device_id: &str,
    subject: &str,
    frame: i32,
    fps: i32,
    curves: &[f32; CURVES],
) -> Vec<u8> {
    let mut out = Vec::with_capacity(1 + 8 + device_id.len() + subject.len() + 17 + 4 * CURVES);
    out.push(VERSION);
    for s in [device_id, subject] {
        // A length past i32::MAX is no name a command line gives.
        out.extend_from_slice(&(s.len() as i32).to_be_bytes());
        out.extend_from_slice(s.as_bytes());
    }
    out.extend_from_slice(&frame.to_be_bytes());
    out.extend_from_slice(&0f32.to_be_bytes());
    out.extend_from_slice(&fps.to_be_bytes());
    out.extend_from_slice(&1i32.to_be_bytes());
    out.push(CURVES as u8);
    for v in curves {
        out.extend_from_slice(&v.to_be_bytes());
    }
    out
}

/// A device ID as the app's: a random UUID (36 characters), new for each sender.
fn random_device_id() -> String {
    let mut bits = [0u64; 2];
    for b in &mut bits {
        let mut h = std::collections::hash_map::RandomState::new().build_hasher();
        h.write_u64(std::process::id().into());
        *b = h.finish();
    }
    let (hi, lo) = (bits[0], bits[1]);
    format!(
        "{:08X}-{:04X}-4{:03X}-{:04X}-{:012X}",
        hi >> 32,
        (hi >> 16) & 0xFFFF,
        hi & 0xFFF,
        0x8000 | (lo >> 48) & 0x3FFF,
        lo & 0xFFFF_FFFF_FFFF
    )
}

/// Sends frames to one Live Link receiver as one subject.
#[derive(Debug)]
pub struct LiveLinkSender {
    target: UdpTarget,
    device_id: String,
    subject: String,
    fps: i32,
    /// For each weight, the ARKit curve it drives (`None`: a shape ARKit lacks, not sent).
    columns: Vec<Option<usize>>,
}

impl LiveLinkSender {
    /// A sender to `target` (`host:port`, or `host` for [`DEFAULT_PORT`]) for weights named
    /// `names` (in any common ARKit spelling), at `fps`, as the Live Link subject `subject`.
    pub fn new(target: &str, subject: &str, names: &[String], fps: i32) -> Result<Self> {
        Ok(Self {
            target: UdpTarget::new("Live Link", target, DEFAULT_PORT)?,
            device_id: random_device_id(),
            subject: subject.to_string(),
            fps,
            columns: names
                .iter()
                .map(|n| arkit_name(n).and_then(|a| ARKIT_NAMES.iter().position(|x| *x == a)))
                .collect(),
        })
    }

    pub fn target(&self) -> SocketAddr {
        self.target.addr()
    }

    /// Sends frame number `frame` with `weights` (in the order of the names given) and, with the
    /// motion layer, its eye and brow curves and the head's and eyes' rotations.
    pub fn send(&self, frame: usize, weights: &[f32], motion: Option<&MotionFrame>) -> Result<()> {
        let mut curves = [0f32; CURVES];
        for (column, &w) in self.columns.iter().zip(weights) {
            if let Some(c) = column {
                curves[*c] = w;
            }
        }
        if let Some(m) = motion {
            for (name, v) in crate::motion::arkit::curves(m) {
                if let Some(c) = ARKIT_NAMES.iter().position(|n| *n == name) {
                    curves[c] = v;
                }
            }
            curves[ARKIT_NAMES.len()..]
                .copy_from_slice(&crate::motion::arkit::head_and_eye_angles(m));
        }
        // A stream of 2^31 frames is 414 days at 60 fps.
        let frame = i32::try_from(frame).unwrap_or(i32::MAX);
        self.target.send(&frame_packet(
            &self.device_id,
            &self.subject,
            frame,
            self.fps,
            &curves,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_packet_is_laid_out_field_by_field() {
        let mut curves = [0f32; CURVES];
        curves[17] = 0.5; // jawOpen
        let p = frame_packet("AB", "Face", 7, 60, &curves);
        let mut want = vec![
            6u8, 0, 0, 0, 2, b'A', b'B', 0, 0, 0, 4, b'F', b'a', b'c', b'e',
        ];
        want.extend_from_slice(&[0, 0, 0, 7, 0, 0, 0, 0, 0, 0, 0, 60, 0, 0, 0, 1, 61]);
        for k in 0..CURVES {
            want.extend_from_slice(&(if k == 17 { 0.5f32 } else { 0.0 }).to_be_bytes());
        }
        assert_eq!(p, want);
    }

    #[test]
    fn rig_names_land_in_their_arkit_curves_and_others_are_left_out() {
        let names: Vec<String> = ["JawOpen", "mouth_close", "notAShape"]
            .map(String::from)
            .into();
        let s = LiveLinkSender::new("127.0.0.1", "GDPnet", &names, 60).unwrap();
        assert_eq!(s.columns, vec![Some(17), Some(18), None]);
        assert_eq!(s.columns.iter().flatten().count(), 2);
        assert_eq!(s.target(), "127.0.0.1:11111".parse().unwrap());
        let id = &s.device_id;
        assert_eq!(id.len(), 36, "{id}");
        assert_eq!(id.matches('-').count(), 4, "{id}");
    }
}
