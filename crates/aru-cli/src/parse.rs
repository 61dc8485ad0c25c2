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

/// Parses a decay `linear:TO:EPISODES` (to TO over EPISODES episodes) or `exp:FLOOR:FACTOR`
/// (multiplied by FACTOR each episode, never below FLOOR) of a rate that starts at `from`;
/// none is the constant `from`. The error says what is wrong with the spec.
pub fn schedule(from: f64, spec: Option<&str>) -> Result<aru_rl::Schedule, String> {
    use aru_rl::Schedule;
    let Some(spec) = spec else {
        return Ok(Schedule::constant(from));
    };
    let parts: Vec<&str> = spec.split(':').map(str::trim).collect();
    match parts.as_slice() {
        ["linear", to, n] => {
            let to = finite(to)?;
            let episodes: usize = n
                .parse()
                .ok()
                .filter(|&e| e >= 1)
                .ok_or_else(|| format!("EPISODES `{n}` is not an integer >= 1"))?;
            Ok(Schedule::Linear { from, to, episodes })
        }
        ["exp", floor, factor] => Ok(Schedule::Exponential {
            from,
            floor: finite(floor)?,
            decay: finite(factor)?,
        }),
        _ => Err("expected linear:TO:EPISODES or exp:FLOOR:FACTOR".into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use aru_rl::Schedule;

    #[test]
    fn schedules() {
        assert_eq!(schedule(0.5, None), Ok(Schedule::constant(0.5)));
        assert_eq!(
            schedule(0.9, Some("linear:0.1:100")),
            Ok(Schedule::Linear {
                from: 0.9,
                to: 0.1,
                episodes: 100
            })
        );
        assert_eq!(
            schedule(0.3, Some(" exp : 0.01 : 0.99 ")),
            Ok(Schedule::Exponential {
                from: 0.3,
                floor: 0.01,
                decay: 0.99
            })
        );
        assert_eq!(
            schedule(0.3, Some("linear:0:0")),
            Err("EPISODES `0` is not an integer >= 1".into())
        );
        assert!(
            schedule(0.3, Some("exp:x:0.5"))
                .unwrap_err()
                .contains("not a number")
        );
        assert_eq!(
            schedule(0.3, Some("cosine:1")),
            Err("expected linear:TO:EPISODES or exp:FLOOR:FACTOR".into())
        );
    }

    #[test]
    fn triples() {
        assert_eq!(triple("1,2.5,-3"), Ok([1.0, 2.5, -3.0]));
        assert!(triple("1,2").is_err());
        assert!(triple("1,nan,2").unwrap_err().contains("finite"));
        assert!(triple("a,b,c").unwrap_err().contains("not a number"));
    }
}
