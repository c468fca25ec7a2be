//! Studies beyond one machine. A study (sweep, REV, gap diagnosis, gap self-test) is a set of
//! independent units of work in stages; `units` makes them explicit and durable in
//! `DIR/units.json`, so that one process can run exactly one unit by index
//! (`rockdem unit DIR --index I`), and `slurm` runs a stage's units as a Slurm job array.
//!
//! Results do not depend on where a unit ran: each unit's scene, seed included, is fixed by the
//! study when it is listed, never by a node or the task order.

pub mod error;
mod queue;
pub mod slurm;
pub mod units;

pub use error::{ClusterError, FailedUnit, Submitted};
pub use slurm::{Dispatch, Event, Slurm};
pub use units::{Unit, Units, Work, UNITS_FILE};
