//! Order statistics shared by the fit, the benchmarks and the operator tools.

/// The median of `values`: the middle value of an odd count, the upper of the two middle values
/// of an even count (so it is always one of `values`); `None` when there are none. Values are
/// ordered by [`f64::total_cmp`], so a NaN counts as larger than every number.
pub fn median(values: &[f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    let mid = v.len() / 2;
    let (_, m, _) = v.select_nth_unstable_by(mid, f64::total_cmp);
    Some(*m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_even_and_empty() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), Some(2.0));
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), Some(3.0));
        assert_eq!(median(&[-1.5]), Some(-1.5));
        assert_eq!(median(&[]), None);
        assert_eq!(median(&[f64::NAN, 1.0, 2.0]), Some(2.0));
    }
}
