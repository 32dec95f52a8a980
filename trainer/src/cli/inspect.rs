//! `gairl inspect`: what a model file holds.

use crate::formats::model;
use anyhow::Result;
use std::path::Path;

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
