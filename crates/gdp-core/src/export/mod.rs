//! Files for other tools: glTF with morph targets and a weights animation (of our rig, of a
//! template's principal components, or added to a user's character), Live Link Face CSV and JSON
//! curves. The live senders are [`crate::live`].

pub mod arkit_curves;
pub mod glb_builder;
pub mod motion_glb;
pub mod pca;
pub mod retarget;
pub mod rig_glb;

pub use arkit_curves::ArkitCurves;
pub use pca::principal_component_rig;
pub use retarget::RetargetPlan;
pub use rig_glb::write_rig_glb;
