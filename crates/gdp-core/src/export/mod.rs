//! Files for other tools: glTF with morph targets and a weights animation (of our rig, of a
//! template's principal components, or added to a user's character), Live Link Face CSV and JSON curves;
//! and live, rig weights over the VMC protocol (OSC over UDP) to VTuber tools and as Live Link Face
//! packets to Unreal Engine.

pub mod arkit_curves;
pub mod glb_builder;
pub mod live_link;
pub mod live_receivers;
pub mod motion_glb;
pub mod osc;
pub mod pca;
pub mod retarget;
pub mod rig_glb;
pub mod udp_target;
pub mod vmc;

pub use arkit_curves::ArkitCurves;
pub use pca::principal_component_rig;
pub use retarget::RetargetPlan;
pub use rig_glb::write_rig_glb;
