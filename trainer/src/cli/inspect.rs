//! `gairl inspect`: what a model file holds, float (versions 1, 3, 4 and 5) or int8 (version 2).

use crate::formats::model;
use anyhow::Result;
use gairl_core::policy::PolicyShape;
use gairl_core::policy_options::OptionsShape;
use gairl_core::reward::RewardShape;
use gairl_runtime::{GaussianPolicy, Header, LoadError, Meta};
use std::path::Path;

/// What `inspect` prints, whichever loader read the file.
struct Contents<'a> {
    header: Header,
    /// `" (int8 weights)"` for a quantised file, empty for a float one.
    numbers: &'static str,
    env: &'a str,
    obs_dim: usize,
    n_actions: usize,
    meta: Meta<'a>,
    policy: Option<PolicyShape>,
    /// A version-4 file's Gaussian policy (continuous actions).
    gaussian: Option<GaussianPolicy<'a>>,
    /// A version-5 file's options policy (heads picked by the reward's gate).
    options: Option<OptionsShape>,
    reward: Option<RewardShape>,
}

/// Runs `gairl inspect`: prints what the file holds, after the runtime's full check.
pub fn inspect(path: &Path) -> Result<()> {
    let bytes = model::read_bytes(path)?;
    let failed = |e: &dyn std::fmt::Display| anyhow::anyhow!("{}: {e}", path.display());
    match gairl_runtime::load(&bytes) {
        Ok(m) => print(
            path,
            bytes.len(),
            &Contents {
                header: *m.header(),
                numbers: "",
                env: m.env().name(),
                obs_dim: m.obs_dim(),
                n_actions: m.n_actions(),
                meta: *m.meta(),
                policy: m.policy().map(|p| *p.shape()),
                gaussian: m.gaussian(),
                options: m.options().map(|o| *o.shape()),
                reward: m.reward().map(|r| *r.shape()),
            },
        ),
        // The int8 format is its own version: only then is the int8 loader the judge.
        Err(LoadError::UnsupportedVersion { found, .. })
            if found == gairl_runtime::int8::VERSION =>
        {
            let q = gairl_runtime::int8::load(&bytes).map_err(|e| failed(&e))?;
            print(
                path,
                bytes.len(),
                &Contents {
                    header: q.header,
                    numbers: " (int8 weights)",
                    env: q.env.name(),
                    obs_dim: q.env.obs_dim(),
                    n_actions: q.env.n_actions(),
                    meta: q.meta,
                    policy: q.policy.map(|p| p.shape),
                    gaussian: None,
                    options: None,
                    reward: q.reward.map(|r| r.shape),
                },
            )
        }
        Err(e) => return Err(failed(&e)),
    }
    Ok(())
}

fn print(path: &Path, len: usize, c: &Contents<'_>) {
    let h = &c.header;
    println!("{}: valid gairl model, {len} bytes", path.display());
    println!(
        "  format version {}{}, schema hash {:#x}, payload {} bytes, crc32 {:#010x}",
        h.version, c.numbers, h.schema_hash, h.payload_len, h.payload_crc
    );
    match &c.gaussian {
        // n_actions is 0 for continuous actions: say what they are instead.
        Some(g) if c.n_actions == 0 => println!(
            "  environment {} (obs_dim {}, continuous actions of {} value(s))",
            c.env,
            c.obs_dim,
            g.action_dim()
        ),
        _ => println!(
            "  environment {} (obs_dim {}, {} actions)",
            c.env, c.obs_dim, c.n_actions
        ),
    }
    let meta = &c.meta;
    println!(
        "  trained by {} ({}), seed {}, {} iterations",
        meta.algorithm, meta.trainer_version, meta.seed, meta.iterations
    );
    match &c.policy {
        Some(s) => println!(
            "  policy: {} -> {} -> {} -> {} ({:?}), {} parameters",
            s.obs_dim,
            s.hidden[0],
            s.hidden[1],
            s.n_actions,
            s.activation,
            s.param_count()
        ),
        None if c.gaussian.is_some() => {}
        None => match &c.options {
            Some(o) => print_options(o),
            None => println!("  policy: none"),
        },
    }
    if let Some(g) = &c.gaussian {
        print_gaussian(g);
    }
    match &c.reward {
        Some(s) => {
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
}

/// An options policy's line: the heads' network, how many, how they share parameters.
fn print_options(o: &OptionsShape) {
    let s = &o.head;
    println!(
        "  policy: {} {:?} options heads, each {} -> {} -> {} -> {} ({:?}), picked by the reward's gate; {} parameters",
        o.heads,
        o.layout,
        s.obs_dim,
        s.hidden[0],
        s.hidden[1],
        s.n_actions,
        s.activation,
        o.param_count()
    );
}

/// A Gaussian policy's line: the mean network, the log-stds and the bounds actions are
/// clipped to.
fn print_gaussian(g: &GaussianPolicy<'_>) {
    let s = g.shape();
    let n = g.action_dim();
    let list = |f: &dyn Fn(usize) -> String| (0..n).map(f).collect::<Vec<_>>().join(", ");
    let log_std = list(&|i| format!("{}", g.log_std(i).unwrap_or(f32::NAN)));
    let bounds = list(&|i| match g.bounds(i) {
        Some((lo, hi)) => format!("[{lo}, {hi}]"),
        None => String::new(),
    });
    println!(
        "  policy: {} -> {} -> {} -> {} diagonal Gaussian ({:?}), log_std [{log_std}], actions clipped to {bounds}, {} parameters",
        s.obs_dim,
        s.hidden[0],
        s.hidden[1],
        s.action_dim,
        s.activation,
        s.param_count()
    );
}
