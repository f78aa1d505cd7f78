//! How figures and animations mark a run that stopped early: the short label of its reason.
//!
//! A stopped run's reason is the message of its `PARTIAL` marker (`partial run: 2289 of
//! 10000 steps; stopped by: state estimator failed at t = 2.289 s: state estimate failed at
//! step 2289: forward kinematics …`) or of its run result (the same from `stopped by:` on).
//! A figure has room for its head only: what failed and when.

use plotters::style::RGBColor;

/// Colour of the stop marks (line and text) in animations, where there are no series.
pub const STOP_COLOUR: RGBColor = RGBColor(200, 20, 30);

/// A label shorter than this takes the next part of the reason too (`safety stop` alone
/// says too little; `safety stop: e_x at 0.12, outside [-0.1, 0.1], t = 1.5 s` says it).
const SHORTEST_HEAD: usize = 20;

/// The longest label, in characters; a longer head is cut with "…".
const LONGEST: usize = 72;

/// The head of a stop reason for a figure: the part after `stopped by: ` (if the text has
/// one), cut at its first `; ` and then at the first `: ` that leaves at least
/// [`SHORTEST_HEAD`] characters, and at most [`LONGEST`] characters long.
///
/// `partial run: 2289 of 10000 steps; stopped by: state estimator failed at t = 2.289 s:
/// state estimate failed …` gives `state estimator failed at t = 2.289 s`.
pub fn stop_label(reason: &str) -> String {
    let reason = reason.trim();
    let reason = match reason.find("stopped by: ") {
        Some(at) => &reason[at + "stopped by: ".len()..],
        None => reason,
    };
    let reason = reason.split("; ").next().unwrap_or(reason);
    let mut head = String::new();
    for part in reason.split(": ") {
        if !head.is_empty() {
            head.push_str(": ");
        }
        head.push_str(part);
        if head.chars().count() >= SHORTEST_HEAD {
            break;
        }
    }
    if head.chars().count() > LONGEST {
        head = head.chars().take(LONGEST - 1).collect::<String>() + "…";
    }
    head
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_name_what_failed_and_when() {
        let partial = "partial run: 2289 of 10000 steps; stopped by: state estimator failed at \
                       t = 2.289 s: state estimate failed at step 2289: forward kinematics of \
                       the measured legs [0.25, 0.38] m: forward kinematics did not converge";
        assert_eq!(stop_label(partial), "state estimator failed at t = 2.289 s");
        // A run result's error has no `stopped by:`.
        assert_eq!(
            stop_label("plant failed at t = 0.5 s: the state is not finite"),
            "plant failed at t = 0.5 s"
        );
        assert_eq!(
            stop_label("safety stop: e_x at 0.12, outside [-0.1, 0.1], t = 1.5 s"),
            "safety stop: e_x at 0.12, outside [-0.1, 0.1], t = 1.5 s"
        );
        assert_eq!(
            stop_label(
                "interrupted by SIGINT at step 120 of 1000; the log holds the 120 rows before it\n"
            ),
            "interrupted by SIGINT at step 120 of 1000"
        );
        let long = "x".repeat(200);
        let label = stop_label(&long);
        assert_eq!(label.chars().count(), LONGEST);
        assert!(label.ends_with('…'));
    }
}
