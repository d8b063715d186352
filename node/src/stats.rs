//! Percentiles of timing samples (loop periods, round trips), one rule for every report: the
//! nearest rank of `q` over the samples sorted, NaN for none.

/// The `q` quantile (0 to 1) of samples sorted ascending: the sample at the nearest rank.
pub fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() || !(0.0..=1.0).contains(&q) {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// `samples` sorted ascending (NaN last), for [`percentile`].
pub fn sorted(mut samples: Vec<f64>) -> Vec<f64> {
    samples.sort_by(f64::total_cmp);
    samples
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_take_the_nearest_rank_and_nothing_is_nan() {
        let s = sorted((1..=101).rev().map(f64::from).collect());
        assert_eq!(percentile(&s, 0.0), 1.0);
        assert_eq!(percentile(&s, 0.5), 51.0);
        assert_eq!(percentile(&s, 0.99), 100.0);
        assert_eq!(percentile(&s, 1.0), 101.0);
        assert!(percentile(&[], 0.5).is_nan());
        assert!(percentile(&s, 1.5).is_nan());
        assert_eq!(percentile(&[7.0], 0.99), 7.0);
    }
}
