//! The environments by name: the one place that turns a name from a flag, a config or a
//! file into an [`EnvId`] (or an [`EnvSetting`], a config's typed `env`) and says what the
//! names are when it is none of them.

use anyhow::{Result, anyhow};
use gairl_core::env::EnvId;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The environment setting of a config (`env = "..."`) or a flag: a registered
/// environment, checked when the config is read, that remembers how it was spelled, so a
/// config written back (a run's `config.toml`) holds the very string it was given.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EnvSetting {
    id: EnvId,
    spelling: String,
}

impl EnvSetting {
    /// The setting named `name` (any ASCII case); else the error that lists the names.
    pub fn parse(name: &str) -> Result<EnvSetting> {
        Ok(EnvSetting {
            id: parse(name)?,
            spelling: name.to_string(),
        })
    }

    /// The environment.
    pub fn id(&self) -> EnvId {
        self.id
    }

    /// The name as it was given.
    pub fn as_str(&self) -> &str {
        &self.spelling
    }
}

impl From<EnvId> for EnvSetting {
    fn from(id: EnvId) -> Self {
        EnvSetting {
            id,
            spelling: id.name().to_string(),
        }
    }
}

/// For flags (clap parses through it): the error lists the names.
impl std::str::FromStr for EnvSetting {
    type Err = String;

    fn from_str(name: &str) -> std::result::Result<Self, String> {
        EnvSetting::parse(name).map_err(|e| e.to_string())
    }
}

impl std::fmt::Display for EnvSetting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.spelling)
    }
}

/// As the string it was read from.
impl Serialize for EnvSetting {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.spelling)
    }
}

/// From a string naming a registered environment; another string is an error naming them.
impl<'de> Deserialize<'de> for EnvSetting {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let name = String::deserialize(d)?;
        EnvSetting::parse(&name).map_err(serde::de::Error::custom)
    }
}

/// The environment named `name` (any ASCII case); else the error that lists the names.
pub fn parse(name: &str) -> Result<EnvId> {
    EnvId::parse(name).ok_or_else(|| anyhow!("unknown environment '{name}' (expected {})", names()))
}

/// `cartpole-v0, cartpole-v1, mountaincar-v0, acrobot-v1, pendulum-v1 or
/// mountaincar-continuous-v0`, from [`EnvId::ALL`].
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
            "unknown environment 'pong' (expected cartpole-v0, cartpole-v1, mountaincar-v0, acrobot-v1, pendulum-v1 or mountaincar-continuous-v0)"
        );
        assert_eq!(parse("Acrobot-v1").unwrap(), EnvId::AcrobotV1);
    }

    #[test]
    fn a_setting_writes_back_the_string_it_was_read_from() {
        #[derive(Serialize, Deserialize)]
        struct C {
            env: EnvSetting,
        }
        for text in ["env = \"CartPole-v1\"\n", "env = \"acrobot-v1\"\n"] {
            let c: C = toml::from_str(text).unwrap();
            assert_eq!(toml::to_string(&c).unwrap(), text);
        }
        let c: C = toml::from_str("env = \"CartPole-v1\"").unwrap();
        assert_eq!(c.env.id(), EnvId::CartPoleV1);
        let e = toml::from_str::<C>("env = \"pong\"")
            .err()
            .unwrap()
            .to_string();
        assert!(e.contains("unknown environment 'pong' (expected"), "{e}");
        assert_eq!(
            EnvSetting::from(EnvId::MountainCarV0).as_str(),
            "mountaincar-v0"
        );
    }
}
