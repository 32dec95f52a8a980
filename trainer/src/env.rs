//! The environments by name: the one place that turns a name from a flag, a config or a
//! file into an [`EnvId`] and says what the names are when it is none of them.

use anyhow::{Result, anyhow};
use gairl_core::env::EnvId;

/// The environment named `name` (any ASCII case); else the error that lists the names.
pub fn parse(name: &str) -> Result<EnvId> {
    EnvId::parse(name).ok_or_else(|| anyhow!("unknown environment '{name}' (expected {})", names()))
}

/// `cartpole-v0, cartpole-v1 or mountaincar-v0`, from [`EnvId::ALL`].
fn names() -> String {
    let all: Vec<&str> = EnvId::ALL.iter().map(EnvId::name).collect();
    match all.split_last() {
        Some((last, [])) => (*last).to_string(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_every_environment_and_rejects_others() {
        assert_eq!(parse("MountainCar-v0").unwrap(), EnvId::MountainCarV0);
        let e = parse("pong").unwrap_err().to_string();
        assert_eq!(
            e,
            "unknown environment 'pong' (expected cartpole-v0, cartpole-v1 or mountaincar-v0)"
        );
    }
}
