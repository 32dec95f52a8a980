//! The environment a model was trained on: a registered [`EnvId`], or (format version 3) a
//! user's environment named in the file with its observation and action sizes.
//!
//! Version 1 files name one of the first three registered environments by tag; version 3
//! files hold a descriptor, so that a model of Acrobot-v1 or of a user's own dynamics says
//! what it was trained on, and loading it for another environment stays an error.

use gairl_core::env::EnvId;

use crate::error::LoadError;

/// Longest user-environment name, in bytes.
pub const MAX_ENV_NAME_LEN: usize = 64;

/// The environment of a loaded model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ModelEnv<'a> {
    /// A registered environment (its sizes are the registry's).
    Registered(EnvId),
    /// A user's environment, by the name its trainer gave it.
    User {
        /// Name (see [`check_env_name`]).
        name: &'a str,
        /// Observation length.
        obs_dim: usize,
        /// Number of discrete actions.
        n_actions: usize,
    },
}

impl ModelEnv<'_> {
    /// The registered environment, `None` for a user's.
    pub fn id(&self) -> Option<EnvId> {
        match *self {
            ModelEnv::Registered(id) => Some(id),
            ModelEnv::User { .. } => None,
        }
    }

    /// gairl's name of a registered environment, or the user's name.
    pub fn name(&self) -> &str {
        match self {
            ModelEnv::Registered(id) => id.name(),
            ModelEnv::User { name, .. } => name,
        }
    }

    /// Observation length.
    pub fn obs_dim(&self) -> usize {
        match *self {
            ModelEnv::Registered(id) => id.obs_dim(),
            ModelEnv::User { obs_dim, .. } => obs_dim,
        }
    }

    /// Number of discrete actions (0 for a continuous action space).
    pub fn n_actions(&self) -> usize {
        match *self {
            ModelEnv::Registered(id) => id.n_actions(),
            ModelEnv::User { n_actions, .. } => n_actions,
        }
    }

    /// `true` for continuous actions: a registered continuous environment, or a user
    /// environment with no discrete actions (`n_actions` 0, which format version 4 reads
    /// as continuous).
    pub fn is_continuous(&self) -> bool {
        match *self {
            ModelEnv::Registered(id) => id.is_continuous(),
            ModelEnv::User { n_actions, .. } => n_actions == 0,
        }
    }
}

impl PartialEq<EnvId> for ModelEnv<'_> {
    fn eq(&self, other: &EnvId) -> bool {
        self.id() == Some(*other)
    }
}

/// A user environment's name: 1 to [`MAX_ENV_NAME_LEN`] bytes of ASCII letters, digits,
/// `-`, `_` and `.`, and not a registered environment's name in any case (a file must
/// not pass a user's dynamics off as a registered task's). [`LoadError::BadEnvName`]
/// otherwise.
pub fn check_env_name(name: &str) -> Result<(), LoadError> {
    let allowed = |b: u8| b.is_ascii_alphanumeric() || matches!(b, b'-' | b'_' | b'.');
    let ok = !name.is_empty()
        && name.len() <= MAX_ENV_NAME_LEN
        && name.bytes().all(allowed)
        && EnvId::parse(name).is_none();
    if ok {
        Ok(())
    } else {
        Err(LoadError::BadEnvName { len: name.len() })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_bounded_plain_and_not_registered() {
        assert!(check_env_name("double-integrator_v0.1").is_ok());
        let long = [b'a'; MAX_ENV_NAME_LEN + 1];
        let long = core::str::from_utf8(&long).unwrap();
        assert!(check_env_name(&long[..MAX_ENV_NAME_LEN]).is_ok());
        for bad in [
            "",
            long,
            "motor v1",
            "mötor",
            "a/b",
            "CartPole-v1",
            "acrobot-v1",
        ] {
            assert_eq!(
                check_env_name(bad),
                Err(LoadError::BadEnvName { len: bad.len() }),
                "{bad}"
            );
        }
    }

    #[test]
    fn sizes_and_names_of_both_kinds() {
        let user = ModelEnv::User {
            name: "motor",
            obs_dim: 3,
            n_actions: 5,
        };
        assert_eq!(
            (user.name(), user.obs_dim(), user.n_actions()),
            ("motor", 3, 5)
        );
        assert_eq!(user.id(), None);
        let reg = ModelEnv::Registered(EnvId::AcrobotV1);
        assert_eq!(
            (reg.name(), reg.obs_dim(), reg.n_actions()),
            ("acrobot-v1", 6, 3)
        );
        assert!(reg == EnvId::AcrobotV1 && user != EnvId::AcrobotV1);
    }
}
