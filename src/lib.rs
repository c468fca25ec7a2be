//! rockdem: a 2D bonded-particle discrete element model of rock, in the family of PFC2D.
//!
//! Layers, each depending only on those above it in this list (checked by `tests/layers.rs`):
//! - `dem`: the mechanics — particles, contact laws, bonds, joints, walls, the model and solver;
//! - `scene`: the RON schema every run is described by;
//! - `lab_test`: the virtual laboratory — specimen genesis (with its DFN), the tests, what is
//!   measured off them, acoustic emission, failure patterns, one job from a scene;
//! - `io`: files and pictures — output folders, plots, laboratory records, colours;
//! - `studies`: many runs — calibration, sweeps, the REV study, the sim-to-real gap;
//! - `app`: the renderer, the live solver thread and the GUI.
//!
//! The physics core (`dem`, `scene`, `lab_test`) does no file I/O and knows nothing of
//! rendering or a GUI. See ARCHITECTURE.md for the map and the flow of data.

pub mod app;
pub mod dem;
pub mod io;
pub mod lab_test;
pub mod scene;
pub mod studies;
