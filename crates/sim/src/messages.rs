//! The messages exchanged between plant and controller, in process and over iceoryx2.
//!
//! These are the one definition of the payloads: `#[repr(C)]`, plain `f64`/`u64` fields in
//! host byte order, so a controller written in another iceoryx2 language can take part.
//! `stewart-ipc` sends them over iceoryx2 under the type names `stewart::StateMsg` and
//! `stewart::CommandMsg` (its `Wire` newtype, of the same layout); here they are the plain
//! structs of the in-process loop.
//!
//! Layout (alignment 8, no padding): StateMsg is 168 bytes — `seq` 0, `config_hash` 8, `t` 16,
//! `q` 24, `qd` 72, `legs` 120. CommandMsg is 360 bytes — `seq` 0, `config_hash` 8, `t` 16,
//! `tau` 24, `tau_cmd` 72, `diagnostics` 120 (18 f64), `qhat` 264, `qdhat` 312.

use stewart_smc::MAX_DIAGNOSTICS;

/// Plant → controller: the measured state at control step `seq`.
///
/// With the ideal sensor the true q, q̇ and leg lengths; with a non-ideal sensor only what
/// the sensor gives (SPEC §9): `leg_encoders` fills `legs` with the readings l̃ and sets q,
/// q̇ to NaN; `noisy_state` fills q, q̇ with the noisy values and sets `legs` to NaN.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[repr(C)]
pub struct StateMsg {
    /// Control step index k.
    pub seq: u64,
    /// Hash of the run's config; the controller refuses a state whose hash differs from its own.
    pub config_hash: u64,
    /// Time t_k, s.
    pub t: f64,
    /// Generalised coordinates q = [x, y, z, φ, θ, ψ].
    pub q: [f64; 6],
    /// Generalised velocities q̇.
    pub qd: [f64; 6],
    /// Leg lengths, m.
    pub legs: [f64; 6],
}

/// Controller → plant: the command for control step `seq`, with its diagnostics.
#[derive(Clone, Copy, Debug, PartialEq)]
#[repr(C)]
pub struct CommandMsg {
    /// Control step index k this command answers.
    pub seq: u64,
    /// Hash of the controller's config.
    pub config_hash: u64,
    /// Time t_k of the state it answers, s.
    pub t: f64,
    /// Leg forces to apply: the controller's output after its own clamping, N.
    pub tau: [f64; 6],
    /// Commanded leg forces Ĵ⁻ᵀQ before clamping, N (diagnostic).
    pub tau_cmd: [f64; 6],
    /// The controller's diagnostics, in the order it declares them (the log's columns after
    /// `ed_*`); for the sliding mode controller σ[6], α[6], Γ[6]. Unused entries are 0.
    pub diagnostics: [f64; MAX_DIAGNOSTICS],
    /// The controller's estimate q̂ of the pose it computed the command from (the log's
    /// `qhat_*` with a non-ideal sensor); NaN when the controller uses the true state.
    pub qhat: [f64; 6],
    /// The controller's estimate of q̇ (the log's `qdhat_*`); NaN when it has none.
    pub qdhat: [f64; 6],
}

impl Default for CommandMsg {
    fn default() -> Self {
        Self {
            seq: 0,
            config_hash: 0,
            t: 0.0,
            tau: [0.0; 6],
            tau_cmd: [0.0; 6],
            diagnostics: [0.0; MAX_DIAGNOSTICS],
            qhat: [0.0; 6],
            qdhat: [0.0; 6],
        }
    }
}
