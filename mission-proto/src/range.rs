//! The one rule for a number a field allows, for every file, flag and command the fleet
//! reads: finite and within `[lo, hi]`. Each caller wraps the answer in its own error type,
//! which names the field.

/// `Ok` when `value` is finite and within `[lo, hi]`; otherwise the allowed range in words
/// (`[lo, hi]`).
pub fn within(value: f64, lo: f64, hi: f64) -> Result<(), String> {
    if value.is_finite() && value >= lo && value <= hi {
        Ok(())
    } else {
        Err(allowed(lo, hi))
    }
}

/// The range `[lo, hi]` in words.
pub fn allowed(lo: f64, hi: f64) -> String {
    format!("[{lo}, {hi}]")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn only_a_finite_number_within_the_range_passes() {
        assert!(within(1.0, 0.0, 1.0).is_ok());
        assert!(within(0.0, 0.0, 1.0).is_ok());
        for v in [f64::NAN, f64::INFINITY, -f64::INFINITY, -0.1, 1.1] {
            assert_eq!(within(v, 0.0, 1.0), Err("[0, 1]".to_string()), "{v}");
        }
    }
}
