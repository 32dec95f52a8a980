//! `gairl experiment` as a scheduler runs it: `--experts-only`, one `--run` per planned run
//! and `--report` end with the same bytes as the in-process queue; `--slurm` writes (and
//! with `--submit`, submits) the chained jobs; bad input is one line and writes nothing.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tmp(name: &str) -> PathBuf {
    let p = std::env::temp_dir().join(format!("gairl-units-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&p);
    p
}

/// `gairl experiment mountaincar --quick --seeds 1 --out OUT ARGS...` (3 runs).
fn mc(out: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gairl"))
        .args(["--threads", "1", "experiment", "mountaincar", "--quick"])
        .args(["--seeds", "1", "--out"])
        .arg(out)
        .args(args)
        .output()
        .unwrap()
}

fn ok(o: &Output) -> String {
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(o.status.success(), "{text}");
    text
}

/// Exit 1 and one line on stderr; returns it.
fn fails(o: &Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    err
}

fn read(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// runs.csv without the columns that differ between two sweeps: training time and folder.
fn runs_csv(dir: &Path) -> Vec<String> {
    let text = String::from_utf8(read(&dir.join("runs.csv"))).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let drop: Vec<usize> = ["train_time_s", "dir"]
        .iter()
        .map(|c| header.iter().position(|h| h == c).unwrap())
        .collect();
    text.lines()
        .map(|l| {
            l.split(',')
                .enumerate()
                .filter(|(k, _)| !drop.contains(k))
                .map(|(_, f)| f)
                .collect::<Vec<_>>()
                .join(",")
        })
        .collect()
}

#[test]
fn experts_then_one_run_per_task_then_report_equals_the_queue() {
    let queue = tmp("queue");
    ok(&mc(&queue, &[]));
    let units = tmp("units");
    ok(&mc(&units, &["--experts-only"]));
    assert!(units.join("mountaincar/runs.json").exists());
    // Nothing finished yet: the report lists every run and writes no table.
    let err = fails(&mc(&units, &["--report"]));
    assert!(err.contains("3 of 3 runs not finished"), "{err}");
    assert!(err.contains("gairl-s1, mixgan-s1, optiongan-s1"), "{err}");
    assert!(!units.join("mountaincar/mountaincar.md").exists());
    // By index and by name.
    ok(&mc(&units, &["--run", "0"]));
    ok(&mc(&units, &["--run", "mixgan-s1"]));
    let err = fails(&mc(&units, &["--report"]));
    assert!(err.contains("1 of 3 runs not finished") && err.contains("optiongan-s1"));
    ok(&mc(&units, &["--run", "2"]));
    ok(&mc(&units, &["--report"]));
    for run in ["gairl-s1", "mixgan-s1", "optiongan-s1"] {
        let f = format!("mountaincar/{run}/model.gairl");
        assert!(
            read(&queue.join(&f)) == read(&units.join(&f)),
            "{f} differs"
        );
    }
    for f in ["mountaincar.md", "curves.csv", "fig7-mountaincar.svg"] {
        let f = format!("mountaincar/{f}");
        assert!(
            read(&queue.join(&f)) == read(&units.join(&f)),
            "{f} differs"
        );
    }
    assert_eq!(
        runs_csv(&queue.join("mountaincar")),
        runs_csv(&units.join("mountaincar"))
    );

    // A resubmitted task finds its run done and leaves it alone.
    let summary = units.join("mountaincar/gairl-s1/summary.json");
    let before = std::fs::metadata(&summary).unwrap().modified().unwrap();
    assert!(ok(&mc(&units, &["--run", "0"])).contains("already done"));
    assert_eq!(
        std::fs::metadata(&summary).unwrap().modified().unwrap(),
        before
    );
    // Bad input: an index out of range, a name not planned, other settings.
    let err = fails(&mc(&units, &["--run", "3"]));
    assert!(err.contains("index 0..=2"), "{err}");
    let err = fails(&mc(&units, &["--run", "gairl-s9"]));
    assert!(err.contains("no such run"), "{err}");
    let o = Command::new(env!("CARGO_BIN_EXE_gairl"))
        .args(["experiment", "mountaincar", "--quick", "--seeds", "2"])
        .arg("--out")
        .arg(&units)
        .args(["--run", "0"])
        .output()
        .unwrap();
    let err = fails(&o);
    assert!(err.contains("planned with other settings"), "{err}");
    assert!(!units.join("mountaincar/gairl-s2").exists());
    std::fs::remove_dir_all(&queue).unwrap();
    std::fs::remove_dir_all(&units).unwrap();
}

#[test]
fn slurm_scripts_chain_the_experts_the_array_and_the_report() {
    let out = tmp("slurm");
    let text = ok(&mc(
        &out,
        &[
            "--slurm",
            "--array-limit",
            "2",
            "--mem",
            "3G",
            "--sbatch=--qos=long",
        ],
    ));
    assert!(text.contains("submit with"), "{text}");
    let dir = out.join("mountaincar/slurm");
    assert!(dir.join("logs").is_dir());
    let runs = String::from_utf8(read(&dir.join("runs.sbatch"))).unwrap();
    for line in [
        "#SBATCH --array=0-2%2\n",
        "#SBATCH --mem=3G\n",
        "#SBATCH --qos=long\n",
        "#SBATCH --cpus-per-task=1\n",
    ] {
        assert!(runs.contains(line), "{line:?} missing:\n{runs}");
    }
    let gairl = std::fs::canonicalize(env!("CARGO_BIN_EXE_gairl")).unwrap();
    assert!(
        runs.contains(&format!("exec {} --threads", gairl.display())),
        "{runs}"
    );
    assert!(runs.contains("--run \"$SLURM_ARRAY_TASK_ID\""), "{runs}");
    let experts = String::from_utf8(read(&dir.join("experts.sbatch"))).unwrap();
    assert!(experts.contains("--quick --seeds 1 --expert-seed 1 --experts-only"));
    let report = String::from_utf8(read(&dir.join("report.sbatch"))).unwrap();
    assert!(report.contains(" --report\n") && !report.contains("--array"));
    // Nothing trained.
    assert!(!out.join("experts").exists());

    // --submit with a stand-in sbatch that logs its arguments and prints ids.
    let bin = out.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    let log = out.join("sbatch.log");
    let fake = bin.join("sbatch");
    std::fs::write(
        &fake,
        format!(
            "#!/bin/sh\necho \"$@\" >> '{}'\necho \"$(wc -l < '{}');cluster\"\n",
            log.display(),
            log.display()
        ),
    )
    .unwrap();
    Command::new("chmod").arg("+x").arg(&fake).status().unwrap();
    let path = format!("{}:/usr/bin:/bin", bin.display());
    let submit = |dir: &Path| {
        Command::new(env!("CARGO_BIN_EXE_gairl"))
            .env("PATH", &path)
            .args(["experiment", "mountaincar", "--quick", "--seeds", "1"])
            .arg("--out")
            .arg(dir)
            .args(["--slurm", "--submit"])
            .output()
            .unwrap()
    };
    let text = ok(&submit(&out));
    assert!(
        text.contains("experts 1, runs 2 (array 0-2), report 3"),
        "{text}"
    );
    assert!(text.contains("squeue -j 1,2,3") && text.contains("sacct -j 1,2,3"));
    let calls = String::from_utf8(read(&log)).unwrap();
    assert_eq!(
        calls.lines().collect::<Vec<_>>(),
        [
            "--parsable experts.sbatch",
            "--parsable --dependency=afterok:1 runs.sbatch",
            "--parsable --dependency=afterok:2 report.sbatch",
        ]
    );

    // --submit without sbatch on PATH: one line, no folder.
    let none = tmp("nosbatch");
    let o = Command::new(env!("CARGO_BIN_EXE_gairl"))
        .env("PATH", "/nonexistent")
        .args(["experiment", "table1", "--quick", "--out"])
        .arg(&none)
        .args(["--slurm", "--submit"])
        .output()
        .unwrap();
    let err = fails(&o);
    assert!(err.contains("sbatch is not on PATH"), "{err}");
    assert!(!none.exists());
    std::fs::remove_dir_all(&out).unwrap();
}
