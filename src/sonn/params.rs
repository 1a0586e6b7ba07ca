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

/// The size cap θ (`max_nodes`, absent = none) of the growing models against their
/// start size: the one check of the value.
pub(crate) fn max_nodes(cap: Option<usize>, start_size: usize) -> Result<(), ParamError> {
    match cap {
        Some(m) => check(
            "max_nodes",
            m,
            m >= start_size,
            ">= start_size, or absent for no cap",
        ),
        None => Ok(()),
    }
}

/// Whether a network of `now` neurons may grow by `adding` under the cap θ: the one rule
/// that enforces `max_nodes` (GNG and the context GNGs add one neuron, SGNG two).
pub(crate) fn room_for(cap: Option<usize>, now: usize, adding: usize) -> bool {
    cap.is_none_or(|m| now + adding <= m)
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

    /// The top-level keys of a serialised struct, in field order.
    fn keys<T: serde::Serialize>(v: &T) -> Vec<String> {
        struct Keys(Vec<String>);
        impl<'de> serde::Deserialize<'de> for Keys {
            fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                struct V;
                impl<'de> serde::de::Visitor<'de> for V {
                    type Value = Keys;
                    fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                        f.write_str("a map")
                    }
                    fn visit_map<A: serde::de::MapAccess<'de>>(
                        self,
                        mut a: A,
                    ) -> Result<Keys, A::Error> {
                        let mut k = Vec::new();
                        while let Some(key) = a.next_key::<String>()? {
                            a.next_value::<serde::de::IgnoredAny>()?;
                            k.push(key);
                        }
                        Ok(Keys(k))
                    }
                }
                d.deserialize_map(V)
            }
        }
        let text = serde_json::to_string(v).unwrap();
        serde_json::from_str::<Keys>(&text).unwrap().0
    }

    /// `T::default()` with every number moved and every flag flipped, so that a
    /// conversion that drops or mixes up a key shows.
    fn moved<T: serde::Serialize + serde::de::DeserializeOwned + Default>() -> T {
        let mut v = serde_json::to_value(T::default()).unwrap();
        for (i, x) in v.as_object_mut().unwrap().values_mut().enumerate() {
            *x = match x.take() {
                serde_json::Value::Bool(b) => (!b).into(),
                serde_json::Value::Number(n) if n.is_u64() => {
                    (n.as_u64().unwrap() + 1 + i as u64).into()
                }
                serde_json::Value::Number(n) => {
                    (n.as_f64().unwrap() * 0.5 + 0.001 * i as f64).into()
                }
                other => other,
            };
        }
        serde_json::from_value(v).unwrap()
    }

    /// The narrow set's keys are the wide set's without `wide_only`, in the same order,
    /// and `narrow` (the narrow set with the keys of `wide`) holds the same values.
    fn assert_narrow<W: serde::Serialize, N: serde::Serialize>(
        wide: &W,
        narrow: &N,
        wide_only: &[&str],
    ) {
        let mut want = keys(wide);
        want.retain(|k| !wide_only.contains(&k.as_str()));
        assert_eq!(
            keys(narrow),
            want,
            "narrow keys: the wide ones but {wide_only:?}"
        );
        let (w, n) = (
            serde_json::to_value(wide).unwrap(),
            serde_json::to_value(narrow).unwrap(),
        );
        for k in &want {
            assert_eq!(w[k], n[k], "key `{k}`");
        }
    }

    #[test]
    fn narrow_parameter_sets_are_the_wide_ones_without_their_extra_keys() {
        use super::super::gamma_gng::GammaGngParams;
        use super::super::gamma_som::GammaSomParams;
        use super::super::growing::Insertion;
        use super::super::mgng::MgngParams;
        use super::super::mng::MngParams;
        use super::super::msom::MsomParams;
        use super::super::ng::NgParams;

        assert_narrow(
            &GammaGngParams::default(),
            &MgngParams::default(),
            &["depth", "insertion"],
        );
        let m: MgngParams = moved();
        assert_ne!(m, MgngParams::default());
        let g = m.widen(5, Insertion::WinCounter);
        assert_narrow(&g, &m, &["depth", "insertion"]);
        assert_eq!((g.depth, g.insertion), (5, Insertion::WinCounter));

        assert_narrow(
            &GammaSomParams::default(),
            &MsomParams::default(),
            &["depth"],
        );
        let m: MsomParams = moved();
        assert_ne!(m, MsomParams::default());
        assert_narrow(&m.with_depth(4), &m, &["depth"]);
        assert_eq!(m.to_gamma().depth, 1);

        let context = ["alpha", "beta", "reset", "entropy_alpha"];
        assert_narrow(&MngParams::default(), &NgParams::default(), &context);
        let w: MngParams = moved();
        assert_ne!(w.narrow(), NgParams::default());
        assert_narrow(&w, &w.narrow(), &context);
    }
}
