//! `gairl experiment NAME --slurm`: the experiment as three chained Slurm jobs.
//!
//! The experts job (`--experts-only`), one job array with a task per planned run
//! (`--run $SLURM_ARRAY_TASK_ID`) and the report job (`--report`), chained with
//! `--dependency=afterok`. Every task calls the same `gairl` binary with the same scale
//! flags, so the tasks train exactly the runs of the in-process queue; resuming, skipping
//! finished runs and atomic writes are the experiment's own.

use super::plan::{Name, Scale};
use crate::formats::fsio;
use anyhow::{Context, Result, bail};
use clap::Args;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Slurm settings of `gairl experiment` (flags override `--slurm-config`).
#[derive(Args, Debug, Clone, Default)]
pub struct SlurmArgs {
    /// Write sbatch scripts to DIR/NAME/slurm/ (experts job, one array task per planned
    /// run, report job) instead of training.
    #[arg(long)]
    pub slurm: bool,
    /// With --slurm: also submit the scripts with `sbatch --parsable`, chained with
    /// --dependency=afterok, and print the job ids.
    #[arg(long, requires = "slurm")]
    pub submit: bool,
    /// TOML file of Slurm settings: keys cpus_per_task, mem, time, experts_time,
    /// report_time, partition, account, array_limit, extra (list of #SBATCH lines), gairl.
    #[arg(long, requires = "slurm")]
    pub slurm_config: Option<PathBuf>,
    /// CPUs per task, passed to gairl as --threads [default: 1 with --quick, else 2].
    #[arg(long, requires = "slurm")]
    pub cpus_per_task: Option<usize>,
    /// Memory per task (sbatch --mem) [default: 1G with --quick, 2G, 4G with --paper-scale].
    #[arg(long, requires = "slurm")]
    pub mem: Option<String>,
    /// Time limit of one run's task [default: 0:15:00 with --quick, 4:00:00 for table1 and
    /// mountaincar at --paper-scale, else 1:00:00].
    #[arg(long, requires = "slurm")]
    pub time: Option<String>,
    /// Slurm partition [default: the cluster's].
    #[arg(long, requires = "slurm")]
    pub partition: Option<String>,
    /// Slurm account [default: the user's].
    #[arg(long, requires = "slurm")]
    pub account: Option<String>,
    /// Tasks of the array running at once (`--array=0-(N-1)%LIMIT`) [default: no limit].
    #[arg(long, requires = "slurm")]
    pub array_limit: Option<usize>,
    /// An extra `#SBATCH` line for every job, e.g. `--sbatch=--qos=long` (repeatable).
    #[arg(long = "sbatch", requires = "slurm", allow_hyphen_values = true)]
    pub extra: Vec<String>,
    /// The gairl binary the jobs call [default: this executable].
    #[arg(long, requires = "slurm")]
    pub gairl: Option<PathBuf>,
}

/// The keys of `--slurm-config` (all optional).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct SlurmFile {
    cpus_per_task: Option<usize>,
    mem: Option<String>,
    time: Option<String>,
    experts_time: Option<String>,
    report_time: Option<String>,
    partition: Option<String>,
    account: Option<String>,
    array_limit: Option<usize>,
    #[serde(default)]
    extra: Vec<String>,
    gairl: Option<PathBuf>,
}

/// Resolved resources of the three jobs.
#[derive(Debug, Clone, PartialEq)]
pub struct Resources {
    /// CPUs per task (and gairl's --threads).
    pub cpus: usize,
    /// `--mem`.
    pub mem: String,
    /// Time limit of a run task.
    pub time: String,
    /// Time limit of the experts job.
    pub experts_time: String,
    /// Time limit of the report job.
    pub report_time: String,
    /// `--partition`.
    pub partition: Option<String>,
    /// `--account`.
    pub account: Option<String>,
    /// `%` limit of the array.
    pub array_limit: Option<usize>,
    /// Extra `#SBATCH` lines.
    pub extra: Vec<String>,
    /// The binary the scripts call (absolute).
    pub gairl: PathBuf,
}

impl SlurmArgs {
    /// Flags over the config file over the defaults of `name` at `scale`.
    pub fn resources(&self, name: Name, scale: &Scale) -> Result<Resources> {
        let file: SlurmFile = match &self.slurm_config {
            Some(p) => {
                let text = std::fs::read_to_string(p)
                    .with_context(|| format!("{}: cannot read Slurm config", p.display()))?;
                toml::from_str(&text).map_err(|e| {
                    anyhow::anyhow!("{}: {}", p.display(), e.message().replace('\n', " "))
                })?
            }
            None => SlurmFile::default(),
        };
        let d = defaults(name, scale);
        let cpus = self.cpus_per_task.or(file.cpus_per_task).unwrap_or(d.cpus);
        if cpus == 0 {
            bail!("--cpus-per-task must be at least 1");
        }
        if self.array_limit.or(file.array_limit) == Some(0) {
            bail!("--array-limit must be at least 1");
        }
        let gairl = match self.gairl.clone().or(file.gairl) {
            Some(p) => p,
            None => std::env::current_exe().context("cannot find the gairl executable")?,
        };
        let gairl = std::path::absolute(&gairl)
            .with_context(|| format!("{}: not a usable path", gairl.display()))?;
        let mut extra = file.extra;
        extra.extend(self.extra.iter().cloned());
        Ok(Resources {
            cpus,
            mem: self.mem.clone().or(file.mem).unwrap_or(d.mem),
            time: self.time.clone().or(file.time).unwrap_or(d.time),
            experts_time: file.experts_time.unwrap_or(d.experts_time),
            report_time: file.report_time.unwrap_or(d.report_time),
            partition: self.partition.clone().or(file.partition),
            account: self.account.clone().or(file.account),
            array_limit: self.array_limit.or(file.array_limit),
            extra,
            gairl,
        })
    }
}

/// Sensible resources per experiment and scale (one run per task).
fn defaults(name: Name, scale: &Scale) -> Resources {
    let quick = scale.mode == "quick";
    let paper = scale.mode == "paper-scale";
    let mountaincar = matches!(name, Name::Table1 | Name::Mountaincar | Name::PolicyOptions);
    // A paper-scale MountainCar run: about 35 minutes on one core here (RESULTS.md).
    let time = match (quick, mountaincar && paper) {
        (true, _) => "0:15:00",
        (false, true) => "4:00:00",
        (false, false) => "1:00:00",
    };
    Resources {
        cpus: if quick { 1 } else { 2 },
        mem: if quick {
            "1G"
        } else if paper {
            "4G"
        } else {
            "2G"
        }
        .into(),
        time: time.into(),
        experts_time: if quick { "0:15:00" } else { "1:00:00" }.into(),
        report_time: if quick { "0:15:00" } else { "0:30:00" }.into(),
        partition: None,
        account: None,
        array_limit: None,
        extra: Vec::new(),
        gairl: PathBuf::new(),
    }
}

/// `sbatch` on PATH, or a clear error (checked before anything is written).
pub fn find_sbatch() -> Result<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .map(|d| d.join("sbatch"))
        .find(|p| p.is_file())
        .ok_or_else(|| {
            anyhow::anyhow!(
                "--submit: sbatch is not on PATH (no Slurm here?); drop --submit to only write the scripts"
            )
        })
}

/// A word for a POSIX shell, single-quoted where needed.
fn quote(s: &str) -> String {
    let plain = |c: char| c.is_ascii_alphanumeric() || "-_./=:,+@%".contains(c);
    if !s.is_empty() && s.chars().all(plain) {
        s.into()
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
    }
}

/// The scale flags that make a task plan exactly the runs of this invocation.
fn scale_flags(scale: &Scale) -> Vec<String> {
    let mut f = Vec::new();
    match scale.mode {
        "quick" => f.push("--quick".to_string()),
        "paper-scale" => f.push("--paper-scale".to_string()),
        _ => {}
    }
    f.push("--seeds".into());
    f.push(scale.seeds.len().to_string());
    f.push("--expert-seed".into());
    f.push(scale.cartpole.expert.seed.to_string());
    f
}

/// One job's script: `#SBATCH` header, then `gairl ... experiment NAME --out ROOT <unit>`.
fn script(
    r: &Resources,
    job: &str,
    what: &str,
    header: &[String],
    time: &str,
    command: &[String],
) -> String {
    let mut s = format!("#!/bin/bash\n# {what} (written by gairl experiment --slurm)\n");
    let mut line = |l: String| s.push_str(&format!("#SBATCH {l}\n"));
    line(format!("--job-name={job}"));
    for h in header {
        line(h.clone());
    }
    line(format!("--cpus-per-task={}", r.cpus));
    line(format!("--mem={}", r.mem));
    line(format!("--time={time}"));
    if let Some(p) = &r.partition {
        line(format!("--partition={p}"));
    }
    if let Some(a) = &r.account {
        line(format!("--account={a}"));
    }
    for e in &r.extra {
        line(e.clone());
    }
    s.push_str("set -euo pipefail\n");
    s.push_str(&format!(
        "exec {} --threads \"${{SLURM_CPUS_PER_TASK:-{}}}\" {}\n",
        quote(&r.gairl.to_string_lossy()),
        r.cpus,
        command.join(" ")
    ));
    s
}

/// The three scripts and `submit.sh`, as (file name, text).
pub fn scripts(
    name: Name,
    root: &Path,
    scale: &Scale,
    runs: usize,
    r: &Resources,
) -> Vec<(&'static str, String)> {
    let n = name.as_str();
    let logs = root.join(n).join("slurm").join("logs");
    let log = |f: &str| quote(&format!("--output={}/{f}", logs.to_string_lossy()));
    let mut base = vec![
        "experiment".to_string(),
        n.to_string(),
        "--out".into(),
        quote(&root.to_string_lossy()),
    ];
    base.extend(scale_flags(scale));
    let with = |unit: &[&str]| {
        let mut c = base.clone();
        c.extend(unit.iter().map(|u| u.to_string()));
        c
    };
    let array = match r.array_limit {
        Some(l) => format!("--array=0-{}%{l}", runs - 1),
        None => format!("--array=0-{}", runs - 1),
    };
    let experts = script(
        r,
        &format!("gairl-{n}-experts"),
        &format!("gairl experiment {n}: train the experts and record their demonstrations"),
        &[log("experts-%j.out")],
        &r.experts_time,
        &with(&["--experts-only"]),
    );
    let tasks = script(
        r,
        &format!("gairl-{n}-runs"),
        &format!(
            "gairl experiment {n}: one task per planned run ({runs}, indices of runs.json); a resubmitted task resumes its checkpoint or finds its run done"
        ),
        &[
            array,
            log("run-%A_%a.out"),
            "--open-mode=append".into(),
            "--requeue".into(),
        ],
        &r.time,
        &with(&["--run", "\"$SLURM_ARRAY_TASK_ID\""]),
    );
    let report = script(
        r,
        &format!("gairl-{n}-report"),
        &format!("gairl experiment {n}: tables and plots from the finished runs"),
        &[log("report-%j.out")],
        &r.report_time,
        &with(&["--report"]),
    );
    let submit = format!(
        "#!/bin/bash\n# Submits the experts job, the runs array and the report job, chained with afterok.\n\
         set -euo pipefail\ncd \"$(dirname \"$0\")\"\n\
         experts=$(sbatch --parsable experts.sbatch); experts=${{experts%%;*}}\n\
         runs=$(sbatch --parsable --dependency=afterok:$experts runs.sbatch); runs=${{runs%%;*}}\n\
         report=$(sbatch --parsable --dependency=afterok:$runs report.sbatch); report=${{report%%;*}}\n\
         echo \"experts $experts, runs $runs (array of {runs}), report $report\"\n\
         echo \"follow: squeue -j $experts,$runs,$report   after: sacct -j $experts,$runs,$report\"\n"
    );
    vec![
        ("experts.sbatch", experts),
        ("runs.sbatch", tasks),
        ("report.sbatch", report),
        ("submit.sh", submit),
    ]
}

/// Writes the scripts into `DIR/NAME/slurm/` (and its `logs/`); returns that folder.
pub fn write(files: &[(&str, String)], dir: &Path) -> Result<()> {
    let logs = dir.join("logs");
    std::fs::create_dir_all(&logs)
        .with_context(|| format!("{}: cannot create folder", logs.display()))?;
    for (f, text) in files {
        fsio::write_atomic(&dir.join(f), text.as_bytes())?;
    }
    Ok(())
}

/// Submits the three jobs, chained; returns their ids (experts, runs, report).
pub fn submit(sbatch: &Path, dir: &Path) -> Result<[String; 3]> {
    let run = |script: &str, after: Option<&str>| -> Result<String> {
        let mut c = Command::new(sbatch);
        c.arg("--parsable").current_dir(dir);
        if let Some(a) = after {
            c.arg(format!("--dependency=afterok:{a}"));
        }
        let out = c
            .arg(script)
            .output()
            .with_context(|| format!("{}: cannot run", sbatch.display()))?;
        if !out.status.success() {
            bail!(
                "sbatch {script}: {}",
                String::from_utf8_lossy(&out.stderr)
                    .trim()
                    .replace('\n', " ")
            );
        }
        let text = String::from_utf8_lossy(&out.stdout);
        let id = text.trim().split(';').next().unwrap_or("").to_string();
        if id.is_empty() {
            bail!("sbatch {script}: printed no job id");
        }
        Ok(id)
    };
    let experts = run("experts.sbatch", None)?;
    let runs = run("runs.sbatch", Some(&experts))?;
    let report = run("report.sbatch", Some(&runs))?;
    Ok([experts, runs, report])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting_leaves_plain_words_and_protects_the_rest() {
        assert_eq!(quote("/a/b-c_d.e"), "/a/b-c_d.e");
        assert_eq!(quote("a b"), "'a b'");
        assert_eq!(quote("it's"), "'it'\\''s'");
        assert_eq!(quote(""), "''");
    }

    #[test]
    fn flags_override_the_config_file_which_overrides_the_defaults() {
        let dir = std::env::temp_dir().join(format!("gairl-slurm-cfg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let cfg = dir.join("slurm.toml");
        std::fs::write(
            &cfg,
            "mem = \"8G\"\ntime = \"3:00:00\"\nextra = [\"--qos=a\"]\ngairl = \"/g\"\n",
        )
        .unwrap();
        let args = SlurmArgs {
            slurm: true,
            slurm_config: Some(cfg.clone()),
            time: Some("5:00:00".into()),
            extra: vec!["--qos=b".into()],
            ..SlurmArgs::default()
        };
        let r = args.resources(Name::Table1, &Scale::paper(5, 1)).unwrap();
        assert_eq!(r.mem, "8G");
        assert_eq!(r.time, "5:00:00");
        assert_eq!(r.cpus, 2);
        assert_eq!(r.extra, ["--qos=a", "--qos=b"]);
        assert_eq!(r.gairl, PathBuf::from("/g"));
        std::fs::write(&cfg, "memory = \"8G\"\n").unwrap();
        let err = args
            .resources(Name::Table1, &Scale::paper(5, 1))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("slurm.toml") && err.contains("memory"),
            "{err}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn the_array_covers_every_run_with_its_limit() {
        let scale = Scale::quick(2, 1);
        let mut r = defaults(Name::Table1, &scale);
        r.gairl = "/opt/gairl".into();
        r.array_limit = Some(3);
        let files = scripts(Name::Table1, Path::new("/x"), &scale, 16, &r);
        let runs = &files[1].1;
        assert!(runs.contains("#SBATCH --array=0-15%3\n"), "{runs}");
        assert!(runs.contains("--run \"$SLURM_ARRAY_TASK_ID\""), "{runs}");
        assert!(runs.contains("--quick --seeds 2 --expert-seed 1"), "{runs}");
    }
}
