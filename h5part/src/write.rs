//! Writing H5Part files: whole files renamed into place when complete, and series that grow
//! one complete step at a time.
//!
//! A whole file ([`Writer::create`]) is written under a temporary name beside its final one and
//! renamed into place by [`Writer::finish`]; until then nothing appears under the final name.
//!
//! A series ([`Writer::open_series`], a run's output) must stay valid, for every client, after
//! a crash or a full disk at any point of its writing: h5py, ParaView and `h5part inspect` open
//! it with every step completed before the failure, and a restart continues from the newest.
//! HDF5 cannot give that inside one growing file. It writes its cached metadata in place, in
//! address order, the superblock last; linking a step into the root group changes the group's
//! local heap, its symbol-table nodes and B-tree and the superblock's end-of-file address, and
//! when the heap or a node is full it moves or splits them into new space that the old
//! metadata points at before the new is written. A kill between two of those writes leaves a
//! root group that cannot be listed (`free block size is zero?`, `addr overflow`): measured on
//! a writer committing tiny steps as fast as it can, 4 of 200 random kills; compact link
//! storage in the object header only moves the hazard into new header chunks (1 in 300).
//!
//! So a series is a small index file and one whole file per step:
//!
//! ```text
//! run.h5part                 Step#0 … Step#N: external links, the file attributes
//! run.h5part.steps/step-0.h5part   Step#0 (a whole H5Part file of one step)
//! run.h5part.steps/step-1.h5part   …
//! ```
//!
//! A commit writes the step's file whole under a temporary name and renames it into place,
//! then writes a new index naming every step under a temporary name and renames it over the
//! old one. Renames are atomic, so at any moment the index on disk names only step files that
//! are on disk whole, and a kill leaves at most an unused step file or temporary, which the
//! next [`Writer::open_series`] of the series removes. HDF5 follows the external links for
//! every reader (h5py, ParaView's H5Part reader, this crate's [`crate::Reader`]), resolving
//! them against the index file's directory. Each step file is an H5Part file of its own.
//! Rewriting the index costs one link per step at each commit, tens of kilobytes for a run of
//! a thousand output steps.
//!
//! A full disk must not corrupt a file either. HDF5 writes new objects at the end of the file
//! and trims it back at each flush; a flush that runs out of space half-way leaves metadata
//! pointing at objects that were never written. So the space HDF5 will use is reserved before
//! it is allocated ([`FileWriter::reserve`], `posix_fallocate` beyond the file's end): before a
//! step's group, each dataset and each flush. A reservation that fails is the step's error, and
//! nothing beyond the reserved space was ever allocated. The index of a series is small and
//! written under a temporary name, so a failure there leaves the old index in place.
//!
//! Within a file a step is built as an anonymous group (`H5Gcreate_anon`), reachable from no
//! link while it is written, and linked as `Step#N` (`H5Olink`) only when complete: a failed
//! step leaves no link behind in a file that is then finished.

use std::cell::Cell;
use std::path::{Path, PathBuf};
use std::rc::Rc;

use crate::error::{Error, Hdf5Context, Result};
use crate::precision::Precision;
use crate::schema::Real;
use crate::step_group_name;
use crate::types::{write_attr, AttrValue, Element};

/// How datasets are laid out on disk.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WriterOptions {
    /// Elements per HDF5 chunk at most (also the unit of streamed reads that follow the
    /// layout); each dataset's chunks are evened out over its length.
    pub chunk_len: usize,
    /// gzip level 1–9, or `None` for uncompressed data (fastest; the paper's choice at scale).
    pub deflate: Option<u8>,
    /// The stored type of the floating-point columns written with [`StepWriter::write_real`]
    /// and [`StepWriter::create_real_dataset`].
    pub precision: Precision,
}

impl Default for WriterOptions {
    fn default() -> Self {
        WriterOptions {
            chunk_len: 1 << 16,
            deflate: None,
            precision: Precision::default(),
        }
    }
}

/// Room for the metadata of a step (group, attributes, dataset headers, chunk indexes, the
/// root group's growth) beyond its data, reserved ahead of it.
const METADATA_MARGIN: u64 = 64 << 10;

/// An H5Part file being written: a whole file ([`Writer::create`]) or a series
/// ([`Writer::open_series`]); see the module documentation.
pub struct Writer {
    layout: Layout,
}

enum Layout {
    Whole(FileWriter),
    Series(Box<Series>),
}

/// A series: its index and the file of the step being written.
struct Series {
    index: SeriesIndex,
    options: WriterOptions,
    current: Option<FileWriter>,
}

/// The index file of a series as it will be written: its attributes and the steps it links.
struct SeriesIndex {
    path: PathBuf,
    /// The step files' directory beside the index, as the links name it.
    dir_name: String,
    /// The steps in index order, each with the file in the step directory that holds it.
    steps: Vec<(u64, String)>,
    attrs: Vec<(String, AttrValue)>,
    /// Whether the index on disk (if any) differs from this one.
    unpublished: bool,
}

/// One HDF5 file being written under a temporary name and renamed to `path` when closed.
struct FileWriter {
    file: Option<hdf5::File>,
    /// The same file, opened for [`FileWriter::reserve`] (the descriptor follows a rename).
    space: std::fs::File,
    path: PathBuf,
    /// Where the file lives until it may appear under `path`.
    temp: Option<PathBuf>,
    options: WriterOptions,
}

/// A second descriptor of the file at `at` (reported as `path`), for reservations.
fn open_for_space(at: &Path, path: &Path) -> Result<std::fs::File> {
    std::fs::OpenOptions::new()
        .write(true)
        .open(at)
        .map_err(|source| Error::Io {
            path: path.to_path_buf(),
            context: "open for writing".into(),
            source,
        })
}

/// The temporary name beside `path` a file is written under: hidden, and marked `.tmp-` so
/// that [`remove_strays`] knows it.
fn temp_name(path: &Path) -> PathBuf {
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let mut name = temp_prefix(path);
    name.push(format!("{}-{n}", std::process::id()));
    path.with_file_name(name)
}

/// What every [`temp_name`] of `path` begins with.
fn temp_prefix(path: &Path) -> std::ffi::OsString {
    let mut name = std::ffi::OsString::from(".");
    name.push(path.file_name().unwrap_or_default());
    name.push(TEMP_MARK);
    name
}

/// Move the finished file `temp` to `path`.
fn rename_into_place(temp: &Path, path: &Path) -> Result<()> {
    std::fs::rename(temp, path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        context: format!("rename {} into place", temp.display()),
        source,
    })
}

const TEMP_MARK: &str = ".tmp-";

/// The directory of the step files of the series `path` (`run.h5part.steps` beside
/// `run.h5part`).
pub fn steps_dir(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".steps");
    path.with_file_name(name)
}

/// The file of step `index` in a series' step directory.
fn step_file_name(index: u64) -> String {
    format!("step-{index}.h5part")
}

/// Remove a series (its index and its step files) or a whole file at `path`; what does not
/// exist is not an error.
pub fn remove_series(path: &Path) -> std::io::Result<()> {
    let gone = |r: std::io::Result<()>| match r {
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        r => r,
    };
    gone(std::fs::remove_file(path))?;
    gone(std::fs::remove_dir_all(steps_dir(path)))
}

/// What a kill can leave of a series besides its index: temporaries of the index and of step
/// files, and step files the index does not name (renamed into place, the index not yet).
/// Best effort: a stray left behind is unused space, never a wrong step.
fn remove_strays(index: &SeriesIndex) {
    let temp_of_index = temp_prefix(&index.path).to_string_lossy().into_owned();
    let parent = match index.path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    if let Ok(entries) = std::fs::read_dir(&parent) {
        for entry in entries.flatten() {
            if entry
                .file_name()
                .to_string_lossy()
                .starts_with(&temp_of_index)
            {
                let _ = std::fs::remove_file(entry.path());
            }
        }
    }
    let named: std::collections::BTreeSet<&String> = index.steps.iter().map(|s| &s.1).collect();
    if let Ok(entries) = std::fs::read_dir(steps_dir(&index.path)) {
        for entry in entries.flatten() {
            let name = entry.file_name().to_string_lossy().into_owned();
            let ours = name.contains(TEMP_MARK)
                || (name.starts_with("step-") && name.ends_with(".h5part"));
            if ours && !named.contains(&name) {
                let _ = std::fs::remove_file(entry.path());
            }
        }
    }
}

impl Writer {
    /// A new file, written under a temporary name beside `path` and renamed to `path` by
    /// [`Writer::finish`]. Dropped without `finish`, the temporary file is removed and nothing
    /// appears under `path`.
    pub fn create(path: impl AsRef<Path>, options: WriterOptions) -> Result<Writer> {
        Ok(Writer {
            layout: Layout::Whole(FileWriter::create(path.as_ref(), options)?),
        })
    }

    /// A series that grows during a run (see the module documentation): created if absent,
    /// otherwise opened for appending, after removing what a crash may have left beside it.
    /// The index appears under `path` with the first committed step (or at
    /// [`Writer::finish`]). A whole file at `path` (its steps inside it) becomes the step file
    /// of those steps, and an index takes its place.
    pub fn open_series(path: impl AsRef<Path>, options: WriterOptions) -> Result<Writer> {
        let path = path.as_ref();
        let dir_name = steps_dir(path)
            .file_name()
            .and_then(|n| n.to_str())
            .map(str::to_owned)
            .ok_or_else(|| Error::Usage {
                path: path.to_path_buf(),
                message: "a series needs a file name in UTF-8 (its step files are linked by name)"
                    .into(),
            })?;
        let mut index = SeriesIndex {
            path: path.to_path_buf(),
            dir_name,
            steps: Vec::new(),
            attrs: Vec::new(),
            unpublished: true,
        };
        if path.exists() {
            index.read(path)?;
        }
        remove_strays(&index);
        Ok(Writer {
            layout: Layout::Series(Box::new(Series {
                index,
                options,
                current: None,
            })),
        })
    }

    /// The path the file (a series' index) has or will have when complete.
    pub fn path(&self) -> &Path {
        match &self.layout {
            Layout::Whole(file) => &file.path,
            Layout::Series(series) => &series.index.path,
        }
    }

    /// Set a file attribute (replacing one of the same name).
    pub fn set_attr(&mut self, name: &str, value: impl Into<AttrValue>) -> Result<()> {
        let value = value.into();
        match &mut self.layout {
            Layout::Whole(file) => write_attr(&file.path, file.file(), name, &value),
            Layout::Series(series) => {
                let attrs = &mut series.index.attrs;
                match attrs.iter_mut().find(|(n, _)| n == name) {
                    Some(slot) => slot.1 = value,
                    None => attrs.push((name.to_owned(), value)),
                }
                series.index.unpublished = true;
                Ok(())
            }
        }
    }

    /// The step indices already in the file, in numeric order.
    pub fn steps(&self) -> Result<Vec<u64>> {
        match &self.layout {
            Layout::Whole(file) => crate::read::step_indices(&file.path, file.file()),
            Layout::Series(series) => Ok(series.index.steps.iter().map(|s| s.0).collect()),
        }
    }

    /// Remove every step with index > `last_kept` (a run restarted from an earlier step).
    pub fn remove_steps_after(&mut self, last_kept: u64) -> Result<()> {
        match &mut self.layout {
            Layout::Whole(file) => {
                let steps = crate::read::step_indices(&file.path, file.file())?;
                for index in steps.into_iter().filter(|&i| i > last_kept) {
                    let name = step_group_name(index);
                    file.file()
                        .unlink(&name)
                        .at(&file.path, || format!("remove step `{name}`"))?;
                }
                file.file().flush().at(&file.path, || "flush".into())
            }
            Layout::Series(series) => {
                let index = &mut series.index;
                if index.steps.iter().all(|s| s.0 <= last_kept) {
                    return Ok(());
                }
                let (kept, removed): (Vec<_>, Vec<_>) =
                    index.steps.drain(..).partition(|s| s.0 <= last_kept);
                index.steps = kept;
                index.publish()?;
                // Unnamed by the index now; a kill before they are gone leaves strays.
                let dir = steps_dir(&index.path);
                for (_, file) in removed {
                    if index.steps.iter().all(|s| s.1 != file) {
                        let _ = std::fs::remove_file(dir.join(file));
                    }
                }
                Ok(())
            }
        }
    }

    /// Begin step group `Step#<index>` with the attributes `TimeValue` = `time` (simulated
    /// seconds, the name ParaView's reader uses) and `Step` = `solver_step`.
    pub fn begin_step(
        &mut self,
        index: u64,
        time: f64,
        solver_step: u64,
    ) -> Result<StepWriter<'_>> {
        match &mut self.layout {
            Layout::Whole(file) => file.begin_step(index, time, solver_step, None),
            Layout::Series(series) => {
                if series.index.steps.iter().any(|s| s.0 == index) {
                    return Err(Error::Usage {
                        path: series.index.path.clone(),
                        message: format!("step `{}` already exists", step_group_name(index)),
                    });
                }
                let dir = steps_dir(&series.index.path);
                std::fs::create_dir_all(&dir).map_err(|source| Error::Io {
                    path: dir.clone(),
                    context: "create the directory of the step files".into(),
                    source,
                })?;
                let Series {
                    index: series_index,
                    options,
                    current,
                } = &mut **series;
                // A step begun before and never committed is dropped with its temporary.
                *current = None;
                let file = current.insert(FileWriter::create(
                    &dir.join(step_file_name(index)),
                    *options,
                )?);
                file.begin_step(index, time, solver_step, Some(series_index))
            }
        }
    }

    /// Flush, close and move the file into place (a series: write its index if it changed).
    pub fn finish(mut self) -> Result<()> {
        match &mut self.layout {
            Layout::Whole(file) => file.close(),
            Layout::Series(series) => {
                series.current = None;
                if series.index.unpublished {
                    series.index.publish()?;
                }
                Ok(())
            }
        }
    }
}

impl SeriesIndex {
    /// Take the steps and attributes of the file at `path`: a series' index, or a whole file
    /// (`sph-solve decompose`'s pieces, a merged file), which becomes the one step file of all
    /// its steps and is replaced by an index. The whole file is hard-linked into the step
    /// directory before the index is renamed over it, so a kill in between leaves it whole
    /// under its own name.
    fn read(&mut self, path: &Path) -> Result<()> {
        let file =
            crate::open_file(path, crate::Access::Read).map_err(|e| crate::open_error(path, e))?;
        let mut external = std::collections::BTreeSet::new();
        file.iter_visit_default(|name, info| {
            if info.link_type == hdf5::LinkType::External {
                external.insert(name.to_owned());
            }
            Ok(())
        })
        .at(path, || "list groups".into())?;
        let mut inside = Vec::new();
        let mut linked = Vec::new();
        for index in crate::read::step_indices(path, &file)? {
            let group = step_group_name(index);
            if !external.contains(&group) {
                inside.push(index);
                continue;
            }
            let target =
                external_file(&file, &group).at(path, || format!("read the link `{group}`"))?;
            let name = target
                .strip_prefix(&format!("{}/", self.dir_name))
                .filter(|n| !n.contains('/'))
                .ok_or_else(|| Error::Usage {
                    path: path.to_path_buf(),
                    message: format!(
                        "`{group}` links to {target}, not to a file in {}/",
                        self.dir_name
                    ),
                })?;
            linked.push((index, name.to_owned()));
        }
        self.attrs = crate::types::read_attrs(path, &file, "file")?;
        drop(file);
        if inside.is_empty() {
            self.steps = linked;
            self.unpublished = false;
            return Ok(());
        }
        if !linked.is_empty() {
            return Err(Error::Usage {
                path: path.to_path_buf(),
                message: "holds steps of its own and links to step files: not a series".into(),
            });
        }
        let dir = steps_dir(path);
        let name = step_file_name(inside[0]);
        let whole = dir.join(&name);
        let io = |context: &str, source| Error::Io {
            path: whole.clone(),
            context: context.to_owned(),
            source,
        };
        std::fs::create_dir_all(&dir)
            .map_err(|e| io("create the directory of the step files", e))?;
        match std::fs::remove_file(&whole) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(io("remove a stray step file", e));
            }
            _ => {}
        }
        std::fs::hard_link(path, &whole)
            .map_err(|e| io(&format!("link {} here", path.display()), e))?;
        self.steps = inside.into_iter().map(|i| (i, name.clone())).collect();
        self.publish()
    }

    /// Write the index under a temporary name and rename it over the old one: the index on
    /// disk is always a whole one.
    fn publish(&mut self) -> Result<()> {
        let temp = temp_name(&self.path);
        let result = self
            .write_to(&temp)
            .and_then(|()| rename_into_place(&temp, &self.path));
        if result.is_err() {
            let _ = std::fs::remove_file(&temp);
        }
        result?;
        self.unpublished = false;
        Ok(())
    }

    fn write_to(&self, temp: &Path) -> Result<()> {
        let file = crate::open_file(temp, crate::Access::Create)
            .at(&self.path, || "create the index".into())?;
        for (name, value) in &self.attrs {
            write_attr(&self.path, &file, name, value)?;
        }
        for (i, step_file) in &self.steps {
            let group = step_group_name(*i);
            let target = format!("{}/{step_file}", self.dir_name);
            file.link_external(&target, &group, &group)
                .at(&self.path, || format!("link `{group}` to {target}"))?;
        }
        file.close().at(&self.path, || "close the index".into())
    }
}

impl FileWriter {
    fn create(path: &Path, options: WriterOptions) -> Result<FileWriter> {
        let temp = temp_name(path);
        let opened = crate::open_file(&temp, crate::Access::Create)
            .at(path, || "create file".into())
            .and_then(|file| Ok((file, open_for_space(&temp, path)?)));
        match opened {
            Ok((file, space)) => Ok(FileWriter {
                file: Some(file),
                space,
                path: path.to_path_buf(),
                temp: Some(temp),
                options,
            }),
            Err(e) => {
                // HDF5 may have created the file before failing (a full disk).
                let _ = std::fs::remove_file(&temp);
                Err(e)
            }
        }
    }

    fn file(&self) -> &hdf5::File {
        self.file.as_ref().expect("file is open until closed")
    }

    /// Make sure the file has `bytes` (plus [`METADATA_MARGIN`]) of disk space beyond what HDF5
    /// has allocated, before HDF5 allocates them (see the module documentation). HDF5 trims
    /// the file back to what it uses at each flush.
    fn reserve(&self, bytes: u64, what: impl FnOnce() -> String) -> Result<()> {
        let end = self.file().size().saturating_add(bytes + METADATA_MARGIN);
        let len = libc::off_t::try_from(end).unwrap_or(libc::off_t::MAX);
        // SAFETY: a plain system call on a descriptor this writer owns.
        let rc =
            unsafe { libc::posix_fallocate(std::os::fd::AsRawFd::as_raw_fd(&self.space), 0, len) };
        if rc != 0 {
            return Err(Error::Io {
                path: self.path.clone(),
                context: format!(
                    "{}: cannot grow the file to {}",
                    what(),
                    sph_cli::human_bytes(end)
                ),
                source: std::io::Error::from_raw_os_error(rc),
            });
        }
        Ok(())
    }

    fn begin_step<'w>(
        &'w mut self,
        index: u64,
        time: f64,
        solver_step: u64,
        series: Option<&'w mut SeriesIndex>,
    ) -> Result<StepWriter<'w>> {
        let final_name = step_group_name(index);
        if self.file().link_exists(&final_name) {
            return Err(Error::Usage {
                path: self.path.clone(),
                message: format!("step `{final_name}` already exists"),
            });
        }
        self.reserve(0, || final_name.clone())?;
        let group = self
            .file()
            .create_group_builder()
            .create(None)
            .at(&self.path, || format!("create `{final_name}`"))?;
        write_attr(&self.path, &group, "TimeValue", &AttrValue::F64(time))?;
        write_attr(&self.path, &group, "Step", &AttrValue::U64(solver_step))?;
        Ok(StepWriter {
            writer: self,
            series,
            group,
            index,
            final_name,
            lengths: Vec::new(),
            open_datasets: Rc::new(Cell::new(0)),
        })
    }

    /// Flush, close and move the file to its final name (once; later calls do nothing).
    fn close(&mut self) -> Result<()> {
        let Some(file) = self.file.take() else {
            return Ok(());
        };
        file.flush().at(&self.path, || "flush".into())?;
        file.close().at(&self.path, || "close".into())?;
        match self.temp.take() {
            Some(temp) => rename_into_place(&temp, &self.path),
            None => Ok(()),
        }
    }
}

impl Drop for FileWriter {
    fn drop(&mut self) {
        // An unfinished file must not appear under its final name, and its temporary must not
        // linger.
        if let Some(temp) = self.temp.take() {
            drop(self.file.take());
            let _ = std::fs::remove_file(temp);
        }
    }
}

/// One step being written; becomes visible as `Step#N` on [`StepWriter::commit`]. Dropped
/// without a commit, its unlinked group is freed when its last handle closes (in a series,
/// its step file is removed when the next step begins or the writer is dropped).
pub struct StepWriter<'w> {
    writer: &'w mut FileWriter,
    /// The series the step's file belongs to, if any.
    series: Option<&'w mut SeriesIndex>,
    /// Anonymous until the commit links it.
    group: hdf5::Group,
    index: u64,
    final_name: String,
    lengths: Vec<(String, usize)>,
    open_datasets: Rc<Cell<usize>>,
}

impl StepWriter<'_> {
    /// The step index this writer fills.
    pub fn index(&self) -> u64 {
        self.index
    }

    /// Set a step attribute (replacing one of the same name).
    pub fn set_attr(&mut self, name: &str, value: impl Into<AttrValue>) -> Result<()> {
        write_attr(&self.writer.path, &self.group, name, &value.into())
    }

    fn new_dataset<T: Element>(&mut self, name: &str, len: usize) -> Result<hdf5::Dataset> {
        if self.lengths.iter().any(|(n, _)| n == name) {
            return Err(Error::Usage {
                path: self.writer.path.clone(),
                message: format!("{}: dataset `{name}` written twice", self.final_name),
            });
        }
        let options = self.writer.options;
        let chunk = even_chunk_len(len, options.chunk_len);
        // HDF5 allocates whole chunks.
        let stored = len.div_ceil(chunk) * chunk;
        let bytes = (stored as u64).saturating_mul(std::mem::size_of::<T>() as u64);
        self.writer
            .reserve(bytes, || format!("{}: `{name}`", self.final_name))?;
        let mut builder = self.group.new_dataset::<T>().shape(len);
        if len > 0 {
            builder = builder.chunk(chunk);
            if let Some(level) = options.deflate {
                builder = builder.deflate(level);
            }
        }
        let dataset = builder.create(name).at(&self.writer.path, || {
            format!("{}: create `{name}`", self.final_name)
        })?;
        self.lengths.push((name.to_string(), len));
        Ok(dataset)
    }

    /// Write a whole 1-D dataset.
    pub fn write<T: Element>(&mut self, name: &str, data: &[T]) -> Result<()> {
        let dataset = self.new_dataset::<T>(name, data.len())?;
        if !data.is_empty() {
            dataset.write_raw(data).at(&self.writer.path, || {
                format!("{}: write `{name}`", self.final_name)
            })?;
        }
        Ok(())
    }

    /// Write a whole floating-point column at the writer's [`Precision`] (an `f32` column is
    /// rounded one HDF5 chunk at a time, so it needs no second copy of the column).
    pub fn write_real(&mut self, name: &str, data: &[Real]) -> Result<()> {
        if self.writer.options.precision == Precision::F64 {
            return self.write(name, data);
        }
        let piece = self.writer.options.chunk_len.max(1);
        let mut column = self.create_real_dataset(name, data.len())?;
        for part in data.chunks(piece) {
            column.append(part)?;
        }
        column.finish()
    }

    /// A floating-point column of `len` elements at the writer's [`Precision`], filled from
    /// `f64` values by consecutive [`RealDatasetWriter::append`] calls.
    pub fn create_real_dataset(&mut self, name: &str, len: usize) -> Result<RealDatasetWriter> {
        Ok(RealDatasetWriter(match self.writer.options.precision {
            Precision::F64 => RealColumn::F64(self.create_dataset(name, len)?),
            Precision::F32 => RealColumn::F32(self.create_dataset(name, len)?, Vec::new()),
        }))
    }

    /// A 1-D dataset of `len` elements filled by consecutive [`DatasetWriter::append`] calls,
    /// so a column never has to be in memory whole.
    pub fn create_dataset<T: Element>(
        &mut self,
        name: &str,
        len: usize,
    ) -> Result<DatasetWriter<T>> {
        let dataset = self.new_dataset::<T>(name, len)?;
        self.open_datasets.set(self.open_datasets.get() + 1);
        Ok(DatasetWriter {
            dataset,
            path: self.writer.path.clone(),
            label: format!("{}: `{name}`", self.final_name),
            written: 0,
            len,
            open_datasets: Rc::clone(&self.open_datasets),
            _element: std::marker::PhantomData,
        })
    }

    /// Finish the step: all datasets must have equal length and be completely written. The
    /// group is then flushed and linked as `Step#N`; a whole file is flushed again, a series'
    /// step file is closed and moved into place and the series' index rewritten to name it.
    pub fn commit(self) -> Result<()> {
        let path = self.writer.path.clone();
        if self.open_datasets.get() > 0 {
            return Err(Error::Usage {
                path,
                message: format!("{}: a streamed dataset was not finished", self.final_name),
            });
        }
        if let Some((first, first_len)) = self.lengths.first() {
            if let Some((other, other_len)) = self.lengths.iter().find(|(_, l)| l != first_len) {
                return Err(Error::LengthMismatch {
                    path,
                    step: self.index,
                    first: first.clone(),
                    first_len: *first_len,
                    other: other.clone(),
                    other_len: *other_len,
                });
            }
        }
        // The step reaches the disk whole before any link names it.
        self.writer.reserve(0, || self.final_name.clone())?;
        self.writer
            .file()
            .flush()
            .at(&path, || format!("{}: flush", self.final_name))?;
        link(&self.group, self.writer.file(), &self.final_name)
            .at(&path, || format!("link `{}`", self.final_name))?;
        let StepWriter {
            writer,
            series,
            group,
            index,
            ..
        } = self;
        drop(group);
        match series {
            None => writer.file().flush().at(&path, || "flush".into()),
            Some(series) => {
                // The step's file on disk whole, then the index that names it.
                writer.close()?;
                let at = series.steps.partition_point(|s| s.0 < index);
                series.steps.insert(at, (index, step_file_name(index)));
                series.publish()
            }
        }
    }
}

/// The chunk length of a dataset of `len` elements: at most `max`, and the same number of
/// chunks as at `max` but evened out over the dataset. HDF5 stores every chunk whole, so at
/// `max` the last chunk of a dataset just longer than a multiple of it would be nearly all
/// padding (73 500 particles in chunks of 65 536 take the space of 131 072).
fn even_chunk_len(len: usize, max: usize) -> usize {
    let chunks = len.div_ceil(max.max(1)).max(1);
    len.div_ceil(chunks).max(1)
}

/// Link the anonymous `object` into `group` as `name` (`H5Olink`, which the `hdf5` crate does
/// not wrap).
fn link(object: &hdf5::Group, group: &hdf5::Group, name: &str) -> hdf5::Result<()> {
    let name = std::ffi::CString::new(name).map_err(|e| hdf5::Error::from(e.to_string()))?;
    hdf5::sync::sync(|| {
        // SAFETY: both identifiers are open objects of this process, `name` outlives the call
        // and the default property lists are valid.
        let rc = unsafe {
            hdf5_sys::h5o::H5Olink(
                object.id(),
                group.id(),
                name.as_ptr(),
                hdf5_sys::h5p::H5P_DEFAULT,
                hdf5_sys::h5p::H5P_DEFAULT,
            )
        };
        hdf5::h5check(rc).map(|_| ())
    })
}

/// The file the external link `name` of `group` points at.
fn external_file(group: &hdf5::Group, name: &str) -> hdf5::Result<String> {
    use hdf5_sys::h5l::{H5Lget_val, H5Lunpack_elink_val};
    let name = std::ffi::CString::new(name).map_err(|e| hdf5::Error::from(e.to_string()))?;
    let mut value = vec![0u8; 4096];
    hdf5::sync::sync(|| {
        // SAFETY: `value` has the length passed, `name` outlives the calls, and the unpacked
        // pointers point into `value`, which outlives their use.
        unsafe {
            hdf5::h5check(H5Lget_val(
                group.id(),
                name.as_ptr(),
                value.as_mut_ptr().cast(),
                value.len(),
                hdf5_sys::h5p::H5P_DEFAULT,
            ))?;
            let mut flags = 0;
            let mut file = std::ptr::null();
            let mut object = std::ptr::null();
            hdf5::h5check(H5Lunpack_elink_val(
                value.as_ptr().cast(),
                value.len(),
                &mut flags,
                &mut file,
                &mut object,
            ))?;
            Ok(std::ffi::CStr::from_ptr(file)
                .to_string_lossy()
                .into_owned())
        }
    })
}

/// A dataset filled piece by piece; see [`StepWriter::create_dataset`].
pub struct DatasetWriter<T: Element> {
    dataset: hdf5::Dataset,
    path: PathBuf,
    label: String,
    written: usize,
    len: usize,
    open_datasets: Rc<Cell<usize>>,
    _element: std::marker::PhantomData<T>,
}

impl<T: Element> DatasetWriter<T> {
    /// Write the next `data.len()` elements.
    pub fn append(&mut self, data: &[T]) -> Result<()> {
        let end = self.written + data.len();
        if end > self.len {
            return Err(self.usage(format!(
                "{end} elements appended to a dataset of {}",
                self.len
            )));
        }
        if !data.is_empty() {
            self.dataset
                .write_slice(data, self.written..end)
                .at(&self.path, || format!("{}: write", self.label))?;
        }
        self.written = end;
        Ok(())
    }

    fn usage(&self, message: String) -> Error {
        Error::Usage {
            path: self.path.clone(),
            message: format!("{}: {message}", self.label),
        }
    }

    /// Check that exactly the declared number of elements was written.
    pub fn finish(self) -> Result<()> {
        if self.written != self.len {
            return Err(self.usage(format!("{} of {} elements written", self.written, self.len)));
        }
        self.open_datasets.set(self.open_datasets.get() - 1);
        Ok(())
    }
}

/// A floating-point column filled piece by piece from `f64` values and stored at the writer's
/// [`Precision`]; see [`StepWriter::create_real_dataset`].
pub struct RealDatasetWriter(RealColumn);

enum RealColumn {
    F64(DatasetWriter<f64>),
    /// With the buffer each piece is rounded into.
    F32(DatasetWriter<f32>, Vec<f32>),
}

impl RealDatasetWriter {
    /// Write the next `data.len()` values, rounded to the nearest `f32` at that precision. A
    /// finite value beyond the range of `f32` is an error naming it: stored, it would be an
    /// infinity that no restart accepts.
    pub fn append(&mut self, data: &[Real]) -> Result<()> {
        match &mut self.0 {
            RealColumn::F64(column) => column.append(data),
            RealColumn::F32(column, rounded) => {
                rounded.clear();
                rounded.extend(data.iter().map(|&v| v as f32));
                let overflow = data
                    .iter()
                    .zip(rounded.iter())
                    .position(|(v, r)| v.is_finite() && !r.is_finite());
                if let Some(k) = overflow {
                    return Err(column.usage(format!(
                        "{:e} at row {} is beyond the range of f32 (±{:e}); write it at precision f64",
                        data[k],
                        column.written + k,
                        f32::MAX
                    )));
                }
                column.append(rounded)
            }
        }
    }

    /// Check that exactly the declared number of values was written.
    pub fn finish(self) -> Result<()> {
        match self.0 {
            RealColumn::F64(column) => column.finish(),
            RealColumn::F32(column, _) => column.finish(),
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn even_chunks_keep_the_count_and_cover_the_length() {
        for (len, max, want) in [
            (73_500, 65_536, 36_750),
            (65_536, 65_536, 65_536),
            (65_537, 65_536, 32_769),
            (10, 65_536, 10),
            (0, 65_536, 1),
            (7, 0, 1),
        ] {
            let chunk = super::even_chunk_len(len, max);
            assert_eq!(chunk, want, "{len} in chunks of at most {max}");
            assert_eq!(len.div_ceil(chunk), len.div_ceil(max.max(1)), "{len}");
        }
    }
}
