//! What a user looks at: the wgpu renderer, the live solver thread and the egui GUI.

#[cfg(feature = "gui")]
pub mod gui;
pub mod live;
pub mod render;
