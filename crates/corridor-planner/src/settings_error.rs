//! [`SettingsError`]: a planner setting outside its allowed range.

use std::fmt;
use thiserror::Error;

/// A [`PlannerSettings`](crate::PlannerSettings) field outside its allowed range: which field,
/// its value, and what it may be.
#[derive(Clone, Debug, Error, PartialEq)]
#[error("{field} must be {allowed}, got {value}")]
pub struct SettingsError {
    /// The field, as a path from the settings (`horizon`, `weights.speed`,
    /// `reference_speed.cap_margin_m`, `corridor.penalty`, …).
    pub field: &'static str,
    /// Its value, in the field's units (a [`Duration`](std::time::Duration) in seconds).
    pub value: f64,
    /// What it may be.
    pub allowed: AllowedRange,
}

impl SettingsError {
    /// `field` = `value` outside `allowed`.
    pub fn new(field: &'static str, value: f64, allowed: AllowedRange) -> Self {
        Self {
            field,
            value,
            allowed,
        }
    }
}

/// The values a planner setting may take.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum AllowedRange {
    /// A whole number in `min..=max`.
    Count {
        /// The smallest allowed value.
        min: usize,
        /// The largest allowed value.
        max: usize,
    },
    /// A finite number `> 0`.
    Positive,
    /// A finite number `>= 0`.
    NonNegative,
    /// A finite number at least this.
    AtLeast(f64),
}

impl AllowedRange {
    /// Whether `value` is in the range.
    pub fn contains(self, value: f64) -> bool {
        match self {
            AllowedRange::Count { min, max } => {
                value.fract() == 0.0 && value >= min as f64 && value <= max as f64
            }
            AllowedRange::Positive => value.is_finite() && value > 0.0,
            AllowedRange::NonNegative => value.is_finite() && value >= 0.0,
            AllowedRange::AtLeast(min) => value.is_finite() && value >= min,
        }
    }

    /// `Ok` when `value` of `field` is in the range.
    ///
    /// # Errors
    /// [`SettingsError`] naming `field` and `value` when it is not.
    pub fn check(self, field: &'static str, value: f64) -> Result<(), SettingsError> {
        if self.contains(value) {
            Ok(())
        } else {
            Err(SettingsError::new(field, value, self))
        }
    }
}

impl fmt::Display for AllowedRange {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            AllowedRange::Count { min, max } => write!(f, "in {min}..={max}"),
            AllowedRange::Positive => f.write_str("finite and positive"),
            AllowedRange::NonNegative => f.write_str("finite and non-negative"),
            AllowedRange::AtLeast(min) => write!(f, "finite and at least {min}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_contain_what_they_say() {
        let count = AllowedRange::Count { min: 1, max: 10 };
        assert!(count.contains(1.0) && count.contains(10.0));
        assert!(!count.contains(0.0) && !count.contains(11.0) && !count.contains(2.5));
        assert!(AllowedRange::Positive.contains(1e-9));
        assert!(!AllowedRange::Positive.contains(0.0));
        assert!(!AllowedRange::Positive.contains(f64::INFINITY));
        assert!(AllowedRange::NonNegative.contains(0.0));
        assert!(!AllowedRange::NonNegative.contains(f64::NAN));
        let e = AllowedRange::Positive.check("dt", -1.0).unwrap_err();
        assert_eq!(e.to_string(), "dt must be finite and positive, got -1");
    }
}
