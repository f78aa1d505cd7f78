//! Key paths into a run table: `plant.mass`, `plant.inertia[2]`, `plant.inertia[0][1]`,
//! `disturbance[*].amplitude` (`[*]`: every element of the array).

use std::fmt::Write as _;

/// Most numeric keys an error lists as "near" a missing one.
const MAX_LISTED: usize = 24;

/// One step of a key path.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Segment {
    /// A key of a table.
    Key(String),
    /// An element of an array.
    Index(usize),
    /// Every element of an array.
    All,
}

/// Parses `a.b[2].c[*]` into segments; the message says what is malformed.
pub fn parse(path: &str) -> Result<Vec<Segment>, String> {
    let mut out = Vec::new();
    if path.is_empty() {
        return Err("is empty; write a key path such as `plant.mass`".into());
    }
    for part in path.split('.') {
        let (name, mut rest) = match part.find('[') {
            Some(i) => (&part[..i], &part[i..]),
            None => (part, ""),
        };
        let bare = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-';
        if name.is_empty() || !name.chars().all(bare) {
            return Err(format!(
                "`{path}`: `{part}` is not a key (letters, digits, `_`, `-`), optionally with `[i]` or `[*]`"
            ));
        }
        out.push(Segment::Key(name.to_string()));
        while !rest.is_empty() {
            let close = rest
                .find(']')
                .filter(|_| rest.starts_with('['))
                .ok_or_else(|| format!("`{path}`: unbalanced `[` in `{part}`"))?;
            let inner = &rest[1..close];
            out.push(if inner == "*" {
                Segment::All
            } else {
                Segment::Index(inner.parse().map_err(|_| {
                    format!("`{path}`: `[{inner}]` is not an index (0, 1, …) or `[*]`")
                })?)
            });
            rest = &rest[close + 1..];
        }
    }
    Ok(out)
}

/// Why a key path does not lead to a number.
#[derive(Debug)]
pub struct Unresolved {
    /// The concrete path as far as it went.
    pub at: String,
    /// What went wrong there.
    pub message: String,
}

/// Calls `f` with every number the path leads to (one, or each element of a `[*]`) and the
/// concrete key path of it (`disturbance[1].amplitude`).
pub fn for_each_number(
    root: &mut toml::Table,
    segments: &[Segment],
    f: &mut dyn FnMut(&mut toml::Value, &str) -> Result<(), String>,
) -> Result<usize, Unresolved> {
    let Some((Segment::Key(first), rest)) = segments.split_first() else {
        return Err(Unresolved {
            at: String::new(),
            message: "a key path starts with a key".into(),
        });
    };
    if let Some(v) = root.get_mut(first) {
        return walk(v, first.clone(), rest, f);
    }
    let mut near = Vec::new();
    for (k, v) in root.iter() {
        collect(v, k, &mut near);
    }
    Err(Unresolved {
        at: first.clone(),
        message: format!("is not a key of the run config; {}", listing(&near)),
    })
}

fn walk(
    value: &mut toml::Value,
    at: String,
    segments: &[Segment],
    f: &mut dyn FnMut(&mut toml::Value, &str) -> Result<(), String>,
) -> Result<usize, Unresolved> {
    let Some((seg, rest)) = segments.split_first() else {
        return match value {
            toml::Value::Float(_) | toml::Value::Integer(_) => {
                f(value, &at).map_err(|message| Unresolved {
                    at: at.clone(),
                    message,
                })?;
                Ok(1)
            }
            other => Err(Unresolved {
                message: format!(
                    "is a {}, not a number; {}",
                    other.type_str(),
                    listing(&numeric_keys(other, &at))
                ),
                at,
            }),
        };
    };
    let problem = match (seg, &*value) {
        (Segment::Key(k), toml::Value::Table(t)) => {
            (!t.contains_key(k)).then(|| format!("has no key `{k}`"))
        }
        (Segment::Index(i), toml::Value::Array(a)) => {
            (*i >= a.len()).then(|| format!("has {} elements, no [{i}]", a.len()))
        }
        (Segment::All, toml::Value::Array(a)) => a.is_empty().then(|| {
            "is an empty array: `[*]` matches no element, so nothing would vary".to_string()
        }),
        (Segment::Key(k), _) => Some(format!("is not a table (no key `{k}`)")),
        _ => Some("is not an array".to_string()),
    };
    if let Some(what) = problem {
        return Err(Unresolved {
            message: format!("{what}; {}", listing(&numeric_keys(value, &at))),
            at,
        });
    }
    let gone = |at: &str| Unresolved {
        at: at.to_string(),
        message: "changed while it was read".to_string(),
    };
    match (seg, value) {
        (Segment::Key(k), toml::Value::Table(t)) => match t.get_mut(k) {
            Some(v) => walk(v, format!("{at}.{k}"), rest, f),
            None => Err(gone(&at)),
        },
        (Segment::Index(i), toml::Value::Array(items)) => match items.get_mut(*i) {
            Some(v) => walk(v, format!("{at}[{i}]"), rest, f),
            None => Err(gone(&at)),
        },
        (Segment::All, toml::Value::Array(items)) => {
            let mut count = 0;
            for (i, v) in items.iter_mut().enumerate() {
                count += walk(v, format!("{at}[{i}]"), rest, f)?;
            }
            Ok(count)
        }
        _ => Err(gone(&at)),
    }
}

/// The numeric key paths in a value, depth first, at most [`MAX_LISTED`] + 1 of them.
fn numeric_keys(value: &toml::Value, at: &str) -> Vec<String> {
    let mut out = Vec::new();
    collect(value, at, &mut out);
    out
}

fn collect(value: &toml::Value, at: &str, out: &mut Vec<String>) {
    if out.len() > MAX_LISTED {
        return;
    }
    match value {
        toml::Value::Float(_) | toml::Value::Integer(_) => out.push(at.to_string()),
        toml::Value::Table(t) => {
            for (k, v) in t {
                let next = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                collect(v, &next, out);
            }
        }
        toml::Value::Array(items) => {
            for (i, v) in items.iter().enumerate() {
                collect(v, &format!("{at}[{i}]"), out);
            }
        }
        _ => {}
    }
}

/// The keys as "numeric keys near it: …" on lines of at most about 100 characters (an error
/// line is cut beyond [`crate::input::QUOTE_LINE_CHARS`]).
fn listing(keys: &[String]) -> String {
    if keys.is_empty() {
        return "there are no numeric keys there".to_string();
    }
    let mut s = String::from("numeric keys near it:");
    let mut line = s.len();
    for (i, k) in keys.iter().take(MAX_LISTED).enumerate() {
        if line + k.len() > 100 {
            s.push_str("\n ");
            line = 1;
        }
        let _ = write!(
            s,
            " {k}{}",
            if i + 1 < keys.len().min(MAX_LISTED) {
                ","
            } else {
                ""
            }
        );
        line += k.len() + 2;
    }
    if keys.len() > MAX_LISTED {
        s.push_str(", …");
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paths_parse_into_keys_indices_and_wildcards() {
        assert_eq!(
            parse("plant.inertia[0][2]").unwrap(),
            vec![
                Segment::Key("plant".into()),
                Segment::Key("inertia".into()),
                Segment::Index(0),
                Segment::Index(2)
            ]
        );
        assert_eq!(parse("disturbance[*].amplitude").unwrap()[1], Segment::All);
        for bad in [
            "",
            "plant..mass",
            "plant.inertia[x]",
            "plant.inertia[1",
            "a b",
        ] {
            assert!(parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn a_missing_key_lists_the_numeric_keys_near_it() {
        let mut t: toml::Table = "[plant]\nmass = 1.0\ntype = \"x\"\ninertia = [1.0, 2.0]\n"
            .parse()
            .unwrap();
        let e =
            for_each_number(&mut t, &parse("plant.mas").unwrap(), &mut |_, _| Ok(())).unwrap_err();
        assert_eq!(e.at, "plant");
        assert!(e.message.contains("plant.mass"), "{}", e.message);
        assert!(e.message.contains("plant.inertia[1]"), "{}", e.message);
        let e =
            for_each_number(&mut t, &parse("plant.type").unwrap(), &mut |_, _| Ok(())).unwrap_err();
        assert!(e.message.contains("not a number"), "{}", e.message);
    }
}
