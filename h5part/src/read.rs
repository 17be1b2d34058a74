//! Reading H5Part files attribute by attribute: whole columns, ranges, chunk streams, and
//! masked or indexed selections that never hold the whole column.
//!
//! Every read goes through [`StepReader::read`] or one slice read beneath the others, which ask
//! HDF5 for the element type the caller wants; HDF5 converts from the stored type (`f32` to
//! `f64` exactly). This is the one place a column's stored type meets the type a tool computes
//! in, so every tool reads `f64` from files of either [`Precision`].

use std::ops::Range;
use std::path::{Path, PathBuf};

use crate::error::{Error, Hdf5Context, Result};
use crate::precision::Precision;
use crate::types::{read_attr, read_attrs, AttrValue, DType, Element};
use crate::{step_group_name, STEP_PREFIX};

/// Elements read at a time by the streaming readers unless [`Reader::with_chunk_len`] says
/// otherwise: 2¹⁸ f64 = 2 MiB, small next to any step worth streaming.
pub const DEFAULT_READ_CHUNK: usize = 1 << 18;

/// Name, element type and length of one dataset of a step.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DatasetInfo {
    pub name: String,
    pub dtype: DType,
    pub len: usize,
}

/// An H5Part file open for reading.
pub struct Reader {
    file: hdf5::File,
    path: PathBuf,
    chunk_len: usize,
}

/// The step indices of `file`, in numeric order (`Step#9` before `Step#10`).
pub(crate) fn step_indices(path: &Path, file: &hdf5::File) -> Result<Vec<u64>> {
    let names = file.member_names().at(path, || "list groups".into())?;
    let mut steps = names
        .iter()
        .filter_map(|n| n.strip_prefix(STEP_PREFIX).map(|suffix| (n, suffix)))
        .map(|(name, suffix)| {
            suffix.parse::<u64>().map_err(|_| Error::BadStepName {
                path: path.to_path_buf(),
                group: name.clone(),
            })
        })
        .collect::<Result<Vec<_>>>()?;
    steps.sort_unstable();
    Ok(steps)
}

impl Reader {
    /// Open `path`; a missing file and a file that is not HDF5 are told apart.
    pub fn open(path: impl AsRef<Path>) -> Result<Reader> {
        let path = path.as_ref();
        std::fs::metadata(path).map_err(|e| Error::Open {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        let file =
            crate::open_file(path, crate::Access::Read).map_err(|e| crate::open_error(path, e))?;
        Ok(Reader {
            file,
            path: path.to_path_buf(),
            chunk_len: DEFAULT_READ_CHUNK,
        })
    }

    /// The same reader with another streaming chunk length (elements per read).
    pub fn with_chunk_len(mut self, chunk_len: usize) -> Reader {
        self.chunk_len = chunk_len.max(1);
        self
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The step indices, in numeric order.
    pub fn steps(&self) -> Result<Vec<u64>> {
        step_indices(&self.path, &self.file)
    }

    /// A file attribute; an error names the file and attribute when it is absent.
    pub fn attr(&self, name: &str) -> Result<AttrValue> {
        read_attr(&self.path, &self.file, "file", name)
    }

    /// A file attribute, or `None` when it is absent.
    pub fn attr_opt(&self, name: &str) -> Result<Option<AttrValue>> {
        optional(self.attr(name))
    }

    /// The units of the file's quantities ([`crate::schema::UNITS_ATTR`]); a file without the
    /// attribute is SI.
    pub fn unit_system(&self) -> Result<crate::schema::UnitSystem> {
        Ok(match self.attr_opt(crate::schema::UNITS_ATTR)? {
            Some(v) => crate::schema::UnitSystem::from_attribute(v.as_strs().unwrap_or_default()),
            None => crate::schema::UnitSystem::Si,
        })
    }

    /// Every file attribute, in name order.
    pub fn attrs(&self) -> Result<Vec<(String, AttrValue)>> {
        read_attrs(&self.path, &self.file, "file")
    }

    /// Step `index`.
    pub fn step(&self, index: u64) -> Result<StepReader> {
        let name = step_group_name(index);
        // A series links each step to its own file, which may be missing or unreadable.
        let group = self.file.group(&name).map_err(|e| {
            if self.file.link_exists(&name) {
                Error::Open {
                    path: self.path.clone(),
                    reason: format!("step `{name}`: {}", crate::error::hdf5_reason(&e)),
                }
            } else {
                Error::MissingStep {
                    path: self.path.clone(),
                    step: index,
                }
            }
        })?;
        Ok(StepReader {
            group,
            path: self.path.clone(),
            index,
            chunk_len: self.chunk_len,
        })
    }
}

fn optional(value: Result<AttrValue>) -> Result<Option<AttrValue>> {
    match value {
        Ok(v) => Ok(Some(v)),
        Err(Error::MissingAttribute { .. }) => Ok(None),
        Err(e) => Err(e),
    }
}

/// One step of an open file.
pub struct StepReader {
    group: hdf5::Group,
    path: PathBuf,
    index: u64,
    chunk_len: usize,
}

impl StepReader {
    /// The file this step is in.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The step index (the `N` of `Step#N`).
    pub fn index(&self) -> u64 {
        self.index
    }

    /// The same step with another streaming chunk length (elements per read).
    pub fn with_chunk_len(mut self, chunk_len: usize) -> StepReader {
        self.chunk_len = chunk_len.max(1);
        self
    }

    /// Elements per read of the streaming readers.
    pub fn chunk_len(&self) -> usize {
        self.chunk_len
    }

    fn location(&self) -> String {
        step_group_name(self.index)
    }

    /// Simulated time, the `TimeValue` attribute.
    pub fn time(&self) -> Result<f64> {
        let value = read_attr(&self.path, &self.group, &self.location(), "TimeValue")?;
        value.as_f64().ok_or_else(|| Error::BadAttribute {
            path: self.path.clone(),
            location: self.location(),
            name: "TimeValue".into(),
            problem: format!("is {value}, not a number"),
        })
    }

    /// The solver step, the `Step` attribute, when present.
    pub fn solver_step(&self) -> Result<Option<u64>> {
        Ok(self.attr_opt("Step")?.and_then(|v| v.as_u64()))
    }

    /// A step attribute, or `None` when it is absent.
    pub fn attr_opt(&self, name: &str) -> Result<Option<AttrValue>> {
        optional(read_attr(&self.path, &self.group, &self.location(), name))
    }

    /// Every step attribute, in name order.
    pub fn attrs(&self) -> Result<Vec<(String, AttrValue)>> {
        read_attrs(&self.path, &self.group, &self.location())
    }

    fn bad(&self, dataset: &str, problem: String) -> Error {
        Error::BadDataset {
            path: self.path.clone(),
            step: self.index,
            dataset: dataset.to_string(),
            problem,
        }
    }

    /// Open `name` and check it is a 1-D dataset of a known element type.
    fn dataset(&self, name: &str) -> Result<(hdf5::Dataset, DatasetInfo)> {
        let dataset = self
            .group
            .dataset(name)
            .map_err(|_| Error::MissingDataset {
                path: self.path.clone(),
                step: self.index,
                dataset: name.to_string(),
            })?;
        let descriptor = dataset
            .dtype()
            .and_then(|t| t.to_descriptor())
            .at(&self.path, || {
                format!("{}: type of `{name}`", self.location())
            })?;
        let dtype = DType::from_descriptor(&descriptor)
            .ok_or_else(|| self.bad(name, format!("unsupported element type {descriptor}")))?;
        let shape = dataset.shape();
        if shape.len() != 1 {
            return Err(self.bad(name, format!("has shape {shape:?}, not one dimension")));
        }
        let info = DatasetInfo {
            name: name.to_string(),
            dtype,
            len: shape[0],
        };
        Ok((dataset, info))
    }

    /// Every dataset of the step, in name order.
    pub fn datasets(&self) -> Result<Vec<DatasetInfo>> {
        let mut names = self
            .group
            .member_names()
            .at(&self.path, || format!("{}: list datasets", self.location()))?;
        names.sort();
        names
            .iter()
            .map(|n| self.dataset(n).map(|(_, info)| info))
            .collect()
    }

    /// The precision of the step's floating-point columns: `f32` when every one is `f32`,
    /// otherwise `f64`, so that a copy at this precision never narrows a column.
    pub fn precision(&self) -> Result<Precision> {
        let floats: Vec<Precision> = self
            .datasets()?
            .iter()
            .filter_map(|d| Precision::of(d.dtype))
            .collect();
        let all_f32 = !floats.is_empty() && floats.iter().all(|&p| p == Precision::F32);
        Ok(if all_f32 {
            Precision::F32
        } else {
            Precision::F64
        })
    }

    /// Whether the step has a member called `name`.
    pub fn has(&self, name: &str) -> bool {
        self.group.link_exists(name)
    }

    /// The particle count: the common length of all datasets (an error names two that differ).
    pub fn len(&self) -> Result<usize> {
        let datasets = self.datasets()?;
        let Some(first) = datasets.first() else {
            return Ok(0);
        };
        if let Some(other) = datasets.iter().find(|d| d.len != first.len) {
            return Err(Error::LengthMismatch {
                path: self.path.clone(),
                step: self.index,
                first: first.name.clone(),
                first_len: first.len,
                other: other.name.clone(),
                other_len: other.len,
            });
        }
        Ok(first.len)
    }

    /// Whether the step holds no particles.
    pub fn is_empty(&self) -> Result<bool> {
        self.len().map(|n| n == 0)
    }

    /// A whole dataset, converted to `T`.
    pub fn read<T: Element>(&self, name: &str) -> Result<Vec<T>> {
        let (dataset, _) = self.dataset(name)?;
        dataset
            .read_raw::<T>()
            .at(&self.path, || format!("{}: read `{name}`", self.location()))
    }

    /// Elements `range` of a dataset.
    pub fn read_range<T: Element>(&self, name: &str, range: Range<usize>) -> Result<Vec<T>> {
        let (dataset, info) = self.dataset(name)?;
        self.read_slice(&dataset, &info, range)
    }

    fn read_slice<T: Element>(
        &self,
        dataset: &hdf5::Dataset,
        info: &DatasetInfo,
        range: Range<usize>,
    ) -> Result<Vec<T>> {
        if range.start > range.end || range.end > info.len {
            return Err(Error::Usage {
                path: self.path.clone(),
                message: format!(
                    "{}: range {range:?} outside `{}` of {} elements",
                    self.location(),
                    info.name,
                    info.len
                ),
            });
        }
        if range.is_empty() {
            return Ok(Vec::new());
        }
        let array = dataset
            .read_slice_1d::<T, _>(range.clone())
            .at(&self.path, || {
                format!("{}: read `{}`[{range:?}]", self.location(), info.name)
            })?;
        Ok(array.into_raw_vec_and_offset().0)
    }

    /// Stream a dataset in consecutive pieces of at most `chunk_len` elements:
    /// `f(offset, piece)`. Memory is O(chunk_len).
    pub fn for_each_chunk<T: Element>(
        &self,
        name: &str,
        chunk_len: usize,
        mut f: impl FnMut(usize, &[T]) -> Result<()>,
    ) -> Result<()> {
        let (dataset, info) = self.dataset(name)?;
        let chunk_len = chunk_len.max(1);
        let mut start = 0;
        while start < info.len {
            let end = (start + chunk_len).min(info.len);
            let piece = self.read_slice::<T>(&dataset, &info, start..end)?;
            f(start, &piece)?;
            start = end;
        }
        Ok(())
    }

    /// The elements where `mask` is true (`mask.len()` must equal the dataset's length),
    /// streamed chunk by chunk: memory O(chunk + selection); chunks with no selected element
    /// are not read at all.
    pub fn read_masked<T: Element>(&self, name: &str, mask: &[bool]) -> Result<Vec<T>> {
        let (dataset, info) = self.dataset(name)?;
        if mask.len() != info.len {
            return Err(Error::Usage {
                path: self.path.clone(),
                message: format!(
                    "{}: mask of {} elements for `{name}` of {}",
                    self.location(),
                    mask.len(),
                    info.len
                ),
            });
        }
        let mut out = Vec::with_capacity(mask.iter().filter(|&&m| m).count());
        for (c, window) in mask.chunks(self.chunk_len).enumerate() {
            let Some(first) = window.iter().position(|&m| m) else {
                continue;
            };
            let last = window.iter().rposition(|&m| m).unwrap_or(first);
            let start = c * self.chunk_len;
            let piece = self.read_slice::<T>(&dataset, &info, start + first..start + last + 1)?;
            out.extend(
                piece
                    .iter()
                    .zip(&window[first..=last])
                    .filter_map(|(&v, &m)| m.then_some(v)),
            );
        }
        Ok(out)
    }

    /// The elements at `indices`, which must be sorted ascending (repeats allowed), streamed:
    /// each read covers at most one chunk length of the file.
    pub fn read_indices<T: Element>(&self, name: &str, indices: &[usize]) -> Result<Vec<T>> {
        let (dataset, info) = self.dataset(name)?;
        if let Some(w) = indices.windows(2).find(|w| w[0] > w[1]) {
            return Err(Error::Usage {
                path: self.path.clone(),
                message: format!(
                    "{}: indices for `{name}` are not sorted ({} before {})",
                    self.location(),
                    w[0],
                    w[1]
                ),
            });
        }
        if let Some(&last) = indices.last() {
            if last >= info.len {
                return Err(Error::Usage {
                    path: self.path.clone(),
                    message: format!(
                        "{}: index {last} outside `{name}` of {} elements",
                        self.location(),
                        info.len
                    ),
                });
            }
        }
        let mut out = Vec::with_capacity(indices.len());
        let mut rest = indices;
        while let Some(&start) = rest.first() {
            let limit = start + self.chunk_len;
            let take = rest.partition_point(|&i| i < limit);
            let end = rest[take - 1] + 1;
            let piece = self.read_slice::<T>(&dataset, &info, start..end)?;
            out.extend(rest[..take].iter().map(|&i| piece[i - start]));
            rest = &rest[take..];
        }
        Ok(out)
    }
}
