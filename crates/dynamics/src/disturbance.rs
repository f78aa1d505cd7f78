//! Disturbance wrenches at P in frame A: rectangular pulses and square waves, summed (SPEC §2, §8).

use crate::errors::DynamicsError;
use nalgebra::Vector6;
use serde::{Deserialize, Serialize};

/// One component of the wrench w_d = [f_x, f_y, f_z, m_x, m_y, m_z] (frame A, at P).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WrenchComponent {
    /// Force along x, N.
    Fx,
    /// Force along y, N.
    Fy,
    /// Force along z, N.
    Fz,
    /// Moment about x, N·m.
    Mx,
    /// Moment about y, N·m.
    My,
    /// Moment about z, N·m.
    Mz,
}

impl WrenchComponent {
    /// Index in the wrench vector [fx, fy, fz, mx, my, mz].
    pub fn index(self) -> usize {
        self as usize
    }
}

/// One `[[disturbance]]` term of SPEC §8.
///
/// Without `period`: a rectangular pulse, `amplitude` for start ≤ t < end, else 0.
/// With `period`: a square wave on start ≤ t < end that is +amplitude for the first
/// `duty`·period of each period (measured from `start`) and −amplitude for the rest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceSpec {
    /// Wrench component acted on.
    pub component: WrenchComponent,
    /// Switch-on time, s.
    pub start: f64,
    /// Switch-off time, s (exclusive).
    pub end: f64,
    /// Pulse height (N or N·m).
    pub amplitude: f64,
    /// Square-wave period, s; absent for a single pulse.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub period: Option<f64>,
    /// Fraction of each period at +amplitude, in [0, 1]; default 0.5.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub duty: Option<f64>,
}

impl DisturbanceSpec {
    /// A rectangular pulse of `amplitude` on [start, end).
    pub fn pulse(component: WrenchComponent, start: f64, end: f64, amplitude: f64) -> Self {
        Self {
            component,
            start,
            end,
            amplitude,
            period: None,
            duty: None,
        }
    }

    /// A ±amplitude square wave of `period` (duty 0.5) on [start, end).
    pub fn square(
        component: WrenchComponent,
        start: f64,
        end: f64,
        amplitude: f64,
        period: f64,
    ) -> Self {
        Self {
            period: Some(period),
            ..Self::pulse(component, start, end, amplitude)
        }
    }

    /// Checks finiteness, end ≥ start, period > 0 and duty ∈ [0, 1]; `index` names the term.
    pub fn validate(&self, index: usize) -> Result<(), DynamicsError> {
        let bad = |field, value, reason| DynamicsError::InvalidDisturbance {
            index,
            field,
            value,
            reason,
        };
        for (field, value) in [
            ("start", self.start),
            ("end", self.end),
            ("amplitude", self.amplitude),
        ] {
            if !value.is_finite() {
                return Err(bad(field, value, "must be finite"));
            }
        }
        if self.end < self.start {
            return Err(bad("end", self.end, "must not be before start"));
        }
        if let Some(period) = self.period
            && !(period.is_finite() && period > 0.0)
        {
            return Err(bad("period", period, "must be finite and > 0"));
        }
        if let Some(duty) = self.duty {
            if self.period.is_none() {
                return Err(bad("duty", duty, "needs a period"));
            }
            if !(0.0..=1.0).contains(&duty) {
                return Err(bad("duty", duty, "must lie in [0, 1]"));
            }
        }
        Ok(())
    }

    /// The term's value at time t.
    #[inline]
    pub fn value(&self, t: f64) -> f64 {
        if !(self.start <= t && t < self.end) {
            return 0.0;
        }
        match self.period {
            None => self.amplitude,
            Some(period) => {
                let phase = (t - self.start).rem_euclid(period);
                if phase < self.duty.unwrap_or(0.5) * period {
                    self.amplitude
                } else {
                    -self.amplitude
                }
            }
        }
    }
}

/// A validated sum of disturbance terms.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(try_from = "Vec<DisturbanceSpec>", into = "Vec<DisturbanceSpec>")]
pub struct DisturbanceSchedule {
    terms: Vec<DisturbanceSpec>,
}

impl DisturbanceSchedule {
    /// A schedule from its terms, each validated.
    pub fn new(terms: Vec<DisturbanceSpec>) -> Result<Self, DynamicsError> {
        for (index, term) in terms.iter().enumerate() {
            term.validate(index)?;
        }
        Ok(Self { terms })
    }

    /// No disturbance.
    pub fn none() -> Self {
        Self::default()
    }

    /// The terms, in order.
    pub fn terms(&self) -> &[DisturbanceSpec] {
        &self.terms
    }

    /// The wrench w_d(t) = [fx, fy, fz, mx, my, mz] at P in frame A (sum of all terms).
    #[inline]
    pub fn wrench(&self, t: f64) -> Vector6<f64> {
        let mut w = Vector6::zeros();
        for term in &self.terms {
            w[term.component.index()] += term.value(t);
        }
        w
    }
}

impl TryFrom<Vec<DisturbanceSpec>> for DisturbanceSchedule {
    type Error = DynamicsError;
    fn try_from(terms: Vec<DisturbanceSpec>) -> Result<Self, Self::Error> {
        Self::new(terms)
    }
}

impl From<DisturbanceSchedule> for Vec<DisturbanceSpec> {
    fn from(schedule: DisturbanceSchedule) -> Self {
        schedule.terms
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pulse_is_on_for_start_le_t_lt_end() {
        let p = DisturbanceSpec::pulse(WrenchComponent::Mx, 2.0, 8.0, 0.05);
        assert_eq!(p.value(1.999), 0.0);
        assert_eq!(p.value(2.0), 0.05);
        assert_eq!(p.value(7.999), 0.05);
        assert_eq!(p.value(8.0), 0.0);
    }

    #[test]
    fn square_wave_alternates_with_duty() {
        let mut s = DisturbanceSpec::square(WrenchComponent::Fz, 1.0, 5.0, 2.0, 1.0);
        assert_eq!(s.value(1.2), 2.0);
        assert_eq!(s.value(1.7), -2.0);
        assert_eq!(s.value(2.1), 2.0);
        assert_eq!(s.value(5.2), 0.0);
        s.duty = Some(0.25);
        assert_eq!(s.value(1.2), 2.0);
        assert_eq!(s.value(1.3), -2.0);
    }

    #[test]
    fn schedule_sums_terms_per_component() {
        let s = DisturbanceSchedule::new(vec![
            DisturbanceSpec::pulse(WrenchComponent::Mx, 2.0, 8.0, 0.05),
            DisturbanceSpec::pulse(WrenchComponent::My, 2.0, 8.0, 0.05),
            DisturbanceSpec::pulse(WrenchComponent::Mx, 3.0, 4.0, 1.0),
            DisturbanceSpec::pulse(WrenchComponent::Fz, 3.0, 7.0, 5.0),
        ])
        .unwrap();
        assert_eq!(s.wrench(3.5), Vector6::new(0.0, 0.0, 5.0, 1.05, 0.05, 0.0));
        assert_eq!(s.wrench(9.0), Vector6::zeros());
        assert_eq!(DisturbanceSchedule::none().wrench(3.0), Vector6::zeros());
    }

    #[test]
    fn invalid_terms_are_typed_errors() {
        let ok = DisturbanceSpec::pulse(WrenchComponent::Fx, 1.0, 2.0, 1.0);
        let cases = [
            (DisturbanceSpec { end: 0.5, ..ok }, "end"),
            (
                DisturbanceSpec {
                    start: f64::NAN,
                    ..ok
                },
                "start",
            ),
            (
                DisturbanceSpec {
                    amplitude: f64::INFINITY,
                    ..ok
                },
                "amplitude",
            ),
            (
                DisturbanceSpec {
                    period: Some(0.0),
                    ..ok
                },
                "period",
            ),
            (
                DisturbanceSpec {
                    period: Some(1.0),
                    duty: Some(1.5),
                    ..ok
                },
                "duty",
            ),
            (
                DisturbanceSpec {
                    duty: Some(0.5),
                    ..ok
                },
                "duty",
            ),
        ];
        for (spec, field) in cases {
            match DisturbanceSchedule::new(vec![ok, spec]) {
                Err(DynamicsError::InvalidDisturbance {
                    index: 1, field: f, ..
                }) => {
                    assert_eq!(f, field)
                }
                other => panic!("{field}: {other:?}"),
            }
        }
    }

    #[test]
    fn wrench_component_index_order() {
        use WrenchComponent::*;
        let idx: Vec<usize> = [Fx, Fy, Fz, Mx, My, Mz].iter().map(|c| c.index()).collect();
        assert_eq!(idx, vec![0, 1, 2, 3, 4, 5]);
    }
}
