//! gdp-viewer as a library: the renderer, the offscreen path and the app, so tests and other
//! programs can render GDPnet animations without a window.

pub mod app;
pub mod character_view;
pub mod gpu;
pub mod headless;
pub mod live;
pub mod live_app;
pub mod offscreen;
pub mod panel;
pub mod pipeline;
pub mod playback;
pub mod render;
pub mod scene_motion;
pub mod state;
