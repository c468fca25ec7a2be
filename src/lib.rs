//! rockdem: a 2D bonded-particle discrete element model of rock, in the family of PFC2D.
//!
//! The physics core — particles, contacts, bonds, walls, the solver, specimen genesis, loading
//! tests, measurement and acoustic emission — does no file I/O and knows nothing of rendering or
//! a GUI. `output` and `plot` (files and pictures) and the CLI build on it.
//! See ARCHITECTURE.md for the map and the flow of data.

pub mod ae;
pub mod bonds;
pub mod calibrate;
pub mod contacts;
pub mod dfn;
pub mod gap;
pub mod gui;
pub mod job;
pub mod joints;
pub mod lab;
pub mod live;
pub mod loading;
pub mod measurement;
pub mod model;
pub mod particles;
pub mod pattern;
pub mod rev;
pub mod scene;
pub mod snapshot;
pub mod solver;
pub mod specimen;
pub mod sweep;
pub mod walls;

pub mod output;
pub mod palette;
pub mod plot;
pub mod render;
