//! MATLAB `.fis` files: reading (tolerant of `#`/`%` comments, blank lines and spaces around
//! `=`, `:` and `,`) and writing (MATLAB's layout; write → read round-trips exactly).

use crate::errors::{FisFileError, FuzzyError};
use crate::membership::MembershipFunction;
use crate::operators::{Defuzz, FisKind, MATLAB_POINTS};
use crate::system::{Connection, Fis, FisDefinition, NamedMf, Rule, Variable};
use std::fmt::Write as _;
use std::path::Path;

/// Removes a `#` or `%` comment that is not inside single quotes.
fn strip_comment(line: &str) -> &str {
    let mut quoted = false;
    for (i, ch) in line.char_indices() {
        match ch {
            '\'' => quoted = !quoted,
            '#' | '%' if !quoted => return &line[..i],
            _ => {}
        }
    }
    line
}

/// A value with optional surrounding single quotes removed.
fn unquote(v: &str) -> &str {
    let v = v.trim();
    v.strip_prefix('\'')
        .and_then(|s| s.strip_suffix('\''))
        .unwrap_or(v)
}

fn parse_f64(s: &str, line: usize, what: &str) -> Result<f64, FisFileError> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| FisFileError::at(line, format!("{what}: '{}' is not a number", s.trim())))?;
    if !v.is_finite() {
        return Err(FisFileError::at(
            line,
            format!("{what}: '{}' is not finite", s.trim()),
        ));
    }
    Ok(v)
}

fn parse_count(s: &str, line: usize, what: &str) -> Result<usize, FisFileError> {
    unquote(s).parse().map_err(|_| {
        FisFileError::at(
            line,
            format!("{what}: '{}' is not a non-negative integer", s.trim()),
        )
    })
}

/// Numbers of a `[a b c]` list (spaces and/or commas between them).
fn parse_list(s: &str, line: usize, what: &str) -> Result<Vec<f64>, FisFileError> {
    let s = s.trim();
    let inner = s
        .strip_prefix('[')
        .and_then(|t| t.strip_suffix(']'))
        .ok_or_else(|| {
            FisFileError::at(line, format!("{what}: expected a [ ... ] list, got '{s}'"))
        })?;
    inner
        .split(|c: char| c.is_whitespace() || c == ',' || c == ';')
        .filter(|t| !t.is_empty())
        .map(|t| parse_f64(t, line, what))
        .collect()
}

#[derive(Default)]
struct SystemSection {
    line: usize,
    name: Option<String>,
    kind: Option<FisKind>,
    version: Option<String>,
    num_inputs: Option<(usize, usize)>,
    num_outputs: Option<(usize, usize)>,
    num_rules: Option<(usize, usize)>,
    and: Option<String>,
    or: Option<String>,
    imp: Option<String>,
    agg: Option<String>,
    defuzz: Option<(String, usize)>,
    points: Option<(usize, usize)>,
    methods_line: [usize; 4],
}

struct VarSection {
    line: usize,
    name: Option<String>,
    range: Option<(f64, f64)>,
    num_mfs: Option<(usize, usize)>,
    /// (index, line, name, kind, params)
    mfs: Vec<(usize, usize, String, String, Vec<f64>)>,
}

enum Section {
    None,
    System,
    Input(usize),
    Output(usize),
    Rules,
}

fn parse_mf(value: &str, line: usize) -> Result<(String, String, Vec<f64>), FisFileError> {
    // 'name':'type',[params]  (the name may itself contain ':' or ',' when quoted)
    let v = value.trim();
    let (name, rest) = match v.strip_prefix('\'') {
        Some(t) => {
            let end = t.find('\'').ok_or_else(|| {
                FisFileError::at(line, "membership function: unterminated quoted name")
            })?;
            let rest = t[end + 1..].trim_start().strip_prefix(':').ok_or_else(|| {
                FisFileError::at(line, "membership function: expected ':' after the name")
            })?;
            (t[..end].to_string(), rest)
        }
        None => {
            let (n, r) = v.split_once(':').ok_or_else(|| {
                FisFileError::at(line, "membership function: expected 'name':'type',[params]")
            })?;
            (n.trim().to_string(), r)
        }
    };
    let (kind, params) = rest.split_once(',').ok_or_else(|| {
        FisFileError::at(
            line,
            "membership function: expected 'type',[params] after ':'",
        )
    })?;
    let kind = unquote(kind).to_ascii_lowercase();
    let params = parse_list(params, line, "membership function parameters")?;
    Ok((name, kind, params))
}

fn parse_rule(text: &str, line: usize, n_in: usize, n_out: usize) -> Result<Rule, FisFileError> {
    // a1 .. an, c1 .. cm (w) : conn
    let (left, rest) = text
        .split_once('(')
        .ok_or_else(|| FisFileError::at(line, "rule: expected '(weight)'"))?;
    let (weight, conn) = rest
        .split_once(')')
        .ok_or_else(|| FisFileError::at(line, "rule: missing ')' after the weight"))?;
    let weight = parse_f64(weight, line, "rule weight")?;
    let conn = conn.trim().strip_prefix(':').ok_or_else(|| {
        FisFileError::at(
            line,
            "rule: expected ': 1' (AND) or ': 2' (OR) after the weight",
        )
    })?;
    let connection = match conn.trim() {
        "1" => Connection::And,
        "2" => Connection::Or,
        other => {
            return Err(FisFileError::at(
                line,
                format!("rule: connection '{other}' must be 1 (AND) or 2 (OR)"),
            ));
        }
    };
    let nums: Result<Vec<i32>, _> = left
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|t| !t.is_empty())
        .map(|t| {
            // MATLAB may write indices as 1.0; accept integral numbers only.
            let v: f64 = t.parse().map_err(|_| {
                FisFileError::at(line, format!("rule: '{t}' is not an integer index"))
            })?;
            if v.fract() != 0.0 || v.abs() > 1e6 {
                return Err(FisFileError::at(
                    line,
                    format!("rule: '{t}' is not an integer index"),
                ));
            }
            Ok(v as i32)
        })
        .collect();
    let nums = nums?;
    if left.contains(',') {
        let (a, _) = left.split_once(',').unwrap_or((left, ""));
        let na = a.split_whitespace().count();
        if na != n_in {
            return Err(FisFileError::at(
                line,
                format!("rule: {na} antecedents for {n_in} inputs"),
            ));
        }
    }
    if nums.len() != n_in + n_out {
        return Err(FisFileError::at(
            line,
            format!(
                "rule: {} indices, expected {} ({n_in} inputs + {n_out} outputs)",
                nums.len(),
                n_in + n_out
            ),
        ));
    }
    Ok(Rule {
        antecedents: nums[..n_in].to_vec(),
        consequents: nums[n_in..].to_vec(),
        weight,
        connection,
    })
}

fn build_vars(
    secs: Vec<Option<VarSection>>,
    what: &str,
    sys_line: usize,
) -> Result<Vec<(Variable, Vec<usize>, usize)>, FisFileError> {
    let mut out = Vec::with_capacity(secs.len());
    for (i, s) in secs.into_iter().enumerate() {
        let s = s.ok_or_else(|| {
            FisFileError::at(sys_line, format!("missing section [{what}{}]", i + 1))
        })?;
        let name = s
            .name
            .ok_or_else(|| FisFileError::at(s.line, format!("[{what}{}]: missing Name", i + 1)))?;
        let range = s
            .range
            .ok_or_else(|| FisFileError::at(s.line, format!("[{what}{}]: missing Range", i + 1)))?;
        let (n_mfs, n_line) = s.num_mfs.ok_or_else(|| {
            FisFileError::at(s.line, format!("[{what}{}]: missing NumMFs", i + 1))
        })?;
        let mut mfs: Vec<Option<(usize, NamedMf)>> = vec![None; n_mfs];
        for (idx, line, mname, kind, params) in s.mfs {
            if idx == 0 || idx > n_mfs {
                return Err(FisFileError::at(
                    line,
                    format!("MF{idx}: index outside 1..={n_mfs} (NumMFs={n_mfs} on line {n_line})"),
                ));
            }
            if mfs[idx - 1].is_some() {
                return Err(FisFileError::at(line, format!("MF{idx} is defined twice")));
            }
            let mf = MembershipFunction::from_parts(&mname, &kind, &params)
                .map_err(|e| FisFileError::at(line, e.to_string()))?;
            mfs[idx - 1] = Some((line, NamedMf::new(mname, mf)));
        }
        let mut lines = Vec::with_capacity(n_mfs);
        let mut list = Vec::with_capacity(n_mfs);
        for (k, m) in mfs.into_iter().enumerate() {
            let (line, m) = m.ok_or_else(|| {
                FisFileError::at(
                    n_line,
                    format!(
                        "[{what}{}]: NumMFs={n_mfs} but MF{} is missing",
                        i + 1,
                        k + 1
                    ),
                )
            })?;
            lines.push(line);
            list.push(m);
        }
        out.push((Variable::new(name, range, list), lines, s.line));
    }
    Ok(out)
}

/// Maps a build error of the whole system to the most specific line we know.
fn locate(
    err: FuzzyError,
    sys: &SystemSection,
    ins: &[(Variable, Vec<usize>, usize)],
    outs: &[(Variable, Vec<usize>, usize)],
    rule_lines: &[usize],
) -> FisFileError {
    let line = match &err {
        FuzzyError::InvalidRule { rule, .. } => rule_lines.get(rule - 1).copied().unwrap_or(0),
        FuzzyError::InvalidRange { variable, .. }
        | FuzzyError::NoMembershipFunctions { variable }
        | FuzzyError::MembershipNotAllowed { variable, .. } => ins
            .iter()
            .chain(outs)
            .find(|v| &v.0.name == variable)
            .map(|v| v.2)
            .unwrap_or(0),
        FuzzyError::InvalidMembership { mf, .. } => ins
            .iter()
            .chain(outs)
            .find_map(|v| v.0.mfs.iter().position(|m| &m.name == mf).map(|k| v.1[k]))
            .unwrap_or(0),
        FuzzyError::IncompatibleDefuzz { .. } => {
            sys.defuzz.as_ref().map(|d| d.1).unwrap_or(sys.line)
        }
        _ => sys.line,
    };
    FisFileError::at(line, err.to_string())
}

fn parse(text: &str) -> Result<FisDefinition, FisFileError> {
    let mut sys = SystemSection::default();
    let mut seen_system = false;
    let mut inputs: Vec<Option<VarSection>> = Vec::new();
    let mut outputs: Vec<Option<VarSection>> = Vec::new();
    let mut rules: Vec<(usize, String)> = Vec::new();
    let mut seen_rules = false;
    let mut section = Section::None;
    let mut last_line = 0;

    for (ln0, raw) in text.lines().enumerate() {
        let line = ln0 + 1;
        last_line = line;
        let l = strip_comment(raw).trim();
        if l.is_empty() {
            continue;
        }
        if let Some(head) = l.strip_prefix('[') {
            let Some(head) = head.strip_suffix(']') else {
                return Err(FisFileError::at(
                    line,
                    format!("section header '{l}' has no closing ']'"),
                ));
            };
            let head = head.trim().to_ascii_lowercase();
            let numbered = |prefix: &str| -> Option<Result<usize, FisFileError>> {
                head.strip_prefix(prefix).map(|n| {
                    n.trim()
                        .parse::<usize>()
                        .ok()
                        .filter(|&k| (1..=10_000).contains(&k))
                        .ok_or_else(|| {
                            FisFileError::at(line, format!("bad section number in '{l}'"))
                        })
                })
            };
            section = if head == "system" {
                if seen_system {
                    return Err(FisFileError::at(line, "[System] appears twice"));
                }
                seen_system = true;
                sys.line = line;
                Section::System
            } else if head == "rules" {
                if seen_rules {
                    return Err(FisFileError::at(line, "[Rules] appears twice"));
                }
                seen_rules = true;
                Section::Rules
            } else if let Some(k) = numbered("input") {
                let k = k?;
                put_var(&mut inputs, k, line, "Input")?;
                Section::Input(k)
            } else if let Some(k) = numbered("output") {
                let k = k?;
                put_var(&mut outputs, k, line, "Output")?;
                Section::Output(k)
            } else {
                return Err(FisFileError::at(line, format!("unknown section '{l}'")));
            };
            continue;
        }
        match section {
            Section::None => {
                return Err(FisFileError::at(line, "text before the first section"));
            }
            Section::Rules => rules.push((line, l.to_string())),
            Section::System => {
                let (k, v) = l.split_once('=').ok_or_else(|| {
                    FisFileError::at(line, format!("expected key=value, got '{l}'"))
                })?;
                let (k, v) = (k.trim(), v.trim());
                match k.to_ascii_lowercase().as_str() {
                    "name" => sys.name = Some(unquote(v).to_string()),
                    "type" => {
                        sys.kind = Some(
                            unquote(v)
                                .parse()
                                .map_err(|e: FuzzyError| FisFileError::at(line, e.to_string()))?,
                        )
                    }
                    "version" => sys.version = Some(unquote(v).to_string()),
                    "numinputs" => {
                        sys.num_inputs = Some((parse_count(v, line, "NumInputs")?, line))
                    }
                    "numoutputs" => {
                        sys.num_outputs = Some((parse_count(v, line, "NumOutputs")?, line))
                    }
                    "numrules" => sys.num_rules = Some((parse_count(v, line, "NumRules")?, line)),
                    "andmethod" => {
                        sys.and = Some(unquote(v).to_string());
                        sys.methods_line[0] = line;
                    }
                    "ormethod" => {
                        sys.or = Some(unquote(v).to_string());
                        sys.methods_line[1] = line;
                    }
                    "impmethod" => {
                        sys.imp = Some(unquote(v).to_string());
                        sys.methods_line[2] = line;
                    }
                    "aggmethod" => {
                        sys.agg = Some(unquote(v).to_string());
                        sys.methods_line[3] = line;
                    }
                    "defuzzmethod" => sys.defuzz = Some((unquote(v).to_string(), line)),
                    "defuzzpoints" => {
                        sys.points = Some((parse_count(v, line, "DefuzzPoints")?, line))
                    }
                    _ => {
                        return Err(FisFileError::at(
                            line,
                            format!("unknown key '{k}' in [System]"),
                        ));
                    }
                }
            }
            Section::Input(k) | Section::Output(k) => {
                let vs = match section {
                    Section::Input(_) => inputs[k - 1].as_mut(),
                    _ => outputs[k - 1].as_mut(),
                }
                .expect("section was created when its header was read");
                let (key, v) = l.split_once('=').ok_or_else(|| {
                    FisFileError::at(line, format!("expected key=value, got '{l}'"))
                })?;
                let key = key.trim();
                let lower = key.to_ascii_lowercase();
                match lower.as_str() {
                    "name" => vs.name = Some(unquote(v).to_string()),
                    "range" => {
                        let r = parse_list(v, line, "Range")?;
                        if r.len() != 2 {
                            return Err(FisFileError::at(
                                line,
                                format!("Range needs 2 numbers, got {}", r.len()),
                            ));
                        }
                        vs.range = Some((r[0], r[1]));
                    }
                    "nummfs" => vs.num_mfs = Some((parse_count(v, line, "NumMFs")?, line)),
                    _ => {
                        let idx = lower
                            .strip_prefix("mf")
                            .and_then(|n| n.trim().parse::<usize>().ok())
                            .ok_or_else(|| {
                                FisFileError::at(line, format!("unknown key '{key}'"))
                            })?;
                        let (name, kind, params) = parse_mf(v, line)?;
                        vs.mfs.push((idx, line, name, kind, params));
                    }
                }
            }
        }
    }

    if !seen_system {
        return Err(FisFileError::at(last_line, "missing [System] section"));
    }
    let need = |o: Option<(usize, usize)>, key: &str| {
        o.ok_or_else(|| FisFileError::at(sys.line, format!("[System]: missing {key}")))
    };
    let (n_in, n_in_line) = need(sys.num_inputs, "NumInputs")?;
    let (n_out, n_out_line) = need(sys.num_outputs, "NumOutputs")?;
    let (n_rules, n_rules_line) = need(sys.num_rules, "NumRules")?;
    if inputs.len() > n_in {
        let l = inputs[n_in..]
            .iter()
            .flatten()
            .map(|v| v.line)
            .next()
            .unwrap_or(n_in_line);
        return Err(FisFileError::at(
            l,
            format!("section [Input{}] but NumInputs={n_in}", inputs.len()),
        ));
    }
    if outputs.len() > n_out {
        let l = outputs[n_out..]
            .iter()
            .flatten()
            .map(|v| v.line)
            .next()
            .unwrap_or(n_out_line);
        return Err(FisFileError::at(
            l,
            format!("section [Output{}] but NumOutputs={n_out}", outputs.len()),
        ));
    }
    inputs.resize_with(n_in, || None);
    outputs.resize_with(n_out, || None);
    let ins = build_vars(inputs, "Input", n_in_line)?;
    let outs = build_vars(outputs, "Output", n_out_line)?;
    if !seen_rules && n_rules > 0 {
        return Err(FisFileError::at(
            last_line,
            format!("missing [Rules] section (NumRules={n_rules})"),
        ));
    }
    if rules.len() != n_rules {
        let l = rules.get(n_rules).map(|r| r.0).unwrap_or(last_line);
        return Err(FisFileError::at(
            l,
            format!(
                "NumRules={n_rules} (line {n_rules_line}) but {} rules are listed",
                rules.len()
            ),
        ));
    }
    let rule_lines: Vec<usize> = rules.iter().map(|r| r.0).collect();
    let parsed_rules = rules
        .iter()
        .map(|(line, t)| parse_rule(t, *line, n_in, n_out))
        .collect::<Result<Vec<_>, _>>()?;

    let kind = sys.kind.unwrap_or(FisKind::Mamdani);
    let mut def = match kind {
        FisKind::Mamdani => FisDefinition::mamdani(""),
        FisKind::Sugeno => FisDefinition::sugeno(""),
    };
    def.name = sys.name.clone().unwrap_or_default();
    if let Some(v) = &sys.version {
        def.version = v.clone();
    }
    let method_err =
        |i: usize| move |e: FuzzyError| FisFileError::at(sys.methods_line[i], e.to_string());
    if let Some(m) = &sys.and {
        def.and_method = m.parse().map_err(method_err(0))?;
    }
    if let Some(m) = &sys.or {
        def.or_method = m.parse().map_err(method_err(1))?;
    }
    if let Some(m) = &sys.imp {
        def.implication = m.parse().map_err(method_err(2))?;
    }
    if let Some(m) = &sys.agg {
        def.aggregation = m.parse().map_err(method_err(3))?;
    }
    if let Some((m, line)) = &sys.defuzz {
        def.defuzz = m
            .parse::<Defuzz>()
            .map_err(|e| FisFileError::at(*line, e.to_string()))?;
    }
    if let Some((n, line)) = sys.points {
        if def.defuzz.points().is_none() || n < 2 {
            return Err(FisFileError::at(
                line,
                format!("DefuzzPoints={n} needs a sampled DefuzzMethod and at least 2 points"),
            ));
        }
        def.defuzz = def.defuzz.with_points(n);
    }
    def.rules = parsed_rules;
    Fis::new(FisDefinition {
        inputs: ins.iter().map(|v| v.0.clone()).collect(),
        outputs: outs.iter().map(|v| v.0.clone()).collect(),
        ..def.clone()
    })
    .map_err(|e| locate(e, &sys, &ins, &outs, &rule_lines))?;
    def.inputs = ins.into_iter().map(|v| v.0).collect();
    def.outputs = outs.into_iter().map(|v| v.0).collect();
    Ok(def)
}

fn put_var(
    list: &mut Vec<Option<VarSection>>,
    k: usize,
    line: usize,
    what: &str,
) -> Result<(), FisFileError> {
    if list.len() < k {
        list.resize_with(k, || None);
    }
    if list[k - 1].is_some() {
        return Err(FisFileError::at(line, format!("[{what}{k}] appears twice")));
    }
    list[k - 1] = Some(VarSection {
        line,
        name: None,
        range: None,
        num_mfs: None,
        mfs: Vec::new(),
    });
    Ok(())
}

/// Shortest round-trip decimal of a number (Rust's `Display` for f64).
fn num(x: f64) -> String {
    format!("{x}")
}

fn write_list(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|&x| num(x)).collect();
    format!("[{}]", parts.join(" "))
}

/// A name quoted for a .fis file (names never contain quotes: `Fis::new` rejects them).
fn quoted(s: &str) -> String {
    format!("'{s}'")
}

impl Fis {
    /// Parses MATLAB `.fis` text.
    pub fn from_fis_str(text: &str) -> Result<Fis, FisFileError> {
        let def = parse(text)?;
        Fis::new(def).map_err(|e| FisFileError::at(0, e.to_string()))
    }

    /// Reads a MATLAB `.fis` file.
    pub fn read_file(path: &Path) -> Result<Fis, FisFileError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| FisFileError::at(0, format!("cannot read: {e}")).in_file(path))?;
        Self::from_fis_str(&text).map_err(|e| e.in_file(path))
    }

    /// The system as MATLAB `.fis` text. `centroid_exact` and a point count other than 101
    /// are written as `DefuzzMethod='centroid_exact'` / `DefuzzPoints=N` (extensions that
    /// MATLAB does not know).
    pub fn to_fis_string(&self) -> String {
        let d = &self.def;
        let mut s = String::new();
        let _ = writeln!(s, "[System]");
        let _ = writeln!(s, "Name={}", quoted(&d.name));
        let _ = writeln!(s, "Type='{}'", d.kind);
        let _ = writeln!(s, "Version={}", d.version);
        let _ = writeln!(s, "NumInputs={}", d.inputs.len());
        let _ = writeln!(s, "NumOutputs={}", d.outputs.len());
        let _ = writeln!(s, "NumRules={}", d.rules.len());
        let _ = writeln!(s, "AndMethod='{}'", d.and_method);
        let _ = writeln!(s, "OrMethod='{}'", d.or_method);
        let _ = writeln!(s, "ImpMethod='{}'", d.implication);
        let _ = writeln!(s, "AggMethod='{}'", d.aggregation);
        let _ = writeln!(s, "DefuzzMethod='{}'", d.defuzz.name());
        if let Some(n) = d.defuzz.points()
            && n != MATLAB_POINTS
        {
            let _ = writeln!(s, "DefuzzPoints={n}");
        }
        for (label, vars) in [("Input", &d.inputs), ("Output", &d.outputs)] {
            for (i, v) in vars.iter().enumerate() {
                let _ = writeln!(s);
                let _ = writeln!(s, "[{label}{}]", i + 1);
                let _ = writeln!(s, "Name={}", quoted(&v.name));
                let _ = writeln!(s, "Range={}", write_list(&[v.range.0, v.range.1]));
                let _ = writeln!(s, "NumMFs={}", v.mfs.len());
                for (k, m) in v.mfs.iter().enumerate() {
                    let _ = writeln!(
                        s,
                        "MF{}={}:'{}',{}",
                        k + 1,
                        quoted(&m.name),
                        m.mf.kind(),
                        write_list(&m.mf.params())
                    );
                }
            }
        }
        let _ = writeln!(s);
        let _ = writeln!(s, "[Rules]");
        for r in &d.rules {
            let a: Vec<String> = r.antecedents.iter().map(|x| x.to_string()).collect();
            let c: Vec<String> = r.consequents.iter().map(|x| x.to_string()).collect();
            let conn = match r.connection {
                Connection::And => 1,
                Connection::Or => 2,
            };
            let _ = writeln!(
                s,
                "{}, {} ({}) : {conn}",
                a.join(" "),
                c.join(" "),
                num(r.weight)
            );
        }
        s
    }

    /// Writes the system as a MATLAB `.fis` file.
    pub fn write_file(&self, path: &Path) -> Result<(), FisFileError> {
        std::fs::write(path, self.to_fis_string())
            .map_err(|e| FisFileError::at(0, format!("cannot write: {e}")).in_file(path))
    }
}
