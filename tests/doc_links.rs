//! Every relative link and image in the docs resolves: `README.md`, `ARCHITECTURE.md` and the
//! other top-level Markdown files, and every `.md` under `docs/`, `configs/`, `examples/` and
//! `crates/`. `docs/SPEC.md` is skipped: it is a verbatim copy of the contract.
//!
//! Links with a scheme (`https:`, `mailto:` …) are not followed. A link's `#fragment` must name
//! a heading of the Markdown file it points to (GitHub's slugs), and a bare `#fragment` one of
//! its own file. Text inside code blocks and code spans is not a link.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

/// Top-level folders searched for Markdown files, besides the repository root itself.
const DOC_DIRS: [&str; 4] = ["docs", "configs", "examples", "crates"];

/// Markdown files not checked, relative to the root.
const SKIPPED: [&str; 1] = ["docs/SPEC.md"];

/// A link target found in a Markdown file.
#[derive(Debug, PartialEq)]
struct Link {
    line: usize,
    target: String,
}

/// The Markdown files to check under `root`, sorted.
fn markdown_files(root: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(root).unwrap() {
        let path = entry.unwrap().path();
        if path.is_file() && is_markdown(&path) {
            files.push(path);
        }
    }
    for dir in DOC_DIRS {
        let dir = root.join(dir);
        if dir.is_dir() {
            collect_markdown(&dir, &mut files);
        }
    }
    files.retain(|f| {
        let rel = f.strip_prefix(root).unwrap();
        !SKIPPED.iter().any(|s| rel == Path::new(s))
    });
    files.sort();
    files
}

fn is_markdown(path: &Path) -> bool {
    path.extension().is_some_and(|e| e == "md")
}

fn collect_markdown(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy();
        if path.is_dir() {
            if !name.starts_with('.') && name != "target" && name != "results" {
                collect_markdown(&path, out);
            }
        } else if is_markdown(&path) {
            out.push(path);
        }
    }
}

/// The lines of `text` outside fenced code blocks, with their 1-based numbers.
fn prose_lines(text: &str) -> Vec<(usize, &str)> {
    let mut fence: Option<(char, usize)> = None;
    let mut lines = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let trimmed = line.trim_start();
        let marker = trimmed.chars().next().filter(|c| *c == '`' || *c == '~');
        let run = marker.map_or(0, |c| trimmed.chars().take_while(|x| *x == c).count());
        match fence {
            Some((c, n)) => {
                if marker == Some(c) && run >= n && trimmed[run..].trim().is_empty() {
                    fence = None;
                }
            }
            None if run >= 3 => fence = Some((marker.unwrap(), run)),
            None => lines.push((i + 1, line)),
        }
    }
    lines
}

/// `line` with its code spans blanked out (so their text is never taken for a link).
fn without_code_spans(line: &str) -> String {
    let chars: Vec<char> = line.chars().collect();
    let mut out = String::with_capacity(line.len());
    let mut i = 0;
    while i < chars.len() {
        if chars[i] != '`' {
            out.push(chars[i]);
            i += 1;
            continue;
        }
        let run = chars[i..].iter().take_while(|c| **c == '`').count();
        // The closing run of exactly the same length.
        let mut j = i + run;
        let mut close = None;
        while j < chars.len() {
            if chars[j] == '`' {
                let r = chars[j..].iter().take_while(|c| **c == '`').count();
                if r == run {
                    close = Some(j);
                    break;
                }
                j += r;
            } else {
                j += 1;
            }
        }
        match close {
            Some(j) => {
                out.extend(std::iter::repeat_n(' ', j + run - i));
                i = j + run;
            }
            None => {
                out.extend(std::iter::repeat_n('`', run));
                i += run;
            }
        }
    }
    out
}

/// The destination of an inline link whose `(` is at `open` in `chars`: up to the matching
/// `)`, without an optional title, and without `<…>`.
fn destination(chars: &[char], open: usize) -> Option<String> {
    let mut depth = 0usize;
    let mut end = None;
    for (k, c) in chars.iter().enumerate().skip(open) {
        match c {
            '(' => depth += 1,
            ')' => {
                depth -= 1;
                if depth == 0 {
                    end = Some(k);
                    break;
                }
            }
            _ => {}
        }
    }
    let inner: String = chars[open + 1..end?].iter().collect();
    let inner = inner.trim();
    let dest = if let Some(rest) = inner.strip_prefix('<') {
        rest.split('>').next().unwrap_or("")
    } else {
        inner.split_whitespace().next().unwrap_or("")
    };
    Some(dest.to_string())
}

/// Every link and image target in `text`: inline `[..](..)` and `![..](..)`, reference
/// definitions `[id]: ..`, and HTML `src="…"` / `href="…"`.
fn links(text: &str) -> Vec<Link> {
    let mut found = Vec::new();
    for (line_no, raw) in prose_lines(text) {
        let line = without_code_spans(raw);
        let chars: Vec<char> = line.chars().collect();
        for k in 1..chars.len() {
            if chars[k] == '(' && chars[k - 1] == ']' {
                if let Some(target) = destination(&chars, k) {
                    found.push(Link {
                        line: line_no,
                        target,
                    });
                }
            }
        }
        let trimmed = line.trim_start();
        if trimmed.starts_with('[') && line.len() - trimmed.len() <= 3 {
            if let Some((label, rest)) = trimmed[1..].split_once("]:") {
                if !label.is_empty() && !label.contains(']') {
                    if let Some(target) = rest.split_whitespace().next() {
                        let target = target.trim_start_matches('<').trim_end_matches('>');
                        found.push(Link {
                            line: line_no,
                            target: target.to_string(),
                        });
                    }
                }
            }
        }
        for attr in ["src=\"", "href=\""] {
            for (pos, _) in line.match_indices(attr) {
                let rest = &line[pos + attr.len()..];
                if let Some(end) = rest.find('"') {
                    found.push(Link {
                        line: line_no,
                        target: rest[..end].to_string(),
                    });
                }
            }
        }
    }
    found
}

/// GitHub's anchor for a heading's text: lower case, spaces to `-`, punctuation other than
/// `-` and `_` dropped, markup characters (`` ` ``, `*`) dropped, a link reduced to its text.
fn slug(heading: &str) -> String {
    let mut text = String::new();
    let chars: Vec<char> = heading.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        // `[text](url)` → `text`
        if chars[i] == ']' && chars.get(i + 1) == Some(&'(') {
            let mut depth = 0;
            let mut j = i + 1;
            while j < chars.len() {
                match chars[j] {
                    '(' => depth += 1,
                    ')' => {
                        depth -= 1;
                        if depth == 0 {
                            break;
                        }
                    }
                    _ => {}
                }
                j += 1;
            }
            i = j + 1;
            continue;
        }
        text.push(chars[i]);
        i += 1;
    }
    text.trim()
        .chars()
        .flat_map(char::to_lowercase)
        .filter_map(|c| match c {
            ' ' => Some('-'),
            '-' | '_' => Some(c),
            c if c.is_alphanumeric() => Some(c),
            _ => None,
        })
        .collect()
}

/// The anchors of the headings of a Markdown text, with GitHub's `-1`, `-2` … for repeats.
fn anchors(text: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    for (_, line) in prose_lines(text) {
        let indent = line.len() - line.trim_start().len();
        let trimmed = line.trim_start();
        let hashes = trimmed.chars().take_while(|c| *c == '#').count();
        if indent > 3 || !(1..=6).contains(&hashes) {
            continue;
        }
        let rest = &trimmed[hashes..];
        if !(rest.is_empty() || rest.starts_with(' ') || rest.starts_with('\t')) {
            continue;
        }
        // An optional closing sequence of `#`s.
        let mut title = rest.trim();
        let stripped = title.trim_end_matches('#');
        if stripped.is_empty() || stripped.ends_with(' ') {
            title = stripped.trim_end();
        }
        let base = slug(title);
        let mut anchor = base.clone();
        let mut n = 0;
        while seen.contains(&anchor) {
            n += 1;
            anchor = format!("{base}-{n}");
        }
        seen.insert(anchor);
    }
    seen
}

/// `%20` and other percent escapes decoded (as a browser would before asking for the file).
fn percent_decode(s: &str) -> String {
    let hex = |b: u8| (b as char).to_digit(16).map(|d| d as u8);
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' && i + 2 < bytes.len() {
            if let (Some(hi), Some(lo)) = (hex(bytes[i + 1]), hex(bytes[i + 2])) {
                out.push(hi * 16 + lo);
                i += 3;
                continue;
            }
        }
        out.push(bytes[i]);
        i += 1;
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Whether a target leaves the repository's files: a URL scheme (`https:`, `mailto:` …) or `//host`.
fn is_external(target: &str) -> bool {
    if target.starts_with("//") {
        return true;
    }
    match target.find(':') {
        Some(colon) => {
            let scheme = &target[..colon];
            !scheme.is_empty()
                && scheme
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || "+-.".contains(c))
                && !scheme.contains('/')
        }
        None => false,
    }
}

/// The broken links of `file` (relative to `root` in the messages), one message each.
fn broken_links(root: &Path, file: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(file).unwrap();
    let name = file
        .strip_prefix(root)
        .unwrap_or(file)
        .display()
        .to_string();
    let mut broken = Vec::new();
    for link in links(&text) {
        let target = link.target.as_str();
        if target.is_empty() {
            broken.push(format!("{name}:{}: empty link target", link.line));
            continue;
        }
        if is_external(target) {
            continue;
        }
        let (path_part, fragment) = match target.split_once('#') {
            Some((p, f)) => (p, Some(f)),
            None => (target, None),
        };
        let path_part = path_part.split('?').next().unwrap_or("");
        let resolved = if path_part.is_empty() {
            file.to_path_buf()
        } else if let Some(abs) = path_part.strip_prefix('/') {
            // GitHub resolves a leading `/` against the repository root.
            root.join(percent_decode(abs))
        } else {
            file.parent().unwrap().join(percent_decode(path_part))
        };
        let shown = resolved.strip_prefix(root).unwrap_or(&resolved).display();
        if !resolved.exists() {
            broken.push(format!(
                "{name}:{}: `{target}`: {shown} does not exist",
                link.line
            ));
            continue;
        }
        if let Some(fragment) = fragment.filter(|f| !f.is_empty()) {
            if resolved.is_file() && is_markdown(&resolved) {
                let other = std::fs::read_to_string(&resolved).unwrap();
                let fragment = percent_decode(fragment).to_lowercase();
                if !anchors(&other).contains(&fragment) {
                    broken.push(format!(
                        "{name}:{}: `{target}`: no heading with anchor #{fragment} in {shown}",
                        link.line
                    ));
                }
            }
        }
    }
    broken
}

#[test]
fn every_relative_link_and_image_resolves() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let files = markdown_files(root);
    for required in ["README.md", "ARCHITECTURE.md", "docs/README.md"] {
        assert!(
            files.iter().any(|f| f == &root.join(required)),
            "{required} is missing"
        );
    }
    let mut checked = 0;
    let mut broken = Vec::new();
    for file in &files {
        checked += links(&std::fs::read_to_string(file).unwrap()).len();
        broken.extend(broken_links(root, file));
    }
    assert!(
        checked > 50,
        "only {checked} links found: is the parser broken?"
    );
    assert!(
        broken.is_empty(),
        "{} broken link(s) in {} files:\n{}",
        broken.len(),
        files.len(),
        broken.join("\n")
    );
}

#[test]
fn the_checker_finds_what_is_broken() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("doc-links");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("docs/figures")).unwrap();
    std::fs::write(dir.join("docs/figures/a.png"), b"").unwrap();
    std::fs::write(
        dir.join("docs/page.md"),
        "# A page\n\n## The paper's claims, point by point\n\n## Repeat\n\n## Repeat\n",
    )
    .unwrap();
    let readme = "\
# Title
[ok](docs/page.md) ![ok](docs/figures/a.png) [ok](docs/page.md#the-papers-claims-point-by-point)
[ok](docs/page.md#repeat-1) [ok](#title) [ok](https://example.invalid/x.md) [ok](mailto:a@b)
`[not a link](missing.md)` and [ok](docs/page.md \"a title\")
```
[not a link](missing.md)
```
[bad](docs/missing.md)
![bad](docs/figures/b.png) [bad](docs/page.md#nowhere)
[bad](#nowhere)
[ref]: docs/gone.md
<img src=\"docs/figures/c.png\">
";
    std::fs::write(dir.join("README.md"), readme).unwrap();
    let broken = broken_links(&dir, &dir.join("README.md"));
    let lines: Vec<&str> = broken
        .iter()
        .map(|b| b.split(": ").next().unwrap())
        .collect();
    assert_eq!(
        lines,
        [
            "README.md:8",
            "README.md:9",
            "README.md:9",
            "README.md:10",
            "README.md:11",
            "README.md:12"
        ],
        "{broken:#?}"
    );
}

#[test]
fn slugs_are_githubs() {
    assert_eq!(
        slug("The paper's claims, point by point"),
        "the-papers-claims-point-by-point"
    );
    assert_eq!(
        slug("Fuzzy engine and `.fis` files"),
        "fuzzy-engine-and-fis-files"
    );
    assert_eq!(
        slug("A controller in Rust: `stewart-custom`"),
        "a-controller-in-rust-stewart-custom"
    );
    assert_eq!(
        slug("One run, from the config to metrics.csv"),
        "one-run-from-the-config-to-metricscsv"
    );
    assert_eq!(slug("Links [here](x.md)"), "links-here");
}
