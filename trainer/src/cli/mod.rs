//! The `gairl` command line: argument types and what each command does. `main.rs` only
//! parses and dispatches, so tests can drive the same functions.

use crate::bc::{self, BcConfig, BcLoss};
use crate::data::demos::{self, Demos};
use crate::data::eval;
use crate::env::parse as parse_env;
use crate::formats::fsio;
use crate::formats::model;
use crate::formats::outputs::Files;
use crate::limits;
use crate::rl::expert::{self, ExpertConfig};
use crate::run;
use anyhow::{Context, Result, bail};
use clap::Args;
use gairl_core::env::EnvId;
use serde::de::DeserializeOwned;
use std::fmt::Write as _;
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

/// Reads a TOML config file into `T` (unknown keys are errors), or `T::default()`.
pub fn read_config<T: DeserializeOwned + Default>(path: Option<&Path>) -> Result<T> {
    match path {
        Some(path) => config_from_bytes(&read_config_bytes(path)?, path),
        None => Ok(T::default()),
    }
}

/// The bytes of the config file at `path`, at most [`limits::MAX_TOML_BYTES`] of them.
fn read_config_bytes(path: &Path) -> Result<Vec<u8>> {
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

/// The expert's settings: the defaults of its environment ([`ExpertConfig::for_env`]; the
/// environment from `env_flag`, else the file's `env`, else CartPole-v0) with the TOML file
/// at `path`, if any, laid over them.
fn read_expert_config(path: Option<&Path>, env_flag: Option<&str>) -> Result<ExpertConfig> {
    let Some(path) = path else {
        let env = env_flag.and_then(EnvId::parse);
        // An unknown environment is named by `validate` once the flag is applied.
        return Ok(env.map_or_else(ExpertConfig::default, ExpertConfig::for_env));
    };
    expert_config_from_bytes(&read_config_bytes(path)?, path, env_flag)
}

/// [`read_expert_config`] of a file held in `bytes`; `path` names it in errors.
pub fn expert_config_from_bytes(
    bytes: &[u8],
    path: &Path,
    env_flag: Option<&str>,
) -> Result<ExpertConfig> {
    // Parsing into the type first keeps its error messages (line, unknown key) for bad files.
    let file: ExpertConfig = config_from_bytes(bytes, path)?;
    let Some(env) = EnvId::parse(env_flag.unwrap_or(&file.env)) else {
        return Ok(file);
    };
    let user: toml::Table = config_from_bytes(bytes, path)?;
    let mut merged = toml::Table::try_from(ExpertConfig::for_env(env))?;
    overlay(&mut merged, user);
    Ok(merged.try_into()?)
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

/// `gairl expert`.
#[derive(Args, Debug)]
pub struct ExpertArgs {
    /// Environment: cartpole-v0, cartpole-v1 or mountaincar-v0. Settings not given default
    /// to the environment's recipe (MountainCar: 200 iterations of 10000 steps, entropy
    /// bonus 0.01).
    #[arg(long)]
    pub env: Option<String>,
    /// Run seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// TRPO iterations (default 60; 200 on MountainCar).
    #[arg(long)]
    pub iterations: Option<u64>,
    /// Minimum steps per batch, whole episodes (default 4000; 10000 on MountainCar). A
    /// batch must fit a 4 GiB memory budget: about 870000 steps with the default network.
    #[arg(long)]
    pub batch_steps: Option<usize>,
    /// Episodes of the final evaluation (at most 1000000).
    #[arg(long)]
    pub eval_episodes: Option<usize>,
    /// Baseline of the advantages: auto (= linear for experts), linear or mlp.
    #[arg(long, value_enum)]
    pub baseline: Option<crate::rl::pg::BaselineKind>,
    /// Entropy bonus: weight of the policy's mean entropy in TRPO's surrogate (0 = none).
    #[arg(long)]
    pub entropy_coef: Option<f64>,
    /// TOML file with any of the settings (flags override it).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Continue an interrupted run in --out.
    #[arg(long)]
    pub resume: bool,
}

impl ExpertArgs {
    /// The resolved configuration.
    pub fn config(&self) -> Result<ExpertConfig> {
        let file = read_expert_config(self.config.as_deref(), self.env.as_deref())?;
        let mut c = file.clone();
        if let Some(v) = &self.env {
            c.env = v.clone();
        }
        if let Some(v) = self.seed {
            c.seed = v;
        }
        if let Some(v) = self.iterations {
            c.iterations = v;
        }
        if let Some(v) = self.batch_steps {
            c.batch_steps = v;
        }
        if let Some(v) = self.eval_episodes {
            c.eval_episodes = v;
        }
        if let Some(b) = self.baseline {
            c.policy.baseline = b;
        }
        if let Some(v) = self.entropy_coef {
            c.policy.trpo.entropy_coef = v;
        }
        let file = self.config.as_deref().map(|p| (p, &file));
        validated(&c, file, ExpertConfig::validate)?;
        Ok(c)
    }
}

/// Runs `gairl expert`.
pub fn expert(a: ExpertArgs) -> Result<()> {
    let c = a.config()?;
    let s = expert::run(&a.out, &c, a.resume)?;
    println!("{}", s.eval);
    println!(
        "kept the policy of iteration {} (see `keep` in the config)",
        s.kept_iteration
    );
    println!(
        "trained {} iterations in {:.1} s; wrote {}/policy.gairl, log.csv, log.jsonl, curve.svg, summary.json",
        s.iterations,
        s.train_time_s,
        a.out.display()
    );
    Ok(())
}

/// `gairl demos`.
#[derive(Args, Debug)]
pub struct DemosArgs {
    /// Policy model to record (mutually exclusive with --from).
    #[arg(long, conflicts_with = "from")]
    pub model: Option<PathBuf>,
    /// Convert an existing demonstrations file (.json or .npz) instead of recording.
    #[arg(long)]
    pub from: Option<PathBuf>,
    /// Environment (defaults to the model's).
    #[arg(long)]
    pub env: Option<String>,
    /// Episodes to record (at most 10000: they are held in memory and written as one file).
    #[arg(long, default_value_t = 100)]
    pub episodes: usize,
    /// Seed of the recording streams.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Record the most likely actions instead of sampling (the paper sampled).
    #[arg(long)]
    pub greedy: bool,
    /// Output file: .json (gairl's format) or .npz (NumPy).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `gairl demos`.
pub fn demos(a: DemosArgs) -> Result<()> {
    let env = a.env.as_deref().map(parse_env).transpose()?;
    let mut files = Files::new().output("--out", &a.out);
    for (flag, p) in [("--model", &a.model), ("--from", &a.from)] {
        if let Some(p) = p {
            files = files.input(flag, p);
        }
    }
    files.check()?;
    let d = match (&a.model, &a.from) {
        (Some(m), None) => {
            if a.episodes == 0 {
                bail!("--episodes must be at least 1");
            }
            limits::check_count("--episodes", a.episodes, limits::MAX_DEMO_EPISODES)?;
            let (env, p) = model::load_policy(m, env)?;
            demos::record(
                env,
                &p.shape,
                &p.weights,
                a.episodes,
                a.seed,
                a.greedy,
                format!("gairl demos --model {} --seed {}", m.display(), a.seed),
            )
            .with_context(|| m.display().to_string())?
        }
        (None, Some(f)) => Demos::load(f)?,
        _ => bail!("give either --model (record) or --from (convert)"),
    };
    if a.out.extension().is_some_and(|e| e == "npz") {
        d.save_npz(&a.out)?;
    } else {
        d.save(&a.out)?;
    }
    let (m, s) = d.return_stats();
    println!(
        "{} episodes ({} steps) of {}, return {m:.2} +/- {s:.2}; wrote {}",
        d.episodes.len(),
        d.steps(),
        d.env.name(),
        a.out.display()
    );
    Ok(())
}

/// Files every run folder holds besides its model.
const RUN_FILES: [&str; 6] = [
    "config.toml",
    "log.csv",
    "log.jsonl",
    "curve.svg",
    "summary.json",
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

/// `gairl bc`.
#[derive(Args, Debug)]
pub struct BcArgs {
    /// Demonstrations (.json or .npz).
    #[arg(long)]
    pub demos: PathBuf,
    /// Environment to evaluate on (defaults to the demonstrations').
    #[arg(long)]
    pub env: Option<String>,
    /// Use only this many demonstrations, chosen at random with --seed.
    #[arg(long)]
    pub n_demos: Option<usize>,
    /// Seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Gradient steps.
    #[arg(long)]
    pub steps: Option<usize>,
    /// Loss: cross-entropy or mse-one-hot (the authors').
    #[arg(long, value_parser = ["cross-entropy", "mse-one-hot"])]
    pub loss: Option<String>,
    /// Evaluation episodes (at most 1000000).
    #[arg(long, default_value_t = 20)]
    pub eval_episodes: usize,
    /// TOML file with any of the settings (flags override it).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `gairl bc`.
pub fn bc(a: BcArgs) -> Result<()> {
    let file: BcConfig = read_config(a.config.as_deref())?;
    let mut c = file.clone();
    if let Some(v) = a.seed {
        c.seed = v;
    }
    if let Some(v) = a.steps {
        c.steps = v;
    }
    if let Some(l) = &a.loss {
        c.loss = if l == "mse-one-hot" {
            BcLoss::MseOneHot
        } else {
            BcLoss::CrossEntropy
        };
    }
    validated(
        &c,
        a.config.as_deref().map(|p| (p, &file)),
        BcConfig::validate,
    )?;
    limits::check_count(
        "--eval-episodes",
        a.eval_episodes,
        limits::MAX_EVAL_EPISODES,
    )?;
    check_run_inputs(&a.demos, &a.out, &["policy.gairl"])?;
    let mut d = Demos::load(&a.demos)?;
    let env = match &a.env {
        Some(e) => parse_env(e)?,
        None => d.env,
    };
    if env.obs_dim() != d.env.obs_dim() || env.n_actions() != d.env.n_actions() {
        bail!(
            "{}: demonstrations of {} do not fit {}",
            a.demos.display(),
            d.env.name(),
            env.name()
        );
    }
    d.env = env;
    if let Some(n) = a.n_demos {
        d = d.choose(n, c.seed)?.0;
    }
    let _lock = run::lock(&a.out)?;
    if ["config.toml", "policy.gairl"]
        .iter()
        .any(|f| a.out.join(f).exists())
    {
        return Err(run::holds_a_run(&a.out, false));
    }
    let r = bc::train(&d, &c)?;
    let ev = eval::evaluate(
        env,
        &r.shape,
        &r.params,
        a.eval_episodes.max(1),
        c.seed,
        true,
    )?;
    model::save_policy(
        &a.out.join("policy.gairl"),
        env,
        r.shape,
        &r.params,
        model::meta("bc", c.seed, c.steps as u64),
    )?;
    fsio::write_atomic(&a.out.join("config.toml"), toml::to_string(&c)?.as_bytes())?;
    let mut csv = String::from("step,loss\n");
    for (s, l) in &r.curve {
        let _ = writeln!(csv, "{s},{l}");
    }
    fsio::write_atomic(&a.out.join("log.csv"), csv.as_bytes())?;
    fsio::write_json(
        &a.out.join("summary.json"),
        &serde_json::json!({ "eval": ev, "train_accuracy": r.train_accuracy, "demos": d.episodes.len() }),
    )?;
    println!("{ev}");
    println!(
        "train accuracy {:.4} on {} demonstrations; wrote {}/policy.gairl",
        r.train_accuracy,
        d.episodes.len(),
        a.out.display()
    );
    Ok(())
}

/// `gairl eval`.
#[derive(Args, Debug)]
pub struct EvalArgs {
    /// Model file holding a policy.
    #[arg(long)]
    pub model: PathBuf,
    /// Environment (defaults to the model's; must have the same sizes).
    #[arg(long)]
    pub env: Option<String>,
    /// Episodes (at most 1000000).
    #[arg(long, default_value_t = 20)]
    pub episodes: usize,
    /// Seed of the evaluation streams.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Most likely actions instead of samples.
    #[arg(long)]
    pub greedy: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    pub json: bool,
}

/// Runs `gairl eval`.
pub fn eval(a: EvalArgs) -> Result<()> {
    if a.episodes == 0 {
        bail!("--episodes must be at least 1");
    }
    limits::check_count("--episodes", a.episodes, limits::MAX_EVAL_EPISODES)?;
    let env = a.env.as_deref().map(parse_env).transpose()?;
    let (env, p) = model::load_policy(&a.model, env)?;
    let r = eval::evaluate(env, &p.shape, &p.weights, a.episodes, a.seed, a.greedy)
        .with_context(|| a.model.display().to_string())?;
    if a.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        println!("{r}");
    }
    Ok(())
}

/// `gairl export`.
#[derive(Args, Debug)]
pub struct ExportArgs {
    /// Model file.
    #[arg(long)]
    pub model: PathBuf,
    /// Write a C header with the bytes as `const uint8_t NAME[]`.
    #[arg(long)]
    pub c_header: Option<PathBuf>,
    /// Write a Rust file with the bytes as `pub static NAME: [u8; N]`.
    #[arg(long)]
    pub rust: Option<PathBuf>,
    /// Symbol name.
    #[arg(long, default_value = "GAIRL_MODEL")]
    pub name: String,
}

/// Words C (C23, and macros of its standard headers) or Rust (2024, strict and reserved)
/// keeps for itself: a symbol named so does not compile in one of them.
const KEYWORDS: &[&str] = &[
    // C
    "alignas",
    "alignof",
    "auto",
    "bool",
    "break",
    "case",
    "char",
    "const",
    "constexpr",
    "continue",
    "default",
    "do",
    "double",
    "else",
    "enum",
    "extern",
    "false",
    "float",
    "for",
    "goto",
    "if",
    "inline",
    "int",
    "long",
    "nullptr",
    "register",
    "restrict",
    "return",
    "short",
    "signed",
    "sizeof",
    "static",
    "static_assert",
    "struct",
    "switch",
    "thread_local",
    "true",
    "typedef",
    "typeof",
    "typeof_unqual",
    "union",
    "unsigned",
    "void",
    "volatile",
    "while",
    "NULL",
    "EOF",
    "errno",
    "assert",
    // Rust (those C has are above)
    "as",
    "async",
    "await",
    "crate",
    "dyn",
    "fn",
    "impl",
    "in",
    "let",
    "loop",
    "match",
    "mod",
    "move",
    "mut",
    "pub",
    "ref",
    "self",
    "Self",
    "super",
    "trait",
    "type",
    "unsafe",
    "use",
    "where",
    "abstract",
    "become",
    "box",
    "final",
    "gen",
    "macro",
    "override",
    "priv",
    "try",
    "unsized",
    "virtual",
    "yield",
    "_",
];

/// Refuses a symbol name that is not an identifier in both C and Rust, or is a keyword of
/// either; names starting with `__` or `_` and a capital are reserved to C's implementation.
fn check_symbol(name: &str) -> Result<()> {
    let identifier = name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
        && name.starts_with(|c: char| c.is_ascii_alphabetic() || c == '_');
    if !identifier {
        bail!(
            "--name '{name}' is not a C and Rust identifier (letters, digits and '_', not starting with a digit)"
        );
    }
    let reserved = name.starts_with("__")
        || (name.starts_with('_') && name[1..].starts_with(|c: char| c.is_ascii_uppercase()));
    if KEYWORDS.contains(&name) || reserved {
        bail!("--name '{name}' is a keyword or reserved name in C or Rust; choose another");
    }
    Ok(())
}

/// Runs `gairl export`.
pub fn export(a: ExportArgs) -> Result<()> {
    if a.c_header.is_none() && a.rust.is_none() {
        bail!("give --c-header FILE and/or --rust FILE");
    }
    let mut files = Files::new().input("--model", &a.model);
    for (flag, p) in [("--c-header", &a.c_header), ("--rust", &a.rust)] {
        if let Some(p) = p {
            files = files.output(flag, p);
        }
    }
    files.check()?;
    check_symbol(&a.name)?;
    let bytes = model::read_bytes(&a.model)?;
    gairl_runtime::load(&bytes).map_err(|e| anyhow::anyhow!("{}: {e}", a.model.display()))?;
    let hex = |per_line: usize| -> String {
        bytes
            .chunks(per_line)
            .map(|c| {
                c.iter()
                    .map(|b| format!("0x{b:02x},"))
                    .collect::<Vec<_>>()
                    .join(" ")
            })
            .collect::<Vec<_>>()
            .join("\n    ")
    };
    let source = a
        .model
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    if let Some(p) = &a.c_header {
        let guard = format!("{}_H", a.name.to_ascii_uppercase());
        let text = format!(
            "/* Generated by `gairl export` from {source}; load with gairl_runtime::load. */\n#ifndef {guard}\n#define {guard}\n#include <stdint.h>\n\n/* Aligned for DMA/flash reads; the runtime itself needs no alignment. */\nstatic const uint8_t {name}[{n}] __attribute__((aligned(4))) = {{\n    {body}\n}};\n#define {name}_LEN {n}u\n\n#endif\n",
            name = a.name,
            n = bytes.len(),
            body = hex(12)
        );
        fsio::write_atomic(p, text.as_bytes())?;
    }
    if let Some(p) = &a.rust {
        let text = format!(
            "// Generated by `gairl export` from {source}; load with `gairl_runtime::load(&{name})`.\n#[rustfmt::skip]\npub static {name}: [u8; {n}] = [\n    {body}\n];\n",
            name = a.name,
            n = bytes.len(),
            body = hex(12)
        );
        fsio::write_atomic(p, text.as_bytes())?;
    }
    println!("exported {} bytes from {}", bytes.len(), a.model.display());
    Ok(())
}

/// Runs `gairl inspect`: prints what the file holds, after the runtime's full check.
pub fn inspect(path: &Path) -> Result<()> {
    let bytes = model::read_bytes(path)?;
    let m = gairl_runtime::load(&bytes).map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
    let h = m.header();
    println!(
        "{}: valid gairl model, {} bytes",
        path.display(),
        bytes.len()
    );
    println!(
        "  format version {}, schema hash {:#x}, payload {} bytes, crc32 {:#010x}",
        h.version, h.schema_hash, h.payload_len, h.payload_crc
    );
    println!(
        "  environment {} (obs_dim {}, {} actions)",
        m.env().name(),
        m.obs_dim(),
        m.n_actions()
    );
    let meta = m.meta();
    println!(
        "  trained by {} ({}), seed {}, {} iterations",
        meta.algorithm, meta.trainer_version, meta.seed, meta.iterations
    );
    match m.policy() {
        Some(p) => {
            let s = p.shape();
            println!(
                "  policy: {} -> {} -> {} -> {} ({:?}), {} parameters",
                s.obs_dim,
                s.hidden[0],
                s.hidden[1],
                s.n_actions,
                s.activation,
                s.param_count()
            );
        }
        None => println!("  policy: none"),
    }
    match m.reward() {
        Some(r) => {
            let s = r.shape();
            let d = s.disc;
            println!(
                "  reward: {} option(s), {:?}, form {:?}; each: window {} x {} -> conv {} -> conv {} ({:?}) -> {} ReLU -> 1; {} parameters in all",
                s.options,
                s.combine,
                s.form,
                d.window,
                d.obs_dim,
                d.filters[0],
                d.filters[1],
                d.conv_activation,
                d.hidden,
                s.param_count()
            );
        }
        None => println!("  reward: none"),
    }
    Ok(())
}

/// `gairl train`.
#[derive(Args, Debug)]
pub struct TrainArgs {
    /// Method.
    #[arg(long, value_enum)]
    pub algo: Option<crate::adversarial::Algo>,
    /// Environment: cartpole-v0, cartpole-v1 or mountaincar-v0.
    #[arg(long)]
    pub env: Option<String>,
    /// Expert demonstrations (.json or .npz); only their observations are used.
    #[arg(long)]
    pub demos: PathBuf,
    /// Run seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// TRPO iterations.
    #[arg(long)]
    pub iterations: Option<u64>,
    /// Minimum steps per batch (whole episodes). The batch and the noise paths must fit a
    /// 4 GiB memory budget: about 800000 steps with the default networks.
    #[arg(long)]
    pub batch_steps: Option<usize>,
    /// Demonstrations to use, chosen at random with the seed.
    #[arg(long)]
    pub n_demos: Option<usize>,
    /// Window length n (states per discriminator input).
    #[arg(long)]
    pub window: Option<usize>,
    /// Reward options (MixGan, OptionGan).
    #[arg(long)]
    pub options: Option<usize>,
    /// Importance (load-balancing) weight.
    #[arg(long)]
    pub importance: Option<f64>,
    /// Mutual-information (correlation) penalty weight.
    #[arg(long)]
    pub mi_weight: Option<f64>,
    /// Update schedule: fixed (3 epochs every 6 iterations) or adaptive (the paper's 3.3.3).
    #[arg(long, value_parser = ["fixed", "adaptive"])]
    pub schedule: Option<String>,
    /// Reward form: d, d-minus-one, log-d or neg-log-one-minus-d.
    #[arg(long, value_parser = ["d", "d-minus-one", "log-d", "neg-log-one-minus-d"])]
    pub reward_form: Option<String>,
    /// Baseline of the policy's advantages: auto (MLP on MountainCar, linear otherwise),
    /// linear or mlp.
    #[arg(long, value_enum)]
    pub baseline: Option<crate::rl::pg::BaselineKind>,
    /// Entropy bonus: weight of the policy's mean entropy in TRPO's surrogate (0 = none).
    #[arg(long)]
    pub entropy_coef: Option<f64>,
    /// TOML file with any of the settings (flags override it).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Output folder.
    #[arg(long)]
    pub out: PathBuf,
    /// Continue an interrupted run in --out.
    #[arg(long)]
    pub resume: bool,
}

impl TrainArgs {
    /// The resolved configuration.
    pub fn config(&self) -> Result<crate::adversarial::TrainConfig> {
        use gairl_core::reward::RewardForm;
        let file: crate::adversarial::TrainConfig = read_config(self.config.as_deref())?;
        let mut c = file.clone();
        if let Some(v) = self.algo {
            c.algo = v;
        }
        if let Some(v) = &self.env {
            c.env = v.clone();
        }
        if let Some(v) = self.seed {
            c.seed = v;
        }
        if let Some(v) = self.iterations {
            c.iterations = v;
        }
        if let Some(v) = self.batch_steps {
            c.batch_steps = v;
        }
        if let Some(v) = self.n_demos {
            c.n_demos = v;
        }
        if let Some(v) = self.window {
            c.window = v;
        }
        if let Some(v) = self.options {
            c.options = v;
        }
        if let Some(v) = self.importance {
            c.loss.importance_weight = v;
        }
        if let Some(v) = self.mi_weight {
            c.loss.mi_weight = v;
        }
        if let Some(s) = &self.schedule {
            c.schedule = if s == "adaptive" {
                crate::adversarial::schedule::Schedule::adaptive()
            } else {
                crate::adversarial::schedule::Schedule::default()
            };
        }
        if let Some(b) = self.baseline {
            c.policy.baseline = b;
        }
        if let Some(v) = self.entropy_coef {
            c.policy.trpo.entropy_coef = v;
        }
        if let Some(f) = &self.reward_form {
            c.reward_form = Some(match f.as_str() {
                "d" => RewardForm::D,
                "d-minus-one" => RewardForm::DMinusOne,
                "log-d" => RewardForm::LogD,
                _ => RewardForm::NegLogOneMinusD,
            });
        }
        let file = self.config.as_deref().map(|p| (p, &file));
        validated(&c, file, crate::adversarial::TrainConfig::validate)?;
        Ok(c)
    }
}

/// Runs `gairl train`.
pub fn train(a: TrainArgs) -> Result<()> {
    let c = a.config()?;
    check_run_inputs(&a.demos, &a.out, &["model.gairl"])?;
    let mut demos = Demos::load(&a.demos)?;
    // Where they came from, for the record at the top of config.toml.
    demos.source = match demos.source.as_str() {
        "" => a.demos.display().to_string(),
        s => format!("{} ({s})", a.demos.display()),
    };
    let env = c.validate()?;
    if demos.env.obs_dim() != env.obs_dim() {
        bail!(
            "{}: demonstrations of {} ({} observations) do not fit {}",
            a.demos.display(),
            demos.env.name(),
            demos.env.obs_dim(),
            env.name()
        );
    }
    let s = crate::adversarial::run(&a.out, &c, &demos, a.resume)?;
    println!("{}", s.eval);
    println!(
        "{} trained {} iterations in {:.1} s from {} demonstrations; wrote {}/model.gairl (policy + reward), log.csv, log.jsonl, curve.svg, summary.json",
        c.algo.name(),
        c.iterations,
        s.train_time_s,
        c.n_demos,
        a.out.display()
    );
    Ok(())
}

/// `gairl quickstart`.
#[derive(Args, Debug)]
pub struct QuickstartArgs {
    /// Environment: cartpole-v0, cartpole-v1 or mountaincar-v0.
    #[arg(long, default_value = "cartpole-v0")]
    pub env: String,
    /// Method.
    #[arg(long, value_enum, default_value = "gairl")]
    pub algo: crate::adversarial::Algo,
    /// Seed of every stage.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output folder (stages go to expert/, demos.json, train/).
    #[arg(long, default_value = "runs/quickstart")]
    pub out: PathBuf,
}

/// Runs `gairl quickstart`: the whole path with default settings. An expert is trained
/// with TRPO on the true reward, 100 demonstrations are recorded, a reward and a policy
/// are learned from 10 of them (states only), and both policies are evaluated.
pub fn quickstart(a: QuickstartArgs) -> Result<()> {
    let env = parse_env(&a.env)?;
    let expert_cfg = ExpertConfig {
        seed: a.seed,
        ..ExpertConfig::for_env(env)
    };
    let expert_dir = a.out.join("expert");
    let resume = expert_dir.join(crate::run::CHECKPOINT).exists();
    println!(
        "1/3 expert: TRPO on the true reward of {} -> {}",
        env.name(),
        expert_dir.display()
    );
    let es = expert::run(&expert_dir, &expert_cfg, resume)?;
    println!("    {}", es.eval);
    let (_, p) = model::load_policy(&expert_dir.join("policy.gairl"), Some(env))?;
    let demos_path = a.out.join("demos.json");
    let d = demos::record(
        env,
        &p.shape,
        &p.weights,
        100,
        a.seed,
        false,
        "gairl quickstart".into(),
    )
    .with_context(|| expert_dir.join("policy.gairl").display().to_string())?;
    d.save(&demos_path)?;
    let (m, s) = d.return_stats();
    println!(
        "2/3 demos: 100 episodes, return {m:.2} +/- {s:.2} -> {}",
        demos_path.display()
    );
    let train_cfg = crate::adversarial::TrainConfig {
        algo: a.algo,
        env: env.name().into(),
        seed: a.seed,
        ..Default::default()
    };
    let train_dir = a.out.join("train");
    let resume = train_dir.join(crate::run::CHECKPOINT).exists();
    println!(
        "3/3 {}: reward and policy from {} demonstrations' states -> {}",
        a.algo.name(),
        train_cfg.n_demos,
        train_dir.display()
    );
    let ts = crate::adversarial::run(&train_dir, &train_cfg, &d, resume)?;
    println!("    {}", ts.eval);
    println!();
    println!("| policy | mean return | std | episodes |");
    println!("|---|---|---|---|");
    println!(
        "| expert (TRPO, true reward) | {:.2} | {:.2} | {} |",
        es.eval.mean, es.eval.std, es.eval.episodes
    );
    println!(
        "| {} (learned reward) | {:.2} | {:.2} | {} |",
        a.algo.name(),
        ts.eval.mean,
        ts.eval.std,
        ts.eval.episodes
    );
    println!();
    println!(
        "model with policy and reward: {}/model.gairl (gairl inspect / gairl export)",
        train_dir.display()
    );
    Ok(())
}
