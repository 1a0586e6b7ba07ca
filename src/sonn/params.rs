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
