//! The verdict rule: a hypothesis' premise and claim as signed margins over seeds, and
//! one of four outcomes from their 95 % intervals.
//!
//! A [`Margin`] is a difference between two rows measured on the same replicates
//! (data seed × training seed), signed so that a positive value favours the statement it
//! tests. Its interval ([`Interval`], Student t over the replicates' paired differences)
//! says whether the sign is established: entirely above 0 *for*, entirely below 0
//! *against*, otherwise *within noise*. A single replicate has no known spread, so
//! every margin is within noise.

use serde::Serialize;

use super::stats::Interval;

/// What the run says about a hypothesis.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Outcome {
    /// Every claim margin is established in the claim's favour.
    Holds,
    /// Some claim margin is established against the claim.
    DoesNotHold,
    /// What the claim presupposes is established to be false.
    PremiseNotMet,
    /// Some margin's interval includes 0 and none contradicts.
    Inconclusive,
}

impl Outcome {
    /// The word the report uses.
    pub fn word(self) -> &'static str {
        match self {
            Outcome::Holds => "holds",
            Outcome::DoesNotHold => "does not hold",
            Outcome::PremiseNotMet => "premise not met",
            Outcome::Inconclusive => "inconclusive (margin within noise)",
        }
    }
}

/// Whether a margin's interval lies above 0, below 0, or includes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sign {
    /// Interval entirely above 0.
    For,
    /// Interval entirely below 0.
    Against,
    /// Interval includes 0 (or is unknown).
    Noise,
}

/// A signed difference over replicates: positive favours the statement.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Margin {
    /// What is compared, e.g. "QE(9.3) − QE(9.4) on held-out dense samples".
    pub what: String,
    /// Mean and 95 % interval of the paired differences.
    pub interval: Interval,
}

impl Margin {
    /// The margin `xs[i] − ys[i]` over replicates `i` (aligned; extra values ignored).
    pub fn paired(what: impl Into<String>, xs: &[f64], ys: &[f64]) -> Margin {
        let d: Vec<f64> = xs.iter().zip(ys).map(|(x, y)| x - y).collect();
        Margin {
            what: what.into(),
            interval: Interval::of(&d),
        }
    }

    /// Where the interval lies relative to 0.
    pub fn sign(&self) -> Sign {
        let i = &self.interval;
        if !(i.mean.is_finite() && i.half.is_finite()) {
            Sign::Noise
        } else if i.lo() > 0.0 {
            Sign::For
        } else if i.hi() < 0.0 {
            Sign::Against
        } else {
            Sign::Noise
        }
    }
}

/// The outcome from the premise's and the claim's margins: a premise established false
/// gives [`Outcome::PremiseNotMet`], one within noise [`Outcome::Inconclusive`]; then
/// one claim margin established against gives [`Outcome::DoesNotHold`], all established
/// for [`Outcome::Holds`], anything else (or no claim margin) [`Outcome::Inconclusive`].
pub fn decide(premise: &[Margin], claim: &[Margin]) -> Outcome {
    if premise.iter().any(|m| m.sign() == Sign::Against) {
        return Outcome::PremiseNotMet;
    }
    if premise.iter().any(|m| m.sign() == Sign::Noise) {
        return Outcome::Inconclusive;
    }
    if claim.iter().any(|m| m.sign() == Sign::Against) {
        Outcome::DoesNotHold
    } else if !claim.is_empty() && claim.iter().all(|m| m.sign() == Sign::For) {
        Outcome::Holds
    } else {
        Outcome::Inconclusive
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn m(xs: &[f64], ys: &[f64]) -> Margin {
        Margin::paired("test", xs, ys)
    }
    const BASE: [f64; 4] = [1.0, 1.1, 0.9, 1.0];
    /// Clearly above BASE (by 0.5 ± little).
    fn above() -> Margin {
        m(&[1.5, 1.62, 1.38, 1.5], &BASE)
    }
    fn below() -> Margin {
        m(&[0.5, 0.58, 0.42, 0.5], &BASE)
    }
    /// Differences +0.1, −0.1, +0.05, −0.05: mean 0, within noise.
    fn noise() -> Margin {
        m(&[1.1, 1.0, 0.95, 0.95], &BASE)
    }

    #[test]
    fn signs_follow_the_interval() {
        assert_eq!(above().sign(), Sign::For);
        assert_eq!(below().sign(), Sign::Against);
        assert_eq!(noise().sign(), Sign::Noise);
        // A large mean with a larger spread is still noise.
        assert_eq!(m(&[3.0, -1.0, 2.5, -0.5], &[0.0; 4]).sign(), Sign::Noise);
        // One replicate: no spread known.
        assert_eq!(m(&[10.0], &[0.0]).sign(), Sign::Noise);
    }

    #[test]
    fn each_outcome_is_reached() {
        assert_eq!(decide(&[above()], &[above(), above()]), Outcome::Holds);
        assert_eq!(decide(&[], &[above()]), Outcome::Holds);
        assert_eq!(
            decide(&[above()], &[above(), below()]),
            Outcome::DoesNotHold
        );
        assert_eq!(decide(&[], &[noise(), below()]), Outcome::DoesNotHold);
        assert_eq!(decide(&[below()], &[above()]), Outcome::PremiseNotMet);
        assert_eq!(
            decide(&[above(), below()], &[below()]),
            Outcome::PremiseNotMet
        );
        assert_eq!(
            decide(&[above()], &[above(), noise()]),
            Outcome::Inconclusive
        );
    }

    #[test]
    fn margins_within_noise_are_inconclusive() {
        assert_eq!(decide(&[], &[noise()]), Outcome::Inconclusive);
        // A premise within noise makes the claim untestable, whatever the claim says.
        assert_eq!(decide(&[noise()], &[above()]), Outcome::Inconclusive);
        assert_eq!(decide(&[noise()], &[below()]), Outcome::Inconclusive);
        // One seed: a large gap is still inconclusive.
        assert_eq!(decide(&[], &[m(&[1.0], &[0.0])]), Outcome::Inconclusive);
        assert_eq!(decide(&[], &[]), Outcome::Inconclusive);
    }
}
