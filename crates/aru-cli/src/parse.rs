//! Value parsers for flags, with one-line errors that say what was expected.

/// Parses `X,Y,Z` into three finite numbers.
pub fn triple(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!(
            "expected X,Y,Z (three numbers in metres), found `{s}`"
        ));
    }
    let mut out = [0.0; 3];
    for (o, p) in out.iter_mut().zip(&parts) {
        *o = finite(p)?;
    }
    Ok(out)
}

/// Parses a finite number (refuses NaN and infinities).
pub fn finite(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("`{s}` is not a finite number"))
    }
}

/// Parses a finite number > 0.
pub fn positive(s: &str) -> Result<f64, String> {
    let v = finite(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("{v} must be > 0"))
    }
}

/// Parses a comma-separated list of finite numbers.
pub fn list(s: &str) -> Result<Vec<f64>, String> {
    if s.trim().is_empty() {
        return Err("expected a comma-separated list of numbers, found nothing".into());
    }
    s.split(',').map(finite).collect()
}

/// A number as a person reads it: `1e308`, not 309 digits; `0.001`, not `1e-3`.
pub fn readable(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e7).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triples() {
        assert_eq!(triple("1,2.5,-3"), Ok([1.0, 2.5, -3.0]));
        assert!(triple("1,2").is_err());
        assert!(triple("1,nan,2").unwrap_err().contains("finite"));
        assert!(triple("a,b,c").unwrap_err().contains("not a number"));
    }

    #[test]
    fn lists() {
        assert_eq!(list("0, 5,10"), Ok(vec![0.0, 5.0, 10.0]));
        assert!(list("").is_err());
        assert!(list("1,inf").is_err());
    }
}
