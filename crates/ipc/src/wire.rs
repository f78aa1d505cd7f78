//! The payloads as they travel over iceoryx2: [`Wire`] wraps `stewart-sim`'s messages under
//! the language-neutral type names `stewart::StateMsg` and `stewart::CommandMsg`, so that the
//! closed loop itself knows nothing of iceoryx2.

use iceoryx2::prelude::ZeroCopySend;
use stewart_sim::messages::{CommandMsg, StateMsg};

/// A message in shared memory: the message itself, of the same layout.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(transparent)]
pub struct Wire<T>(pub T);

// SAFETY: `StateMsg` is `#[repr(C)]` of `u64` and `f64` fields and arrays only: no pointers,
// no padding (its layout is pinned by `payload_layouts_are_the_documented_ones`), so it is
// valid in any process that maps it; `Wire` is transparent over it.
unsafe impl ZeroCopySend for Wire<StateMsg> {
    unsafe fn type_name() -> &'static str {
        "stewart::StateMsg"
    }
}

// SAFETY: as for `StateMsg`: `CommandMsg` is `#[repr(C)]` of `u64`/`f64` fields and arrays.
unsafe impl ZeroCopySend for Wire<CommandMsg> {
    unsafe fn type_name() -> &'static str {
        "stewart::CommandMsg"
    }
}
