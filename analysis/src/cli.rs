//! Parsing of the CLI's small value languages (periodic axes, regions, bins), kept in the
//! library so they are tested and the binary stays a thin shell. Step selections are
//! [`sph_h5part::StepSelection`], the syntax of every command.

use crate::math::{Periodic, Real, AXIS_NAMES};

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
