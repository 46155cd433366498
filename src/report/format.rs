//! Numbers as text, shared by the reports that carry formatted text (the model description of
//! `report::analytic`) and the writers of `output`, so that a number reads the same wherever it
//! is printed. It sits in `report` because `report` must not import `output`.

/// `x` to `digits` significant digits: fixed notation for 1e-3 <= |x| < 1e5, scientific
/// otherwise (`1.234e7`); "inf", "-inf", "NaN" and "0" as such.
pub fn number(x: f64, digits: usize) -> String {
    let digits = digits.max(1);
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".to_string();
    }
    let exponent = x.abs().log10().floor() as i32;
    if (-3..5).contains(&exponent) {
        let decimals = (digits as i32 - 1 - exponent).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.*e}", digits - 1)
    }
}

#[cfg(test)]
mod tests {
    use super::number;

    #[test]
    fn numbers_keep_the_significant_digits_asked_for() {
        assert_eq!(number(6.571428, 4), "6.571");
        assert_eq!(number(529.0, 4), "529.0");
        assert_eq!(number(0.0012345, 3), "0.00123");
        assert_eq!(number(2.52e7, 3), "2.52e7");
        assert_eq!(number(-1.5e-5, 2), "-1.5e-5");
        assert_eq!(number(f64::INFINITY, 3), "inf");
        assert_eq!(number(0.0, 3), "0");
    }
}
