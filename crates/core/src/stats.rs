//! The few summary statistics the lab reports (median, root mean square, mean absolute
//! value), in one place so that every table computes them the same way.

/// Median of `v` (sorted in place); NaN when empty.
pub fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// Root mean square of the values; 0 when there are none.
pub fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x * x, n + 1));
    if n == 0 {
        0.0
    } else {
        (s / n as f64).sqrt()
    }
}

/// Mean of the absolute values; 0 when there are none.
pub fn mean_abs(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x.abs(), n + 1));
    if n == 0 {
        0.0
    } else {
        s / n as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even_counts_and_of_nothing() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(&mut []).is_nan());
    }

    #[test]
    fn rms_and_mean_abs() {
        assert!((rms([3.0, -4.0].into_iter()) - (12.5f64).sqrt()).abs() < 1e-15);
        assert_eq!(mean_abs([3.0, -5.0].into_iter()), 4.0);
        assert_eq!(rms(std::iter::empty()), 0.0);
        assert_eq!(mean_abs(std::iter::empty()), 0.0);
    }
}
