//! Entropy-controlled α (SPEC §3 `EntropyAlpha`, reconstructed, §13.7): one controller
//! for every context model (MNG, MSOM, γ-SOM, MGNG, γ-GNG), one preset form.
//!
//! Preset form, the same for every model:
//! ```toml
//! entropy_alpha = { window = 0, momentum = 0.9, gain = 0.1, alpha_max = 0.5 }
//! ```
//! Each key may be left out (defaults shown; `window = 0` is one run, N steps).
//! `entropy_alpha = true` turns it on with the defaults; absent or `false` leaves α constant.
//!
//! Behaviour: α starts at 0. Every W steps, `H = −Σ p_i ln p_i` of the window's winner
//! frequencies; `Δα ← μΔα + κ(H − H_prev)`, `α ← clamp(α + Δα, 0, α_max)`. The first
//! window has no previous entropy: it only records `H_prev` and leaves α at 0
//! (docs/models-som.md, "Entropy α", says why).

use serde::{Deserialize, Serialize};

use super::params::{self, ParamError};

/// The preset keys of earlier versions and the keys that replace them.
pub(crate) const RENAMED_KEYS: &[(&str, &str)] = &[
    ("entropy_window", "entropy_alpha.window"),
    ("entropy_momentum", "entropy_alpha.momentum"),
    ("entropy_gain", "entropy_alpha.gain"),
    ("alpha_max", "entropy_alpha.alpha_max"),
    ("entropy_alpha.mu", "entropy_alpha.momentum"),
    ("entropy_alpha.kappa", "entropy_alpha.gain"),
];

/// Settings of the controller (preset `entropy_alpha = { ... }`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EntropyAlphaParams {
    /// Window W in steps (0 = one run, N samples).
    pub window: u64,
    /// Momentum μ.
    pub momentum: f64,
    /// Gain κ.
    pub gain: f64,
    /// Upper clamp α_max.
    pub alpha_max: f64,
}

impl Default for EntropyAlphaParams {
    fn default() -> Self {
        EntropyAlphaParams {
            window: 0,
            momentum: 0.9,
            gain: 0.1,
            alpha_max: 0.5,
        }
    }
}

impl EntropyAlphaParams {
    /// Range checks; the error names the key as written in the preset.
    pub fn validate(&self) -> Result<(), ParamError> {
        params::below_one("entropy_alpha.momentum", self.momentum, "in [0, 1)")?;
        params::non_negative("entropy_alpha.gain", self.gain)?;
        params::unit("entropy_alpha.alpha_max", self.alpha_max)
    }

    /// Checks an optional setting (`None` = off).
    pub fn validate_option(setting: &Option<Self>) -> Result<(), ParamError> {
        setting.as_ref().map_or(Ok(()), Self::validate)
    }
}

/// The α a model starts with: 0 under entropy control (the controller raises it),
/// else the preset's constant.
pub fn initial_alpha(setting: &Option<EntropyAlphaParams>, alpha: f64) -> f64 {
    if setting.is_some() {
        0.0
    } else {
        alpha
    }
}

/// Serde form of `Option<EntropyAlphaParams>` in the params structs: presets (TOML,
/// JSON) also accept `true`/`false`; binary checkpoints store the plain option.
pub mod setting {
    use super::EntropyAlphaParams;
    use serde::de::{self, Deserializer, MapAccess, Visitor};
    use serde::{Deserialize, Serialize, Serializer};

    /// Serialises like `Option<EntropyAlphaParams>`.
    pub fn serialize<S: Serializer>(
        v: &Option<EntropyAlphaParams>,
        s: S,
    ) -> Result<S::Ok, S::Error> {
        v.serialize(s)
    }

    /// Reads `true`, `false` or a table in presets; the plain option elsewhere.
    pub fn deserialize<'de, D: Deserializer<'de>>(
        d: D,
    ) -> Result<Option<EntropyAlphaParams>, D::Error> {
        if d.is_human_readable() {
            d.deserialize_any(Written)
        } else {
            Option::<EntropyAlphaParams>::deserialize(d)
        }
    }

    struct Written;

    impl<'de> Visitor<'de> for Written {
        type Value = Option<EntropyAlphaParams>;

        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("true, false or a table { window, momentum, gain, alpha_max }")
        }

        fn visit_bool<E: de::Error>(self, on: bool) -> Result<Self::Value, E> {
            Ok(on.then(EntropyAlphaParams::default))
        }

        fn visit_none<E: de::Error>(self) -> Result<Self::Value, E> {
            Ok(None)
        }

        fn visit_unit<E: de::Error>(self) -> Result<Self::Value, E> {
            Ok(None)
        }

        fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Self::Value, D::Error> {
            d.deserialize_any(Written)
        }

        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
            EntropyAlphaParams::deserialize(de::value::MapAccessDeserializer::new(map)).map(Some)
        }
    }
}

/// The controller state: winner counts of the current window, the previous entropy
/// and the momentum term.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EntropyAlpha {
    /// Settings, with the window resolved to a step count.
    params: EntropyAlphaParams,
    wins: Vec<u32>,
    seen: u64,
    h_prev: Option<f64>,
    delta: f64,
}

impl EntropyAlpha {
    /// A controller over `n` neurons; `run_len` = N resolves `window = 0`.
    pub fn new(mut params: EntropyAlphaParams, n: usize, run_len: u64) -> Self {
        if params.window == 0 {
            params.window = run_len.max(1);
        }
        EntropyAlpha {
            params,
            wins: vec![0; n],
            seen: 0,
            h_prev: None,
            delta: 0.0,
        }
    }

    /// The controller for an optional setting.
    pub fn from_setting(
        setting: &Option<EntropyAlphaParams>,
        n: usize,
        run_len: u64,
    ) -> Option<Self> {
        setting.map(|p| Self::new(p, n, run_len))
    }

    /// The settings (window resolved).
    pub fn params(&self) -> &EntropyAlphaParams {
        &self.params
    }

    /// Entropy of the current window's winner frequencies (over the neurons that exist).
    pub fn entropy(&self) -> f64 {
        let total: f64 = self.wins.iter().map(|&v| v as f64).sum();
        self.wins
            .iter()
            .filter(|&&v| v > 0)
            .map(|&v| {
                let p = v as f64 / total;
                -p * p.ln()
            })
            .sum()
    }

    /// Counts a win of neuron `i`.
    pub fn win(&mut self, i: usize) {
        self.wins[i] += 1;
    }

    /// Ends a step; at the end of a window updates `alpha` (from the second window on).
    pub fn end_step(&mut self, alpha: &mut f64) {
        self.seen += 1;
        if self.seen < self.params.window {
            return;
        }
        let h = self.entropy();
        if let Some(hp) = self.h_prev {
            self.delta = self.params.momentum * self.delta + self.params.gain * (h - hp);
            *alpha = (*alpha + self.delta).clamp(0.0, self.params.alpha_max);
        }
        self.h_prev = Some(h);
        self.wins.iter_mut().for_each(|c| *c = 0);
        self.seen = 0;
    }

    /// [`EntropyAlpha::win`] and [`EntropyAlpha::end_step`] (models that neither grow
    /// nor shrink within a step).
    pub fn record(&mut self, i: usize, alpha: &mut f64) {
        self.win(i);
        self.end_step(alpha);
    }

    /// A neuron was appended.
    pub fn push_neuron(&mut self) {
        self.wins.push(0);
    }

    /// Neuron `i` was removed (later ones shift down); its wins leave the window.
    pub fn remove_neuron(&mut self, i: usize) {
        self.wins.remove(i);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_window_only_records() {
        let mut e = EntropyAlpha::new(
            EntropyAlphaParams {
                window: 2,
                ..Default::default()
            },
            3,
            0,
        );
        let mut alpha = 0.0;
        e.record(0, &mut alpha);
        e.record(1, &mut alpha);
        assert_eq!(alpha, 0.0, "no previous entropy: α stays");
        // Second window: one winner, H = 0, ΔH = −ln 2 → α clamps at 0.
        e.record(2, &mut alpha);
        e.record(2, &mut alpha);
        assert_eq!(alpha, 0.0);
        // Third: H = ln 2 again; Δα = 0.9·(−0.1 ln 2) + 0.1·ln 2 = 0.01 ln 2.
        e.record(0, &mut alpha);
        e.record(1, &mut alpha);
        assert!((alpha - 0.01 * 2f64.ln()).abs() < 1e-15, "{alpha}");
    }

    #[test]
    fn presets_accept_switch_and_table() {
        #[derive(Deserialize)]
        struct P {
            #[serde(default, with = "setting")]
            entropy_alpha: Option<EntropyAlphaParams>,
        }
        let on: P = toml::from_str("entropy_alpha = true").unwrap();
        assert_eq!(on.entropy_alpha, Some(EntropyAlphaParams::default()));
        let off: P = toml::from_str("entropy_alpha = false").unwrap();
        assert_eq!(off.entropy_alpha, None);
        let none: P = toml::from_str("").unwrap();
        assert_eq!(none.entropy_alpha, None);
        let t: P = toml::from_str("entropy_alpha = { window = 7, gain = 0.2 }").unwrap();
        assert_eq!(
            t.entropy_alpha,
            Some(EntropyAlphaParams {
                window: 7,
                gain: 0.2,
                ..Default::default()
            })
        );
    }
}
