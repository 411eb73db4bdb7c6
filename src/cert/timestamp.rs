//! TRUSTED. The form of an `issued_at` timestamp that `verify` accepts:
//! RFC 3339 UTC with whole seconds, `YYYY-MM-DDTHH:MM:SSZ`, from 1970 on.
//! Making timestamps (the clock, `SOURCE_DATE_EPOCH`) and converting them
//! to seconds is the producer's side, in [`super::time`].

/// The fields `[year, month, day, hour, minute, second]` of a
/// `YYYY-MM-DDTHH:MM:SSZ` timestamp, or `None` if it is not exactly of that
/// form with valid fields (a real day of the proleptic Gregorian calendar,
/// year 1970 or later, no leap second).
pub fn fields(s: &str) -> Option<[u64; 6]> {
    let b = s.as_bytes();
    let seps = [
        (4, b'-'),
        (7, b'-'),
        (10, b'T'),
        (13, b':'),
        (16, b':'),
        (19, b'Z'),
    ];
    if b.len() != 20 || seps.iter().any(|&(i, c)| b[i] != c) {
        return None;
    }
    let num = |at: usize, len: usize| -> Option<u64> {
        let part = &b[at..at + len];
        let digits = part.iter().all(u8::is_ascii_digit);
        digits.then(|| part.iter().fold(0, |n, d| n * 10 + u64::from(d - b'0')))
    };
    let (y, mo, d) = (num(0, 4)?, num(5, 2)?, num(8, 2)?);
    let (h, mi, se) = (num(11, 2)?, num(14, 2)?, num(17, 2)?);
    let leap = (y.is_multiple_of(4) && !y.is_multiple_of(100)) || y.is_multiple_of(400);
    let days = match mo {
        2 if leap => 29,
        2 => 28,
        4 | 6 | 9 | 11 => 30,
        _ => 31,
    };
    let valid = y >= 1970 && (1..=12).contains(&mo) && (1..=days).contains(&d);
    (valid && h <= 23 && mi <= 59 && se <= 59).then_some([y, mo, d, h, mi, se])
}
