//! Timestamps: seconds since the Unix epoch, UTC, written as RFC 3339 (`2026-05-01T12:00:00Z`).
//!
//! The core never reads the clock: a time is always an argument. Only the store's edge and
//! the CLI ask the system for "now".

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// A point in time: whole seconds since 1970-01-01T00:00:00Z.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Timestamp(pub i64);

/// Days since 1970-01-01 of a civil date (proleptic Gregorian; H. Hinnant's algorithm).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// The civil date of a day count since 1970-01-01.
fn civil_from_days(z: i64) -> (i64, i64, i64) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    (y, m, d)
}

/// Text that is not a UTC time of the form [`Timestamp::parse`] reads.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("expected a UTC time such as \"2026-05-01T12:00:00Z\", found {text:?}")]
pub struct TimestampError {
    /// The text as given.
    pub text: String,
}

impl Timestamp {
    /// Reads `YYYY-MM-DDTHH:MM:SSZ` (a space may stand for the `T`).
    pub fn parse(text: &str) -> Result<Timestamp, TimestampError> {
        let bad = || TimestampError { text: text.to_string() };
        let b = text.as_bytes();
        if b.len() != 20 || b[4] != b'-' || b[7] != b'-' || !matches!(b[10], b'T' | b' ') {
            return Err(bad());
        }
        if b[13] != b':' || b[16] != b':' || b[19] != b'Z' {
            return Err(bad());
        }
        let num = |r: std::ops::Range<usize>| text.get(r).and_then(|s| s.parse::<i64>().ok()).ok_or_else(bad);
        let (y, mo, d) = (num(0..4)?, num(5..7)?, num(8..10)?);
        let (h, mi, s) = (num(11..13)?, num(14..16)?, num(17..19)?);
        if !(1..=12).contains(&mo) || !(1..=31).contains(&d) || h > 23 || mi > 59 || s > 59 {
            return Err(bad());
        }
        let days = days_from_civil(y, mo, d);
        if civil_from_days(days) != (y, mo, d) {
            return Err(bad());
        }
        Ok(Timestamp(days * 86_400 + h * 3600 + mi * 60 + s))
    }
}

impl fmt::Display for Timestamp {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let days = self.0.div_euclid(86_400);
        let secs = self.0.rem_euclid(86_400);
        let (y, m, d) = civil_from_days(days);
        write!(f, "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z", secs / 3600, secs / 60 % 60, secs % 60)
    }
}

impl Serialize for Timestamp {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&self.to_string())
    }
}

impl<'de> Deserialize<'de> for Timestamp {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        Timestamp::parse(&text).map_err(serde::de::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_read_and_write_as_rfc3339() {
        assert_eq!(Timestamp(0).to_string(), "1970-01-01T00:00:00Z");
        assert_eq!(Timestamp(1_777_636_800).to_string(), "2026-05-01T12:00:00Z");
        assert_eq!(Timestamp::parse("2026-05-01T12:00:00Z"), Ok(Timestamp(1_777_636_800)));
        assert_eq!(
            Timestamp::parse("2000-02-29 23:59:59Z").map(|t| t.to_string()).as_deref(),
            Ok("2000-02-29T23:59:59Z")
        );
        for t in [-86_401, 951_782_400, 4_102_444_800] {
            assert_eq!(Timestamp::parse(&Timestamp(t).to_string()), Ok(Timestamp(t)));
        }
    }

    #[test]
    fn malformed_times_are_refused() {
        for bad in ["2026-02-30T00:00:00Z", "2026-05-01", "2026-05-01T12:00:00+01:00", "2026-13-01T00:00:00Z"]
        {
            assert!(Timestamp::parse(bad).is_err(), "{bad}");
        }
        assert_eq!(
            Timestamp::parse("2026-05-01").map_err(|e| e.to_string()),
            Err("expected a UTC time such as \"2026-05-01T12:00:00Z\", found \"2026-05-01\"".to_string())
        );
    }
}
