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
}
