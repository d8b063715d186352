//! Seconds given on the command line, checked as clap parses them: a value out of range (or
//! not a number, NaN, infinite) is refused naming the flag and the allowed range; never
//! clamped into something the person did not ask for, never a panic.

/// The longest wait any flag may ask for, seconds (a day).
pub const MAX_FLAG_S: f64 = 86_400.0;

fn seconds_in(text: &str, lo: f64, hi: f64) -> Result<f64, String> {
    let s: f64 = text
        .trim()
        .parse()
        .map_err(|_| format!("{text:?} is not a number of seconds; allowed [{lo}, {hi}]"))?;
    stinger_proto::range::within(s, lo, hi)
        .map(|()| s)
        .map_err(|allowed| format!("{s} s is out of range; allowed {allowed}"))
}

/// A wait that may be nothing: [0, a day].
pub fn wait_s(text: &str) -> Result<f64, String> {
    seconds_in(text, 0.0, MAX_FLAG_S)
}

/// A query's time-out: [0.01, a day].
pub fn timeout_s(text: &str) -> Result<f64, String> {
    seconds_in(text, 0.01, MAX_FLAG_S)
}

/// How long `--wait` follows a goal: [0.1, a day].
pub fn goal_wait_s(text: &str) -> Result<f64, String> {
    seconds_in(text, 0.1, MAX_FLAG_S)
}

/// How long a recording or bridge runs: [0.001, a week].
pub fn run_for_s(text: &str) -> Result<f64, String> {
    seconds_in(text, 0.001, 7.0 * MAX_FLAG_S)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seconds_out_of_range_are_refused_naming_the_range() {
        assert_eq!(wait_s("90"), Ok(90.0));
        assert_eq!(wait_s(" 0 "), Ok(0.0));
        assert_eq!(timeout_s("0.01"), Ok(0.01));
        for bad in ["NaN", "-1", "inf", "86401", "soon", ""] {
            let e = wait_s(bad).expect_err(bad);
            assert!(e.contains("allowed [0, 86400]"), "{bad}: {e}");
        }
        assert!(timeout_s("0")
            .unwrap_err()
            .contains("allowed [0.01, 86400]"));
        assert!(run_for_s("NaN")
            .unwrap_err()
            .contains("allowed [0.001, 604800]"));
        assert!(goal_wait_s("0.05")
            .unwrap_err()
            .contains("allowed [0.1, 86400]"));
    }
}
