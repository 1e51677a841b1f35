//! A symmetric part lands as well turned by a multiple of 2π/order: of those equivalent
//! orientations, the one deepest inside the band the landing point is reachable with.

use std::f64::consts::TAU;
use throwcell_model::PhiInterval;

/// No orientation equivalent to the wanted one lies in the reachable band.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SymmetryError {
    #[error(
        "no orientation φ = {phi:.4} rad + k·2π/{order} lies in the reachable band {}",
        throwcell_model::orientation::describe(band)
    )]
    OutOfBand {
        phi: f64,
        order: u32,
        band: Vec<PhiInterval>,
    },
    #[error("φ = {phi} or the symmetry order {order} is unusable (φ finite, order ≥ 1)")]
    Invalid { phi: f64, order: u32 },
}

/// The orientation φ + k·2π/`order` (k any integer) inside `band` (unwrapped intervals,
/// `min` ≤ `max`) with the largest inset from the nearer edge of its interval; the first such
/// interval on a tie. The result is written in the interval's own range.
pub fn equivalent_in_band(phi: f64, order: u32, band: &[PhiInterval]) -> Result<f64, SymmetryError> {
    if !phi.is_finite() || order == 0 {
        return Err(SymmetryError::Invalid { phi, order });
    }
    let step = TAU / order as f64;
    let mut best: Option<(f64, f64)> = None; // (inset, φ)
    for i in band
        .iter()
        .filter(|i| i.min.is_finite() && i.max.is_finite() && i.min <= i.max)
    {
        let (k_lo, k_hi) = (((i.min - phi) / step).ceil(), ((i.max - phi) / step).floor());
        if k_lo > k_hi {
            continue;
        }
        // The candidate nearest the interval's middle has the largest inset.
        let mid = 0.5 * (i.min + i.max);
        let k = ((mid - phi) / step).round().clamp(k_lo, k_hi);
        let c = phi + k * step;
        let inset = (c - i.min).min(i.max - c);
        if best.is_none_or(|(b, _)| inset > b) {
            best = Some((inset, c));
        }
    }
    best.map(|(_, c)| c).ok_or_else(|| SymmetryError::OutOfBand {
        phi,
        order,
        band: band.to_vec(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn band(pairs: &[[f64; 2]]) -> Vec<PhiInterval> {
        PhiInterval::from_pairs(pairs)
    }

    #[test]
    fn a_block_turned_half_round_lands_inside_the_band() {
        // Wanted 0.1 rad; the band holds only 3.0–3.4: the block (order 2) lands at 0.1 + π.
        let b = band(&[[3.0, 3.4]]);
        let phi = equivalent_in_band(0.1, 2, &b).unwrap();
        assert!((phi - (0.1 + PI)).abs() < 1e-12);
        // The T (order 1) cannot.
        assert!(matches!(
            equivalent_in_band(0.1, 1, &b),
            Err(SymmetryError::OutOfBand { order: 1, .. })
        ));
    }

    #[test]
    fn whole_turns_count_and_the_deepest_candidate_wins() {
        // 0.2 rad is in the first interval near its edge; 0.2 + 2π sits in the middle of the second.
        let b = band(&[[0.15, 1.0], [TAU + 0.0, TAU + 0.4]]);
        let phi = equivalent_in_band(0.2, 1, &b).unwrap();
        assert!((phi - (TAU + 0.2)).abs() < 1e-12, "φ = {phi}");
        // Order 4 on a band 1.5–1.7 from φ = 0: π/2 is the only candidate.
        let phi = equivalent_in_band(0.0, 4, &band(&[[1.5, 1.7]])).unwrap();
        assert!((phi - PI / 2.0).abs() < 1e-12);
        // Negative k: wanted 5 rad, band −1.5..−1.0 holds 5 − 2π ≈ −1.283.
        let phi = equivalent_in_band(5.0, 1, &band(&[[-1.5, -1.0]])).unwrap();
        assert!((phi - (5.0 - TAU)).abs() < 1e-12);
    }

    #[test]
    fn the_error_carries_the_band() {
        let b = band(&[[0.5, 0.6]]);
        assert_eq!(
            equivalent_in_band(2.0, 2, &b),
            Err(SymmetryError::OutOfBand {
                phi: 2.0,
                order: 2,
                band: b.clone()
            })
        );
        assert!(matches!(
            equivalent_in_band(2.0, 0, &b),
            Err(SymmetryError::Invalid { .. })
        ));
        assert!(matches!(
            equivalent_in_band(2.0, 1, &[]),
            Err(SymmetryError::OutOfBand { .. })
        ));
    }
}
