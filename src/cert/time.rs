//! `issued_at` timestamps: RFC 3339 UTC with whole seconds,
//! `YYYY-MM-DDTHH:MM:SSZ`.
//!
//! When `SOURCE_DATE_EPOCH` is set (reproducible builds convention: decimal
//! seconds since 1970-01-01T00:00:00Z) it is used instead of the clock, so
//! the same inputs and key give a byte-identical certificate. The calendar
//! conversion is Howard Hinnant's `civil_from_days`, small enough not to
//! need a date crate.

use std::time::{SystemTime, UNIX_EPOCH};

/// Why no timestamp could be made.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TimeError {
    /// `SOURCE_DATE_EPOCH` is not a decimal number of seconds in range.
    #[error("SOURCE_DATE_EPOCH={0:?} is not a whole number of seconds between 0 and 253402300799 (year 9999)")]
    BadSourceDateEpoch(String),
    /// The system clock is before 1970.
    #[error("the system clock is before 1970")]
    ClockBeforeEpoch,
}

/// The largest representable second, 9999-12-31T23:59:59Z.
const MAX_SECONDS: u64 = 253_402_300_799;

/// The time a certificate is issued: `SOURCE_DATE_EPOCH` when set, else now.
pub fn issued_at_now() -> Result<String, TimeError> {
    match std::env::var("SOURCE_DATE_EPOCH") {
        Ok(s) => issued_at_from_source_date_epoch(&s),
        Err(_) => {
            let secs = SystemTime::now()
                .duration_since(UNIX_EPOCH)
                .map_err(|_| TimeError::ClockBeforeEpoch)?
                .as_secs();
            Ok(rfc3339_utc(secs.min(MAX_SECONDS)))
        }
    }
}

/// The timestamp for a `SOURCE_DATE_EPOCH` value.
pub fn issued_at_from_source_date_epoch(value: &str) -> Result<String, TimeError> {
    let bad = || TimeError::BadSourceDateEpoch(value.to_string());
    let v = value.trim();
    if v.is_empty() || !v.bytes().all(|b| b.is_ascii_digit()) {
        return Err(bad());
    }
    let secs: u64 = v.parse().map_err(|_| bad())?;
    if secs > MAX_SECONDS {
        return Err(bad());
    }
    Ok(rfc3339_utc(secs))
}

/// `YYYY-MM-DDTHH:MM:SSZ` for seconds since the epoch (at most year 9999).
pub fn rfc3339_utc(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let (y, m, d) = civil_from_days(days);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        (rem / 60) % 60,
        rem % 60
    )
}

/// Seconds since the epoch of a `YYYY-MM-DDTHH:MM:SSZ` timestamp, or `None`
/// if it is not exactly of that form with valid fields (the form is
/// [`super::timestamp::fields`], which the verifier checks `issued_at` with).
pub fn parse_rfc3339_utc(s: &str) -> Option<u64> {
    let [y, mo, d, h, mi, se] = super::timestamp::fields(s)?;
    let days = days_from_civil(y as i64, mo as u32, d as u32);
    Some(days as u64 * 86_400 + h * 3600 + mi * 60 + se)
}

/// (year, month, day) of the day `z` days after 1970-01-01 (proleptic
/// Gregorian), Hinnant's algorithm with eras of 400 years.
fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097); // [0, 146096]
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365; // [0, 399]
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100); // [0, 365]
    let mp = (5 * doy + 2) / 153; // [0, 11], March = 0
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (if m <= 2 { y + 1 } else { y }, m, d)
}

/// Inverse of [`civil_from_days`].
fn days_from_civil(y: i64, m: u32, d: u32) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y.rem_euclid(400);
    let mp = if m > 2 { m - 3 } else { m + 9 } as i64;
    let doy = (153 * mp + 2) / 5 + d as i64 - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_dates() {
        for (seconds, date) in [
            (0, "1970-01-01T00:00:00Z"),
            (951_782_400, "2000-02-29T00:00:00Z"),
            (1_700_000_000, "2023-11-14T22:13:20Z"),
            (4_107_542_399, "2100-02-28T23:59:59Z"),
            (MAX_SECONDS, "9999-12-31T23:59:59Z"),
        ] {
            assert_eq!(rfc3339_utc(seconds), date, "{seconds} s");
        }
    }

    #[test]
    fn parse_inverts_format_on_every_day_boundary_sample() {
        // Every 7919th second-of-day over ~ 400 years covers leap rules.
        let mut s = 0u64;
        while s < 13_000_000_000 {
            let text = rfc3339_utc(s);
            assert_eq!(parse_rfc3339_utc(&text), Some(s), "{text}");
            s += 86_400 * 13 + 7919;
        }
    }

    #[test]
    fn parse_rejects_malformed() {
        for bad in [
            "2023-11-14 22:13:20Z",
            "2023-11-14T22:13:20",
            "2023-02-29T00:00:00Z",
            "2023-13-01T00:00:00Z",
            "2023-11-14T24:00:00Z",
            "2023-11-14T22:13:20.5Z",
            "1969-12-31T23:59:59Z",
            "+023-11-14T22:13:20Z",
        ] {
            assert_eq!(parse_rfc3339_utc(bad), None, "{bad}");
        }
    }

    #[test]
    fn source_date_epoch_values() {
        assert_eq!(
            issued_at_from_source_date_epoch("1700000000").as_deref(),
            Ok("2023-11-14T22:13:20Z")
        );
        for bad in ["", "-1", "1e9", "12a", "253402300800"] {
            assert!(issued_at_from_source_date_epoch(bad).is_err(), "{bad}");
        }
    }
}
