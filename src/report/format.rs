//! The one number formatter of the report: four significant digits, trailing
//! zeros trimmed, scientific notation outside `[1e-3, 1e5)`, never `-0`, and
//! a unit when the quantity has one. The rounding is the standard library's
//! correctly rounded `{:.N}` / `{:.Ne}` formatting; this module only chooses
//! the form.

/// Significant digits shown.
const DIGITS: usize = 4;

/// `x` with [`DIGITS`] significant digits (`12.5`, `0.01235`, `1.053e-7`,
/// `2.5e5`); `0` for zero (and `-0`), `—` for a non-finite value.
pub(crate) fn sig(x: f64) -> String {
    if !x.is_finite() {
        return "—".into();
    }
    if x == 0.0 {
        return "0".into();
    }
    let e = format!("{:.*e}", DIGITS - 1, x);
    let (mantissa, exp) = e.split_once('e').expect("{:e} has an exponent");
    let exp: i32 = exp.parse().expect("{:e} exponent is an integer");
    if !(-3..5).contains(&exp) {
        return format!("{}e{exp}", trim(mantissa));
    }
    // Fixed, from the rounded digits (so 12345.6 is 12350, not 12346).
    let (sign, m) = match mantissa.strip_prefix('-') {
        Some(m) => ("-", m),
        None => ("", mantissa),
    };
    let digits: String = m.chars().filter(char::is_ascii_digit).collect();
    let fixed = if exp < 0 {
        format!("0.{}{digits}", "0".repeat((-exp - 1) as usize))
    } else {
        let point = exp as usize + 1;
        if point >= digits.len() {
            format!("{digits}{}", "0".repeat(point - digits.len()))
        } else {
            format!("{}.{}", &digits[..point], &digits[point..])
        }
    };
    format!("{sign}{}", trim(&fixed))
}

/// `x` and its unit (`2.5 s`, `0.01235 m`); the unit is left out when empty.
pub(crate) fn quantity(x: f64, unit: &str) -> String {
    if unit.is_empty() || !x.is_finite() {
        sig(x)
    } else {
        format!("{} {unit}", sig(x))
    }
}

/// [`quantity`] of an optional value (`—` when absent).
pub(crate) fn opt(x: Option<f64>, unit: &str) -> String {
    x.map_or_else(|| "—".into(), |x| quantity(x, unit))
}

/// An optional value as text (`—` when absent).
pub(crate) fn or_dash(x: Option<impl std::fmt::Display>) -> String {
    x.map_or_else(|| "—".into(), |x| x.to_string())
}

/// [`sig`] of an optional number (`—` when absent).
pub(crate) fn num(x: Option<f64>) -> String {
    or_dash(x.map(sig))
}

/// `s` cut short, with `…`, when it is longer than `max` bytes: it keeps
/// the characters that start before the last one starting below `max`.
pub(crate) fn shorten(s: &mut String, max: usize) {
    if s.len() > max {
        s.truncate(
            s.char_indices()
                .take_while(|(i, _)| *i < max)
                .last()
                .map(|(i, _)| i)
                .unwrap_or(0),
        );
        s.push('…');
    }
}

/// Trailing zeros (and a trailing point) of a decimal number removed.
fn trim(s: &str) -> String {
    if !s.contains('.') {
        return s.to_string();
    }
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_significant_digits_and_no_negative_zero() {
        for (x, text) in [
            (12.5, "12.5"),
            (3.0, "3"),
            (193.0, "193"),
            (15.605557983640045, "15.61"),
            (0.7999999999999999, "0.8"),
            (0.012345, "0.01235"),
            (0.001, "0.001"),
            (9.9996, "10"),
            (99999.0, "1e5"),
            (12345.6, "12350"),
            (-2.0e-2, "-0.02"),
            (250000000.0, "2.5e8"),
            (1e-9, "1e-9"),
            (1.0534643113402353e-7, "1.053e-7"),
            (-0.0, "0"),
            (-1.9e-5, "-1.9e-5"),
            (f64::NAN, "—"),
        ] {
            assert_eq!(sig(x), text, "{x:?}");
        }
    }

    #[test]
    fn units() {
        assert_eq!(quantity(2.5, "s"), "2.5 s");
        assert_eq!(quantity(0.25, ""), "0.25");
        assert_eq!(opt(None, "s"), "—");
    }
}
