//! The general fuzzy inference system: its plain-data definition, validation, and the
//! evaluation plan precomputed once when a system is built.

use crate::errors::{FuzzyError, clip};
use crate::limits::{
    MAX_ABS_VALUE, MAX_INPUTS, MAX_MFS, MAX_OUTPUT_SAMPLES, MAX_OUTPUTS, MAX_POINTS, MAX_RULES,
};
use crate::membership::MembershipFunction;
use crate::operators::{AggMethod, AndMethod, Defuzz, FisKind, ImpMethod, OrMethod};

/// A named membership function of a variable.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedMf {
    /// Linguistic term, e.g. `NB`.
    pub name: String,
    /// The function.
    pub mf: MembershipFunction,
}

impl NamedMf {
    /// A named membership function.
    pub fn new(name: impl Into<String>, mf: MembershipFunction) -> Self {
        Self {
            name: name.into(),
            mf,
        }
    }
}

/// An input or output variable: name, range and membership functions.
#[derive(Debug, Clone, PartialEq)]
pub struct Variable {
    /// Variable name, e.g. `e_dot`.
    pub name: String,
    /// Range [lo, hi]; inputs are clamped to it, outputs are sampled over it.
    pub range: (f64, f64),
    /// The membership (or Sugeno output) functions, in file order (index 1 is the first).
    pub mfs: Vec<NamedMf>,
}

impl Variable {
    /// A variable with its membership functions.
    pub fn new(name: impl Into<String>, range: (f64, f64), mfs: Vec<NamedMf>) -> Self {
        Self {
            name: name.into(),
            range,
            mfs,
        }
    }
}

/// How the antecedents of a rule are combined.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Connection {
    /// AND (`: 1` in a .fis file).
    And,
    /// OR (`: 2`).
    Or,
}

/// A rule in MATLAB's index form: per input/output a 1-based MF index, 0 = don't care / none,
/// negative = NOT.
#[derive(Debug, Clone, PartialEq)]
pub struct Rule {
    /// One index per input.
    pub antecedents: Vec<i32>,
    /// One index per output.
    pub consequents: Vec<i32>,
    /// Weight in [0, 1] multiplying the firing strength.
    pub weight: f64,
    /// AND or OR of the antecedents.
    pub connection: Connection,
}

impl Rule {
    /// An AND rule with weight 1.
    pub fn and(antecedents: Vec<i32>, consequents: Vec<i32>) -> Self {
        Self {
            antecedents,
            consequents,
            weight: 1.0,
            connection: Connection::And,
        }
    }
}

/// The plain data of a fuzzy inference system (what a `.fis` file holds).
#[derive(Debug, Clone, PartialEq)]
pub struct FisDefinition {
    /// System name.
    pub name: String,
    /// Mamdani or Sugeno.
    pub kind: FisKind,
    /// The file format version string (MATLAB writes `1.0`).
    pub version: String,
    /// Fuzzy AND.
    pub and_method: AndMethod,
    /// Fuzzy OR.
    pub or_method: OrMethod,
    /// Implication.
    pub implication: ImpMethod,
    /// Aggregation.
    pub aggregation: AggMethod,
    /// Defuzzification.
    pub defuzz: Defuzz,
    /// Input variables.
    pub inputs: Vec<Variable>,
    /// Output variables.
    pub outputs: Vec<Variable>,
    /// Rules.
    pub rules: Vec<Rule>,
}

impl FisDefinition {
    /// An empty Mamdani definition with MATLAB's defaults (min, max, min, max, centroid).
    pub fn mamdani(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            kind: FisKind::Mamdani,
            version: "1.0".into(),
            and_method: AndMethod::Min,
            or_method: OrMethod::Max,
            implication: ImpMethod::Min,
            aggregation: AggMethod::Max,
            defuzz: Defuzz::default(),
            inputs: Vec::new(),
            outputs: Vec::new(),
            rules: Vec::new(),
        }
    }

    /// An empty Sugeno definition with MATLAB's defaults (prod, probor, prod, sum, wtaver).
    pub fn sugeno(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            kind: FisKind::Sugeno,
            version: "1.0".into(),
            and_method: AndMethod::Prod,
            or_method: OrMethod::Probor,
            implication: ImpMethod::Prod,
            aggregation: AggMethod::Sum,
            defuzz: Defuzz::WtAver,
            inputs: Vec::new(),
            outputs: Vec::new(),
            rules: Vec::new(),
        }
    }
}

/// Per input of the grid fast path: the MF peaks in increasing order and their MF indices.
#[derive(Debug, Clone)]
pub(crate) struct PartitionInput {
    pub peaks: Vec<f64>,
    pub order: Vec<usize>,
    /// trimf parameters in peak order.
    pub tri: Vec<[f64; 3]>,
}

/// The grid fast path: inputs are trimf partitions (at most two adjacent sets are non-zero at
/// any x) and all rules are AND rules with positive antecedents, so only the rules of the
/// (≤ 2ⁿ) cells of active MFs can fire.
#[derive(Debug, Clone)]
pub(crate) struct GridPlan {
    pub inputs: Vec<PartitionInput>,
    pub strides: Vec<usize>,
    /// Rules of cell i are `cell_rules[cell_start[i]..cell_start[i + 1]]`, as (index, weight).
    pub cell_start: Vec<u32>,
    pub cell_rules: Vec<(u32, f64)>,
}

/// Linear pieces of one output's MFs for the exact centroid.
#[derive(Debug, Clone)]
pub(crate) struct ExactPlan {
    /// Sorted breakpoints (range ends and MF vertices inside the range).
    pub bounds: Vec<f64>,
    /// `(alpha, beta)` of μ = alpha + beta·x per interval (row) and MF (column).
    pub lines: Vec<(f64, f64)>,
    /// Per interval, bit m set when MF m is not identically zero there (MFs 64+ always set).
    pub masks: Vec<u64>,
    /// Set when the output MFs are a triangle partition (see [`TrianglePartition`]).
    pub partition: Option<TrianglePartition>,
}

/// Output MFs that are trimf sets with peaks b₀ < b₁ < … on the range ends and each foot on the
/// neighbouring peak (50 % overlap): on interval [bₖ, bₖ₊₁] exactly MF k falls as 1 − t and
/// MF k + 1 rises as t, t = (x − bₖ)/(bₖ₊₁ − bₖ).
#[derive(Debug, Clone)]
pub(crate) struct TrianglePartition {
    /// Per interval: left end bₖ, width bₖ₊₁ − bₖ, falling MF index, rising MF index.
    pub intervals: Vec<(f64, f64, u32, u32)>,
}

/// The triangle partition of `v`'s MFs, if they form one.
fn triangle_partition(v: &Variable) -> Option<TrianglePartition> {
    let mut tri: Vec<(usize, [f64; 3])> = Vec::with_capacity(v.mfs.len());
    for (i, m) in v.mfs.iter().enumerate() {
        match m.mf {
            MembershipFunction::Trimf(p) => tri.push((i, p)),
            _ => return None,
        }
    }
    if tri.len() < 2 || tri.len() > u32::MAX as usize {
        return None;
    }
    tri.sort_by(|a, b| a.1[1].total_cmp(&b.1[1]));
    let n = tri.len();
    if tri[0].1[1] != v.range.0 || tri[n - 1].1[1] != v.range.1 {
        return None;
    }
    let mut intervals = Vec::with_capacity(n - 1);
    for w in tri.windows(2) {
        let ((i, [_, b0, c0]), (k, [a1, b1, _])) = (w[0], w[1]);
        if !(b0 < b1 && c0 == b1 && a1 == b0) {
            return None;
        }
        intervals.push((b0, b1 - b0, i as u32, k as u32));
    }
    Some(TrianglePartition { intervals })
}

/// Precomputed data of one output.
#[derive(Debug, Clone)]
pub(crate) struct OutputPlan {
    /// Sample points (Mamdani sampled methods).
    pub xs: Vec<f64>,
    /// μ of each MF at the sample points, MF-major (`n_mfs × xs.len()`).
    pub samples: Vec<f64>,
    /// Half-open index range of the non-zero samples of each MF.
    pub support: Vec<(usize, usize)>,
    /// Exact-centroid data.
    pub exact: Option<ExactPlan>,
    /// Sampled path over a triangle partition: per interval between peaks, the half-open
    /// sample range and its (falling, rising) MFs, every other MF sampling to exactly 0 there.
    pub sample_pairs: Option<Vec<(usize, usize, u32, u32)>>,
}

/// Everything precomputed at build time.
#[derive(Debug, Clone)]
pub(crate) struct Plan {
    pub outputs: Vec<OutputPlan>,
    /// Rule consequents, rule-major (`n_rules × n_outputs`).
    pub consequents: Vec<i32>,
    pub grid: Option<GridPlan>,
    /// Implication min and aggregation max with no NOT consequents: rules sharing a
    /// consequent combine into one clip level.
    pub clip_max: bool,
    pub max_mfs_in: usize,
    pub max_mfs_out: usize,
    pub max_points: usize,
    /// Upper bound on the implied sets of one output for the exact centroid (0: not used).
    pub exact_sets: usize,
}

/// A validated Mamdani or Sugeno fuzzy inference system with MATLAB semantics.
#[derive(Debug, Clone)]
pub struct Fis {
    pub(crate) def: FisDefinition,
    pub(crate) plan: Plan,
}

impl PartialEq for Fis {
    fn eq(&self, other: &Self) -> bool {
        self.def == other.def
    }
}

/// Names must survive a `.fis` round trip: no quotes, comment characters or control characters.
fn check_name(name: &str) -> Result<(), FuzzyError> {
    if let Some(ch) = name
        .chars()
        .find(|&c| c == '\'' || c == '#' || c == '%' || c.is_control())
    {
        return Err(FuzzyError::InvalidName {
            name: name.to_string(),
            reason: format!("contains {ch:?}"),
        });
    }
    if name.trim() != name {
        return Err(FuzzyError::InvalidName {
            name: name.to_string(),
            reason: "has leading or trailing spaces".into(),
        });
    }
    Ok(())
}

fn check_range(v: &Variable) -> Result<(), FuzzyError> {
    check_name(&v.name)?;
    for m in &v.mfs {
        check_name(&m.name)?;
    }
    let (lo, hi) = v.range;
    let bounded = |x: f64| x.abs() <= MAX_ABS_VALUE;
    if !(bounded(lo) && bounded(hi) && lo < hi && (hi - lo).is_finite()) {
        return Err(FuzzyError::InvalidRange {
            variable: v.name.clone(),
            lo,
            hi,
        });
    }
    if v.mfs.is_empty() {
        return Err(FuzzyError::NoMembershipFunctions {
            variable: v.name.clone(),
        });
    }
    too_large("membership functions of a variable", v.mfs.len(), MAX_MFS)?;
    for m in &v.mfs {
        m.mf.validate(&m.name)?;
    }
    Ok(())
}

/// `Err(TooLarge)` when `value` exceeds `limit`.
fn too_large(what: &'static str, value: usize, limit: usize) -> Result<(), FuzzyError> {
    if value > limit {
        return Err(FuzzyError::TooLarge { what, value, limit });
    }
    Ok(())
}

fn validate(def: &FisDefinition) -> Result<(), FuzzyError> {
    check_name(&def.name)?;
    if def.inputs.is_empty() || def.outputs.is_empty() {
        return Err(FuzzyError::EmptySystem {
            inputs: def.inputs.len(),
            outputs: def.outputs.len(),
        });
    }
    too_large("inputs", def.inputs.len(), MAX_INPUTS)?;
    too_large("outputs", def.outputs.len(), MAX_OUTPUTS)?;
    too_large("rules", def.rules.len(), MAX_RULES)?;
    for v in &def.inputs {
        check_range(v)?;
        if let Some(m) = v.mfs.iter().find(|m| m.mf.is_sugeno_output()) {
            return Err(FuzzyError::MembershipNotAllowed {
                variable: v.name.clone(),
                mf: m.name.clone(),
                kind: m.mf.kind(),
                context: "input",
            });
        }
    }
    for v in &def.outputs {
        check_output(def, v)?;
    }
    for (i, r) in def.rules.iter().enumerate() {
        check_rule(def, i + 1, r)?;
    }
    check_defuzz(def, def.defuzz)
}

/// An output variable: its range, and MFs of the system's kind.
fn check_output(def: &FisDefinition, v: &Variable) -> Result<(), FuzzyError> {
    check_range(v)?;
    for m in &v.mfs {
        let ok = match def.kind {
            FisKind::Mamdani => !m.mf.is_sugeno_output(),
            FisKind::Sugeno => m.mf.is_sugeno_output(),
        };
        if !ok {
            return Err(FuzzyError::MembershipNotAllowed {
                variable: v.name.clone(),
                mf: m.name.clone(),
                kind: m.mf.kind(),
                context: match def.kind {
                    FisKind::Mamdani => "mamdani output",
                    FisKind::Sugeno => "sugeno output",
                },
            });
        }
        if let MembershipFunction::Linear(c) = &m.mf
            && c.len() != def.inputs.len() + 1
        {
            return Err(FuzzyError::InvalidMembership {
                mf: m.name.clone(),
                kind: "linear",
                reason: format!(
                    "needs {} coefficients (one per input and a constant), got {}",
                    def.inputs.len() + 1,
                    c.len()
                ),
            });
        }
    }
    Ok(())
}

/// Rule number `rule` (1-based): lengths, weight and indices.
fn check_rule(def: &FisDefinition, rule: usize, r: &Rule) -> Result<(), FuzzyError> {
    let bad = |reason: String| Err(FuzzyError::InvalidRule { rule, reason });
    if r.antecedents.len() != def.inputs.len() {
        return bad(format!(
            "has {} antecedents for {} inputs",
            r.antecedents.len(),
            def.inputs.len()
        ));
    }
    if r.consequents.len() != def.outputs.len() {
        return bad(format!(
            "has {} consequents for {} outputs",
            r.consequents.len(),
            def.outputs.len()
        ));
    }
    if !(r.weight.is_finite() && (0.0..=1.0).contains(&r.weight)) {
        return bad(format!("weight {} is outside [0, 1]", r.weight));
    }
    if r.antecedents.iter().all(|&a| a == 0) {
        return bad("has no antecedent (all indices are 0)".into());
    }
    for (k, (&a, v)) in r.antecedents.iter().zip(&def.inputs).enumerate() {
        if a.unsigned_abs() as usize > v.mfs.len() {
            return bad(format!(
                "antecedent {} = {a}: input '{}' has {} membership functions",
                k + 1,
                clip(&v.name),
                v.mfs.len()
            ));
        }
    }
    for (k, (&c, v)) in r.consequents.iter().zip(&def.outputs).enumerate() {
        if c.unsigned_abs() as usize > v.mfs.len() {
            return bad(format!(
                "consequent {} = {c}: output '{}' has {} membership functions",
                k + 1,
                clip(&v.name),
                v.mfs.len()
            ));
        }
        if c < 0 && def.kind == FisKind::Sugeno {
            return bad(format!(
                "consequent {} = {c}: a Sugeno output cannot be negated",
                k + 1
            ));
        }
    }
    Ok(())
}

fn check_defuzz(def: &FisDefinition, d: Defuzz) -> Result<(), FuzzyError> {
    let bad = |reason: &str| {
        Err(FuzzyError::IncompatibleDefuzz {
            method: d.to_string(),
            reason: reason.to_string(),
        })
    };
    match def.kind {
        FisKind::Sugeno if !d.is_sugeno() => bad("a Sugeno system needs wtaver or wtsum"),
        FisKind::Mamdani if d.is_sugeno() => bad("wtaver and wtsum are for Sugeno systems"),
        _ => {
            if let Some(n) = d.points() {
                if n < 2 {
                    return bad("needs at least 2 output samples");
                }
                too_large("defuzzification points", n, MAX_POINTS)?;
                if def.kind == FisKind::Mamdani {
                    let samples = def
                        .outputs
                        .iter()
                        .map(|v| n.saturating_mul(v.mfs.len()))
                        .fold(0usize, usize::saturating_add);
                    too_large(
                        "output samples (points x membership functions)",
                        samples,
                        MAX_OUTPUT_SAMPLES,
                    )?;
                }
            }
            if d == Defuzz::CentroidExact {
                if def.aggregation == AggMethod::Probor {
                    return bad("probor aggregation is not piecewise linear");
                }
                for v in &def.outputs {
                    if let Some(m) = v.mfs.iter().find(|m| !m.mf.is_piecewise_linear()) {
                        return Err(FuzzyError::IncompatibleDefuzz {
                            method: d.to_string(),
                            reason: format!(
                                "output '{}' set '{}' is {}, not piecewise linear (trimf/trapmf)",
                                v.name,
                                m.name,
                                m.mf.kind()
                            ),
                        });
                    }
                }
            }
            Ok(())
        }
    }
}

/// MATLAB `linspace(lo, hi, n)`.
pub(crate) fn linspace(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    let step = (hi - lo) / (n - 1) as f64;
    let mut xs: Vec<f64> = (0..n).map(|k| lo + k as f64 * step).collect();
    xs[n - 1] = hi;
    xs
}

/// Most inputs of a system on the grid fast path.
const GRID_MAX_INPUTS: usize = 16;

fn grid_plan(def: &FisDefinition) -> Option<GridPlan> {
    let simple_rules = def
        .rules
        .iter()
        .all(|r| r.connection == Connection::And && r.antecedents.iter().all(|&a| a > 0));
    // The fast path visits 2ⁿ combinations of active sets per evaluation.
    if !simple_rules || def.inputs.len() > GRID_MAX_INPUTS {
        return None;
    }
    let mut inputs = Vec::with_capacity(def.inputs.len());
    for v in &def.inputs {
        let mut tri: Vec<(usize, [f64; 3])> = Vec::with_capacity(v.mfs.len());
        for (i, m) in v.mfs.iter().enumerate() {
            match m.mf {
                MembershipFunction::Trimf(p) => tri.push((i, p)),
                _ => return None,
            }
        }
        tri.sort_by(|a, b| a.1[1].total_cmp(&b.1[1]));
        let n = tri.len();
        for j in 0..n {
            let [a, b, c] = tri[j].1;
            if j + 1 < n && !(b < tri[j + 1].1[1] && c <= tri[j + 1].1[1]) {
                return None;
            }
            if j > 0 && a < tri[j - 1].1[1] {
                return None;
            }
        }
        inputs.push(PartitionInput {
            peaks: tri.iter().map(|t| t.1[1]).collect(),
            order: tri.iter().map(|t| t.0).collect(),
            tri: tri.iter().map(|t| t.1).collect(),
        });
    }
    let mut strides = Vec::with_capacity(def.inputs.len());
    let mut cells = 1usize;
    for v in &def.inputs {
        strides.push(cells);
        cells = cells.checked_mul(v.mfs.len())?;
        if cells > 1 << 16 {
            return None;
        }
    }
    let cell_of = |r: &Rule| -> usize {
        r.antecedents
            .iter()
            .zip(&strides)
            .map(|(&a, &s)| (a as usize - 1) * s)
            .sum()
    };
    let mut counts = vec![0u32; cells + 1];
    for r in &def.rules {
        counts[cell_of(r) + 1] += 1;
    }
    for i in 0..cells {
        counts[i + 1] += counts[i];
    }
    let mut fill = counts.clone();
    let mut cell_rules = vec![(0u32, 0.0); def.rules.len()];
    for (ri, r) in def.rules.iter().enumerate() {
        let c = cell_of(r);
        cell_rules[fill[c] as usize] = (ri as u32, r.weight);
        fill[c] += 1;
    }
    Some(GridPlan {
        inputs,
        strides,
        cell_start: counts,
        cell_rules,
    })
}

fn exact_plan(v: &Variable) -> ExactPlan {
    let (lo, hi) = v.range;
    let mut bounds = vec![lo, hi];
    for m in &v.mfs {
        bounds.extend(m.mf.vertices().into_iter().filter(|&x| x > lo && x < hi));
    }
    bounds.sort_by(f64::total_cmp);
    bounds.dedup();
    let mut lines = Vec::with_capacity((bounds.len() - 1) * v.mfs.len());
    let mut masks = Vec::with_capacity(bounds.len() - 1);
    for w in bounds.windows(2) {
        let (p, q) = (w[0], w[1]);
        // Sample strictly inside the interval: the MFs are linear there, and this avoids the
        // jump of a degenerate (a == b) trimf at its peak.
        let (u, t) = (p + (q - p) / 3.0, p + 2.0 * (q - p) / 3.0);
        let mut mask = 0u64;
        for (k, m) in v.mfs.iter().enumerate() {
            let (mu, mt) = (m.mf.eval(u), m.mf.eval(t));
            let beta = (mt - mu) / (t - u);
            let alpha = mu - beta * u;
            if k >= 64 || alpha != 0.0 || beta != 0.0 {
                mask |= 1u64 << k.min(63);
            }
            lines.push((alpha, beta));
        }
        masks.push(mask);
    }
    ExactPlan {
        bounds,
        lines,
        masks,
        partition: triangle_partition(v),
    }
}

/// The sample ranges of the intervals of a triangle partition (the last one closed at the
/// range end), if `v` is one and every MF outside an interval's pair samples to 0 in it.
fn sample_pairs(
    v: &Variable,
    xs: &[f64],
    samples: &[f64],
) -> Option<Vec<(usize, usize, u32, u32)>> {
    if xs.is_empty() {
        return None;
    }
    let tp = triangle_partition(v)?;
    let n = xs.len();
    let last = tp.intervals.len() - 1;
    let mut pairs = Vec::with_capacity(tp.intervals.len());
    for (i, &(p, _, fall, rise)) in tp.intervals.iter().enumerate() {
        let start = xs.partition_point(|&x| x < p);
        let end = if i == last {
            n
        } else {
            let next = tp.intervals[i + 1].0;
            xs.partition_point(|&x| x < next)
        };
        for m in 0..v.mfs.len() {
            if m != fall as usize
                && m != rise as usize
                && samples[m * n + start..m * n + end]
                    .iter()
                    .any(|&y| y != 0.0)
            {
                return None;
            }
        }
        pairs.push((start, end, fall, rise));
    }
    (pairs.first()?.0 == 0 && pairs.windows(2).all(|w| w[0].1 == w[1].0)).then_some(pairs)
}

pub(crate) fn build_plan(def: &FisDefinition) -> Plan {
    let points = def.defuzz.points();
    let outputs = def
        .outputs
        .iter()
        .map(|v| {
            let (xs, samples, support) = match (def.kind, points) {
                (FisKind::Mamdani, Some(n)) => {
                    let xs = linspace(v.range.0, v.range.1, n);
                    let mut samples = Vec::with_capacity(n * v.mfs.len());
                    let mut support = Vec::with_capacity(v.mfs.len());
                    for m in &v.mfs {
                        let start = samples.len();
                        samples.extend(xs.iter().map(|&x| m.mf.eval(x)));
                        let s = &samples[start..];
                        let first = s.iter().position(|&y| y != 0.0);
                        let last = s.iter().rposition(|&y| y != 0.0);
                        support.push(match (first, last) {
                            (Some(f), Some(l)) => (f, l + 1),
                            _ => (0, 0),
                        });
                    }
                    (xs, samples, support)
                }
                _ => (Vec::new(), Vec::new(), Vec::new()),
            };
            let exact = (def.defuzz == Defuzz::CentroidExact).then(|| exact_plan(v));
            let sample_pairs = sample_pairs(v, &xs, &samples);
            OutputPlan {
                xs,
                samples,
                support,
                exact,
                sample_pairs,
            }
        })
        .collect();
    let negated = def
        .rules
        .iter()
        .any(|r| r.consequents.iter().any(|&c| c < 0));
    Plan {
        outputs,
        consequents: def
            .rules
            .iter()
            .flat_map(|r| r.consequents.iter().copied())
            .collect(),
        grid: grid_plan(def),
        clip_max: def.implication == ImpMethod::Min
            && def.aggregation == AggMethod::Max
            && !negated,
        max_mfs_in: def.inputs.iter().map(|v| v.mfs.len()).max().unwrap_or(0),
        max_mfs_out: def.outputs.iter().map(|v| v.mfs.len()).max().unwrap_or(0),
        max_points: points.unwrap_or(0),
        exact_sets: if def.defuzz == Defuzz::CentroidExact {
            if def.aggregation == AggMethod::Max {
                2 * def.outputs.iter().map(|v| v.mfs.len()).max().unwrap_or(0)
            } else {
                def.rules.len()
            }
        } else {
            0
        },
    }
}

impl Fis {
    /// Validates a definition and precomputes its evaluation plan.
    pub fn new(def: FisDefinition) -> Result<Self, FuzzyError> {
        validate(&def)?;
        let plan = build_plan(&def);
        Ok(Self { def, plan })
    }

    /// The plain data of the system.
    pub fn definition(&self) -> &FisDefinition {
        &self.def
    }

    /// Gives the plain data back (e.g. to edit and rebuild).
    pub fn into_definition(self) -> FisDefinition {
        self.def
    }

    /// System name.
    pub fn name(&self) -> &str {
        &self.def.name
    }

    /// Mamdani or Sugeno.
    pub fn kind(&self) -> FisKind {
        self.def.kind
    }

    /// The defuzzification method in use.
    pub fn defuzz(&self) -> Defuzz {
        self.def.defuzz
    }

    /// Switches the defuzzification method (e.g. to [`Defuzz::CentroidExact`] or N points).
    pub fn set_defuzz(&mut self, defuzz: Defuzz) -> Result<(), FuzzyError> {
        check_defuzz(&self.def, defuzz)?;
        self.def.defuzz = defuzz;
        self.plan = build_plan(&self.def);
        Ok(())
    }

    /// The same system with another defuzzification method.
    pub fn with_defuzz(mut self, defuzz: Defuzz) -> Result<Self, FuzzyError> {
        self.set_defuzz(defuzz)?;
        Ok(self)
    }

    /// Input variables.
    pub fn inputs(&self) -> &[Variable] {
        &self.def.inputs
    }

    /// Output variables.
    pub fn outputs(&self) -> &[Variable] {
        &self.def.outputs
    }

    /// Rules.
    pub fn rules(&self) -> &[Rule] {
        &self.def.rules
    }

    /// Input names in order.
    pub fn input_names(&self) -> Vec<&str> {
        self.def.inputs.iter().map(|v| v.name.as_str()).collect()
    }

    /// Output names in order.
    pub fn output_names(&self) -> Vec<&str> {
        self.def.outputs.iter().map(|v| v.name.as_str()).collect()
    }

    /// Range of input `i` (panics if `i >= num_inputs()`, like slice indexing).
    pub fn input_range(&self, i: usize) -> (f64, f64) {
        self.def.inputs[i].range
    }

    /// Range of output `i` (panics if `i >= num_outputs()`, like slice indexing).
    pub fn output_range(&self, i: usize) -> (f64, f64) {
        self.def.outputs[i].range
    }

    /// True when evaluation uses the grid fast path (trimf partitions, AND rules), which
    /// visits only the ≤ 2ⁿ rule cells of the active input sets.
    pub fn uses_grid_fast_path(&self) -> bool {
        self.plan.grid.is_some()
    }
}
