//! The one parser for command-line specs of the form `name:key=value,key=value` (trajectories,
//! aggregation objects and starts, sweep families), and for `name:v1,v2,...` lists of numbers.
//!
//! [`split_name`] separates the name from the body (everything after the first `:`); [`Params`]
//! splits a body into `key=value` items, rejects malformed items, unknown keys and keys given
//! twice, and then hands out typed values ([`Params::number`], [`Params::whole`],
//! [`Params::range`]) that check their domain. [`numbers`] reads a positional list. Every error
//! is a [`ParamError`] naming the key (or the list position); callers wrap it with the whole spec.
//!
//! Whitespace around names, keys and values is ignored, and so are empty items (a trailing comma).

use std::fmt;
use std::ops::RangeInclusive;

/// Why a spec's parameter is invalid: the key (empty for a position in a list) and the problem.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParamError {
    /// The parameter key as written (or the whole item when it has no `=`); empty for list values.
    pub key: String,
    /// What is wrong, with the accepted keys or domain.
    pub message: String,
}

impl ParamError {
    /// An error about parameter `key`.
    pub fn new(key: &str, message: impl Into<String>) -> ParamError {
        ParamError {
            key: key.to_string(),
            message: message.into(),
        }
    }

    /// The error for a required parameter that was not given; `example` shows how to give it.
    pub fn missing(key: &str, example: &str) -> ParamError {
        ParamError::new(key, format!("missing: give it as {example}"))
    }
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.key.is_empty() {
            write!(f, "{}", self.message)
        } else {
            write!(f, "parameter \"{}\": {}", self.key, self.message)
        }
    }
}

impl std::error::Error for ParamError {}

/// The values a real-valued parameter may take (every one must also be finite).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Domain {
    /// Strictly positive.
    Positive,
    /// Zero or positive.
    NonNegative,
    /// Any finite number.
    Finite,
}

impl Domain {
    fn admits(self, v: f64) -> bool {
        v.is_finite()
            && match self {
                Domain::Positive => v > 0.0,
                Domain::NonNegative => v >= 0.0,
                Domain::Finite => true,
            }
    }

    fn describe(self) -> &'static str {
        match self {
            Domain::Positive => "a finite number > 0",
            Domain::NonNegative => "a finite number ≥ 0",
            Domain::Finite => "a finite number",
        }
    }
}

/// Splits `name:body` at the first `:` into the trimmed name and the body (None without a `:`).
pub fn split_name(spec: &str) -> (&str, Option<&str>) {
    match spec.split_once(':') {
        Some((name, body)) => (name.trim(), Some(body)),
        None => (spec.trim(), None),
    }
}

/// The `key=value` items of a spec body, checked against the keys the spec accepts.
#[derive(Debug, Clone)]
pub struct Params<'a> {
    items: Vec<(&'a str, &'a str)>,
}

impl<'a> Params<'a> {
    /// Splits `body` (None or blank: no items) at commas into `key=value` items; errors on an item
    /// without `=`, a key not in `keys`, or a key given twice (each listing the accepted keys).
    pub fn parse(body: Option<&'a str>, keys: &[&str]) -> Result<Params<'a>, ParamError> {
        let known = keys.join(", ");
        let mut items: Vec<(&str, &str)> = Vec::new();
        for item in body.unwrap_or("").split(',') {
            if item.trim().is_empty() {
                continue;
            }
            let (key, value) = item.split_once('=').ok_or_else(|| {
                ParamError::new(item.trim(), format!("expected key=value (keys: {known})"))
            })?;
            let key = key.trim();
            if !keys.contains(&key) {
                return Err(ParamError::new(
                    key,
                    format!("unknown parameter (keys: {known})"),
                ));
            }
            if items.iter().any(|(k, _)| *k == key) {
                return Err(ParamError::new(key, "given twice"));
            }
            items.push((key, value.trim()));
        }
        Ok(Params { items })
    }

    /// True when no item was given.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// The value text of `key`, trimmed, if given.
    pub fn raw(&self, key: &str) -> Option<&'a str> {
        self.items.iter().find(|(k, _)| *k == key).map(|(_, v)| *v)
    }

    /// The real value of `key` (units as the caller documents), checked against `domain`.
    pub fn number(&self, key: &str, domain: Domain) -> Result<Option<f64>, ParamError> {
        let Some(text) = self.raw(key) else {
            return Ok(None);
        };
        let v: f64 = text
            .parse()
            .map_err(|_| ParamError::new(key, format!("\"{text}\" is not a number")))?;
        if !domain.admits(v) {
            return Err(ParamError::new(
                key,
                format!("{v} is not {}", domain.describe()),
            ));
        }
        Ok(Some(v))
    }

    /// [`Params::number`] with `default` when `key` is not given.
    pub fn number_or(&self, key: &str, domain: Domain, default: f64) -> Result<f64, ParamError> {
        Ok(self.number(key, domain)?.unwrap_or(default))
    }

    /// The whole-number value of `key`, which must lie in `allowed`.
    pub fn whole(
        &self,
        key: &str,
        allowed: RangeInclusive<u64>,
    ) -> Result<Option<u64>, ParamError> {
        let Some(text) = self.raw(key) else {
            return Ok(None);
        };
        let v: u64 = text
            .parse()
            .map_err(|_| ParamError::new(key, format!("\"{text}\" is not a whole number")))?;
        if !allowed.contains(&v) {
            return Err(ParamError::new(
                key,
                format!("{v} must be within {}..={}", allowed.start(), allowed.end()),
            ));
        }
        Ok(Some(v))
    }

    /// The value of `key` as an inclusive range (see [`parse_range`]) inside `allowed`.
    pub fn range(
        &self,
        key: &str,
        allowed: RangeInclusive<usize>,
    ) -> Result<Option<RangeInclusive<usize>>, ParamError> {
        self.raw(key)
            .map(|text| parse_range(key, text, allowed))
            .transpose()
    }
}

/// Parses `k`, `a..b` or `a..=b` (whole numbers, both ends included) for parameter `key`; the
/// range must be non-empty and inside `allowed`.
pub fn parse_range(
    key: &str,
    text: &str,
    allowed: RangeInclusive<usize>,
) -> Result<RangeInclusive<usize>, ParamError> {
    let whole = |s: &str| -> Result<usize, ParamError> {
        s.trim().parse::<usize>().map_err(|_| {
            ParamError::new(
                key,
                format!(
                    "\"{}\" is not a whole number (give k, a..b or a..=b)",
                    s.trim()
                ),
            )
        })
    };
    let text = text.trim();
    let r = match text.split_once("..") {
        Some((a, b)) => whole(a)?..=whole(b.strip_prefix('=').unwrap_or(b))?,
        None => {
            let k = whole(text)?;
            k..=k
        }
    };
    if r.start() > r.end() {
        return Err(ParamError::new(
            key,
            format!("range {}..{} is empty", r.start(), r.end()),
        ));
    }
    if r.start() < allowed.start() || r.end() > allowed.end() {
        let given = if r.start() == r.end() {
            r.start().to_string()
        } else {
            format!("{}..={}", r.start(), r.end())
        };
        return Err(ParamError::new(
            key,
            format!(
                "{given} must be within {}..={}",
                allowed.start(),
                allowed.end()
            ),
        ));
    }
    Ok(r)
}

/// A positional list `v1,v2,...` of finite numbers (a blank body is the empty list); errors name
/// the position (1-based) and the text.
pub fn numbers(body: &str) -> Result<Vec<f64>, ParamError> {
    if body.trim().is_empty() {
        return Ok(Vec::new());
    }
    body.split(',')
        .enumerate()
        .map(|(k, s)| {
            let s = s.trim();
            let v: f64 = s.parse().map_err(|_| {
                ParamError::new("", format!("value {} (\"{s}\") is not a number", k + 1))
            })?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(ParamError::new(
                    "",
                    format!("value {} ({v}) is not finite", k + 1),
                ))
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_split_at_the_first_colon() {
        assert_eq!(
            split_name(" circle :radius=1"),
            ("circle", Some("radius=1"))
        );
        assert_eq!(split_name("figure8"), ("figure8", None));
        assert_eq!(
            split_name("waypoints:C:/a.csv"),
            ("waypoints", Some("C:/a.csv"))
        );
    }

    #[test]
    fn typed_values_are_read_with_defaults() {
        let keys = ["radius", "speed", "n", "seed"];
        let p = Params::parse(Some(" radius = 0.25, n=3..=7,seed=42,"), &keys).unwrap();
        assert_eq!(p.number("radius", Domain::Positive).unwrap(), Some(0.25));
        assert_eq!(p.number_or("speed", Domain::Positive, 0.04).unwrap(), 0.04);
        assert_eq!(p.range("n", 3..=10).unwrap(), Some(3..=7));
        assert_eq!(p.whole("seed", 0..=u64::MAX).unwrap(), Some(42));
        assert_eq!(p.raw("speed"), None);
        assert!(Params::parse(None, &keys).unwrap().is_empty());
        assert!(Params::parse(Some("  "), &keys).unwrap().is_empty());
        assert_eq!(parse_range("n", "5", 1..=9).unwrap(), 5..=5);
        assert_eq!(numbers(" 1, -2.5,3e-2").unwrap(), [1.0, -2.5, 0.03]);
        assert!(numbers("").unwrap().is_empty());
    }

    /// The error of `f`, as text, must name `key` (when not empty) and contain `needle`.
    fn rejects<T: std::fmt::Debug>(r: Result<T, ParamError>, key: &str, needle: &str) {
        let e = r.expect_err(needle);
        assert_eq!(e.key, key, "{e}");
        let text = e.to_string();
        assert!(text.contains(needle), "{text}");
        if !key.is_empty() {
            assert!(text.contains(&format!("\"{key}\"")), "{text}");
        }
    }

    #[test]
    fn bad_items_are_rejected_with_named_errors() {
        let keys = ["size", "period"];
        rejects(
            Params::parse(Some("size"), &keys),
            "size",
            "key=value (keys: size, period)",
        );
        rejects(
            Params::parse(Some("width=2"), &keys),
            "width",
            "unknown parameter",
        );
        rejects(
            Params::parse(Some("size=1,size=2"), &keys),
            "size",
            "given twice",
        );
        let p = Params::parse(Some("size=abc,period=-1"), &keys).unwrap();
        rejects(
            p.number("size", Domain::Finite),
            "size",
            "\"abc\" is not a number",
        );
        rejects(p.number("period", Domain::Positive), "period", "> 0");
        let p = Params::parse(Some("size=inf,period=NaN"), &keys).unwrap();
        rejects(p.number("size", Domain::Finite), "size", "finite");
        rejects(p.number("period", Domain::NonNegative), "period", "≥ 0");
        let p = Params::parse(Some("size=0,period=1.5"), &keys).unwrap();
        rejects(p.whole("size", 1..=1000), "size", "within 1..=1000");
        rejects(p.whole("period", 0..=9), "period", "not a whole number");
        rejects(p.range("period", 0..=9), "period", "not a whole number");
        rejects(parse_range("n", "5..3", 3..=9), "n", "is empty");
        rejects(
            parse_range("n", "2..5", 3..=9),
            "n",
            "2..=5 must be within 3..=9",
        );
        rejects(
            parse_range("n", "12", 3..=9),
            "n",
            "12 must be within 3..=9",
        );
        rejects(
            parse_range("n", "-1", 3..=9),
            "n",
            "\"-1\" is not a whole number",
        );
        rejects(numbers("1,x,3"), "", "value 2 (\"x\") is not a number");
        rejects(numbers("1,2,inf"), "", "value 3 (inf) is not finite");
        assert_eq!(
            ParamError::missing("radius", "cylinder:radius=R").to_string(),
            "parameter \"radius\": missing: give it as cylinder:radius=R"
        );
    }
}
