//! Parsing of the CLI's small value languages (step ranges, periodic axes, regions, bins), kept
//! in the library so they are tested and the binary stays a thin shell.

use crate::math::{Periodic, Real, AXIS_NAMES};

/// A set of step indices: comma-separated items `N`, `A:B` (inclusive), `A:` or `:B`, and
/// `A:B:S` (stride S).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StepRange {
    items: Vec<(u64, u64, u64)>,
}

impl StepRange {
    /// Every step.
    pub fn all() -> StepRange {
        StepRange {
            items: vec![(0, u64::MAX, 1)],
        }
    }

    pub fn contains(&self, step: u64) -> bool {
        self.items
            .iter()
            .any(|&(a, b, s)| step >= a && step <= b && (step - a).is_multiple_of(s))
    }

    /// The steps of `available` in the range, in their order.
    pub fn select(&self, available: &[u64]) -> Vec<u64> {
        available
            .iter()
            .copied()
            .filter(|&s| self.contains(s))
            .collect()
    }

    /// Inclusive bounds, when the range is a single `A:B` item (the statistics filter).
    pub fn bounds(&self) -> Option<(u64, u64)> {
        match self.items.as_slice() {
            [(a, b, 1)] => Some((*a, *b)),
            _ => None,
        }
    }
}

impl std::str::FromStr for StepRange {
    type Err = String;

    fn from_str(s: &str) -> Result<StepRange, String> {
        let bad = || {
            format!("bad step range `{s}` (expected e.g. `5`, `10:20`, `10:`, `0:100:10`, `1,3,7`)")
        };
        let num = |t: &str, default: u64| -> Result<u64, String> {
            if t.is_empty() {
                Ok(default)
            } else {
                t.trim().parse::<u64>().map_err(|_| bad())
            }
        };
        let mut items = Vec::new();
        for part in s.split(',') {
            let fields: Vec<&str> = part.split(':').collect();
            let item = match fields.as_slice() {
                [n] => {
                    let n =
                        num(n, 0).and_then(|v| if n.is_empty() { Err(bad()) } else { Ok(v) })?;
                    (n, n, 1)
                }
                [a, b] => (num(a, 0)?, num(b, u64::MAX)?, 1),
                [a, b, st] => (num(a, 0)?, num(b, u64::MAX)?, num(st, 1)?),
                _ => return Err(bad()),
            };
            if item.0 > item.1 || item.2 == 0 {
                return Err(bad());
            }
            items.push(item);
        }
        Ok(StepRange { items })
    }
}

/// Parses `AXIS=LO:HI` (e.g. `z=0:0.004`) into `periodic`.
pub fn parse_periodic(specs: &[String]) -> Result<Periodic, String> {
    let mut p = Periodic::none();
    for spec in specs {
        let bad = || format!("bad periodic axis `{spec}` (expected e.g. `z=0:0.004`)");
        let (axis, range) = spec.split_once('=').ok_or_else(bad)?;
        let a = AXIS_NAMES
            .iter()
            .position(|n| *n == axis.trim())
            .ok_or_else(bad)?;
        let (lo, hi) = range.split_once(':').ok_or_else(bad)?;
        let lo: Real = lo.trim().parse().map_err(|_| bad())?;
        let hi: Real = hi.trim().parse().map_err(|_| bad())?;
        if !(lo.is_finite() && hi.is_finite() && hi > lo) {
            return Err(bad());
        }
        p.axes[a] = Some((lo, hi));
    }
    Ok(p)
}

/// Parses `X0,Y0,Z0:X1,Y1,Z1` into the corners of a box.
pub fn parse_region(s: &str) -> Result<([Real; 3], [Real; 3]), String> {
    let bad = || format!("bad region `{s}` (expected `x0,y0,z0:x1,y1,z1`)");
    let (a, b) = s.split_once(':').ok_or_else(bad)?;
    let corner = |t: &str| -> Result<[Real; 3], String> {
        let v: Vec<Real> = t
            .split(',')
            .map(|x| x.trim().parse::<Real>().map_err(|_| bad()))
            .collect::<Result<_, _>>()?;
        <[Real; 3]>::try_from(v).map_err(|_| bad())
    };
    Ok((corner(a)?, corner(b)?))
}

/// Parses `LO:HI:N` histogram bins.
pub fn parse_bins(s: &str) -> Result<(Real, Real, usize), String> {
    let bad = || format!("bad bins `{s}` (expected `lo:hi:n`, e.g. `0:200e-6:40`)");
    let f: Vec<&str> = s.split(':').collect();
    match f.as_slice() {
        [lo, hi, n] => Ok((
            lo.trim().parse().map_err(|_| bad())?,
            hi.trim().parse().map_err(|_| bad())?,
            n.trim().parse().map_err(|_| bad())?,
        )),
        _ => Err(bad()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_ranges() {
        let r: StepRange = "2,10:12,20:30:5,40:".parse().unwrap();
        let got = r.select(&(0..60).collect::<Vec<_>>());
        let mut want = vec![2, 10, 11, 12, 20, 25, 30];
        want.extend(40..60);
        assert_eq!(got, want);
        assert_eq!(":5".parse::<StepRange>().unwrap().bounds(), Some((0, 5)));
        for bad in ["", "a", "5:3", "1:2:0", "1:2:3:4"] {
            assert!(bad.parse::<StepRange>().is_err(), "{bad}");
        }
    }

    #[test]
    fn periodic_regions_bins() {
        let p = parse_periodic(&["z=0:0.004".into(), "x=-1:1".into()]).unwrap();
        assert_eq!(p.axes, [Some((-1.0, 1.0)), None, Some((0.0, 0.004))]);
        assert!(parse_periodic(&["w=0:1".into()]).is_err());
        assert!(parse_periodic(&["x=1:0".into()]).is_err());
        assert_eq!(
            parse_region("0,0,0:1,2,3").unwrap(),
            ([0.0; 3], [1.0, 2.0, 3.0])
        );
        assert!(parse_region("0,0:1,2").is_err());
        assert_eq!(parse_bins("0:2e-4:40").unwrap(), (0.0, 2e-4, 40));
    }
}
