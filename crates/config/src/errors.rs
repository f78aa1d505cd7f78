//! Errors of configs: where (the key path) and what.

/// A problem with a config: where (the key path, e.g. `controller.scheduler.gamma_fis`) and what.
///
/// Shown as `path: message`; a message that starts with its own path (a lower crate's error
/// that names its key) is shown without repeating it.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    /// Dotted key path into the config (`file` for problems with the file as a whole).
    pub path: String,
    /// What is wrong.
    pub message: String,
}

impl std::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let message = match self.message.strip_prefix(self.path.as_str()) {
            Some(rest) if !self.path.is_empty() && rest.starts_with(' ') => rest.trim_start(),
            Some(rest) if !self.path.is_empty() && rest.starts_with(": ") => &rest[2..],
            _ => &self.message,
        };
        write!(f, "{}: {message}", self.path)
    }
}

impl std::error::Error for ConfigError {}

impl ConfigError {
    /// An error at `path`.
    ///
    /// Offending input quoted in the path or the message is cut to about 200 characters
    /// (see [`QUOTE_LINE_CHARS`]).
    pub fn new(path: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            path: clip_lines(path.into()),
            message: clip_lines(message.into()),
        }
    }

    /// The same error with `prefix.` put in front of its path.
    pub fn within(mut self, prefix: &str) -> Self {
        self.path = if self.path.is_empty() {
            prefix.to_string()
        } else {
            format!("{prefix}.{}", self.path)
        };
        self
    }
}

/// Characters a line of an error message may have before it is cut.
pub const QUOTE_LINE_CHARS: usize = 300;

/// Characters kept from the start of a cut line (about one quoted value).
pub const QUOTE_CHARS: usize = stewart_fuzzy::errors::QUOTE_CHARS;

/// Characters kept from the end of a cut line (what the message expected, say).
pub const QUOTE_TAIL_CHARS: usize = 60;

/// `text` with every line longer than [`QUOTE_LINE_CHARS`] cut to its head and tail.
fn clip_lines(text: String) -> String {
    if !text
        .lines()
        .any(|l| l.chars().nth(QUOTE_LINE_CHARS).is_some())
    {
        return text;
    }
    let clip = |line: &str| -> String {
        let n = line.chars().count();
        if n <= QUOTE_LINE_CHARS {
            return line.to_string();
        }
        let head: String = line.chars().take(QUOTE_CHARS).collect();
        let tail: String = line.chars().skip(n - QUOTE_TAIL_CHARS).collect();
        format!("{head}…{tail}")
    };
    text.split('\n').map(clip).collect::<Vec<_>>().join("\n")
}

/// A step time k·dt for messages: rounded to 1 ns, so 2.046 prints as `2.046`, not
/// `2.0460000000000003`.
pub fn step_time(t: f64) -> f64 {
    (t * 1e9).round() / 1e9
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_times_print_without_float_noise() {
        let t = 2046.0 * 0.001;
        assert_eq!(format!("{t}"), "2.0460000000000003");
        assert_eq!(format!("{}", step_time(t)), "2.046");
        assert_eq!(step_time(0.0), 0.0);
        assert_eq!(step_time(1e-3), 1e-3);
    }
}
