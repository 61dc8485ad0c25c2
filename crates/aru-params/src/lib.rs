//! Checked parameter sections, in the manner of linfa's `ParamGuard`: each library owns the
//! parameters of its configuration section as a plain (serde) struct, and its `check()` returns
//! the checked value or *every* [`FieldError`], each naming the offending field by its
//! section-local name (`cells_x`, `custom.a`). The configuration layer (`aru-config`) prefixes
//! the section (`grid.cells_x`) and adds where the value was set; no library knows the dotted
//! keys of another section, and no one maps a field back to a key by name.
//!
//! [`Checks`] collects the errors with the messages every section shares ("3 is out of range;
//! allowed 5 to 10"), so that the wording is the same everywhere.

use std::fmt;

/// One parameter that breaks a rule: its section-local field, what is wrong (with the value
/// and the allowed range) and a fix where one is known.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FieldError {
    /// The field within its section, e.g. `cells_x` (nested: `custom.a`).
    pub field: String,
    /// What is wrong, with the value and the allowed range.
    pub message: String,
    /// How to fix it, where a fix is known.
    pub hint: Option<String>,
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}: {}", self.field, self.message)
    }
}

/// A parameter section: the table of the configuration it is, and its check.
pub trait Section {
    /// The checked parameters.
    type Checked;
    /// Checks every field and every rule within the section; every violation is reported.
    fn check(&self) -> Result<Self::Checked, Vec<FieldError>>;
}

/// Collects the violations of one section.
#[derive(Debug, Default)]
pub struct Checks {
    errors: Vec<FieldError>,
}

/// Formats a number readably: integers as such, large or small magnitudes in `e` notation.
pub fn num(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let a = v.abs();
    if a != 0.0 && !(1e-4..1e9).contains(&a) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// `None` when `v` is finite and in `[lo, hi]`, else the message ("... is out of range;
/// allowed [lo, hi] unit").
pub fn in_range(v: f64, lo: f64, hi: f64, unit: &str) -> Option<String> {
    (!(v.is_finite() && v >= lo && v <= hi)).then(|| {
        format!(
            "{} is out of range; allowed [{}, {}]{unit}",
            num(v),
            num(lo),
            num(hi)
        )
    })
}

/// Resolves a possibly negative index (`-1` = last) into `0..n`.
pub fn resolve_index(i: i64, n: usize) -> Option<usize> {
    let n = i64::try_from(n).ok()?;
    let r = if i < 0 { n.checked_add(i)? } else { i };
    (0..n).contains(&r).then_some(r as usize)
}

impl Checks {
    /// No violation yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// A violation of `field`.
    pub fn push(&mut self, field: &str, message: String) {
        self.errors.push(FieldError {
            field: field.into(),
            message,
            hint: None,
        });
    }

    /// A violation of `field` with a fix.
    pub fn push_hint(&mut self, field: &str, message: String, hint: impl Into<String>) {
        self.errors.push(FieldError {
            field: field.into(),
            message,
            hint: Some(hint.into()),
        });
    }

    /// `v` must be finite and in `[lo, hi]`.
    pub fn range(&mut self, field: &str, v: f64, lo: f64, hi: f64, unit: &str) {
        if let Some(m) = in_range(v, lo, hi, unit) {
            self.push(field, m);
        }
    }

    /// `v` must be finite and `> 0`.
    pub fn positive(&mut self, field: &str, v: f64, unit: &str) {
        if !(v.is_finite() && v > 0.0) {
            self.push(
                field,
                format!("{} must be a finite number > 0{unit}", num(v)),
            );
        }
    }

    /// `v` must be in `lo..=hi`.
    pub fn count(&mut self, field: &str, v: usize, lo: usize, hi: usize) {
        if v < lo || v > hi {
            self.push(field, format!("{v} is out of range; allowed {lo} to {hi}"));
        }
    }

    /// A list of at least `min_len` entries, each passing `each` (`Some(message)` when not).
    pub fn list<T: Copy>(
        &mut self,
        field: &str,
        xs: &[T],
        min_len: usize,
        mut each: impl FnMut(T) -> Option<String>,
    ) {
        if xs.len() < min_len {
            self.push(
                field,
                format!(
                    "needs at least {min_len} value{}",
                    if min_len == 1 { "" } else { "s" }
                ),
            );
        }
        for (i, &x) in xs.iter().enumerate() {
            if let Some(m) = each(x) {
                self.push(field, format!("entry {i}: {m}"));
            }
        }
    }

    /// The violations of a nested section, each field prefixed by `prefix.`.
    pub fn nested(&mut self, prefix: &str, errors: Vec<FieldError>) {
        for mut e in errors {
            e.field = format!("{prefix}.{}", e.field);
            self.errors.push(e);
        }
    }

    /// Whether no violation was found.
    pub fn is_ok(&self) -> bool {
        self.errors.is_empty()
    }

    /// Whether `field` has a violation.
    pub fn failed(&self, field: &str) -> bool {
        self.errors.iter().any(|e| e.field == field)
    }

    /// The violations found.
    pub fn into_errors(self) -> Vec<FieldError> {
        self.errors
    }

    /// `Ok(make())` when no violation was found, else every violation.
    pub fn finish<T>(self, make: impl FnOnce() -> T) -> Result<T, Vec<FieldError>> {
        if self.errors.is_empty() {
            Ok(make())
        } else {
            Err(self.errors)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_state_the_value_and_the_range() {
        let mut c = Checks::new();
        c.range("x_m", f64::NAN, 1.0, 10.0, " m");
        c.count("cells", 0, 2, 1000);
        c.positive("speed_mps", -1.0, " m/s");
        c.list("levels", &[1.0, 20.0], 3, |v| in_range(v, 0.0, 10.0, " m"));
        let e = c.into_errors();
        assert_eq!(e[0].message, "NaN is out of range; allowed [1, 10] m");
        assert_eq!(e[1].message, "0 is out of range; allowed 2 to 1000");
        assert_eq!(e[2].message, "-1 must be a finite number > 0 m/s");
        assert_eq!(e[3].message, "needs at least 3 values");
        assert_eq!(
            e[4].message,
            "entry 1: 20 is out of range; allowed [0, 10] m"
        );
        assert_eq!(num(1e12), "1e12");
        assert_eq!(num(2.5), "2.5");
    }

    #[test]
    fn negative_indices_count_from_the_end() {
        assert_eq!(resolve_index(-1, 5), Some(4));
        assert_eq!(resolve_index(-5, 5), Some(0));
        assert_eq!(resolve_index(-6, 5), None);
        assert_eq!(resolve_index(5, 5), None);
        assert_eq!(resolve_index(0, 0), None);
    }

    #[test]
    fn nested_fields_are_prefixed_and_finish_reports_all() {
        let mut c = Checks::new();
        c.nested(
            "custom",
            vec![FieldError {
                field: "a".into(),
                message: "bad".into(),
                hint: None,
            }],
        );
        assert!(c.failed("custom.a"));
        assert_eq!(c.finish(|| ()).unwrap_err().len(), 1);
        assert_eq!(Checks::new().finish(|| 3), Ok(3));
    }
}
