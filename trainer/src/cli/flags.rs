//! Flags that set a config's fields: each listed once, in a [`flag_fields!`] table that
//! lays the given flags over the config and shows each field's default in `--help`.
//!
//! The overlay assigns typed values field by field: a generic overlay through
//! `toml::Value` would refuse seeds above `i64::MAX`, which the flags accept.

use serde::Serialize;

/// Flags of `Self` that overlay fields of a config `C`.
pub(crate) trait Overlay<C> {
    /// Sets each field of `c` whose flag was given.
    fn overlay(&self, c: &mut C);
    /// Each flag's id and the value of its field in `c` as `--help` shows it (none for a
    /// field without one, such as an unset `Option`).
    fn shown(c: &C) -> Shown;
}

/// Each flag's id and its field's value as `--help` shows it.
pub(crate) type Shown = Vec<(&'static str, Option<String>)>;

/// `impl Overlay<Config> for Args` from one table: `flag => field.path`, optionally
/// `with conversion` (a function of the flag's value giving the field's), and `+ inner:
/// Type` for a `#[command(flatten)]` group of flags that overlays the same config.
/// `Args => [ConfigA, ConfigB] { .. }` implements the same table for each config.
macro_rules! flag_fields {
    ($args:ty => [$($config:ty),+] $table:tt) => {
        $( $crate::cli::flags::flag_fields!($args => $config $table); )+
    };
    (
        $args:ty => $config:ty {
            $($flag:ident => $($field:ident).+ $(with $convert:expr)?),* $(,)?
        }
        $(+ $inner:ident : $inner_ty:ty)*
    ) => {
        impl $crate::cli::flags::Overlay<$config> for $args {
            fn overlay(&self, c: &mut $config) {
                $( $crate::cli::flags::Overlay::<$config>::overlay(&self.$inner, c); )*
                $(
                    if let Some(v) = self.$flag.clone() {
                        c.$($field).+ = $crate::cli::flags::flag_fields!(@convert v $(, $convert)?);
                    }
                )*
            }

            fn shown(c: &$config) -> $crate::cli::flags::Shown {
                let mut shown = $crate::cli::flags::Shown::new();
                $( shown.extend(<$inner_ty as $crate::cli::flags::Overlay<$config>>::shown(c)); )*
                shown.extend([
                    $( (stringify!($flag), $crate::cli::flags::shown(&c.$($field).+)), )*
                ]);
                shown
            }
        }
    };
    (@convert $v:ident) => { $v };
    (@convert $v:ident, $convert:expr) => { ($convert)($v) };
}
pub(crate) use flag_fields;

/// `value` as `--help` shows it: a string as is, a tagged table (a schedule) by its
/// `kind`, a number or a boolean as TOML writes it; none for an absent value.
pub(crate) fn shown(value: &impl Serialize) -> Option<String> {
    let v = toml::Value::try_from(value).ok()?;
    Some(match v {
        toml::Value::String(s) => s,
        toml::Value::Table(t) => t.get("kind")?.as_str()?.to_string(),
        v => v.to_string(),
    })
}

/// The default of each flag of `A` across environments: [`default_text`] of its field in
/// each `(env, config)`; the flag `picks`, which chooses among them, shows only the first.
pub(crate) fn defaults<A: Overlay<C>, C>(
    configs: &[(&str, C)],
    picks: &str,
) -> Vec<(&'static str, String)> {
    let groups: Vec<(&str, Vec<(&str, &C)>)> = configs
        .iter()
        .map(|(env, c)| (*env, vec![("", c)]))
        .collect();
    grouped_defaults::<A, C>(&groups, &[picks])
}

/// [`defaults`] where an environment has one config per choice of another setting (the
/// method): a flag whose value is the same for all of an environment's choices is
/// labelled with the environment, else each choice as `env (choice)`. The flags in
/// `picks` choose among the configs and show only the first one's value.
pub(crate) fn grouped_defaults<A: Overlay<C>, C>(
    groups: &[(&str, Vec<(&str, &C)>)],
    picks: &[&str],
) -> Vec<(&'static str, String)> {
    let shown: Vec<(&str, Vec<(&str, Shown)>)> = groups
        .iter()
        .map(|(env, cs)| (*env, cs.iter().map(|(k, c)| (*k, A::shown(c))).collect()))
        .collect();
    let Some(first) = shown.first().and_then(|(_, cs)| cs.first()) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for (i, (flag, _)) in first.1.iter().enumerate() {
        let mut values: Vec<(String, Option<String>)> = Vec::new();
        let of = |s: &Shown| s[i].1.clone();
        for (env, cs) in &shown {
            let Some((_, one)) = cs.first() else {
                continue;
            };
            let same = cs.iter().all(|(_, s)| of(s) == of(one));
            if same || picks.contains(flag) {
                values.push((env.to_string(), of(one)));
            } else {
                values.extend(cs.iter().map(|(k, s)| (format!("{env} ({k})"), of(s))));
            }
            if picks.contains(flag) {
                break;
            }
        }
        let values: Vec<(&str, Option<String>)> = values
            .iter()
            .map(|(l, v)| (l.as_str(), v.clone()))
            .collect();
        if let Some(text) = default_text(&values) {
            out.push((*flag, text));
        }
    }
    out
}

/// `[default: V]` with V the first value, followed by `; env: W` for each other labelled
/// value W that differs from it; none if the first has no value.
pub(crate) fn default_text(values: &[(&str, Option<String>)]) -> Option<String> {
    let (_, Some(v)) = values.first()? else {
        return None;
    };
    let mut text = format!("[default: {v}");
    for (env, w) in &values[1..] {
        if let Some(w) = w.as_ref().filter(|w| *w != v) {
            text.push_str(&format!("; {env}: {w}"));
        }
    }
    text.push(']');
    Some(text)
}

/// `cmd` with each `(flag, text)` of `defaults` appended to that flag's help.
pub(crate) fn show_defaults(
    mut cmd: clap::Command,
    defaults: &[(&'static str, String)],
) -> clap::Command {
    for (flag, text) in defaults {
        cmd = cmd.mut_arg(*flag, |a| {
            let help = a.get_help().map(ToString::to_string).unwrap_or_default();
            a.help(format!("{help} {text}"))
        });
    }
    cmd
}
