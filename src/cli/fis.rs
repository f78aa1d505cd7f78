//! `stewart fis …`: evaluate, show, plot and export MATLAB `.fis` files (SPEC §6).

use anyhow::{Context, bail};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use stewart_fuzzy::errors::clip;
use stewart_fuzzy::limits::MAX_POINTS;
use stewart_fuzzy::{Connection, Defuzz, Fis, FuzzyInferenceSystem, paper};

/// Most grid points per axis of `fis surface` (a 1001 × 1001 grid is a million evaluations).
pub const MAX_GRID: usize = 1001;

/// Subcommands of `stewart fis`.
#[derive(clap::Subcommand)]
pub enum FisCommand {
    /// Evaluate FILE.fis on CSV rows from stdin (header row of input names); writes each row
    /// with the output columns appended to stdout.
    Eval(EvalArgs),
    /// Print the variables, membership functions and rules (as MATLAB's showrule does).
    Show(ShowArgs),
    /// Sample the control surface on a grid: DIR/surface_<output>.csv and .png.
    Surface(SurfaceArgs),
    /// Write one of the paper's gain systems as a MATLAB .fis file.
    Export(ExportArgs),
}

/// How to defuzzify, from the command line.
#[derive(clap::Args)]
pub struct DefuzzArgs {
    /// Samples of the discrete centroid (MATLAB: 101), in 2..=100000.
    #[arg(long, value_name = "N", value_parser = points_in_range)]
    points: Option<usize>,
    /// Use the exact centroid of the piecewise-linear output sets instead of sampling.
    #[arg(long, conflicts_with = "points")]
    exact: bool,
}

/// A count `text` in `lo..=hi`, for clap.
fn count_in(text: &str, lo: usize, hi: usize) -> Result<usize, String> {
    let n: usize = text
        .trim()
        .parse()
        .map_err(|_| format!("'{}' is not a whole number in {lo}..={hi}", clip(text)))?;
    if !(lo..=hi).contains(&n) {
        return Err(format!("{n} is outside {lo}..={hi}"));
    }
    Ok(n)
}

/// `--points`: 2..=[`MAX_POINTS`].
fn points_in_range(text: &str) -> Result<usize, String> {
    count_in(text, 2, MAX_POINTS)
}

/// `--grid`: 2..=[`MAX_GRID`].
fn grid_in_range(text: &str) -> Result<usize, String> {
    count_in(text, 2, MAX_GRID)
}

impl DefuzzArgs {
    fn apply(&self, fis: Fis) -> anyhow::Result<Fis> {
        let d = if self.exact {
            Defuzz::CentroidExact
        } else if let Some(n) = self.points {
            match fis.defuzz().points() {
                Some(_) => fis.defuzz().with_points(n),
                None => bail!(
                    "--points applies to sampled defuzzification; '{}' uses {}",
                    fis.name(),
                    fis.defuzz()
                ),
            }
        } else {
            return Ok(fis);
        };
        Ok(fis.with_defuzz(d)?)
    }
}

/// Arguments of `stewart fis eval`.
#[derive(clap::Args)]
pub struct EvalArgs {
    /// The MATLAB .fis file.
    file: PathBuf,
    #[command(flatten)]
    defuzz: DefuzzArgs,
}

/// Arguments of `stewart fis show`.
#[derive(clap::Args)]
pub struct ShowArgs {
    /// The MATLAB .fis file.
    file: PathBuf,
}

/// Arguments of `stewart fis surface`.
#[derive(clap::Args)]
pub struct SurfaceArgs {
    /// The MATLAB .fis file.
    file: PathBuf,
    /// Grid points per axis, in 2..=1001.
    #[arg(long, default_value_t = 41, value_parser = grid_in_range)]
    grid: usize,
    /// Output folder.
    #[arg(long)]
    out: PathBuf,
    #[command(flatten)]
    defuzz: DefuzzArgs,
}

/// Which paper system to export.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum PaperSystem {
    /// Sliding-surface slopes α, output range [1, 9].
    Alpha,
    /// Reaching gains Γ, output range [10, 90].
    Gamma,
}

/// Which rule table to export.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum TableChoice {
    /// The paper's tuned table (Table 1 for Γ, Table 2 for α).
    Paper,
    /// All consequents M: reproduces the conventional SMC gains.
    AllM,
}

/// Arguments of `stewart fis export`.
#[derive(clap::Args)]
pub struct ExportArgs {
    /// The system.
    #[arg(long)]
    system: PaperSystem,
    /// The rule table.
    #[arg(long, value_enum, default_value_t = TableChoice::Paper)]
    table: TableChoice,
    /// Output range LO,HI (default: SPEC §3, α [1, 9], Γ [10, 90]).
    #[arg(long, value_name = "LO,HI", allow_hyphen_values = true)]
    range: Option<String>,
    /// The .fis file to write.
    #[arg(long)]
    out: PathBuf,
}

/// Runs one `stewart fis` subcommand.
pub fn run(cmd: FisCommand) -> anyhow::Result<ExitCode> {
    match cmd {
        FisCommand::Eval(a) => eval(a),
        FisCommand::Show(a) => show(a),
        FisCommand::Surface(a) => surface(a),
        FisCommand::Export(a) => export(a),
    }
}

/// Reads a `.fis` file; an output whose sets cover less than its range is a warning.
fn read(path: &Path) -> anyhow::Result<Fis> {
    let fis = Fis::read_file(path)?;
    for short in stewart_fuzzy::coverage::short_outputs(&fis) {
        eprintln!("warning: {}: {short}", path.display());
    }
    Ok(fis)
}

fn eval(a: EvalArgs) -> anyhow::Result<ExitCode> {
    // The signal policy of long commands: on SIGINT/SIGTERM the rows done so far are flushed
    // and the command exits 130.
    stewart_sim::signals::install();
    let _clean = stewart_sim::signals::clean_stop();
    let fis = a.defuzz.apply(read(&a.file)?)?;
    let stdin = std::io::stdin();
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(true)
        .trim(csv::Trim::All)
        .from_reader(stdin.lock());
    let header = reader
        .headers()
        .context("reading the CSV header from stdin")?
        .clone();
    let mut columns = Vec::with_capacity(fis.num_inputs());
    for name in fis.input_names() {
        let found: Vec<usize> = header
            .iter()
            .enumerate()
            .filter(|(_, h)| *h == name)
            .map(|(i, _)| i)
            .collect();
        match found.as_slice() {
            [i] => columns.push(*i),
            [] => bail!(
                "the CSV header ({}) has no column '{name}' (the inputs of '{}' are {})",
                clip(&header.iter().collect::<Vec<_>>().join(",")),
                fis.name(),
                fis.input_names().join(",")
            ),
            _ => bail!("the CSV header has column '{name}' more than once"),
        }
    }
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    let mut fields: Vec<String> = header.iter().map(str::to_string).collect();
    fields.extend(fis.output_names().iter().map(|s| s.to_string()));
    writeln!(out, "{}", fields.join(","))?;
    let mut scratch = fis.new_scratch();
    let mut x = vec![0.0; fis.num_inputs()];
    let mut y = vec![0.0; fis.num_outputs()];
    for (row, rec) in reader.records().enumerate() {
        if stewart_sim::signals::received().is_some() {
            break;
        }
        let line = row + 2;
        let rec = match rec {
            // A read cut short by a signal ends the input.
            Err(_) if stewart_sim::signals::received().is_some() => break,
            other => other.with_context(|| format!("stdin line {line}"))?,
        };
        for (k, &c) in columns.iter().enumerate() {
            let text = rec.get(c).unwrap_or("");
            x[k] = text.parse().with_context(|| {
                format!(
                    "stdin line {line}, column '{}': '{}' is not a number",
                    &header[c],
                    clip(text)
                )
            })?;
        }
        fis.evaluate_into(&x, &mut y, &mut scratch)
            .with_context(|| format!("stdin line {line}"))?;
        let mut fields: Vec<String> = rec.iter().map(str::to_string).collect();
        fields.extend(y.iter().map(|v| format!("{v}")));
        writeln!(out, "{}", fields.join(","))?;
    }
    out.flush()?;
    if let Some(sig) = stewart_sim::signals::received() {
        eprintln!(
            "fis eval: interrupted by {}; the rows before it are written",
            stewart_sim::signals::name(sig)
        );
        return Ok(ExitCode::from(stewart_sim::signals::EXIT_INTERRUPTED));
    }
    Ok(ExitCode::SUCCESS)
}

/// The rules in MATLAB `showrule` verbose form, e.g.
/// `1. If (e is NB) and (e_dot is NB) then (gamma is M) (1)`.
pub fn rule_lines(fis: &Fis) -> Vec<String> {
    let d = fis.definition();
    d.rules
        .iter()
        .enumerate()
        .map(|(i, r)| {
            let term = |name: &str, mfs: &[stewart_fuzzy::NamedMf], idx: i32| {
                let m = &mfs[idx.unsigned_abs() as usize - 1].name;
                if idx < 0 {
                    format!("({name} is not {m})")
                } else {
                    format!("({name} is {m})")
                }
            };
            let ants: Vec<String> = r
                .antecedents
                .iter()
                .zip(&d.inputs)
                .filter(|(a, _)| **a != 0)
                .map(|(&a, v)| term(&v.name, &v.mfs, a))
                .collect();
            let cons: String = r
                .consequents
                .iter()
                .zip(&d.outputs)
                .filter(|(c, _)| **c != 0)
                .map(|(&c, v)| term(&v.name, &v.mfs, c))
                .collect();
            let joiner = match r.connection {
                Connection::And => " and ",
                Connection::Or => " or ",
            };
            format!(
                "{}. If {} then {} ({})",
                i + 1,
                ants.join(joiner),
                cons,
                r.weight
            )
        })
        .collect()
}

fn show(a: ShowArgs) -> anyhow::Result<ExitCode> {
    let fis = read(&a.file)?;
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    write_show(&mut out, &fis)?;
    out.flush()?;
    Ok(ExitCode::SUCCESS)
}

/// The text of `fis show`: methods, variables with their MFs, rules, and the rule table of a
/// paper system. An I/O error (e.g. a closed pipe) is returned as is.
fn write_show(out: &mut impl Write, fis: &Fis) -> std::io::Result<()> {
    let d = fis.definition();
    writeln!(
        out,
        "System '{}' ({}), {} rules",
        d.name,
        d.kind,
        d.rules.len()
    )?;
    writeln!(
        out,
        "  AND {}  OR {}  implication {}  aggregation {}  defuzzification {}",
        d.and_method, d.or_method, d.implication, d.aggregation, d.defuzz
    )?;
    for (label, vars) in [("Input", &d.inputs), ("Output", &d.outputs)] {
        for (i, v) in vars.iter().enumerate() {
            writeln!(
                out,
                "{label} {} '{}' on [{}, {}]",
                i + 1,
                v.name,
                v.range.0,
                v.range.1
            )?;
            for (k, m) in v.mfs.iter().enumerate() {
                let p: Vec<String> = m.mf.params().iter().map(|x| x.to_string()).collect();
                writeln!(
                    out,
                    "  {}. {} {} [{}]",
                    k + 1,
                    m.name,
                    m.mf.kind(),
                    p.join(" ")
                )?;
            }
        }
    }
    writeln!(out, "Rules")?;
    for l in rule_lines(fis) {
        writeln!(out, "{l}")?;
    }
    if let Some(t) = paper::rule_table(fis) {
        writeln!(out, "Rule table ({} by e and e_dot)", d.outputs[0].name)?;
        write!(out, "{}", paper::format_table(&t))?;
    }
    Ok(())
}

fn surface(a: SurfaceArgs) -> anyhow::Result<ExitCode> {
    let fis = a.defuzz.apply(read(&a.file)?)?;
    let files = crate::figures::surface::write_surface(&fis, a.grid, &a.out)?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    for f in files {
        writeln!(out, "{}", f.csv.display())?;
        writeln!(out, "{}", f.png.display())?;
    }
    out.flush()?;
    Ok(ExitCode::SUCCESS)
}

fn parse_range(text: &str) -> anyhow::Result<(f64, f64)> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    let [lo, hi] = parts.as_slice() else {
        bail!("--range expects LO,HI, got '{}'", clip(text));
    };
    let number = |t: &str| -> anyhow::Result<f64> {
        t.parse()
            .map_err(|_| anyhow::anyhow!("--range: '{}' is not a number", clip(t)))
    };
    let (lo, hi) = (number(lo)?, number(hi)?);
    Ok((lo, hi))
}

fn export(a: ExportArgs) -> anyhow::Result<ExitCode> {
    let (default_range, paper_table, build): (_, _, fn(_, _) -> _) = match a.system {
        PaperSystem::Alpha => (paper::ALPHA_RANGE, paper::ALPHA_TABLE, paper::alpha_system),
        PaperSystem::Gamma => (paper::GAMMA_RANGE, paper::GAMMA_TABLE, paper::gamma_system),
    };
    let table = match a.table {
        TableChoice::Paper => paper_table,
        TableChoice::AllM => paper::ALL_MEDIUM,
    };
    let range = match &a.range {
        Some(r) => parse_range(r)?,
        None => default_range,
    };
    let fis: Fis = build(range, &table)?;
    if let Some(dir) = a.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    fis.write_file(&a.out)?;
    let stdout = std::io::stdout();
    let mut out = stdout.lock();
    writeln!(out, "{}", a.out.display())?;
    out.flush()?;
    Ok(ExitCode::SUCCESS)
}
