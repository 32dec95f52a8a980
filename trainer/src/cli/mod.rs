//! The `gairl` command line: argument types and what each command does. `main.rs` only
//! parses and dispatches, so tests can drive the same functions. One file per command;
//! this one holds what they share: error lines, reading TOML settings, laying them over an
//! environment's recipe, the defaults `--help` shows, and the check that a run does not
//! overwrite its inputs. [`flags`] lays flags over a config; [`run_flags`] holds the flags
//! of every TRPO run.

mod bc;
mod demos;
mod eval;
mod expert;
mod export;
mod flags;
mod inspect;
mod quantize;
mod quickstart;
mod run_flags;
mod train;
mod train_on_reward;

pub use bc::{BcArgs, bc};
pub use demos::{DemosArgs, demos};
pub use eval::{EvalArgs, eval};
pub use expert::{ExpertArgs, expert, expert_config_from_bytes};
pub use export::{ExportArgs, export};
pub use inspect::inspect;
pub use quantize::{QuantizeArgs, quantize};
pub use quickstart::{QuickstartArgs, quickstart};
pub use run_flags::RunFlags;
pub use train::{RewardFormArg, ScheduleArg, TrainArgs, train};
pub use train_on_reward::{TrainOnRewardArgs, train_on_reward};

use crate::formats::outputs::Files;
use crate::limits;
use crate::run;
use anyhow::{Context, Result, bail};
use serde::de::DeserializeOwned;
use std::path::{Path, PathBuf};

/// An error and its causes on one line: `outer: inner: root`. Control characters are
/// escaped: messages quote names from the input (JSON keys, zip members, environments),
/// and a newline or a terminal escape among them must not break the line.
pub fn one_line(e: &anyhow::Error) -> String {
    let mut parts: Vec<String> = Vec::new();
    for cause in e.chain() {
        let s = cause.to_string();
        if parts.iter().any(|p| p.contains(&s)) {
            continue;
        }
        // A cause that repeats the context it is wrapped in (`a.npz` then `a.npz: bad`).
        if parts.last().is_some_and(|p| s.starts_with(p.as_str())) {
            parts.pop();
        }
        parts.push(s);
    }
    parts
        .join(": ")
        .chars()
        .map(|c| match c {
            c if c.is_control() => c.escape_default().to_string(),
            c => c.to_string(),
        })
        .collect()
}

/// What a run's target stop did, in one line for the terminal.
fn target_line(t: &crate::run::target::TargetStop) -> String {
    match t.reached_at {
        Some(it) => format!(
            "reached the target {} at iteration {it} (judged on the {})",
            t.target, t.judged_on
        ),
        None => format!(
            "did not reach the target {} (judged on the {})",
            t.target, t.judged_on
        ),
    }
}

/// Reads a TOML config file into `T` (unknown keys are errors), or `T::default()`.
pub fn read_config<T: DeserializeOwned + Default>(path: Option<&Path>) -> Result<T> {
    match path {
        Some(path) => config_from_bytes(&read_config_bytes(path)?, path),
        None => Ok(T::default()),
    }
}

/// A run's settings laid over its environment's recipe: `recipe` of the environment
/// `env_flag` names, else the file's, else the default's, with the TOML file in `bytes`
/// (read from `path`), if any, laid over it. `recipe` also gets the file as parsed, for
/// settings the recipe depends on (the method of `gairl train`); `env_of` reads a
/// config's environment.
pub(crate) fn recipe_config<T>(
    file: Option<(&[u8], &Path)>,
    env_flag: Option<&str>,
    recipe: impl Fn(gairl_core::env::EnvId, Option<&T>) -> T,
    env_of: fn(&T) -> gairl_core::env::EnvId,
) -> Result<T>
where
    T: DeserializeOwned + serde::Serialize + Default,
{
    let Some((bytes, path)) = file else {
        let env = env_flag.and_then(gairl_core::env::EnvId::parse);
        // An unknown environment is named by `validate` once the flag is applied.
        return Ok(env.map_or_else(T::default, |e| recipe(e, None)));
    };
    // Parsing into the type first keeps its error messages (line, unknown key) for bad files.
    let parsed: T = config_from_bytes(bytes, path)?;
    let Some(env) = env_flag.map_or(Some(env_of(&parsed)), gairl_core::env::EnvId::parse) else {
        return Ok(parsed);
    };
    let user: toml::Table = config_from_bytes(bytes, path)?;
    let mut merged = toml::Table::try_from(recipe(env, Some(&parsed)))?;
    overlay(&mut merged, user);
    Ok(merged.try_into()?)
}

/// The bytes of the config file at `path`, at most [`limits::MAX_TOML_BYTES`] of them.
pub(crate) fn read_config_bytes(path: &Path) -> Result<Vec<u8>> {
    let mut bytes = Vec::new();
    std::fs::File::open(path)
        .and_then(|f| {
            let mut f = std::io::Read::take(f, limits::MAX_TOML_BYTES + 1);
            std::io::Read::read_to_end(&mut f, &mut bytes)
        })
        .with_context(|| format!("{}: cannot read config", path.display()))?;
    if bytes.len() as u64 > limits::MAX_TOML_BYTES {
        bail!(
            "{}: larger than the {} MiB limit of a config file",
            path.display(),
            limits::MAX_TOML_BYTES >> 20
        );
    }
    Ok(bytes)
}

/// Parses the TOML file held in `bytes` into `T`; `path` names it in errors.
pub fn config_from_bytes<T: DeserializeOwned>(bytes: &[u8], path: &Path) -> Result<T> {
    let text = std::str::from_utf8(bytes)
        .map_err(|e| anyhow::anyhow!("{}: not UTF-8 text: {e}", path.display()))?;
    parse_config(path, text)
}

/// Parses the TOML `text` of the file at `path` into `T`, naming the file in errors.
fn parse_config<T: DeserializeOwned>(path: &Path, text: &str) -> Result<T> {
    toml::from_str(text).map_err(|e| {
        anyhow::anyhow!(
            "{}: {}",
            path.display(),
            without_rust_types(e.to_string().trim()).replace('\n', " ")
        )
    })
}

/// serde's "expected struct ValueConfig" names a Rust type; a TOML user wants a table.
fn without_rust_types(message: &str) -> String {
    let mut out = String::with_capacity(message.len());
    let mut rest = message;
    while let Some(i) = rest.find("struct ") {
        out.push_str(&rest[..i]);
        rest = rest[i + "struct ".len()..].trim_start_matches(|c: char| c.is_alphanumeric());
        out.push_str("a table");
    }
    out.push_str(rest);
    out
}

/// Checks `merged` (the file's settings with flags laid over them) with `check`. A problem
/// the file's own settings already have is the file's: the message then names it.
fn validated<T, R>(
    merged: &T,
    file: Option<(&Path, &T)>,
    check: impl Fn(&T) -> Result<R>,
) -> Result<R> {
    check(merged).map_err(|e| match file {
        Some((path, f)) if check(f).is_err_and(|fe| fe.to_string() == e.to_string()) => {
            anyhow::anyhow!("{}: {e}", path.display())
        }
        _ => e,
    })
}

/// The `gairl` command with the defaults of the commands whose flags overlay a config
/// shown in their `--help` (the other commands' defaults are clap's own).
pub fn with_defaults(cmd: clap::Command) -> clap::Command {
    cmd.mut_subcommand("train", |c| flags::show_defaults(c, &TrainArgs::defaults()))
        .mut_subcommand("expert", |c| {
            flags::show_defaults(c, &ExpertArgs::defaults())
        })
        .mut_subcommand("bc", |c| flags::show_defaults(c, &BcArgs::defaults()))
        .mut_subcommand("train-on-reward", |c| {
            flags::show_defaults(c, &TrainOnRewardArgs::defaults())
        })
}

/// Lays `top` over `base`: tables merge key by key, anything else replaces.
fn overlay(base: &mut toml::Table, top: toml::Table) {
    for (k, v) in top {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(t)) => overlay(b, t),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Files every run folder holds besides its model.
const RUN_FILES: [&str; 6] = [
    "config.toml",
    "log.csv",
    "log.jsonl",
    "curve.svg",
    run::SUMMARY,
    run::CHECKPOINT,
];

/// Refuses a `--demos` file that the run into `out` would overwrite.
fn check_run_inputs(demos: &Path, out: &Path, models: &[&str]) -> Result<()> {
    let outs: Vec<PathBuf> = models
        .iter()
        .chain(&RUN_FILES)
        .map(|f| out.join(f))
        .collect();
    outs.iter()
        .fold(Files::new().input("--demos", demos), |f, p| {
            f.output("--out", p)
        })
        .check()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::adversarial::{Algo, TrainConfig};
    use crate::bc::BcConfig;
    use crate::rl::expert::ExpertConfig;
    use clap::Args;
    use gairl_core::env::EnvId;

    /// The `gairl` commands whose flags these tests read, with the defaults `main` shows.
    fn gairl() -> clap::Command {
        let sub = |name: &'static str, augment: fn(clap::Command) -> clap::Command| {
            augment(clap::Command::new(name))
        };
        with_defaults(clap::Command::new("gairl").subcommands([
            sub("quickstart", QuickstartArgs::augment_args),
            sub("expert", ExpertArgs::augment_args),
            sub("demos", DemosArgs::augment_args),
            sub("bc", BcArgs::augment_args),
            sub("eval", EvalArgs::augment_args),
            sub("train", TrainArgs::augment_args),
            sub("train-on-reward", TrainOnRewardArgs::augment_args),
            sub("export", ExportArgs::augment_args),
            sub("quantize", QuantizeArgs::augment_args),
            sub(
                "experiment",
                crate::experiment::ExperimentArgs::augment_args,
            ),
        ]))
    }

    /// The help of flag `id` of `gairl cmd`.
    fn help(cmd: &str, id: &str) -> String {
        let app = gairl();
        let sub = app.find_subcommand(cmd).unwrap();
        let a = sub.get_arguments().find(|a| a.get_id() == id).unwrap();
        a.get_help().map(ToString::to_string).unwrap_or_default()
    }

    /// Options that take a value and have no default value: absent means "none" or "from
    /// the input", as their help says.
    const NO_DEFAULT: &[(&str, &str)] = &[
        ("expert", "config"),
        ("train", "config"),
        ("train", "policy_options"),
        ("bc", "config"),
        ("bc", "env"),
        ("bc", "n_demos"),
        ("demos", "model"),
        ("demos", "from"),
        ("demos", "env"),
        ("eval", "env"),
        ("eval", "variant"),
        ("train-on-reward", "config"),
        ("train-on-reward", "variant"),
        ("export", "c_header"),
        ("export", "rust"),
        ("quantize", "golden"),
        ("experiment", "run"),
        ("experiment", "slurm_config"),
        ("experiment", "extra"),
    ];

    /// Every option of every command that takes a value and may be left out shows its
    /// default (clap's, or ours from the config types), or is listed in [`NO_DEFAULT`].
    #[test]
    fn every_command_shows_every_default() {
        for sub in gairl().get_subcommands() {
            let name = sub.get_name();
            for a in sub.get_arguments() {
                let id = a.get_id().as_str();
                let takes_value = a.get_action().takes_values() && a.get_long().is_some();
                if !takes_value || a.is_required_set() || id == "help" {
                    continue;
                }
                let help = a.get_help().map(ToString::to_string).unwrap_or_default();
                // "[default: V]", or "default V" in the text (not "defaults to the input's").
                let shown = !a.get_default_values().is_empty()
                    || help.contains("default ")
                    || help.contains("[default:");
                let listed = NO_DEFAULT.contains(&(name, id));
                assert!(shown != listed, "gairl {name} --{id}: {help:?}");
            }
        }
    }

    /// `gairl eval --help` names every variant with its task (the list is written out).
    #[test]
    fn eval_help_lists_every_variant() {
        let h = help("eval", "variant");
        for v in &gairl_core::env::variant::ALL {
            assert!(
                h.contains(v.name) && h.contains(v.base.name()),
                "{}: {h}",
                v.env_name
            );
        }
    }

    /// `gairl train --help` shows [`TrainConfig::default`]'s values.
    #[test]
    fn train_help_shows_the_config_defaults() {
        let d = TrainConfig::default();
        let ends = |id: &str, v: String| {
            let h = help("train", id);
            assert!(h.ends_with(&format!("[default: {v}]")), "{id}: {h}");
        };
        // The default, then each environment whose defaults differ, in `EnvId::ALL` order.
        let mut iterations = d.iterations.to_string();
        for id in EnvId::ALL {
            let n = TrainConfig::for_env(id).iterations;
            if n != d.iterations {
                iterations += &format!("; {}: {n}", id.name());
            }
        }
        assert_ne!(
            iterations,
            d.iterations.to_string(),
            "a continuous task's own"
        );
        ends("iterations", iterations);
        // A setting whose default depends on the method shows it per method where it does.
        let mut window = d.window.to_string();
        for id in EnvId::ALL {
            let ns = Algo::ALL.map(|a| TrainConfig::recipe(id, a).window);
            let labelled: Vec<(String, usize)> = match ns.iter().all(|&n| n == ns[0]) {
                true => vec![(id.name().to_string(), ns[0])],
                false => (Algo::ALL.iter().zip(ns))
                    .map(|(a, n)| (format!("{} ({})", id.name(), a.name()), n))
                    .collect(),
            };
            for (label, n) in labelled.into_iter().filter(|&(_, n)| n != d.window) {
                window += &format!("; {label}: {n}");
            }
        }
        assert!(window.contains('('), "a method's own: {window}");
        ends("window", window);
        ends("algo", Algo::Gairl.name().into());
        ends("seed", d.seed.to_string());
        ends("importance", format!("{:?}", d.loss.importance_weight));
        // Acrobot's methods take their expert's entropy bonus.
        let acrobot = TrainConfig::for_env(EnvId::AcrobotV1)
            .policy
            .trpo
            .entropy_coef;
        let entropy = format!("{:?}; acrobot-v1: {acrobot:?}", d.policy.trpo.entropy_coef);
        ends("entropy_coef", entropy);
        ends("schedule", "fixed".into());
        ends("env", d.env.to_string());
        // The default, then each environment whose form differs from it, in `EnvId::ALL` order.
        let cp = flags::shown(&d.effective_form(EnvId::CartPoleV0)).unwrap();
        let mut want = cp.clone();
        for id in EnvId::ALL {
            let form = flags::shown(&d.effective_form(id)).unwrap();
            if form != cp {
                want += &format!("; {}: {form}", id.name());
            }
        }
        ends("reward_form", want);
    }

    /// `gairl train` resolves the method's own recipe: from `--algo`, else the file's
    /// `algo`, and a file's own value still wins over the recipe's.
    #[test]
    fn train_takes_the_methods_recipe() {
        use clap::FromArgMatches;
        let dir = std::env::temp_dir().join(format!("gairl-recipe-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let config = |args: &[&str]| {
            let cmd = TrainArgs::augment_args(clap::Command::new("train"));
            let base = [
                "train",
                "--demos",
                "d.json",
                "--out",
                "o",
                "--env",
                "pendulum-v1",
            ];
            let m = cmd.get_matches_from(base.iter().chain(args));
            TrainArgs::from_arg_matches(&m).unwrap().config().unwrap()
        };
        let file = |name: &str, text: &str| {
            let p = dir.join(name);
            std::fs::write(&p, text).unwrap();
            p.display().to_string()
        };
        let recipe = |a| TrainConfig::recipe(EnvId::PendulumV1, a);
        for a in Algo::ALL {
            assert_eq!(config(&["--algo", a.name()]), recipe(a), "{}", a.name());
            let f = file(a.name(), &format!("algo = {:?}\n", a.name()));
            assert_eq!(
                config(&["--config", &f]),
                recipe(a),
                "{} in a file",
                a.name()
            );
        }
        assert_ne!(recipe(Algo::Mixgan).window, recipe(Algo::Optiongan).window);
        let own = file("own.toml", "algo = \"mixgan\"\nwindow = 4\n");
        assert_eq!(config(&["--config", &own]).window, 4);
        let flag = file("flag.toml", "window = 3\n");
        let c = config(&["--config", &flag, "--algo", "mixgan"]);
        assert_eq!((c.algo, c.window), (Algo::Mixgan, 3));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    /// `gairl expert --help` shows the default recipe and each environment's where it differs.
    #[test]
    fn expert_help_shows_each_environments_recipe() {
        let d = ExpertConfig::default();
        let it = help("expert", "iterations");
        let mut want = format!("[default: {}", d.iterations);
        for id in EnvId::ALL {
            let n = ExpertConfig::for_env(id).iterations;
            if n != d.iterations {
                want += &format!("; {}: {n}", id.name());
            }
        }
        want += "]";
        assert!(it.ends_with(&want), "{it}");
        let seed = help("expert", "seed");
        assert!(seed.ends_with(&format!("[default: {}]", d.seed)), "{seed}");
        let env = help("expert", "env");
        assert!(env.ends_with(&format!("[default: {}]", d.env)), "{env}");
        let ev = help("expert", "eval_episodes");
        assert!(
            ev.ends_with(&format!("[default: {}]", d.eval_episodes)),
            "{ev}"
        );
    }

    /// `gairl bc --help` shows [`BcConfig::default`]'s values.
    #[test]
    fn bc_help_shows_the_config_defaults() {
        let d = BcConfig::default();
        let steps = help("bc", "steps");
        assert!(
            steps.ends_with(&format!("[default: {}]", d.steps)),
            "{steps}"
        );
        let loss = help("bc", "loss");
        let name = flags::shown(&d.loss).unwrap();
        assert!(loss.ends_with(&format!("[default: {name}]")), "{loss}");
    }

    /// A flag given overrides the file, one not given keeps the file's value, and a seed
    /// above `i64::MAX` (which TOML cannot hold) is accepted.
    #[test]
    fn flags_overlay_the_config_field_by_field() {
        use clap::FromArgMatches;
        let parse = |args: &[&str]| {
            let cmd = TrainArgs::augment_args(clap::Command::new("train"));
            let m = cmd.try_get_matches_from(args).unwrap();
            TrainArgs::from_arg_matches(&m).unwrap()
        };
        let a = parse(&[
            "train",
            "--demos",
            "d.json",
            "--out",
            "o",
            "--seed",
            "18446744073709551615",
            "--importance",
            "0.5",
            "--reward-form",
            "log-d",
            "--schedule",
            "adaptive",
        ]);
        let mut c = TrainConfig {
            iterations: 7,
            ..TrainConfig::default()
        };
        flags::Overlay::overlay(&a, &mut c);
        assert_eq!(c.seed, u64::MAX);
        assert_eq!(c.iterations, 7);
        assert_eq!(c.loss.importance_weight, 0.5);
        assert_eq!(c.reward_form, Some(gairl_core::reward::RewardForm::LogD));
        assert_eq!(
            c.schedule,
            crate::adversarial::schedule::Schedule::adaptive()
        );
        let unchanged = TrainConfig {
            iterations: 7,
            ..TrainConfig::default()
        };
        let mut c = unchanged.clone();
        flags::Overlay::overlay(&parse(&["train", "--demos", "d", "--out", "o"]), &mut c);
        assert_eq!(c, unchanged);
    }
}
