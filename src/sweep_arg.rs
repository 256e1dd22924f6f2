//! `FROM:TO:STEP` ranges on the command line (speed sweeps).

use anyhow::{Result, bail};

/// The values FROM, FROM+STEP, … up to TO (included when it falls on the grid), validated.
pub fn parse(name: &str, text: &str, lo: f64, hi: f64) -> Result<Vec<f64>> {
    let parts: Vec<&str> = text.split(':').collect();
    let [from, to, step] = parts.as_slice() else {
        bail!("--{name} `{text}`: expected FROM:TO:STEP, e.g. -10:68:1");
    };
    let num = |what: &str, s: &str| -> Result<f64> {
        let v: f64 = s
            .trim()
            .parse()
            .map_err(|_| anyhow::anyhow!("--{name} `{text}`: {what} `{s}` is not a number"))?;
        if !v.is_finite() {
            bail!("--{name} `{text}`: {what} must be finite");
        }
        Ok(v)
    };
    let (from, to, step) = (num("FROM", from)?, num("TO", to)?, num("STEP", step)?);
    for (what, v) in [("FROM", from), ("TO", to)] {
        if !(lo..=hi).contains(&v) {
            bail!("--{name} `{text}`: {what} = {v} is out of range: allowed {lo} to {hi}");
        }
    }
    if step <= 0.0 || to < from {
        bail!("--{name} `{text}`: needs FROM <= TO and STEP > 0");
    }
    let n = ((to - from) / step + 1e-9).floor() as usize + 1;
    if n > 10_000 {
        bail!("--{name} `{text}`: {n} points, at most 10000");
    }
    Ok((0..n).map(|i| from + step * i as f64).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_inclusive_ranges() {
        assert_eq!(parse("sweep", "-10:68:1", -30.0, 120.0).unwrap().len(), 79);
        assert_eq!(
            parse("sweep", "0:10:5", -30.0, 120.0).unwrap(),
            vec![0.0, 5.0, 10.0]
        );
        assert_eq!(
            parse("sweep", "0:9:5", -30.0, 120.0).unwrap(),
            vec![0.0, 5.0]
        );
    }

    #[test]
    fn refuses_bad_ranges_naming_the_option() {
        for bad in ["0:10", "a:10:1", "0:10:0", "10:0:1", "0:500:1", "0:nan:1"] {
            let e = parse("sweep", bad, -30.0, 120.0).unwrap_err().to_string();
            assert!(e.contains("--sweep"), "{bad}: {e}");
        }
    }
}
