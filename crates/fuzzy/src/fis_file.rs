//! MATLAB `.fis` files: reading (tolerant of `#`/`%` comments, blank lines, spaces around
//! `=`, `:` and `,`, and a UTF-8 byte-order mark) and writing (MATLAB's layout; write → read
//! round-trips exactly).
//!
//! The reader takes the text line by line, with one function per section (`[System]`,
//! `[InputN]`/`[OutputN]`, `[Rules]`), then assembles and validates the system; every error
//! names its line. Sizes are checked against [`crate::limits`] on the line that states them,
//! before anything is sized by them: `NumInputs` ≤ [`MAX_INPUTS`], `NumOutputs` ≤
//! [`MAX_OUTPUTS`], `NumMFs` ≤ [`MAX_MFS`], `NumRules` ≤ [`MAX_RULES`], `DefuzzPoints` in
//! 2..=[`MAX_POINTS`], at most [`MAX_MF_PARAMS`] numbers in a list, range bounds and MF
//! parameters at most [`MAX_ABS_VALUE`] in magnitude, and files of at most
//! [`MAX_FIS_FILE_BYTES`] bytes.

use crate::errors::{FisFileError, FuzzyError, clip};
use crate::limits::{
    MAX_ABS_VALUE, MAX_FIS_FILE_BYTES, MAX_INPUTS, MAX_MF_PARAMS, MAX_MFS, MAX_OUTPUTS, MAX_POINTS,
    MAX_RULES,
};
use crate::membership::MembershipFunction;
use crate::operators::{Defuzz, FisKind, MATLAB_POINTS};
use crate::system::{Connection, Fis, FisDefinition, NamedMf, Rule, Variable};
use std::fmt::Write as _;
use std::io::Read as _;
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

/// `key=value` of a line, both trimmed.
fn key_value(line: usize, l: &str) -> Result<(&str, &str), FisFileError> {
    let (k, v) = l
        .split_once('=')
        .ok_or_else(|| FisFileError::at(line, format!("expected key=value, got '{}'", clip(l))))?;
    Ok((k.trim(), v.trim()))
}

fn parse_f64(s: &str, line: usize, what: &str) -> Result<f64, FisFileError> {
    let t = s.trim();
    let v: f64 = t
        .parse()
        .map_err(|_| FisFileError::at(line, format!("{what}: '{}' is not a number", clip(t))))?;
    if !v.is_finite() {
        return Err(FisFileError::at(
            line,
            format!("{what}: '{}' is not finite", clip(t)),
        ));
    }
    Ok(v)
}

/// A count `what=s` of at most `limit`.
fn parse_count(s: &str, line: usize, what: &str, limit: usize) -> Result<usize, FisFileError> {
    let t = unquote(s);
    let over = || {
        FisFileError::at(
            line,
            format!("{what}={} exceeds the limit of {limit}", clip(t)),
        )
    };
    match t.parse::<usize>() {
        Ok(n) if n <= limit => Ok(n),
        Ok(_) => Err(over()),
        // Digits only, but too many for a usize.
        Err(_) if !t.is_empty() && t.bytes().all(|b| b.is_ascii_digit()) => Err(over()),
        Err(_) => Err(FisFileError::at(
            line,
            format!("{what}: '{}' is not a non-negative integer", clip(s.trim())),
        )),
    }
}

/// Numbers of a `[a b c]` list (spaces and/or commas between them), at most
/// [`MAX_MF_PARAMS`].
fn parse_list(s: &str, line: usize, what: &str) -> Result<Vec<f64>, FisFileError> {
    let s = s.trim();
    let inner = s
        .strip_prefix('[')
        .and_then(|t| t.strip_suffix(']'))
        .ok_or_else(|| {
            FisFileError::at(
                line,
                format!("{what}: expected a [ ... ] list, got '{}'", clip(s)),
            )
        })?;
    let mut out = Vec::new();
    for t in inner
        .split(|c: char| c.is_whitespace() || c == ',' || c == ';')
        .filter(|t| !t.is_empty())
    {
        if out.len() == MAX_MF_PARAMS {
            return Err(FisFileError::at(
                line,
                format!("{what}: more numbers than the limit of {MAX_MF_PARAMS}"),
            ));
        }
        out.push(parse_f64(t, line, what)?);
    }
    Ok(out)
}

/// `Range=[lo hi]`, each bound at most [`MAX_ABS_VALUE`] in magnitude.
fn parse_range(v: &str, line: usize) -> Result<(f64, f64), FisFileError> {
    let r = parse_list(v, line, "Range")?;
    if r.len() != 2 {
        return Err(FisFileError::at(
            line,
            format!("Range needs 2 numbers, got {}", r.len()),
        ));
    }
    if let Some(x) = r.iter().find(|x| x.abs() > MAX_ABS_VALUE) {
        return Err(FisFileError::at(
            line,
            format!("Range: bound {x:e} exceeds the limit of {MAX_ABS_VALUE:e} in magnitude"),
        ));
    }
    Ok((r[0], r[1]))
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

/// A rule line `a1 .. an, c1 .. cm (w) : conn` of a system with `n_in` inputs and `n_out`
/// outputs.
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
                format!(
                    "rule: connection '{}' must be 1 (AND) or 2 (OR)",
                    clip(other)
                ),
            ));
        }
    };
    let nums: Result<Vec<i32>, _> = left
        .split(|c: char| c.is_whitespace() || c == ',')
        .filter(|t| !t.is_empty())
        .map(|t| {
            // MATLAB may write indices as 1.0; accept integral numbers only.
            let v: f64 = t.parse().map_err(|_| {
                FisFileError::at(line, format!("rule: '{}' is not an integer index", clip(t)))
            })?;
            if v.fract() != 0.0 || v.abs() > 1e6 {
                return Err(FisFileError::at(
                    line,
                    format!("rule: '{}' is not an integer index", clip(t)),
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

/// The `[System]` section as read: each value with its line.
#[derive(Default)]
struct SystemSection {
    line: usize,
    name: Option<String>,
    kind: Option<FisKind>,
    version: Option<String>,
    num_inputs: Option<(usize, usize)>,
    num_outputs: Option<(usize, usize)>,
    num_rules: Option<(usize, usize)>,
    /// AND, OR, implication and aggregation method names, with their lines.
    methods: [Option<(String, usize)>; 4],
    defuzz: Option<(String, usize)>,
    points: Option<(usize, usize)>,
}

/// An `[InputN]` or `[OutputN]` section as read.
struct VarSection {
    line: usize,
    name: Option<String>,
    range: Option<(f64, f64)>,
    num_mfs: Option<(usize, usize)>,
    /// (index, line, name, kind, params)
    mfs: Vec<(usize, usize, String, String, Vec<f64>)>,
}

/// The section the reader is in.
#[derive(Default, Clone, Copy)]
enum Section {
    #[default]
    None,
    System,
    Input(usize),
    Output(usize),
    Rules,
}

/// Where a variable and its MFs were defined, to attribute a validation error to a line.
struct VarLines {
    name: String,
    line: usize,
    mfs: Vec<(String, usize)>,
}

/// The reader's state: the sections read so far.
#[derive(Default)]
struct Reader<'a> {
    sys: SystemSection,
    seen_system: bool,
    inputs: Vec<Option<VarSection>>,
    outputs: Vec<Option<VarSection>>,
    rules: Vec<(usize, &'a str)>,
    seen_rules: bool,
    section: Section,
    last_line: usize,
}

impl<'a> Reader<'a> {
    /// Reads one non-empty line `l` (comment stripped, trimmed) at 1-based `line`.
    fn line(&mut self, line: usize, l: &'a str) -> Result<(), FisFileError> {
        if let Some(head) = l.strip_prefix('[') {
            return self.header(line, l, head);
        }
        match self.section {
            Section::None => Err(FisFileError::at(line, "text before the first section")),
            Section::Rules => {
                if self.rules.len() == MAX_RULES {
                    return Err(FisFileError::at(
                        line,
                        format!("more rules than the limit of {MAX_RULES}"),
                    ));
                }
                self.rules.push((line, l));
                Ok(())
            }
            Section::System => system_key(&mut self.sys, line, l),
            Section::Input(k) => variable_key(open_var(&mut self.inputs, k), line, l),
            Section::Output(k) => variable_key(open_var(&mut self.outputs, k), line, l),
        }
    }

    /// A section header `[...]`; `head` is the text after `[`.
    fn header(&mut self, line: usize, l: &str, head: &str) -> Result<(), FisFileError> {
        let Some(head) = head.strip_suffix(']') else {
            return Err(FisFileError::at(
                line,
                format!("section header '{}' has no closing ']'", clip(l)),
            ));
        };
        let head = head.trim().to_ascii_lowercase();
        self.section = if head == "system" {
            if self.seen_system {
                return Err(FisFileError::at(line, "[System] appears twice"));
            }
            self.seen_system = true;
            self.sys.line = line;
            Section::System
        } else if head == "rules" {
            if self.seen_rules {
                return Err(FisFileError::at(line, "[Rules] appears twice"));
            }
            self.seen_rules = true;
            Section::Rules
        } else if let Some(n) = head.strip_prefix("input") {
            let k = section_number(n, line, l, "Input", MAX_INPUTS)?;
            put_var(&mut self.inputs, k, line, "Input")?;
            Section::Input(k)
        } else if let Some(n) = head.strip_prefix("output") {
            let k = section_number(n, line, l, "Output", MAX_OUTPUTS)?;
            put_var(&mut self.outputs, k, line, "Output")?;
            Section::Output(k)
        } else {
            return Err(FisFileError::at(
                line,
                format!("unknown section '{}'", clip(l)),
            ));
        };
        Ok(())
    }

    /// Checks the counts against the sections read, and builds the system.
    fn finish(mut self) -> Result<Fis, FisFileError> {
        if !self.seen_system {
            return Err(FisFileError::at(self.last_line, "missing [System] section"));
        }
        let sys_line = self.sys.line;
        let need = |o: Option<(usize, usize)>, key: &str| {
            o.ok_or_else(|| FisFileError::at(sys_line, format!("[System]: missing {key}")))
        };
        let (n_in, n_in_line) = need(self.sys.num_inputs, "NumInputs")?;
        let (n_out, n_out_line) = need(self.sys.num_outputs, "NumOutputs")?;
        let (n_rules, n_rules_line) = need(self.sys.num_rules, "NumRules")?;
        no_extra_sections(&self.inputs, n_in, n_in_line, "Input", "NumInputs")?;
        no_extra_sections(&self.outputs, n_out, n_out_line, "Output", "NumOutputs")?;
        self.inputs.resize_with(n_in, || None);
        self.outputs.resize_with(n_out, || None);
        let (inputs, in_lines) = build_vars(self.inputs, "Input", n_in_line)?;
        let (outputs, out_lines) = build_vars(self.outputs, "Output", n_out_line)?;
        if !self.seen_rules && n_rules > 0 {
            return Err(FisFileError::at(
                self.last_line,
                format!("missing [Rules] section (NumRules={n_rules})"),
            ));
        }
        if self.rules.len() != n_rules {
            let l = self
                .rules
                .get(n_rules)
                .map(|r| r.0)
                .unwrap_or(self.last_line);
            return Err(FisFileError::at(
                l,
                format!(
                    "NumRules={n_rules} (line {n_rules_line}) but {} rules are listed",
                    self.rules.len()
                ),
            ));
        }
        let rules = self
            .rules
            .iter()
            .map(|&(line, t)| parse_rule(t, line, n_in, n_out))
            .collect::<Result<Vec<_>, _>>()?;
        let mut def = system_definition(&self.sys)?;
        def.inputs = inputs;
        def.outputs = outputs;
        def.rules = rules;
        let rule_lines: Vec<usize> = self.rules.iter().map(|r| r.0).collect();
        Fis::new(def).map_err(|e| locate(e, &self.sys, &in_lines, &out_lines, &rule_lines))
    }
}

/// The number N of a section `[InputN]`/`[OutputN]`, in 1..=`limit`.
fn section_number(
    n: &str,
    line: usize,
    l: &str,
    what: &str,
    limit: usize,
) -> Result<usize, FisFileError> {
    let k = n
        .trim()
        .parse::<usize>()
        .ok()
        .filter(|&k| k >= 1)
        .ok_or_else(|| FisFileError::at(line, format!("bad section number in '{}'", clip(l))))?;
    if k > limit {
        return Err(FisFileError::at(
            line,
            format!("section [{what}{k}] exceeds the limit of {limit} [{what}N] sections"),
        ));
    }
    Ok(k)
}

/// Opens section `[{what}k]`, an error if it was already read.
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

/// The section `k` opened by [`put_var`].
fn open_var(list: &mut [Option<VarSection>], k: usize) -> &mut VarSection {
    list[k - 1]
        .as_mut()
        .expect("section was created when its header was read")
}

/// A `key=value` line of `[System]`.
fn system_key(sys: &mut SystemSection, line: usize, l: &str) -> Result<(), FisFileError> {
    let (k, v) = key_value(line, l)?;
    let method = |i: usize, sys: &mut SystemSection| {
        sys.methods[i] = Some((unquote(v).to_string(), line));
    };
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
            sys.num_inputs = Some((parse_count(v, line, "NumInputs", MAX_INPUTS)?, line))
        }
        "numoutputs" => {
            sys.num_outputs = Some((parse_count(v, line, "NumOutputs", MAX_OUTPUTS)?, line))
        }
        "numrules" => sys.num_rules = Some((parse_count(v, line, "NumRules", MAX_RULES)?, line)),
        "andmethod" => method(0, sys),
        "ormethod" => method(1, sys),
        "impmethod" => method(2, sys),
        "aggmethod" => method(3, sys),
        "defuzzmethod" => sys.defuzz = Some((unquote(v).to_string(), line)),
        "defuzzpoints" => {
            sys.points = Some((parse_count(v, line, "DefuzzPoints", MAX_POINTS)?, line))
        }
        _ => {
            return Err(FisFileError::at(
                line,
                format!("unknown key '{}' in [System]", clip(k)),
            ));
        }
    }
    Ok(())
}

/// A `key=value` line of `[InputN]` or `[OutputN]`.
fn variable_key(vs: &mut VarSection, line: usize, l: &str) -> Result<(), FisFileError> {
    let (key, v) = key_value(line, l)?;
    let lower = key.to_ascii_lowercase();
    match lower.as_str() {
        "name" => vs.name = Some(unquote(v).to_string()),
        "range" => vs.range = Some(parse_range(v, line)?),
        "nummfs" => vs.num_mfs = Some((parse_count(v, line, "NumMFs", MAX_MFS)?, line)),
        _ => {
            let idx = lower
                .strip_prefix("mf")
                .and_then(|n| n.trim().parse::<usize>().ok())
                .ok_or_else(|| FisFileError::at(line, format!("unknown key '{}'", clip(key))))?;
            if idx > MAX_MFS || vs.mfs.len() == MAX_MFS {
                return Err(FisFileError::at(
                    line,
                    format!(
                        "MF{idx}: more membership functions than the limit of {MAX_MFS} per variable"
                    ),
                ));
            }
            let (name, kind, params) = parse_mf(v, line)?;
            vs.mfs.push((idx, line, name, kind, params));
        }
    }
    Ok(())
}

/// An error when a section `[{what}N]` has N beyond `count`, the `key` stated on `key_line`.
fn no_extra_sections(
    list: &[Option<VarSection>],
    count: usize,
    key_line: usize,
    what: &str,
    key: &str,
) -> Result<(), FisFileError> {
    if list.len() <= count {
        return Ok(());
    }
    let l = list[count..]
        .iter()
        .flatten()
        .map(|v| v.line)
        .next()
        .unwrap_or(key_line);
    Err(FisFileError::at(
        l,
        format!("section [{what}{}] but {key}={count}", list.len()),
    ))
}

/// The variables of the `[{what}N]` sections, and where each was defined.
fn build_vars(
    secs: Vec<Option<VarSection>>,
    what: &str,
    count_line: usize,
) -> Result<(Vec<Variable>, Vec<VarLines>), FisFileError> {
    let mut vars = Vec::with_capacity(secs.len());
    let mut lines = Vec::with_capacity(secs.len());
    for (i, s) in secs.into_iter().enumerate() {
        let label = format!("{what}{}", i + 1);
        let s =
            s.ok_or_else(|| FisFileError::at(count_line, format!("missing section [{label}]")))?;
        let (v, l) = build_var(s, &label)?;
        vars.push(v);
        lines.push(l);
    }
    Ok((vars, lines))
}

/// The variable of section `[label]`.
fn build_var(s: VarSection, label: &str) -> Result<(Variable, VarLines), FisFileError> {
    let missing = |key: &str| FisFileError::at(s.line, format!("[{label}]: missing {key}"));
    let name = s.name.clone().ok_or_else(|| missing("Name"))?;
    let range = s.range.ok_or_else(|| missing("Range"))?;
    let (n_mfs, n_line) = s.num_mfs.ok_or_else(|| missing("NumMFs"))?;
    // n_mfs <= MAX_MFS: checked when NumMFs was read.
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
    let mut mf_lines = Vec::with_capacity(n_mfs);
    let mut list = Vec::with_capacity(n_mfs);
    for (k, m) in mfs.into_iter().enumerate() {
        let (line, m) = m.ok_or_else(|| {
            FisFileError::at(
                n_line,
                format!("[{label}]: NumMFs={n_mfs} but MF{} is missing", k + 1),
            )
        })?;
        mf_lines.push((m.name.clone(), line));
        list.push(m);
    }
    let lines = VarLines {
        name: name.clone(),
        line: s.line,
        mfs: mf_lines,
    };
    Ok((Variable::new(name, range, list), lines))
}

/// The definition's name, type and methods from `[System]` (no variables or rules yet).
fn system_definition(sys: &SystemSection) -> Result<FisDefinition, FisFileError> {
    let mut def = match sys.kind.unwrap_or(FisKind::Mamdani) {
        FisKind::Mamdani => FisDefinition::mamdani(""),
        FisKind::Sugeno => FisDefinition::sugeno(""),
    };
    def.name = sys.name.clone().unwrap_or_default();
    if let Some(v) = &sys.version {
        def.version = v.clone();
    }
    let at = |line: usize| move |e: FuzzyError| FisFileError::at(line, e.to_string());
    let [and, or, imp, agg] = &sys.methods;
    if let Some((m, line)) = and {
        def.and_method = m.parse().map_err(at(*line))?;
    }
    if let Some((m, line)) = or {
        def.or_method = m.parse().map_err(at(*line))?;
    }
    if let Some((m, line)) = imp {
        def.implication = m.parse().map_err(at(*line))?;
    }
    if let Some((m, line)) = agg {
        def.aggregation = m.parse().map_err(at(*line))?;
    }
    if let Some((m, line)) = &sys.defuzz {
        def.defuzz = m.parse::<Defuzz>().map_err(at(*line))?;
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
    Ok(def)
}

/// Maps a build error of the whole system to the most specific line we know.
fn locate(
    err: FuzzyError,
    sys: &SystemSection,
    ins: &[VarLines],
    outs: &[VarLines],
    rule_lines: &[usize],
) -> FisFileError {
    let line = match &err {
        FuzzyError::InvalidRule { rule, .. } => rule_lines.get(rule - 1).copied().unwrap_or(0),
        FuzzyError::InvalidRange { variable, .. }
        | FuzzyError::NoMembershipFunctions { variable }
        | FuzzyError::MembershipNotAllowed { variable, .. } => ins
            .iter()
            .chain(outs)
            .find(|v| &v.name == variable)
            .map(|v| v.line)
            .unwrap_or(0),
        FuzzyError::InvalidMembership { mf, .. } => ins
            .iter()
            .chain(outs)
            .find_map(|v| v.mfs.iter().find(|m| &m.0 == mf).map(|m| m.1))
            .unwrap_or(0),
        FuzzyError::IncompatibleDefuzz { .. } => {
            sys.defuzz.as_ref().map(|d| d.1).unwrap_or(sys.line)
        }
        _ => sys.line,
    };
    FisFileError::at(line, err.to_string())
}

/// Reads `.fis` text into a validated system.
fn parse(text: &str) -> Result<Fis, FisFileError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut reader = Reader::default();
    for (ln0, raw) in text.lines().enumerate() {
        let line = ln0 + 1;
        reader.last_line = line;
        let l = strip_comment(raw).trim();
        if !l.is_empty() {
            reader.line(line, l)?;
        }
    }
    reader.finish()
}

/// The text of the file at `path`, refused once past [`MAX_FIS_FILE_BYTES`] (so that an
/// endless stream such as `/dev/zero` is not read on).
fn read_capped(path: &Path) -> Result<String, String> {
    let file = crate::limits::open_input(path).map_err(|e| format!("cannot read: {e}"))?;
    let mut text = String::new();
    file.take(MAX_FIS_FILE_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(|e| format!("cannot read: {e}"))?;
    if text.len() as u64 > MAX_FIS_FILE_BYTES {
        return Err(format!(
            "larger than the limit of {} MiB for a .fis file",
            MAX_FIS_FILE_BYTES >> 20
        ));
    }
    Ok(text)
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

/// The `[System]` section.
fn write_system(s: &mut String, d: &FisDefinition) {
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
}

/// Section `[{label}{number}]` of variable `v`, after a blank line.
fn write_variable(s: &mut String, label: &str, number: usize, v: &Variable) {
    let _ = writeln!(s);
    let _ = writeln!(s, "[{label}{number}]");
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

/// The `[Rules]` section, after a blank line.
fn write_rules(s: &mut String, rules: &[Rule]) {
    let _ = writeln!(s);
    let _ = writeln!(s, "[Rules]");
    for r in rules {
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
}

impl Fis {
    /// Parses MATLAB `.fis` text (a leading UTF-8 byte-order mark is skipped).
    pub fn from_fis_str(text: &str) -> Result<Fis, FisFileError> {
        parse(text)
    }

    /// Reads a MATLAB `.fis` file of at most [`MAX_FIS_FILE_BYTES`] bytes.
    pub fn read_file(path: &Path) -> Result<Fis, FisFileError> {
        let text = read_capped(path).map_err(|reason| FisFileError::at(0, reason).in_file(path))?;
        Self::from_fis_str(&text).map_err(|e| e.in_file(path))
    }

    /// The system as MATLAB `.fis` text. `centroid_exact` and a point count other than 101
    /// are written as `DefuzzMethod='centroid_exact'` / `DefuzzPoints=N` (extensions that
    /// MATLAB does not know).
    pub fn to_fis_string(&self) -> String {
        let d = &self.def;
        let mut s = String::new();
        write_system(&mut s, d);
        for (label, vars) in [("Input", &d.inputs), ("Output", &d.outputs)] {
            for (i, v) in vars.iter().enumerate() {
                write_variable(&mut s, label, i + 1, v);
            }
        }
        write_rules(&mut s, &d.rules);
        s
    }

    /// Writes the system as a MATLAB `.fis` file.
    pub fn write_file(&self, path: &Path) -> Result<(), FisFileError> {
        std::fs::write(path, self.to_fis_string())
            .map_err(|e| FisFileError::at(0, format!("cannot write: {e}")).in_file(path))
    }
}
