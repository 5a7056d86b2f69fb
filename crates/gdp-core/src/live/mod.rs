//! Live outputs: a stream's frames sent as they come, rig weights over the VMC protocol (OSC over UDP)
//! to VTuber tools and as Live Link Face packets to Unreal Engine. Above [`crate::stream`], whose
//! frames they send; nothing below imports them.

pub mod live_link;
pub mod osc;
pub mod receivers;
pub mod udp_target;
pub mod vmc;

pub use receivers::{LiveReceiverSpec, LiveReceivers};
