//! `stewart experiment --shard K/N` and `stewart merge` (SPEC §15): shards run as separate
//! processes merge into the unsharded run's files byte for byte, draw i's row does not depend
//! on N, and bad shard sets and bad `--shard` values are refused with messages naming them.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn stewart() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stewart"))
}

/// Two scenarios (0.5 s), two controllers, and a `[montecarlo]` of `runs` draws with seed
/// `seed`, one in four with a disturbance the controllers cannot hold (a failed draw).
fn experiment(runs: u64, seed: u64) -> String {
    let fis = format!("{}/configs/fis", env!("CARGO_MANIFEST_DIR"));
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

[reference]
type = "paper"

[[scenario]]
name = "rotational"
disturbance = [
  {{ component = "mx", start = 0.1, end = 0.4, amplitude = 0.05 }},
  {{ component = "my", start = 0.1, end = 0.4, amplitude = 0.05 }},
]

[[scenario]]
name = "vertical"
disturbance = [{{ component = "fz", start = 0.1, end = 0.4, amplitude = 5.0 }}]

[[controllers]]
name = "SMC"
[controllers.controller]
type = "sliding_mode"
scheduler = {{ type = "fixed", alpha = [5.0, 5.0, 5.0, 5.0, 5.0, 5.0], gamma = [50.0, 50.0, 50.0, 50.0, 50.0, 50.0] }}

[[controllers]]
name = "alphaGamma"
[controllers.controller]
type = "sliding_mode"
scheduler = {{ type = "fuzzy", alpha_fis = "{fis}/paper_alpha.fis", gamma_fis = "{fis}/paper_gamma.fis" }}

[montecarlo]
runs = {runs}
seed = {seed}
[[montecarlo.vary]]
key = "plant.mass"
distribution = "uniform"
low = 0.85
high = 1.15
relative = true
[[montecarlo.vary]]
key = "plant.inertia[2]"
distribution = "normal"
mean = 0.005
std = 0.0002
[[montecarlo.vary]]
key = "disturbance[*].amplitude"
distribution = "choice"
values = [0.7, 1.0, 1.3, 100000.0]
relative = true
"#
    )
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

fn experiment_run(config: &Path, out: &Path, extra: &[&str]) -> Output {
    stewart()
        .args(["experiment", "--config"])
        .arg(config)
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap()
}

fn merge(shards: &[&Path], out: &Path) -> Output {
    stewart()
        .arg("merge")
        .args(shards)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

fn ok(o: &Output) {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// The stderr of a refused command (exit 1 or 2, no panic).
fn refused(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!o.status.success(), "accepted: {err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

/// Every file the unsharded run wrote at its root and per scenario (montecarlo.csv,
/// montecarlo.md, the figures), by path below `out`.
fn outputs(out: &Path, scenarios: &[&str]) -> Vec<PathBuf> {
    let mut files = vec![
        PathBuf::from("montecarlo.csv"),
        PathBuf::from("montecarlo.md"),
    ];
    for s in scenarios {
        let mut figures: Vec<PathBuf> = std::fs::read_dir(out.join(s))
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .filter(|n| n.to_string_lossy().starts_with("montecarlo_"))
            .map(|n| Path::new(s).join(n))
            .collect();
        figures.sort();
        assert_eq!(
            figures.len(),
            8,
            "{s}: the cost box plot, 6 envelopes and the trade-off"
        );
        files.extend(figures);
    }
    files
}

fn assert_same_files(a: &Path, b: &Path, scenarios: &[&str]) {
    for f in outputs(a, scenarios) {
        let (x, y) = (std::fs::read(a.join(&f)), std::fs::read(b.join(&f)));
        assert!(
            x.as_ref().unwrap()
                == y.as_ref()
                    .unwrap_or_else(|e| panic!("{}: {e}", f.display())),
            "{} differs",
            f.display()
        );
    }
}

/// The data lines of a montecarlo.csv (its header dropped).
fn csv_lines(out: &Path) -> Vec<String> {
    std::fs::read_to_string(out.join("montecarlo.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(String::from)
        .collect()
}

#[test]
fn three_shards_merge_into_the_unsharded_files_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(dir.path(), "experiment.toml", &experiment(7, 11));
    let whole = dir.path().join("whole");
    ok(&experiment_run(&cfg, &whole, &[]));
    let shards: Vec<PathBuf> = (1..=3)
        .map(|k| dir.path().join(format!("shard-{k}")))
        .collect();
    for (k, s) in shards.iter().enumerate() {
        let o = experiment_run(&cfg, s, &["--shard", &format!("{}/3", k + 1)]);
        ok(&o);
        let said = String::from_utf8_lossy(&o.stdout);
        assert!(said.contains(&format!("shard {}/3", k + 1)), "{said}");
        for f in ["shard.toml", "shard-draws.jsonl", "montecarlo.csv"] {
            assert!(s.join(f).is_file(), "{}: {f}", s.display());
        }
        assert!(!s.join("montecarlo.md").exists());
    }
    let lines = csv_lines(&whole);
    // 2 scenarios × 2 controllers × 7 draws, some failed: the failures merge too.
    assert_eq!(lines.len(), 28);
    assert!(lines.iter().any(|l| l.ends_with(",ok")));
    assert!(lines.iter().any(|l| !l.ends_with(",ok")), "no failed draw");
    // Each shard's own montecarlo.csv holds the whole run's rows of its draws (i mod 3 = K − 1).
    for (k, s) in shards.iter().enumerate() {
        let mine: Vec<String> = lines
            .iter()
            .enumerate()
            .filter(|(i, _)| (i % 7) % 3 == k)
            .map(|(_, l)| l.clone())
            .collect();
        assert_eq!(csv_lines(s), mine, "shard {}/3", k + 1);
    }
    let merged = dir.path().join("merged");
    // Any order of the folders.
    let o = merge(&[&shards[2], &shards[0], &shards[1]], &merged);
    ok(&o);
    assert_same_files(&whole, &merged, &["rotational", "vertical"]);
    // The console summary is the unsharded run's.
    let table = |o: &Output| {
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .take_while(|l| !l.starts_with("wrote"))
            .map(String::from)
            .collect::<Vec<_>>()
    };
    let again = dir.path().join("again");
    assert_eq!(table(&experiment_run(&cfg, &again, &[])), table(&o));
    // The config hash is the experiment's, not the output folder's.
    let hash = |s: &Path| {
        let text = std::fs::read_to_string(s.join("shard.toml")).unwrap();
        let line = text
            .lines()
            .find(|l| l.starts_with("config_hash = "))
            .unwrap();
        line.to_string()
    };
    assert!(shards.iter().all(|s| hash(s) == hash(&shards[0])));
}

#[test]
fn the_envelopes_of_the_first_200_draws_merge_exactly() {
    // Past ENVELOPE_MAX_DRAWS = 200, draws count in the statistics but not in the envelopes.
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(dir.path(), "experiment.toml", &experiment(203, 5));
    let extra = ["--scenario", "rotational", "--duration", "0.05"];
    let whole = dir.path().join("whole");
    ok(&experiment_run(&cfg, &whole, &extra));
    let shards: Vec<PathBuf> = (1..=2).map(|k| dir.path().join(format!("s{k}"))).collect();
    for (k, s) in shards.iter().enumerate() {
        let shard = format!("{}/2", k + 1);
        ok(&experiment_run(
            &cfg,
            s,
            &[&extra[..], &["--shard", &shard]].concat(),
        ));
    }
    let merged = dir.path().join("merged");
    ok(&merge(&[&shards[0], &shards[1]], &merged));
    assert_same_files(&whole, &merged, &["rotational"]);
}

#[test]
fn more_shards_than_draws_leave_empty_shards_that_merge_too() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(dir.path(), "experiment.toml", &experiment(2, 4));
    let extra = ["--scenario", "vertical", "--duration", "0.1"];
    let whole = dir.path().join("whole");
    ok(&experiment_run(&cfg, &whole, &extra));
    let shards: Vec<PathBuf> = (1..=3).map(|k| dir.path().join(format!("s{k}"))).collect();
    for (k, s) in shards.iter().enumerate() {
        let shard = format!("{}/3", k + 1);
        ok(&experiment_run(
            &cfg,
            s,
            &[&extra[..], &["--shard", &shard]].concat(),
        ));
    }
    assert!(csv_lines(&shards[2]).is_empty());
    let merged = dir.path().join("merged");
    ok(&merge(&[&shards[0], &shards[1], &shards[2]], &merged));
    assert_same_files(&whole, &merged, &["vertical"]);
}

#[test]
fn draw_i_has_the_same_row_whatever_the_shard_count() {
    use proptest::prelude::*;
    use proptest::test_runner::{Config, TestRunner};
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(dir.path(), "experiment.toml", &experiment(9, 3));
    let whole = dir.path().join("whole");
    ok(&experiment_run(&cfg, &whole, &[]));
    let lines = csv_lines(&whole);
    let mut runner = TestRunner::new(Config {
        cases: 5,
        ..Config::default()
    });
    let shard = (1u64..=12).prop_flat_map(|n| (1..=n, Just(n)));
    runner
        .run(&shard, |(k, n)| {
            let out = dir.path().join(format!("shard-{k}-of-{n}"));
            ok(&experiment_run(
                &cfg,
                &out,
                &["--shard", &format!("{k}/{n}")],
            ));
            let mine: Vec<String> = lines
                .iter()
                .enumerate()
                .filter(|(i, _)| (i % 9) as u64 % n == k - 1)
                .map(|(_, l)| l.clone())
                .collect();
            prop_assert_eq!(csv_lines(&out), mine);
            Ok(())
        })
        .unwrap();
}

#[test]
fn bad_shard_sets_are_refused_naming_the_shards() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(dir.path(), "experiment.toml", &experiment(3, 11));
    let other = write(dir.path(), "other.toml", &experiment(3, 12));
    let shard = |cfg: &Path, name: &str, k: &str| {
        let out = dir.path().join(name);
        ok(&experiment_run(cfg, &out, &["--shard", k]));
        out
    };
    let s1 = shard(&cfg, "s1", "1/3");
    let s2 = shard(&cfg, "s2", "2/3");
    let s3 = shard(&cfg, "s3", "3/3");
    let s3_other = shard(&other, "s3-other", "3/3");
    let s2_again = shard(&cfg, "s2-again", "2/3");
    let s1_of_2 = shard(&cfg, "s1-of-2", "1/2");
    let s3_shorter = {
        let out = dir.path().join("s3-shorter");
        ok(&experiment_run(
            &cfg,
            &out,
            &["--shard", "3/3", "--duration", "0.2"],
        ));
        out
    };
    let out = dir.path().join("merged");
    let name = |p: &Path| p.display().to_string();

    let err = refused(&merge(&[&s1, &s2, &s3_other], &out));
    assert!(err.contains("different configs"), "{err}");
    assert!(
        err.contains(&name(&s1)) && err.contains(&name(&s3_other)),
        "{err}"
    );
    // --duration is part of the config.
    let err = refused(&merge(&[&s1, &s2, &s3_shorter], &out));
    assert!(
        err.contains("different configs") && err.contains(&name(&s3_shorter)),
        "{err}"
    );

    let err = refused(&merge(&[&s1, &s3], &out));
    assert!(err.contains("missing shard(s) 2/3"), "{err}");
    assert!(
        err.contains(&name(&s1)) && err.contains(&name(&s3)),
        "{err}"
    );

    let err = refused(&merge(&[&s1, &s2, &s2_again, &s3], &out));
    assert!(err.contains("shard 2/3 is given twice"), "{err}");
    assert!(
        err.contains(&name(&s2)) && err.contains(&name(&s2_again)),
        "{err}"
    );
    let err = refused(&merge(&[&s1, &s2, &s2, &s3], &out));
    assert!(err.contains("shard 2/3 is given twice"), "{err}");

    let err = refused(&merge(&[&s1, &s2, &s1_of_2], &out));
    assert!(err.contains("different counts"), "{err}");
    assert!(err.contains(&name(&s1_of_2)), "{err}");

    let err = refused(&merge(&[&s1, &s2, &s3], &s2));
    assert!(
        err.contains("one of the shard folders (shard 2/3)"),
        "{err}"
    );
    assert!(s2.join("shard.toml").is_file() && !s2.join("montecarlo.md").exists());

    let whole = dir.path().join("whole");
    ok(&experiment_run(&cfg, &whole, &[]));
    let err = refused(&merge(&[&s1, &whole, &s3], &out));
    assert!(
        err.contains(&name(&whole)) && err.contains("no shard.toml"),
        "{err}"
    );
    let err = refused(&merge(&[&s1, &dir.path().join("nowhere")], &out));
    assert!(err.contains("no such folder"), "{err}");

    // None of the refusals wrote anything.
    assert!(!out.exists());

    // A data file cut short: named, and the merge's half-written files are removed.
    let data = s2.join("shard-draws.jsonl");
    let text = std::fs::read_to_string(&data).unwrap();
    let cut: Vec<&str> = text.lines().collect();
    std::fs::write(&data, cut[..cut.len() - 1].join("\n") + "\n").unwrap();
    let err = refused(&merge(&[&s1, &s2, &s3], &out));
    assert!(
        err.contains(&name(&s2)) && err.contains("shard-draws.jsonl"),
        "{err}"
    );
    assert!(err.contains("ends after"), "{err}");
    assert!(!out.join("montecarlo.csv").exists() && !out.join("montecarlo.md").exists());
    // A garbled line too.
    std::fs::write(&data, text.replacen("\"run\"", "\"rnu\"", 1)).unwrap();
    let err = refused(&merge(&[&s1, &s2, &s3], &out));
    assert!(err.contains(&name(&s2)) && err.contains("line 1"), "{err}");
    // And a shard.toml that is not one.
    std::fs::write(s3.join("shard.toml"), "format = 1\n").unwrap();
    let err = refused(&merge(&[&s1, &s2, &s3], &out));
    assert!(
        err.contains(&name(&s3)) && err.contains("shard.toml"),
        "{err}"
    );
}

#[test]
fn an_interrupted_shard_says_so_and_the_merge_refuses_it() {
    use std::time::{Duration, Instant};
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(dir.path(), "experiment.toml", &experiment(5000, 11));
    let s1 = dir.path().join("s1");
    let mut child = stewart()
        .args(["experiment", "--config"])
        .arg(&cfg)
        .arg("--out")
        .arg(&s1)
        .args(["--shard", "1/2"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the first chunk is in the shard's CSV, then interrupt.
    let csv = s1.join("montecarlo.csv");
    let start = Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count()) < 3 {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no draws written"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    // SAFETY: kill(2) with the pid of our own, not yet reaped, child.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    let start = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if start.elapsed() > Duration::from_secs(60) {
            let _ = child.kill();
            panic!("did not stop after SIGINT");
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    assert_eq!(status.code(), Some(130));
    let manifest = std::fs::read_to_string(s1.join("shard.toml")).unwrap();
    assert!(manifest.contains("complete = false"), "{manifest}");
    let partial = std::fs::read_to_string(s1.join("PARTIAL")).unwrap();
    assert!(
        partial.contains("interrupted by SIGINT") && partial.contains("shard 1/2"),
        "{partial}"
    );
    let err = refused(&merge(&[&s1], &dir.path().join("merged")));
    assert!(err.contains(&s1.display().to_string()), "{err}");
    assert!(
        err.contains("(shard 1/2) is incomplete: interrupted by SIGINT"),
        "{err}"
    );
}

#[test]
fn bad_shard_values_are_refused_with_the_reason() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(dir.path(), "experiment.toml", &experiment(3, 11));
    let out = dir.path().join("out");
    for (given, says) in [
        ("0/3", "K is 0"),
        ("4/3", "K = 4 is more than N = 3"),
        ("1/0", "N is 0"),
        ("2", "not of the form K/N"),
        ("x/3", "not a whole number"),
        ("1/3/5", "not a whole number"),
    ] {
        let err = refused(&experiment_run(&cfg, &out, &["--shard", given]));
        assert!(
            err.contains("--shard") && err.contains(says),
            "{given}: {err}"
        );
    }
    assert!(!out.exists());
    // Without [montecarlo] there are no draws to shard.
    let plain = experiment(3, 11);
    let plain = &plain[..plain.find("[montecarlo]").unwrap()];
    let plain = write(dir.path(), "plain.toml", plain);
    let err = refused(&experiment_run(&plain, &out, &["--shard", "1/2"]));
    assert!(
        err.contains("--shard 1/2") && err.contains("no [montecarlo] table"),
        "{err}"
    );
    assert!(!out.exists());
    // merge needs at least one folder and --out.
    let err = refused(
        &stewart()
            .args(["merge", "--out"])
            .arg(&out)
            .output()
            .unwrap(),
    );
    assert!(err.contains("SHARD_DIR"), "{err}");
}

/// PATH with the built `stewart` first, as the recipes call it.
fn path_with_stewart() -> std::ffi::OsString {
    let bin = Path::new(env!("CARGO_BIN_EXE_stewart")).parent().unwrap();
    let mut paths = vec![bin.to_path_buf()];
    paths.extend(std::env::split_paths(
        &std::env::var_os("PATH").unwrap_or_default(),
    ));
    std::env::join_paths(paths).unwrap()
}

/// The argument line of the recipe that holds `command` (`stewart experiment`, `stewart
/// merge`): the `- …` line of a container's `args`.
fn k8s_line(yaml: &str, command: &str) -> String {
    let line = yaml
        .lines()
        .map(str::trim)
        .find(|l| l.starts_with("- ") && l.contains(command))
        .unwrap_or_else(|| panic!("no `{command}` in the Kubernetes recipe"));
    line[2..].to_string()
}

#[test]
fn the_cluster_recipes_run_the_tested_shard_and_merge_path() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = write(dir.path(), "experiment.toml", &experiment(5, 2));
    let whole = dir.path().join("whole");
    ok(&experiment_run(&cfg, &whole, &[]));
    let root = env!("CARGO_MANIFEST_DIR");

    // Slurm: the array's tasks and the merge job, as Slurm would start them.
    let script = format!("{root}/examples/cluster/slurm-array.sh");
    let slurm = dir.path().join("slurm");
    let run = |args: &[&str], task: Option<u64>| {
        let mut cmd = Command::new("bash");
        cmd.arg(&script)
            .args(args)
            .arg(&cfg)
            .arg(&slurm)
            .arg("3")
            .env("PATH", path_with_stewart());
        if let Some(k) = task {
            cmd.env("SLURM_ARRAY_TASK_ID", k.to_string());
        }
        cmd.output().unwrap()
    };
    for k in 1..=3 {
        ok(&run(&["shard"], Some(k)));
    }
    ok(&run(&["merge"], None));
    assert_same_files(&whole, &slurm.join("merged"), &["rotational", "vertical"]);

    // Kubernetes: each index's shard command, then the merge command, with /results here.
    let yaml =
        std::fs::read_to_string(format!("{root}/examples/cluster/k8s-indexed-job.yaml")).unwrap();
    assert!(yaml.contains("completionMode: Indexed"));
    let results = dir.path().join("results");
    std::fs::create_dir_all(&results).unwrap();
    let here = |line: String| line.replace("/results", &results.display().to_string());
    let sh = |line: String, index: Option<u64>| {
        let mut cmd = Command::new("sh");
        cmd.arg("-c")
            .arg(line)
            .env("PATH", path_with_stewart())
            .env("SHARDS", "3")
            .env("CONFIG", &cfg);
        if let Some(i) = index {
            cmd.env("JOB_COMPLETION_INDEX", i.to_string());
        }
        cmd.output().unwrap()
    };
    for i in 0..3 {
        ok(&sh(here(k8s_line(&yaml, "stewart experiment")), Some(i)));
    }
    ok(&sh(
        here(k8s_line(&yaml, "ls /results/shard-*/shard.toml")),
        None,
    ));
    ok(&sh(here(k8s_line(&yaml, "stewart merge")), None));
    assert_same_files(&whole, &results.join("merged"), &["rotational", "vertical"]);
}
