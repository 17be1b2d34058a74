//! A summary of a file for people: steps, times, particle counts per phase, attributes,
//! datasets and bytes per particle. The `h5part inspect` command prints it.

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::read::{DatasetInfo, Reader, DEFAULT_READ_CHUNK};
use crate::types::AttrValue;

/// What [`inspect`] found in a file.
#[derive(Clone, Debug)]
pub struct Inspection {
    pub path: PathBuf,
    pub attrs: Vec<(String, AttrValue)>,
    pub steps: Vec<StepSummary>,
    /// The file's size on disk (a series: with its step files).
    pub file_bytes: u64,
}

impl Inspection {
    /// The file's size over its particles summed over its steps (metadata and attributes
    /// included), or `None` for a file without particles.
    pub fn file_bytes_per_particle(&self) -> Option<f64> {
        let records: usize = self.steps.iter().map(|s| s.particles).sum();
        (records > 0).then(|| self.file_bytes as f64 / records as f64)
    }
}

/// One step of an [`Inspection`].
#[derive(Clone, Debug)]
pub struct StepSummary {
    pub index: u64,
    pub time: f64,
    pub solver_step: Option<u64>,
    pub particles: usize,
    /// Particle count per `phase` value (empty when the step has no `phase` dataset).
    pub phase_counts: BTreeMap<u8, usize>,
    pub attrs: Vec<(String, AttrValue)>,
    pub datasets: Vec<DatasetInfo>,
}

impl StepSummary {
    /// The bytes one particle takes in the step's datasets: the sum of their element sizes.
    pub fn bytes_per_particle(&self) -> usize {
        self.datasets.iter().map(|d| d.dtype.size()).sum()
    }
}

/// Summarize `path`, streaming each step's `phase` column to count particles per phase.
pub fn inspect(path: &Path) -> Result<Inspection> {
    let reader = Reader::open(path)?;
    let mut steps = Vec::new();
    for index in reader.steps()? {
        let step = reader.step(index)?;
        let particles = step.len()?;
        let mut phase_counts = BTreeMap::new();
        if step.has(crate::schema::PHASE) {
            step.for_each_chunk::<u8>(crate::schema::PHASE, DEFAULT_READ_CHUNK, |_, phases| {
                for &p in phases {
                    *phase_counts.entry(p).or_insert(0) += 1;
                }
                Ok(())
            })?;
        }
        steps.push(StepSummary {
            index,
            time: step.time()?,
            solver_step: step.solver_step()?,
            particles,
            phase_counts,
            attrs: step.attrs()?,
            datasets: step.datasets()?,
        });
    }
    let file_bytes = stored_bytes(path)?;
    Ok(Inspection {
        path: path.to_path_buf(),
        attrs: reader.attrs()?,
        steps,
        file_bytes,
    })
}

impl fmt::Display for Inspection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let phase_names: Vec<String> = self
            .attrs
            .iter()
            .find(|(n, _)| n == crate::schema::PHASE_NAMES_ATTR)
            .and_then(|(_, v)| v.as_strs().map(<[String]>::to_vec))
            .unwrap_or_default();
        writeln!(f, "file {}", self.path.display())?;
        writeln!(f, "attributes:")?;
        for (name, value) in &self.attrs {
            let text = value.to_string();
            // Case files are stored whole; show their size, not their text.
            if text.len() > 120 {
                writeln!(f, "  {name} = <{} characters>", text.len())?;
            } else {
                writeln!(f, "  {name} = {text}")?;
            }
        }
        writeln!(f, "steps: {}", self.steps.len())?;
        for step in &self.steps {
            write!(
                f,
                "Step#{} TimeValue={} particles={} bytes_per_particle={}",
                step.index,
                step.time,
                step.particles,
                step.bytes_per_particle()
            )?;
            if let Some(s) = step.solver_step {
                write!(f, " solver_step={s}")?;
            }
            for (&phase, &count) in &step.phase_counts {
                match phase_names.get(usize::from(phase)) {
                    Some(name) => write!(f, " phase{phase}({name})={count}")?,
                    None => write!(f, " phase{phase}={count}")?,
                }
            }
            writeln!(f)?;
            for (name, value) in &step.attrs {
                if name != "TimeValue" && name != "Step" {
                    writeln!(f, "    attribute {name} = {value}")?;
                }
            }
            for d in &step.datasets {
                writeln!(f, "    dataset {} {} [{}]", d.name, d.dtype, d.len)?;
            }
        }
        let records: usize = self.steps.iter().map(|s| s.particles).sum();
        write!(
            f,
            "on disk: {} bytes ({}) for {records} particles over all steps",
            self.file_bytes,
            sph_cli::human_bytes(self.file_bytes)
        )?;
        match self.file_bytes_per_particle() {
            Some(b) => writeln!(f, ", bytes_per_particle={b:.1}"),
            None => writeln!(f),
        }
    }
}

/// The bytes `path` takes on disk: the file, and for a series its step files too.
fn stored_bytes(path: &Path) -> Result<u64> {
    let size = |p: &Path| {
        std::fs::metadata(p)
            .map(|m| m.len())
            .map_err(|source| Error::Io {
                path: p.to_path_buf(),
                context: "read the file size".into(),
                source,
            })
    };
    let mut bytes = size(path)?;
    if let Ok(entries) = std::fs::read_dir(crate::steps_dir(path)) {
        for entry in entries.flatten() {
            bytes += size(&entry.path())?;
        }
    }
    Ok(bytes)
}
