//! Many runs toward one answer: calibration, sweeps of a field, the scale-effect (REV) study and the sim-to-real gap.

pub mod calibrate;
pub mod cluster;
pub mod gap;
pub mod rev;
pub mod sweep;
