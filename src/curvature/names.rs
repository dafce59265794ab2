//! The one spelling of each option value, for flags, records, reports and bench ids:
//! `FromStr` / `Display` for [`Estimator`] (`quadric`, `cotan`), [`Normalize`] (`none`, `bbox`,
//! `length=L`) and [`Neighborhood`] (`rings2`, `radius0.1` in mesh units, `edges2.5` in mean
//! edge lengths: file-safe, as the bench uses them in file names) and [`Preset`] (`auto`,
//! `fast`, `balanced`, `accurate`). `parse(x.to_string())` gives `x` back.

use super::{Estimator, Neighborhood, Normalize, Preset, ScaleLength};
use crate::{bail, Error, Result};
use std::fmt;
use std::str::FromStr;

impl FromStr for Estimator {
    type Err = Error;
    fn from_str(s: &str) -> Result<Estimator> {
        match s {
            "quadric" => Ok(Estimator::Quadric),
            "cotan" => Ok(Estimator::Cotan),
            _ => crate::bail_usage!("--method must be quadric or cotan, got '{s}'"),
        }
    }
}

impl fmt::Display for Estimator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Estimator::Quadric => "quadric",
            Estimator::Cotan => "cotan",
            Estimator::Scale => "scale",
        })
    }
}

impl FromStr for ScaleLength {
    type Err = Error;
    /// `--scale`: a length (`0.02`, mesh or world units), a diagonal fraction (`0.01d`) or
    /// `auto` (chosen from the data).
    fn from_str(text: &str) -> Result<ScaleLength> {
        let t = text.trim();
        if t.eq_ignore_ascii_case("auto") {
            return Ok(ScaleLength::Auto);
        }
        let (num, diagonal) = match t.strip_suffix('d') {
            Some(n) => (n, true),
            None => (t, false),
        };
        match num.trim().parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 && diagonal => Ok(ScaleLength::Diagonal(x)),
            Ok(x) if x.is_finite() && x > 0.0 => Ok(ScaleLength::Units(x)),
            _ => crate::bail_usage!(
                "--scale must be a length > 0 (e.g. 0.02), a fraction of the bounding-box diagonal (e.g. 0.01d) or auto, got '{text}'"
            ),
        }
    }
}

impl FromStr for Preset {
    type Err = Error;
    /// Case-insensitive, as [`Preset::parse`].
    fn from_str(s: &str) -> Result<Preset> {
        match Preset::parse(s) {
            Some(p) => Ok(p),
            None => {
                crate::bail_usage!("--preset must be auto, fast, balanced or accurate, got '{s}'")
            }
        }
    }
}

impl fmt::Display for Preset {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Normalize {
    type Err = Error;
    fn from_str(s: &str) -> Result<Normalize> {
        match s {
            "none" => Ok(Normalize::None),
            "bbox" => Ok(Normalize::BBox),
            _ => match s.strip_prefix("length=").map(str::parse::<f64>) {
                Some(Ok(l)) if l.is_finite() && l > 0.0 => Ok(Normalize::Length(l)),
                _ => crate::bail_usage!(
                    "--normalize must be none, bbox or length=L with L > 0, got '{s}'"
                ),
            },
        }
    }
}

impl fmt::Display for Normalize {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Normalize::None => f.write_str("none"),
            Normalize::BBox => f.write_str("bbox"),
            Normalize::Length(l) => write!(f, "length={l}"),
        }
    }
}

impl FromStr for Neighborhood {
    type Err = Error;
    fn from_str(s: &str) -> Result<Neighborhood> {
        let num = |rest: &str| {
            rest.parse::<f64>()
                .ok()
                .filter(|x| x.is_finite() && *x > 0.0)
        };
        if let Some(k) = s.strip_prefix("rings").and_then(|k| k.parse().ok()) {
            return Ok(Neighborhood::Rings(k));
        }
        if let Some(r) = s.strip_prefix("radius").and_then(num) {
            return Ok(Neighborhood::Radius(r));
        }
        if let Some(x) = s.strip_prefix("edges").and_then(num) {
            return Ok(Neighborhood::RadiusEdges(x));
        }
        if let Some(x) = s.strip_prefix("diag").and_then(num) {
            return Ok(Neighborhood::RadiusDiagonal(x));
        }
        bail!("neighbourhood must be ringsK, radiusR, edgesX or diagD (R, X, D > 0), got '{s}'")
    }
}

impl fmt::Display for Neighborhood {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Neighborhood::Rings(k) => write!(f, "rings{k}"),
            // Rust's shortest round-trip form: `2`, `2.5`, `0.1` (never a trailing `.0`).
            Neighborhood::Radius(r) => write!(f, "radius{r}"),
            Neighborhood::RadiusEdges(x) => write!(f, "edges{x}"),
            Neighborhood::RadiusDiagonal(x) => write!(f, "diag{x}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_spelling_round_trips() {
        for m in [Estimator::Quadric, Estimator::Cotan] {
            assert_eq!(m.to_string().parse::<Estimator>().unwrap(), m);
        }
        for n in [Normalize::None, Normalize::BBox, Normalize::Length(2.5)] {
            assert_eq!(n.to_string().parse::<Normalize>().unwrap(), n);
        }
        for n in [
            Neighborhood::TWO_RINGS,
            Neighborhood::Radius(0.1),
            Neighborhood::RadiusEdges(2.5),
            Neighborhood::RadiusEdges(3.0),
        ] {
            assert_eq!(n.to_string().parse::<Neighborhood>().unwrap(), n);
        }
        assert_eq!(Neighborhood::RadiusEdges(3.0).to_string(), "edges3");
        assert_eq!(Normalize::Length(2.0).to_string(), "length=2");
    }

    #[test]
    fn scale_lengths_parse_in_units_or_diagonal_fractions() {
        assert_eq!(
            "0.02".parse::<ScaleLength>().unwrap(),
            ScaleLength::Units(0.02)
        );
        assert_eq!(
            " 0.01d".parse::<ScaleLength>().unwrap(),
            ScaleLength::Diagonal(0.01)
        );
        assert_eq!("Auto".parse::<ScaleLength>().unwrap(), ScaleLength::Auto);
        for bad in ["0", "-1", "nan", "inf", "0.01dd", "d", "abc", ""] {
            let e = bad.parse::<ScaleLength>().unwrap_err().to_string();
            assert!(
                e.starts_with("--scale") && e.contains(&format!("'{bad}'")),
                "{e}"
            );
        }
    }

    #[test]
    fn bad_spellings_name_the_flag_and_value() {
        let e = "foo".parse::<Estimator>().unwrap_err().to_string();
        assert_eq!(e, "--method must be quadric or cotan, got 'foo'");
        for bad in ["length=0", "length=-1", "length=inf", "length=", "box"] {
            let e = bad.parse::<Normalize>().unwrap_err().to_string();
            assert!(e.starts_with("--normalize") && e.contains(bad), "{e}");
        }
        for bad in ["rings", "ringsx", "rings0", "radius0", "edges-1", "ring2"] {
            assert!(bad.parse::<Neighborhood>().is_err(), "{bad}");
        }
    }
}
