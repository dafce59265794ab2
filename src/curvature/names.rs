//! The one spelling of each option value, for flags, records, reports and bench ids:
//! `FromStr` / `Display` for [`Method`] (`quadric`, `cotan`), [`Normalize`] (`none`, `bbox`,
//! `length=L`) and [`Neighborhood`] (`rings2`, `radius0.1` in mesh units, `edges2.5` in mean
//! edge lengths: file-safe, as the bench uses them in file names). `parse(x.to_string())`
//! gives `x` back.

use super::{Method, Neighborhood, Normalize};
use crate::{bail, Error, Result};
use std::fmt;
use std::str::FromStr;

impl FromStr for Method {
    type Err = Error;
    fn from_str(s: &str) -> Result<Method> {
        match s {
            "quadric" => Ok(Method::Quadric),
            "cotan" => Ok(Method::Cotan),
            "scale" => Ok(Method::Scale),
            _ => bail!("--method must be quadric, cotan or scale, got '{s}'"),
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Method::Quadric => "quadric",
            Method::Cotan => "cotan",
            Method::Scale => "scale",
        })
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
                _ => bail!("--normalize must be none, bbox or length=L with L > 0, got '{s}'"),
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
        if let Some(k) = s.strip_prefix("rings").and_then(|k| k.parse::<u32>().ok()) {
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
        for m in [Method::Quadric, Method::Cotan, Method::Scale] {
            assert_eq!(m.to_string().parse::<Method>().unwrap(), m);
        }
        for n in [Normalize::None, Normalize::BBox, Normalize::Length(2.5)] {
            assert_eq!(n.to_string().parse::<Normalize>().unwrap(), n);
        }
        for n in [
            Neighborhood::Rings(2),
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
    fn bad_spellings_name_the_flag_and_value() {
        let e = "foo".parse::<Method>().unwrap_err().to_string();
        assert_eq!(e, "--method must be quadric, cotan or scale, got 'foo'");
        for bad in ["length=0", "length=-1", "length=inf", "length=", "box"] {
            let e = bad.parse::<Normalize>().unwrap_err().to_string();
            assert!(e.starts_with("--normalize") && e.contains(bad), "{e}");
        }
        for bad in ["rings", "ringsx", "radius0", "edges-1", "ring2"] {
            assert!(bad.parse::<Neighborhood>().is_err(), "{bad}");
        }
    }
}
