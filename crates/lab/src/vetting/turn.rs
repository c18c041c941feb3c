//! Headings and turns: an angle wrapped to (−π, π], and the unwrapped total turn of a
//! trial's headings (the trials and the cycle screen both measure turns).

/// The unwrapped change of a sequence of headings (rad, each reported within ±π): the
/// sum of the successive differences, each wrapped to (−π, π]. No command turns the
/// robot half a revolution, so this is the turn it made.
pub(crate) fn total_turn(headings: &[f64]) -> f64 {
    headings.windows(2).map(|w| wrap_angle(w[1] - w[0])).sum()
}

/// An angle wrapped to (−π, π].
pub(crate) fn wrap_angle(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let w = a - tau * (a / tau).round();
    if w <= -std::f64::consts::PI {
        w + tau
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn the_total_turn_unwraps_a_circle_that_the_end_heading_hides() {
        // Two full turns left in 10° steps, each heading reported within ±180°.
        let headings: Vec<f64> = (0..=72)
            .map(|i| wrap_angle((10.0 * i as f64).to_radians()))
            .collect();
        assert!(headings.iter().all(|h| h.abs() <= PI));
        assert!((total_turn(&headings).to_degrees() - 720.0).abs() < 1e-9);
        // A right turn through the ±180° seam: +170° to −170° is +20°, not −340°.
        let seam = [170f64.to_radians(), (-170f64).to_radians()];
        assert!((total_turn(&seam).to_degrees() - 20.0).abs() < 1e-9);
        let back = [(-170f64).to_radians(), 170f64.to_radians()];
        assert!((total_turn(&back).to_degrees() + 20.0).abs() < 1e-9);
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
    }
}
