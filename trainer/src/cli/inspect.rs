//! `gairl inspect`: what a model file holds, float (versions 1 and 3) or int8 (version 2).

use crate::formats::model;
use anyhow::Result;
use gairl_core::policy::PolicyShape;
use gairl_core::reward::RewardShape;
use gairl_runtime::{Header, LoadError, Meta};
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
    println!(
        "  environment {} (obs_dim {}, {} actions)",
        c.env, c.obs_dim, c.n_actions
    );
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
        None => println!("  policy: none"),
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
