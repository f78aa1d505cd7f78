//! Plant and controller as separate processes over iceoryx2 shared memory (SPEC §7).
//!
//! Per deployment instance `I` there are four services: `stewart/I/state` (publish-subscribe of
//! [`stewart_sim::messages::StateMsg`], plant → controller), `stewart/I/command`
//! ([`stewart_sim::messages::CommandMsg`], controller → plant), and the event services
//! `stewart/I/state_event` / `stewart/I/command_event` that wake the peer after each message
//! (event id 1) or tell it the run finished (id 2).

/// Prints one status line to stderr in a single write, so that lines of processes sharing
/// a terminal do not interleave mid-line.
macro_rules! status {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let mut line = format!($($arg)*);
        line.push('\n');
        let _ = std::io::stderr().write_all(line.as_bytes());
    }};
}

pub mod controller;
pub mod deadline;
pub mod errors;
pub mod plant;
pub mod priority;
pub mod settings;
/// The signal policy, shared with the in-process commands (see [`stewart_sim::signals`]).
pub use stewart_sim::signals;
pub mod stats;
pub mod supervisor;
pub mod transport;
pub mod wire;

pub use controller::{ControllerReport, run_controller};
pub use errors::IpcError;
pub use plant::{PlantReport, run_plant};
pub use settings::{Overrides, Settings};
pub use supervisor::{DeployPlan, DeployReport, deploy};
pub use transport::{Link, ServiceNames, WaitMode};

#[cfg(test)]
mod tests {
    use crate::wire::Wire;
    use core::mem::{align_of, offset_of, size_of};
    use iceoryx2::prelude::ZeroCopySend;
    use stewart_sim::messages::{CommandMsg, StateMsg};
    #[test]
    fn wire_payloads_have_the_layout_of_the_messages() {
        assert_eq!(size_of::<Wire<StateMsg>>(), size_of::<StateMsg>());
        assert_eq!(size_of::<Wire<CommandMsg>>(), size_of::<CommandMsg>());
        assert_eq!(align_of::<Wire<CommandMsg>>(), align_of::<CommandMsg>());
    }

    /// The byte layout documented in the README for peers written in other languages.
    #[test]
    fn payload_layouts_are_the_documented_ones() {
        assert_eq!((size_of::<StateMsg>(), align_of::<StateMsg>()), (168, 8));
        assert_eq!(offset_of!(StateMsg, seq), 0);
        assert_eq!(offset_of!(StateMsg, config_hash), 8);
        assert_eq!(offset_of!(StateMsg, t), 16);
        assert_eq!(offset_of!(StateMsg, q), 24);
        assert_eq!(offset_of!(StateMsg, qd), 72);
        assert_eq!(offset_of!(StateMsg, legs), 120);
        assert_eq!(
            (size_of::<CommandMsg>(), align_of::<CommandMsg>()),
            (360, 8)
        );
        assert_eq!(offset_of!(CommandMsg, seq), 0);
        assert_eq!(offset_of!(CommandMsg, config_hash), 8);
        assert_eq!(offset_of!(CommandMsg, t), 16);
        assert_eq!(offset_of!(CommandMsg, tau), 24);
        assert_eq!(offset_of!(CommandMsg, tau_cmd), 72);
        // The diagnostics block: σ at 120, α at 168, Γ at 216 for the sliding mode controller.
        assert_eq!(offset_of!(CommandMsg, diagnostics), 120);
        // The controller's estimate (NaN without one).
        assert_eq!(offset_of!(CommandMsg, qhat), 264);
        assert_eq!(offset_of!(CommandMsg, qdhat), 312);
    }

    #[test]
    fn payload_type_names_are_language_neutral() {
        // SAFETY: type_name only returns the name given to the derive.
        unsafe {
            assert_eq!(Wire::<StateMsg>::type_name(), "stewart::StateMsg");
            assert_eq!(Wire::<CommandMsg>::type_name(), "stewart::CommandMsg");
        }
    }

    #[test]
    fn instance_names_are_checked_and_end_up_in_every_service() {
        let n = super::ServiceNames::new("rig-2_b").unwrap();
        for s in [&n.state, &n.state_event, &n.command, &n.command_event] {
            assert!(s.starts_with("stewart/rig-2_b/"), "{s}");
        }
        assert_ne!(n.state, super::ServiceNames::new("rig-3").unwrap().state);
        for bad in ["", "a/b", "with space", &"x".repeat(65)] {
            assert!(matches!(
                super::ServiceNames::new(bad),
                Err(super::IpcError::BadInstance { .. })
            ));
        }
    }
}
