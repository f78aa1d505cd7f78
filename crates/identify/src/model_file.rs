//! The files identification and calibration write: `[nominal]` (what
//! `[controller.nominal] from = "model.toml"` reads) with a `[report]`, and `[plant]`
//! geometry keys (`base_anchors`, `platform_anchors`, `leg_offsets`).

use crate::calibration::Calibration;
use crate::dynamic::{Identification, MAX_PARAMETERS};
use crate::synthetic::SyntheticTruth;
use std::fmt::Write as _;
use stewart_dynamics::Payload;
use stewart_dynamics::regressor::INERTIAL_PARAMETERS;

fn list(values: &[f64]) -> String {
    let items: Vec<String> = values.iter().map(|v| format!("{v:?}")).collect();
    format!("[{}]", items.join(", "))
}

fn rows3(rows: &[[f64; 3]]) -> String {
    let items: Vec<String> = rows.iter().map(|r| list(r)).collect();
    format!("[{}]", items.join(", "))
}

/// `model.toml` of an identification: `[nominal]` with `mass`, `com_offset`, `inertia` (3×3
/// about the centre of mass) and, with friction, `friction = { viscous, coulomb }` per leg;
/// `[report]` with the parameters, their estimates and standard errors, the condition number
/// and the residual. Fails if the estimate is not a physical body.
pub fn model_toml(id: &Identification, sources: &[String]) -> Result<String, String> {
    let (mass, payload) = id.body.clone()?;
    let mut out = String::new();
    header(&mut out, sources);
    nominal_table(&mut out, mass, &payload, id.friction());
    report_table(&mut out, id);
    Ok(out)
}

/// `model.toml` with the physically consistent estimate (SPEC §13): `[nominal]` holds the
/// body nearest the least-squares estimate among bodies that can exist (the least-squares
/// one itself when it is a body), `[report]` as in [`model_toml`] with `projected`, and
/// `[report.unconstrained]` the least-squares estimate. Fails only if no physical estimate
/// could be made.
pub fn physical_model_toml(id: &Identification, sources: &[String]) -> Result<String, String> {
    let physical = id.physical.clone()?;
    let (mass, payload) = physical.body;
    let friction = (physical.estimate.len() == MAX_PARAMETERS).then(|| {
        let e = &physical.estimate[INERTIAL_PARAMETERS..];
        (
            std::array::from_fn(|i| e[i]),
            std::array::from_fn(|i| e[6 + i]),
        )
    });
    let mut out = String::new();
    header(&mut out, sources);
    nominal_table(&mut out, mass, &payload, friction);
    let _ = writeln!(out, "\n[report]");
    let names: Vec<String> = id.names.iter().map(|n| format!("{n:?}")).collect();
    let _ = writeln!(out, "parameters = [{}]", names.join(", "));
    let _ = writeln!(out, "estimate = {}", list(&physical.estimate));
    let _ = writeln!(out, "projected = {}", physical.projected);
    let _ = writeln!(out, "residual_norm = {:?}", physical.residual_norm);
    let _ = writeln!(out, "condition_number = {:?}", id.condition_number);
    let _ = writeln!(out, "equations = {}", id.equations);
    let _ = writeln!(out, "\n[report.unconstrained]");
    let _ = writeln!(out, "estimate = {}", list(&id.estimate));
    let _ = writeln!(out, "std_error = {}", list(&id.std_error));
    let _ = writeln!(out, "relative_residual = {:?}", id.relative_residual);
    let _ = writeln!(out, "residual_rms = {:?}", id.residual_rms);
    if let Err(e) = &id.body {
        let _ = writeln!(out, "not_a_body = {e:?}");
    }
    Ok(out)
}

fn header(out: &mut String, sources: &[String]) {
    let _ = writeln!(
        out,
        "# Identified by `stewart identify` from {}",
        sources.join(", ")
    );
}

/// `[nominal]`: mass, com_offset, inertia about the centre of mass and, if given, friction.
fn nominal_table(
    out: &mut String,
    mass: f64,
    payload: &Payload,
    friction: Option<([f64; 6], [f64; 6])>,
) {
    let _ = writeln!(out, "[nominal]");
    let _ = writeln!(out, "mass = {mass:?}");
    let c = payload.com_offset;
    let _ = writeln!(out, "com_offset = {}", list(&[c.x, c.y, c.z]));
    let i = payload.inertia;
    let rows: Vec<[f64; 3]> = (0..3).map(|r| [i[(r, 0)], i[(r, 1)], i[(r, 2)]]).collect();
    let _ = writeln!(out, "inertia = {}", rows3(&rows));
    if let Some((b, fc)) = friction {
        // Friction cannot be negative; an estimate below zero (within its noise) is written as 0.
        let (b, fc) = (b.map(|v| v.max(0.0)), fc.map(|v| v.max(0.0)));
        let _ = writeln!(
            out,
            "friction = {{ viscous = {}, coulomb = {} }}",
            list(&b),
            list(&fc)
        );
    }
}

/// `[report]` of the least-squares estimate.
fn report_table(out: &mut String, id: &Identification) {
    let _ = writeln!(out, "\n[report]");
    let names: Vec<String> = id.names.iter().map(|n| format!("{n:?}")).collect();
    let _ = writeln!(out, "parameters = [{}]", names.join(", "));
    let _ = writeln!(out, "estimate = {}", list(&id.estimate));
    let _ = writeln!(out, "std_error = {}", list(&id.std_error));
    let _ = writeln!(out, "condition_number = {:?}", id.condition_number);
    let _ = writeln!(out, "relative_residual = {:?}", id.relative_residual);
    let _ = writeln!(out, "residual_rms = {:?}", id.residual_rms);
    let _ = writeln!(out, "equations = {}", id.equations);
}

/// `geometry.toml` of a calibration: `[plant]` `base_anchors`, `platform_anchors` (6×3, m)
/// and `leg_offsets` (6, m), and a `[report]` with standard errors and residuals.
pub fn geometry_toml(cal: &Calibration, source: &str) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# Calibrated by `stewart calibrate` from {source}");
    plant_table(
        &mut out,
        &cal.base_anchors,
        &cal.platform_anchors,
        &cal.leg_offsets,
    );
    let _ = writeln!(out, "\n[report]");
    let se = |range: std::ops::Range<usize>| -> Vec<[f64; 3]> {
        cal.std_error
            .iter()
            .map(|s| [s[range.start], s[range.start + 1], s[range.start + 2]])
            .collect()
    };
    let _ = writeln!(out, "base_anchors_std_error = {}", rows3(&se(0..3)));
    let _ = writeln!(out, "platform_anchors_std_error = {}", rows3(&se(3..6)));
    let offsets: Vec<f64> = cal.std_error.iter().map(|s| s[6]).collect();
    let _ = writeln!(out, "leg_offsets_std_error = {}", list(&offsets));
    let _ = writeln!(out, "rms_before = {:?}", cal.rms_before);
    let _ = writeln!(out, "rms_after = {:?}", cal.rms_after);
    let _ = writeln!(out, "poses = {}", cal.poses);
    out
}

fn plant_table(
    out: &mut String,
    base: &[nalgebra::Vector3<f64>; 6],
    platform: &[nalgebra::Vector3<f64>; 6],
    offsets: &[f64; 6],
) {
    let rows = |v: &[nalgebra::Vector3<f64>; 6]| -> Vec<[f64; 3]> {
        v.iter().map(|a| [a.x, a.y, a.z]).collect()
    };
    let _ = writeln!(out, "[plant]");
    let _ = writeln!(out, "base_anchors = {}", rows3(&rows(base)));
    let _ = writeln!(out, "platform_anchors = {}", rows3(&rows(platform)));
    let _ = writeln!(out, "leg_offsets = {}", list(offsets));
}

/// The `[plant]` geometry of synthetic data's hidden truth.
pub fn truth_toml(truth: &SyntheticTruth) -> String {
    let mut out = String::from("# The perturbed geometry behind `stewart calibration-data`\n");
    plant_table(
        &mut out,
        truth.geometry.base_anchors(),
        truth.geometry.platform_anchors(),
        &truth.leg_offsets,
    );
    out
}
