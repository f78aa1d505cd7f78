//! Plant and controller as separate processes over iceoryx2 shared memory (SPEC §7).
//!
//! Per deployment instance `I` there are four services: `stewart/I/state` (publish-subscribe of
//! [`crate::messages::StateMsg`], plant → controller), `stewart/I/command`
//! ([`crate::messages::CommandMsg`], controller → plant), and the event services
//! `stewart/I/state_event` / `stewart/I/command_event` that wake the peer after each message
//! (event id 1) or tell it the run finished (id 2).

pub mod deadline;
pub mod errors;
pub mod signals;
pub mod stats;
pub mod transport;

pub use errors::IpcError;
pub use transport::{Link, ServiceNames, WaitMode};
