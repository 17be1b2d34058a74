//! Drop-size statistics over chosen steps and filters.
//!
//! Definitions (for droplets with equivalent diameters dᵢ after filtering):
//! - D10 = Σd/N, D32 (Sauter) = Σd³/Σd², D43 = Σd⁴/Σd³.
//! - Volume weights are dᵢ³ (the equivalent sphere's volume, also in 2D, where d is the
//!   area-equivalent diameter), so D43 and the Dv's use the same weights.
//! - Dv_q is the smallest diameter at which the cumulative volume fraction of droplets sorted by
//!   diameter reaches q (the lower inverse of the step CDF, no interpolation);
//!   span = (Dv90 − Dv10) / Dv50.
//! - Histograms: number and volume fractions per bin `[lo, hi)` of all filtered droplets;
//!   droplets outside the bins are counted as below/above and excluded from the fractions'
//!   bins but not from the totals.

use std::fmt;

use crate::math::Real;
use crate::records::DropletRecord;

/// Which droplets enter the statistics.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StatsFilter {
    /// Inclusive step range.
    pub steps: Option<(u64, u64)>,
    /// Keep d ≥ this (e.g. 14 µm, the camera limit of Braun et al.).
    pub min_diameter: Option<Real>,
    /// Keep d ≤ this.
    pub max_diameter: Option<Real>,
    /// Drop droplets touching a wall (attached liquid).
    pub detached_only: bool,
    /// Keep droplets whose centre lies in this box (min, max corners).
    pub region: Option<([Real; 3], [Real; 3])>,
}

impl StatsFilter {
    pub fn accepts(&self, r: &DropletRecord) -> bool {
        if let Some((a, b)) = self.steps {
            if r.step < a || r.step > b {
                return false;
            }
        }
        if self.min_diameter.is_some_and(|d| r.diameter < d) {
            return false;
        }
        if self.max_diameter.is_some_and(|d| r.diameter > d) {
            return false;
        }
        if self.detached_only && r.wall_contact {
            return false;
        }
        if let Some((lo, hi)) = self.region {
            if (0..3).any(|a| r.centre[a] < lo[a] || r.centre[a] > hi[a]) {
                return false;
            }
        }
        true
    }
}

/// Histogram bin edges (ascending).
#[derive(Clone, Debug, PartialEq)]
pub struct Bins {
    pub edges: Vec<Real>,
}

/// Invalid statistics parameters.
#[derive(Debug, thiserror::Error)]
pub enum StatsError {
    #[error("bins need lo < hi and at least one bin (lo {lo}, hi {hi}, n {n}); logarithmic bins need lo > 0")]
    BadBins { lo: Real, hi: Real, n: usize },
}

impl Bins {
    pub fn linear(lo: Real, hi: Real, n: usize) -> Result<Bins, StatsError> {
        if lo >= hi || n == 0 || !lo.is_finite() || !hi.is_finite() {
            return Err(StatsError::BadBins { lo, hi, n });
        }
        Ok(Bins {
            edges: (0..=n)
                .map(|k| lo + (hi - lo) * k as Real / n as Real)
                .collect(),
        })
    }

    pub fn logarithmic(lo: Real, hi: Real, n: usize) -> Result<Bins, StatsError> {
        if lo <= 0.0 || lo.is_nan() {
            return Err(StatsError::BadBins { lo, hi, n });
        }
        let lin = Bins::linear(lo.ln(), hi.ln(), n)?;
        Ok(Bins {
            edges: lin.edges.into_iter().map(Real::exp).collect(),
        })
    }

    /// Bin of `v`, or `Err(true)` above / `Err(false)` below the range.
    fn find(&self, v: Real) -> Result<usize, bool> {
        let e = &self.edges;
        if v < e[0] {
            return Err(false);
        }
        if v >= e[e.len() - 1] {
            return Err(true);
        }
        Ok(e.partition_point(|&x| x <= v) - 1)
    }
}

/// Number- and volume-weighted histogram.
#[derive(Clone, Debug, PartialEq)]
pub struct Histogram {
    pub edges: Vec<Real>,
    pub count: Vec<u64>,
    /// Fraction of the number of filtered droplets per bin.
    pub number_fraction: Vec<Real>,
    /// Fraction of the volume (Σd³) of filtered droplets per bin.
    pub volume_fraction: Vec<Real>,
    pub below: u64,
    pub above: u64,
}

/// Droplet count and D32 of one step (after the filter).
#[derive(Clone, Debug, PartialEq)]
pub struct StepCount {
    pub step: u64,
    pub time: Real,
    pub count: u64,
    pub d32: Real,
}

/// The statistics of a filtered set of droplets. Means are NaN for an empty set.
#[derive(Clone, Debug, PartialEq)]
pub struct Statistics {
    pub count: u64,
    pub d10: Real,
    pub d32: Real,
    pub d43: Real,
    pub dv10: Real,
    pub dv50: Real,
    pub dv90: Real,
    pub span: Real,
    /// Σ record volume.
    pub total_volume: Real,
    pub histogram: Histogram,
    /// Per step (every step present in the input, in order, even if no droplet passes).
    pub over_time: Vec<StepCount>,
    /// Filtered diameters, ascending, and cumulative volume fractions (for the plot).
    pub cumulative: Vec<(Real, Real)>,
}

/// Statistics of the records `filter` accepts.
pub fn statistics(records: &[DropletRecord], filter: &StatsFilter, bins: &Bins) -> Statistics {
    let kept: Vec<&DropletRecord> = records.iter().filter(|r| filter.accepts(r)).collect();
    let mut d: Vec<Real> = kept.iter().map(|r| r.diameter).collect();
    d.sort_by(Real::total_cmp);
    let moment = |p: i32| d.iter().map(|x| x.powi(p)).sum::<Real>();
    let n = d.len() as Real;
    let (s1, s2, s3, s4) = (moment(1), moment(2), moment(3), moment(4));
    let mut cumulative = Vec::with_capacity(d.len());
    let mut acc = 0.0;
    for &x in &d {
        acc += x * x * x;
        cumulative.push((x, acc / s3));
    }
    let dv = |q: Real| {
        cumulative
            .iter()
            .find(|(_, f)| *f >= q * (1.0 - 1e-12))
            .map_or(Real::NAN, |(x, _)| *x)
    };
    let (dv10, dv50, dv90) = (dv(0.1), dv(0.5), dv(0.9));

    let nb = bins.edges.len() - 1;
    let mut hist = Histogram {
        edges: bins.edges.clone(),
        count: vec![0; nb],
        number_fraction: vec![0.0; nb],
        volume_fraction: vec![0.0; nb],
        below: 0,
        above: 0,
    };
    for &x in &d {
        match bins.find(x) {
            Ok(b) => {
                hist.count[b] += 1;
                hist.volume_fraction[b] += x * x * x / s3;
            }
            Err(true) => hist.above += 1,
            Err(false) => hist.below += 1,
        }
    }
    for b in 0..nb {
        hist.number_fraction[b] = hist.count[b] as Real / n;
    }

    let mut over_time: Vec<StepCount> = Vec::new();
    let mut sums: Vec<(Real, Real)> = Vec::new();
    for r in records {
        if filter.steps.is_some_and(|(a, b)| r.step < a || r.step > b) {
            continue;
        }
        let k = match over_time.iter().position(|s| s.step == r.step) {
            Some(k) => k,
            None => {
                over_time.push(StepCount {
                    step: r.step,
                    time: r.time,
                    count: 0,
                    d32: Real::NAN,
                });
                sums.push((0.0, 0.0));
                over_time.len() - 1
            }
        };
        if filter.accepts(r) {
            over_time[k].count += 1;
            sums[k].0 += r.diameter.powi(3);
            sums[k].1 += r.diameter.powi(2);
        }
    }
    for (s, (a, b)) in over_time.iter_mut().zip(&sums) {
        if s.count > 0 {
            s.d32 = a / b;
        }
    }
    over_time.sort_by_key(|s| s.step);

    Statistics {
        count: d.len() as u64,
        d10: s1 / n,
        d32: s3 / s2,
        d43: s4 / s3,
        dv10,
        dv50,
        dv90,
        span: (dv90 - dv10) / dv50,
        total_volume: kept.iter().map(|r| r.volume).sum(),
        histogram: hist,
        over_time,
        cumulative,
    }
}

impl Statistics {
    /// `(quantity, value)` rows of the summary table.
    pub fn summary_rows(&self) -> Vec<(&'static str, Real)> {
        vec![
            ("count", self.count as Real),
            ("D10", self.d10),
            ("D32", self.d32),
            ("D43", self.d43),
            ("Dv10", self.dv10),
            ("Dv50", self.dv50),
            ("Dv90", self.dv90),
            ("span", self.span),
            ("total_volume", self.total_volume),
        ]
    }
}

impl fmt::Display for Statistics {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{:<14} {:>14}", "quantity", "value")?;
        for (name, value) in self.summary_rows() {
            if name == "count" {
                writeln!(f, "{name:<14} {:>14}", self.count)?;
            } else {
                writeln!(f, "{name:<14} {value:>14.6e}")?;
            }
        }
        writeln!(f)?;
        writeln!(
            f,
            "{:>13} {:>13} {:>8} {:>10} {:>10}",
            "d_lo", "d_hi", "count", "number", "volume"
        )?;
        let h = &self.histogram;
        for b in 0..h.count.len() {
            writeln!(
                f,
                "{:>13.5e} {:>13.5e} {:>8} {:>10.4} {:>10.4}",
                h.edges[b],
                h.edges[b + 1],
                h.count[b],
                h.number_fraction[b],
                h.volume_fraction[b]
            )?;
        }
        write!(f, "below range: {}, above range: {}", h.below, h.above)
    }
}
