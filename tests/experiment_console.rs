//! What `stewart experiment` tells a user (issue 24): the Monte Carlo failures counted by
//! reason and the runaways, both recomputed here from `montecarlo.csv`; the summary table
//! printed last; `--controller`; and a copied config that finds its `.fis` files through
//! `[paths] base` or `--base`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn stewart() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stewart"))
}

/// Two scenarios, three controllers (one with a safety supervisor, one too weak to hold the
/// platform), 0.5 s runs, and disturbance amplitudes drawn from ×1, ×30 and ×1e5: the draws
/// complete, run away, stop at the supervisor or fail in the plant or the controller.
/// `fis` is the folder the `.fis` paths are written relative to or in.
fn experiment(fis: &str, montecarlo: bool) -> String {
    let mc = if montecarlo {
        r#"
[montecarlo]
runs = 12
seed = 3
[[montecarlo.vary]]
key = "disturbance[*].amplitude"
distribution = "choice"
values = [1.0, 30.0, 100000.0]
relative = true
"#
    } else {
        ""
    };
    format!(
        r#"
[simulation]
duration = 0.5
dt = 0.001
initial_pose = [0.0, 0.0, 0.25, 0.0, 0.0, 0.0]

[plant]
type = "stewart_platform"
base_radius = 0.20
platform_radius = 0.10
base_joint_spacing_deg = 20.0
platform_joint_spacing_deg = 100.0
mass = 1.1324
inertia = [0.003, 0.003, 0.005]
com_offset = [0.0, 0.0, 0.0]
gravity = 9.81
force_limit = 100.0

[metrics]
settle_time = 0.2

[reference]
type = "paper"

[[scenario]]
name = "rotational"
disturbance = [{{ component = "mx", start = 0.1, end = 0.4, amplitude = 0.05 }}]

[[scenario]]
name = "vertical"
disturbance = [{{ component = "fz", start = 0.1, end = 0.4, amplitude = 5.0 }}]

[[controllers]]
name = "SMC"
[controllers.controller]
type = "sliding_mode"
safety = {{ workspace_min = [-0.15, -0.15, 0.15, -0.75, -0.75, -0.75], workspace_max = [0.15, 0.15, 0.40, 0.75, 0.75, 0.75] }}
scheduler = {{ type = "fixed", alpha = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0], gamma = [50.0, 50.0, 50.0, 50.0, 50.0, 50.0] }}

[[controllers]]
name = "weak"
[controllers.controller]
type = "sliding_mode"
scheduler = {{ type = "fixed", alpha = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1], gamma = [0.1, 0.1, 0.1, 0.1, 0.1, 0.1] }}

[[controllers]]
name = "alphaGamma"
[controllers.controller]
type = "sliding_mode"
scheduler = {{ type = "fuzzy", alpha_fis = "{fis}paper_alpha.fis", gamma_fis = "{fis}paper_gamma.fis" }}
{mc}
"#
    )
}

fn fis_dir() -> String {
    format!("{}/configs/fis/", env!("CARGO_MANIFEST_DIR"))
}

/// Runs `stewart experiment` with stdout and stderr into one file (so their order is kept)
/// and returns the output and that text.
fn run_merged(config: &Path, out: &Path, extra: &[&str], cwd: &Path) -> (Output, String) {
    let log = out.with_extension("log");
    let file = std::fs::File::create(&log).unwrap();
    let o = stewart()
        .current_dir(cwd)
        .args(["experiment", "--config"])
        .arg(config)
        .arg("--out")
        .arg(out)
        .args(extra)
        .stdout(Stdio::from(file.try_clone().unwrap()))
        .stderr(Stdio::from(file))
        .output()
        .unwrap();
    (o, std::fs::read_to_string(&log).unwrap())
}

fn rows(csv: &Path) -> Vec<BTreeMap<String, String>> {
    let mut r = csv::Reader::from_path(csv).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|rec| {
            header
                .iter()
                .cloned()
                .zip(rec.unwrap().iter().map(String::from))
                .collect()
        })
        .collect()
}

fn num(row: &BTreeMap<String, String>, key: &str) -> f64 {
    row[key]
        .parse()
        .unwrap_or_else(|_| panic!("{key} = {:?}", row[key]))
}

/// The kind of a failure as the docs define it: the text before the first `:` without
/// ` at t = … s`, and for "… failed" the cause after it the same way, numbers as `…`.
fn kind(status: &str) -> String {
    let part = |p: &str| {
        let p = p.split(" at t = ").next().unwrap().trim();
        let mut out = String::new();
        let mut in_number = false;
        for c in p.chars() {
            let digit = c.is_ascii_digit() || in_number && c == '.';
            if digit && !in_number {
                out.push('…');
            } else if !digit {
                out.push(c);
            }
            in_number = digit;
        }
        out
    };
    let mut parts = status.split(':');
    let head = part(parts.next().unwrap());
    match parts.next() {
        Some(cause) if head.ends_with("failed") => format!("{head}: {}", part(cause)),
        _ => head,
    }
}

#[test]
fn the_failure_summary_and_the_runaways_agree_with_montecarlo_csv() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("mc.toml");
    std::fs::write(&config, experiment(&fis_dir(), true)).unwrap();
    let out = dir.path().join("out");
    let (o, text) = run_merged(&config, &out, &[], dir.path());
    assert!(o.status.success(), "{text}");
    let r = rows(&out.join("montecarlo.csv"));
    assert_eq!(r.len(), 2 * 3 * 12);

    // Failures by kind, from the CSV.
    let failed: Vec<&BTreeMap<String, String>> = r.iter().filter(|x| x["status"] != "ok").collect();
    let mut by_kind: BTreeMap<String, u64> = BTreeMap::new();
    for x in &failed {
        *by_kind.entry(kind(&x["status"])).or_default() += 1;
    }
    assert!(
        by_kind.len() >= 2,
        "want several kinds of failure: {by_kind:?}"
    );
    assert!(by_kind.contains_key("safety stop"), "{by_kind:?}");
    let head = format!("{} of {} draws failed, by reason:", failed.len(), r.len());
    assert!(text.contains(&head), "{text}");
    let width = failed.len().to_string().len();
    for (k, n) in &by_kind {
        assert!(
            text.contains(&format!("\n  {n:>width$}  {k}\n")),
            "{k}: {n}\n{text}"
        );
    }
    // The first five named, in the CSV's order, and the rest counted.
    for x in failed.iter().take(5) {
        let line = format!(
            "  {}/{}/draw {}: {}\n",
            x["scenario"], x["controller"], x["draw"], x["status"]
        );
        assert!(text.contains(&line), "{line}\n{text}");
    }
    let sixth = failed[5];
    assert!(!text.contains(&format!(
        "{}/{}/draw {}: ",
        sixth["scenario"], sixth["controller"], sixth["draw"]
    )));
    let more = format!(
        "  {} more in {}",
        failed.len() - 5,
        out.join("montecarlo.csv").display()
    );
    assert!(text.contains(&more), "{more}\n{text}");

    // Runaways: completed, RMS e xyz after the settle time above 0.1 m or J above 500.
    let mut runaways: BTreeMap<(String, String), u64> = BTreeMap::new();
    for x in &r {
        let key = (x["scenario"].clone(), x["controller"].clone());
        let n = runaways.entry(key).or_default();
        if x["status"] != "ok" {
            assert_eq!(x["runaway"], "", "a failed draw is no runaway: {x:?}");
            continue;
        }
        assert!(num(x, "settled_samples") > 0.0);
        let away = num(x, "cost") > 500.0 || num(x, "rms_e_translation_settled") > 0.1;
        assert_eq!(x["runaway"], away.to_string(), "{x:?}");
        *n += u64::from(away);
    }
    let total: u64 = runaways.values().sum();
    assert!(
        total > 0 && total < (r.len() - failed.len()) as u64,
        "{runaways:?}"
    );
    assert!(
        text.contains(&format!("({} failed, {total} runaway)", failed.len())),
        "{text}"
    );

    // The table is last, one row per scenario × controller with its counts.
    let table_at = text
        .find("scenario    controller")
        .expect("the table's header");
    assert!(table_at > text.find(&head).unwrap());
    assert!(table_at > text.find("wrote ").unwrap());
    let table: Vec<&str> = text[table_at..].lines().collect();
    assert_eq!(table.len(), 1 + 6, "nothing after the table: {text}");
    let md = std::fs::read_to_string(out.join("montecarlo.md")).unwrap();
    for ((s, c), n) in &runaways {
        let fails = failed
            .iter()
            .filter(|x| &x["scenario"] == s && &x["controller"] == c)
            .count();
        let row = table
            .iter()
            .find(|l| l.split_whitespace().take(2).eq([s.as_str(), c.as_str()]))
            .unwrap_or_else(|| panic!("{s}/{c} in\n{text}"));
        let cells: Vec<&str> = row.split_whitespace().collect();
        assert_eq!(
            cells[2..5],
            ["12", &fails.to_string(), &n.to_string()],
            "{row}"
        );
        // mean/p50/p95 of J beside each other.
        assert_eq!(cells[5].split('/').count(), 3, "{row}");
        assert!(
            md.contains(&format!("| {c} | J | 12 | {fails} | {n} |")),
            "{md}"
        );
    }
    // montecarlo.md counts the same failures.
    assert!(md.contains(&format!("{head}\n")), "{md}");
    for (k, n) in &by_kind {
        assert!(md.contains(&format!("| {k} | {n} |")), "{md}");
    }
    assert!(md.contains(&format!("{} more in `montecarlo.csv`.", failed.len() - 5)));
}

#[test]
fn controller_keeps_exactly_those_rows() {
    let dir = tempfile::tempdir().unwrap();
    // A plain experiment: metrics.csv.
    let plain = dir.path().join("plain.toml");
    std::fs::write(&plain, experiment(&fis_dir(), false)).unwrap();
    let out = dir.path().join("plain");
    let (o, text) = run_merged(
        &plain,
        &out,
        &["--controller", "alphaGamma", "--controller", "SMC"],
        dir.path(),
    );
    assert!(o.status.success(), "{text}");
    let got: Vec<(String, String)> = rows(&out.join("metrics.csv"))
        .into_iter()
        .map(|x| (x["scenario"].clone(), x["controller"].clone()))
        .collect();
    let want: Vec<(String, String)> = ["rotational", "vertical"]
        .iter()
        .flat_map(|s| ["SMC", "alphaGamma"].map(|c| (s.to_string(), c.to_string())))
        .collect();
    assert_eq!(got, want);
    assert!(!out.join("rotational/weak").exists());

    // A Monte Carlo, whole and as a shard, with --scenario too.
    let mc = dir.path().join("mc.toml");
    std::fs::write(&mc, experiment(&fis_dir(), true)).unwrap();
    for (name, extra) in [("mc", vec![]), ("shard", vec!["--shard", "1/2"])] {
        let out = dir.path().join(name);
        let mut args = vec!["--controller", "weak", "--scenario", "vertical"];
        args.extend(extra);
        let (o, text) = run_merged(&mc, &out, &args, dir.path());
        assert!(o.status.success(), "{text}");
        let r = rows(&out.join("montecarlo.csv"));
        assert_eq!(r.len(), if name == "mc" { 12 } else { 6 }, "{name}");
        assert!(
            r.iter()
                .all(|x| x["controller"] == "weak" && x["scenario"] == "vertical"),
            "{name}"
        );
    }

    // An unknown name lists the known ones.
    let (o, text) = run_merged(
        &mc,
        &dir.path().join("bad"),
        &["--controller", "SMC", "--controller", "nope"],
        dir.path(),
    );
    assert!(!o.status.success());
    assert!(
        text.contains("no controller `nope`; known: SMC, weak, alphaGamma"),
        "{text}"
    );
}

/// `from/fis/` holds the `.fis` files; the config names them as `fis/…`, relative to its
/// folder `from`. The copy lives in `elsewhere/copies` and runs from `elsewhere/cwd`.
fn copied_config(dir: &Path, paths: &str) -> PathBuf {
    let from = dir.join("from");
    std::fs::create_dir_all(from.join("fis")).unwrap();
    for f in ["paper_alpha.fis", "paper_gamma.fis"] {
        std::fs::copy(format!("{}{f}", fis_dir()), from.join("fis").join(f)).unwrap();
    }
    let text = format!("{paths}\n{}", experiment("fis/", false));
    std::fs::write(from.join("experiment.toml"), &text).unwrap();
    let copies = dir.join("elsewhere/copies");
    std::fs::create_dir_all(&copies).unwrap();
    std::fs::create_dir_all(dir.join("elsewhere/cwd")).unwrap();
    let copy = copies.join("copy.toml");
    std::fs::copy(from.join("experiment.toml"), &copy).unwrap();
    copy
}

#[test]
fn a_copied_config_finds_its_fis_files_from_another_folder() {
    let dir = tempfile::tempdir().unwrap();
    let cwd = dir.path().join("elsewhere/cwd");
    let only = ["--controller", "alphaGamma", "--scenario", "vertical"];

    // Without [paths] the copy does not find them, and the error says against what it
    // resolved and how to point elsewhere.
    let copy = copied_config(dir.path(), "");
    let (o, text) = run_merged(
        Path::new("../copies/copy.toml"),
        &cwd.join("o1"),
        &only,
        &cwd,
    );
    assert!(!o.status.success());
    assert!(
        text.contains("file not found: ../copies/fis/paper_alpha.fis"),
        "{text}"
    );
    assert!(
        text.contains("relative paths resolve against ../copies"),
        "{text}"
    );
    assert!(
        text.contains("[paths] base") && text.contains("--base DIR"),
        "{text}"
    );

    // --base DIR (relative to the working folder) finds them.
    let (o, text) = run_merged(
        Path::new("../copies/copy.toml"),
        &cwd.join("o2"),
        &[&only[..], &["--base", "../../from"]].concat(),
        &cwd,
    );
    assert!(o.status.success(), "{text}");
    let metrics = std::fs::read_to_string(cwd.join("o2/metrics.csv")).unwrap();

    // So does [paths] base, relative to the copy's folder, written before the copy.
    std::fs::remove_file(&copy).unwrap();
    copied_config(dir.path(), "[paths]\nbase = \"../../from\"\n");
    let (o, text) = run_merged(
        Path::new("../copies/copy.toml"),
        &cwd.join("o3"),
        &only,
        &cwd,
    );
    assert!(o.status.success(), "{text}");
    assert_eq!(
        std::fs::read_to_string(cwd.join("o3/metrics.csv")).unwrap(),
        metrics
    );
    // The run's config.toml repeats it from anywhere (absolute paths, no [paths]).
    let run = std::fs::read_to_string(cwd.join("o3/vertical/alphaGamma/config.toml")).unwrap();
    assert!(!run.contains("[paths]"), "{run}");
    let again = stewart()
        .current_dir(dir.path())
        .args(["simulate", "--config"])
        .arg(cwd.join("o3/vertical/alphaGamma/config.toml"))
        .arg("--out")
        .arg(dir.path().join("again"))
        .output()
        .unwrap();
    assert!(
        again.status.success(),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );

    // A base that is no folder names what it resolved against.
    std::fs::remove_file(&copy).unwrap();
    copied_config(dir.path(), "[paths]\nbase = \"../nowhere\"\n");
    let (o, text) = run_merged(
        Path::new("../copies/copy.toml"),
        &cwd.join("o4"),
        &only,
        &cwd,
    );
    assert!(!o.status.success());
    assert!(
        text.contains("paths.base: folder not found: ../copies/../nowhere (`../nowhere` resolved against the config file's folder ../copies)"),
        "{text}"
    );
}

/// The `config.toml` written beside a run is a copy of its config in another folder: its
/// `from` files (a nominal model here) are written as absolute paths, as its `.fis` files
/// are, so it repeats the run from anywhere.
#[test]
fn a_runs_config_toml_finds_its_from_files_from_another_folder() {
    let dir = tempfile::tempdir().unwrap();
    let config =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/identify/loop-identified.toml");
    assert!(
        std::fs::read_to_string(&config)
            .unwrap()
            .contains("from = \"model.toml\"")
    );
    let simulate = |config: &Path, out: &Path| {
        let o = stewart()
            .current_dir(dir.path())
            .args(["simulate", "--config"])
            .arg(config)
            .args(["--duration", "0.05", "--out"])
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let first = dir.path().join("first");
    simulate(&config, &first);
    let written = std::fs::read_to_string(first.join("config.toml")).unwrap();
    let model = std::path::absolute(config.parent().unwrap().join("model.toml")).unwrap();
    assert!(
        written.contains(&format!("from = {:?}", model.display().to_string())),
        "{written}"
    );
    let again = dir.path().join("again");
    simulate(Path::new("first/config.toml"), &again);
    assert_eq!(
        std::fs::read(first.join("trajectory.csv")).unwrap(),
        std::fs::read(again.join("trajectory.csv")).unwrap()
    );
}
