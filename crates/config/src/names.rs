//! The one rule for names that end up in folder names, service names and column names.

/// Longest accepted name, in bytes.
pub const MAX_NAME_LEN: usize = 64;

/// Checks that `name` is 1–[`MAX_NAME_LEN`] characters of `[A-Za-z0-9_-]`; the error says
/// what is wrong with it, quoting at most [`MAX_NAME_LEN`] characters of it.
pub fn check_name(name: &str) -> Result<(), String> {
    let ok = !name.is_empty()
        && name.len() <= MAX_NAME_LEN
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_');
    if ok {
        return Ok(());
    }
    let shown: String = name.chars().take(MAX_NAME_LEN).collect();
    let more = if name.chars().count() > MAX_NAME_LEN {
        "…"
    } else {
        ""
    };
    Err(format!(
        "`{shown}{more}` must be 1-{MAX_NAME_LEN} characters of [A-Za-z0-9_-]"
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn accepts_and_refuses() {
        for good in [
            "a",
            "rig-2_b",
            "alphaGamma-tuned",
            &"x".repeat(MAX_NAME_LEN),
        ] {
            assert!(check_name(good).is_ok(), "{good}");
        }
        for bad in ["", "a/b", "with space", "ü", &"x".repeat(MAX_NAME_LEN + 1)] {
            assert!(check_name(bad).is_err(), "{bad}");
        }
        let long = check_name(&"y".repeat(10_000)).unwrap_err();
        assert!(
            long.len() < 200,
            "the message quotes a bounded prefix: {long}"
        );
    }
}
