//! Parameter checks shared by every model's `validate()`: one error type and one small
//! set of range checks, so that every preset key is checked and reported the same way.
//!
//! Each check names the preset key, so a message points at the line to change.

use thiserror::Error;

/// Why a model's parameters, or the data given to initialise it, cannot be used.
#[derive(Debug, Error, PartialEq)]
pub enum ParamError {
    /// A value is outside its allowed range.
    #[error("parameter `{key}` = {value} is out of range: it must be {expected}; change it in the preset's [params]")]
    OutOfRange {
        /// The preset key (`table.key` inside a sub-table).
        key: &'static str,
        /// The value given, formatted.
        value: String,
        /// What is allowed.
        expected: &'static str,
    },
    /// A preset key of an earlier version that this build no longer reads.
    #[error("parameter `{old}` is no longer read: write `{new}` instead (see docs/models-som.md, \"Entropy α\")")]
    Renamed {
        /// The old key.
        old: &'static str,
        /// The key that replaces it.
        new: &'static str,
    },
    /// The data set cannot initialise the model (too few samples, wrong dof).
    #[error("the data set cannot initialise this model: {0}")]
    Data(String),
}

/// `Ok` if `ok`, else [`ParamError::OutOfRange`] for `key` with `value` and what is allowed.
pub(crate) fn check(
    key: &'static str,
    value: impl std::fmt::Display,
    ok: bool,
    expected: &'static str,
) -> Result<(), ParamError> {
    if ok {
        Ok(())
    } else {
        Err(ParamError::OutOfRange {
            key,
            value: value.to_string(),
            expected,
        })
    }
}

/// `0 <= v <= 1` (NaN fails).
pub(crate) fn unit(key: &'static str, v: f64) -> Result<(), ParamError> {
    check(key, v, (0.0..=1.0).contains(&v), "in [0, 1]")
}

/// `0 < v <= 1` (a learning rate that must move something).
pub(crate) fn rate(key: &'static str, v: f64) -> Result<(), ParamError> {
    check(key, v, v > 0.0 && v <= 1.0, "in (0, 1]")
}

/// `0 <= v < 1` (a cutoff or momentum; 1 would never decay).
pub(crate) fn below_one(
    key: &'static str,
    v: f64,
    expected: &'static str,
) -> Result<(), ParamError> {
    check(key, v, (0.0..1.0).contains(&v), expected)
}

/// A finite `v > 0`.
pub(crate) fn positive(key: &'static str, v: f64) -> Result<(), ParamError> {
    check(key, v, v > 0.0 && v.is_finite(), "a finite number > 0")
}

/// A finite `v >= 0`.
pub(crate) fn non_negative(key: &'static str, v: f64) -> Result<(), ParamError> {
    check(key, v, v >= 0.0 && v.is_finite(), "a finite number >= 0")
}

/// The context depth K (`depth`): 1 (the merge context) to 16.
pub(crate) fn depth(k: usize) -> Result<(), ParamError> {
    check("depth", k, (1..=16).contains(&k), "an integer in 1..=16")
}

/// The growth constants every growing model shares: learning rates `eta_bmu`, `eta_n`,
/// insertion interval `lambda`, the per-step decay (`decay_key`, named per model) and `delta`.
pub(crate) fn growth(
    eta_bmu: f64,
    eta_n: f64,
    lambda: u64,
    (decay_key, decay): (&'static str, f64),
    delta: f64,
) -> Result<(), ParamError> {
    unit("eta_bmu", eta_bmu)?;
    unit("eta_n", eta_n)?;
    check("lambda", lambda, lambda >= 1, "an integer >= 1")?;
    unit(decay_key, decay)?;
    unit("delta", delta)
}

/// Refuses keys that earlier versions read and this one does not, naming the new key
/// (otherwise `deny_unknown_fields` would only say "unknown field").
pub(crate) fn refuse_renamed(
    table: &toml::Table,
    renamed: &[(&'static str, &'static str)],
) -> Result<(), ParamError> {
    for &(old, new) in renamed {
        let found = match old.split_once('.') {
            Some((sub, key)) => table
                .get(sub)
                .and_then(|v| v.as_table())
                .is_some_and(|t| t.contains_key(key)),
            None => table.contains_key(old),
        };
        if found {
            return Err(ParamError::Renamed { old, new });
        }
    }
    Ok(())
}

/// Declares the preset parameters of two models where one (`$narrow`, e.g. MSOM) has
/// the keys of the other (`$wide`, e.g. γ-SOM) but those in `@wide_only { .. }` blocks,
/// which it fixes. Each field is written once, with its doc and default; both structs get
/// `#[serde(deny_unknown_fields, default)]`, the listed field order (the order of their
/// bincode encoding in checkpoints and of their JSON), and `Default` from the listed
/// values. `$wide::narrow` keeps the shared keys; `$narrow::widen(rest)` is `rest` with
/// the shared keys taken from `self`. At most two `@wide_only` blocks; the shared runs
/// around them are `$s1`, `$s2`, `$s3`, the wide-only ones `$w1`, `$w2`.
///
/// Not `#[serde(flatten)]` of a shared struct: bincode cannot decode flattened fields
/// and `deny_unknown_fields` does not work with them.
macro_rules! params_pair {
    (
        $(#[$wide_meta:meta])*
        pub struct $wide:ident;
        $(#[$narrow_meta:meta])*
        pub struct $narrow:ident;
        $($(#[$s1_meta:meta])* $s1:ident: $s1_ty:ty = $s1_default:expr,)*
        $(@wide_only {
            $($(#[$w1_meta:meta])* $w1:ident: $w1_ty:ty = $w1_default:expr,)*
        }
        $($(#[$s2_meta:meta])* $s2:ident: $s2_ty:ty = $s2_default:expr,)*
        $(@wide_only {
            $($(#[$w2_meta:meta])* $w2:ident: $w2_ty:ty = $w2_default:expr,)*
        }
        $($(#[$s3_meta:meta])* $s3:ident: $s3_ty:ty = $s3_default:expr,)*)?)?
    ) => {
        $(#[$wide_meta])*
        #[derive(Debug, Clone, PartialEq, ::serde::Serialize, ::serde::Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct $wide {
            $($(#[$s1_meta])* pub $s1: $s1_ty,)*
            $(
                $($(#[$w1_meta])* pub $w1: $w1_ty,)*
                $($(#[$s2_meta])* pub $s2: $s2_ty,)*
                $(
                    $($(#[$w2_meta])* pub $w2: $w2_ty,)*
                    $($(#[$s3_meta])* pub $s3: $s3_ty,)*
                )?
            )?
        }

        $(#[$narrow_meta])*
        #[derive(Debug, Clone, PartialEq, ::serde::Serialize, ::serde::Deserialize)]
        #[serde(deny_unknown_fields, default)]
        pub struct $narrow {
            $($(#[$s1_meta])* pub $s1: $s1_ty,)*
            $(
                $($(#[$s2_meta])* pub $s2: $s2_ty,)*
                $($($(#[$s3_meta])* pub $s3: $s3_ty,)*)?
            )?
        }

        impl Default for $wide {
            fn default() -> Self {
                $wide {
                    $($s1: $s1_default,)*
                    $(
                        $($w1: $w1_default,)*
                        $($s2: $s2_default,)*
                        $($($w2: $w2_default,)* $($s3: $s3_default,)*)?
                    )?
                }
            }
        }

        impl Default for $narrow {
            fn default() -> Self {
                $wide::default().narrow()
            }
        }

        impl $wide {
            #[doc = concat!("The keys [`", stringify!($narrow), "`] shares with these.")]
            pub fn narrow(&self) -> $narrow {
                $narrow {
                    $($s1: self.$s1.clone(),)*
                    $($($s2: self.$s2.clone(),)* $($($s3: self.$s3.clone(),)*)?)?
                }
            }
        }

        impl $narrow {
            #[doc = concat!("`rest` with the keys shared with [`", stringify!($wide), "`] taken from `self`.")]
            pub fn widen(&self, rest: $wide) -> $wide {
                $wide {
                    $($s1: self.$s1.clone(),)*
                    $($($s2: self.$s2.clone(),)* $($($s3: self.$s3.clone(),)*)?)?
                    ..rest
                }
            }
        }
    };
}
pub(crate) use params_pair;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_name_the_key_and_the_range() {
        let e = unit("delta", 1.5).unwrap_err();
        assert_eq!(
            e.to_string(),
            "parameter `delta` = 1.5 is out of range: it must be in [0, 1]; change it in the preset's [params]"
        );
        assert!(unit("delta", f64::NAN).is_err());
        assert!(rate("eta0", 0.0).is_err() && rate("eta0", 1.0).is_ok());
        assert!(positive("sigma0", f64::INFINITY).is_err());
        assert!(non_negative("gain", 0.0).is_ok());
        assert!(below_one("momentum", 1.0, "in [0, 1)").is_err());
    }

    #[test]
    fn renamed_keys_are_refused_with_the_new_name() {
        let t: toml::Table = toml::from_str("entropy_alpha = { mu = 0.5 }").unwrap();
        let e = refuse_renamed(&t, &[("entropy_alpha.mu", "entropy_alpha.momentum")]);
        assert_eq!(
            e,
            Err(ParamError::Renamed {
                old: "entropy_alpha.mu",
                new: "entropy_alpha.momentum"
            })
        );
        let ok: toml::Table = toml::from_str("alpha = 0.3").unwrap();
        assert!(refuse_renamed(&ok, &[("alpha_max", "entropy_alpha.alpha_max")]).is_ok());
    }
}
