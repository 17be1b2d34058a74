//! Tracking droplets through time by shared particle ids.
//!
//! Particle ids persist over a run, so droplets of consecutive analysed steps are linked when
//! they share at least `min_shared` particles (the ids of both steps are sorted and
//! merge-joined; only the previous step is kept in memory).
//!
//! - A **breakup** is a droplet with two or more successors; a **coalescence** a droplet with
//!   two or more predecessors. An event carries the later step's time and the centre of the
//!   single droplet (the parent of a breakup, the product of a coalescence).
//! - **Trajectories**: a droplet continues the track of its main predecessor (most shared
//!   particles, ties to the lower label) when it is that predecessor's main successor too;
//!   otherwise it starts a new track.
//! - **Breakup frequency of the wall-attached liquid**: breakups whose parent touches a wall
//!   and that release at least one detached child, divided by the time covered by the
//!   analysed steps (first to last).

use std::fmt::Write as _;
use std::path::Path;

use sph_h5part::Reader;

use crate::error::{Error, Result};
use crate::math::Real;
use crate::records::DropletRecord;
use crate::report::write_atomically;
use crate::step::{analyze_step_resolved, resolve, Params, StepAnalysis};

/// Parameters of the linking.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackParams {
    /// Droplets of consecutive steps are linked when they share at least this many particles.
    pub min_shared: u64,
}

impl Default for TrackParams {
    fn default() -> Self {
        TrackParams { min_shared: 1 }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventKind {
    Breakup,
    Coalescence,
}

impl EventKind {
    pub fn name(self) -> &'static str {
        match self {
            EventKind::Breakup => "breakup",
            EventKind::Coalescence => "coalescence",
        }
    }
}

/// A breakup (1 → n) or coalescence (n → 1) between two analysed steps.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    pub kind: EventKind,
    /// Step and time after the event.
    pub step: u64,
    pub time: Real,
    /// Step before the event.
    pub previous_step: u64,
    /// Droplet labels at `previous_step`.
    pub parents: Vec<u32>,
    /// Droplet labels at `step`.
    pub children: Vec<u32>,
    /// Centre of the single droplet of the event.
    pub location: [Real; 3],
    /// Breakup: the parent touches a wall and a child does not (shedding from attached liquid).
    pub sheds_from_wall: bool,
}

/// One droplet of one step on its track.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectoryPoint {
    pub track: u64,
    pub record: DropletRecord,
}

/// Everything tracking produces.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Tracking {
    pub events: Vec<Event>,
    pub trajectories: Vec<TrajectoryPoint>,
    /// Breakups shedding from wall-attached liquid.
    pub wall_breakups: u64,
    /// Time from the first to the last analysed step.
    pub duration: Real,
    /// `wall_breakups / duration` (NaN when fewer than two steps).
    pub wall_breakup_frequency: Real,
}

struct Previous {
    step: u64,
    records: Vec<DropletRecord>,
    /// (particle id, label), sorted by id.
    pairs: Vec<(u64, u32)>,
    tracks: Vec<u64>,
}

/// Incremental tracker: feed steps in order with [`Tracker::push`].
pub struct Tracker {
    params: TrackParams,
    previous: Option<Previous>,
    first_time: Option<Real>,
    next_track: u64,
    out: Tracking,
}

impl Tracker {
    pub fn new(params: TrackParams) -> Tracker {
        Tracker {
            params,
            previous: None,
            first_time: None,
            next_track: 0,
            out: Tracking::default(),
        }
    }

    /// Adds one analysed step; `particle_ids` must be present. Returns the events it closes.
    pub fn push(&mut self, path: &Path, analysis: &StepAnalysis) -> Result<&[Event]> {
        let ids = analysis
            .particle_ids
            .as_ref()
            .ok_or_else(|| Error::NoParticleIds {
                path: path.to_path_buf(),
                step: analysis.step,
            })?;
        let mut pairs: Vec<(u64, u32)> = ids
            .iter()
            .copied()
            .zip(analysis.clusters.labels.iter().copied())
            .collect();
        pairs.sort_unstable();
        let count = analysis.records.len();
        let events_before = self.out.events.len();
        let tracks = match self.previous.take() {
            None => {
                self.first_time = Some(analysis.time);
                (0..count).map(|_| self.new_track()).collect()
            }
            Some(prev) => {
                let links = shared_particles(&prev.pairs, &pairs, self.params.min_shared);
                self.events(&prev, analysis, &links);
                self.continue_tracks(&prev, count, &links)
            }
        };
        for (label, r) in analysis.records.iter().enumerate() {
            self.out.trajectories.push(TrajectoryPoint {
                track: tracks[label],
                record: r.clone(),
            });
        }
        let first = self.first_time.unwrap_or(analysis.time);
        self.out.duration = analysis.time - first;
        self.previous = Some(Previous {
            step: analysis.step,
            records: analysis.records.clone(),
            pairs,
            tracks,
        });
        Ok(&self.out.events[events_before..])
    }

    fn new_track(&mut self) -> u64 {
        self.next_track += 1;
        self.next_track - 1
    }

    fn events(&mut self, prev: &Previous, next: &StepAnalysis, links: &[(u32, u32, u64)]) {
        let mut successors: Vec<Vec<u32>> = vec![Vec::new(); prev.records.len()];
        let mut predecessors: Vec<Vec<u32>> = vec![Vec::new(); next.records.len()];
        for &(a, b, _) in links {
            successors[a as usize].push(b);
            predecessors[b as usize].push(a);
        }
        for (a, children) in successors.iter().enumerate() {
            if children.len() < 2 {
                continue;
            }
            let parent = &prev.records[a];
            let sheds = parent.wall_contact
                && children
                    .iter()
                    .any(|&b| !next.records[b as usize].wall_contact);
            self.out.wall_breakups += u64::from(sheds);
            self.out.events.push(Event {
                kind: EventKind::Breakup,
                step: next.step,
                time: next.time,
                previous_step: prev.step,
                parents: vec![a as u32],
                children: children.clone(),
                location: parent.centre,
                sheds_from_wall: sheds,
            });
        }
        for (b, parents) in predecessors.iter().enumerate() {
            if parents.len() < 2 {
                continue;
            }
            self.out.events.push(Event {
                kind: EventKind::Coalescence,
                step: next.step,
                time: next.time,
                previous_step: prev.step,
                parents: parents.clone(),
                children: vec![b as u32],
                location: next.records[b].centre,
                sheds_from_wall: false,
            });
        }
    }

    fn continue_tracks(
        &mut self,
        prev: &Previous,
        count: usize,
        links: &[(u32, u32, u64)],
    ) -> Vec<u64> {
        // (shared, Reverse(label)) maximised: most shared, ties to the lower label.
        let better = |cand: (u64, u32), best: Option<(u64, u32)>| match best {
            None => true,
            Some(b) => cand.0 > b.0 || (cand.0 == b.0 && cand.1 < b.1),
        };
        let mut main_successor: Vec<Option<(u64, u32)>> = vec![None; prev.records.len()];
        let mut main_predecessor: Vec<Option<(u64, u32)>> = vec![None; count];
        for &(a, b, n) in links {
            if better((n, b), main_successor[a as usize]) {
                main_successor[a as usize] = Some((n, b));
            }
            if better((n, a), main_predecessor[b as usize]) {
                main_predecessor[b as usize] = Some((n, a));
            }
        }
        (0..count)
            .map(|b| match main_predecessor[b] {
                Some((_, a)) if main_successor[a as usize].map(|s| s.1) == Some(b as u32) => {
                    prev.tracks[a as usize]
                }
                _ => self.new_track(),
            })
            .collect()
    }

    /// The events, trajectories and the wall breakup frequency.
    pub fn finish(mut self) -> Tracking {
        let steps = self.out.trajectories.iter().map(|p| p.record.step);
        let distinct = steps.collect::<std::collections::BTreeSet<_>>().len();
        self.out.wall_breakup_frequency = if distinct >= 2 && self.out.duration > 0.0 {
            self.out.wall_breakups as Real / self.out.duration
        } else {
            Real::NAN
        };
        self.out
    }
}

/// `(label before, label after, shared particles)` for every pair of droplets sharing at least
/// `min_shared` particles; inputs sorted by particle id.
pub fn shared_particles(
    before: &[(u64, u32)],
    after: &[(u64, u32)],
    min_shared: u64,
) -> Vec<(u32, u32, u64)> {
    let mut pairs: Vec<(u32, u32)> = Vec::new();
    let (mut i, mut j) = (0, 0);
    while i < before.len() && j < after.len() {
        match before[i].0.cmp(&after[j].0) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                pairs.push((before[i].1, after[j].1));
                i += 1;
                j += 1;
            }
        }
    }
    pairs.sort_unstable();
    let mut out: Vec<(u32, u32, u64)> = Vec::new();
    for p in pairs {
        match out.last_mut() {
            Some(last) if (last.0, last.1) == p => last.2 += 1,
            _ => out.push((p.0, p.1, 1)),
        }
    }
    out.retain(|l| l.2 >= min_shared);
    out
}

/// Tracks droplets over `steps` of `reader` (in the given order). `on_step` is called after
/// each step (progress reporting).
pub fn track(
    reader: &Reader,
    steps: &[u64],
    params: &Params,
    track_params: &TrackParams,
    mut on_step: impl FnMut(u64),
) -> Result<Tracking> {
    let params = Params {
        keep_particle_ids: true,
        ..params.clone()
    };
    let resolved = resolve(reader, &params)?;
    let mut tracker = Tracker::new(*track_params);
    for &step in steps {
        let analysis = analyze_step_resolved(reader, step, &params, &resolved)?;
        tracker.push(reader.path(), &analysis)?;
        on_step(step);
    }
    Ok(tracker.finish())
}

impl Tracking {
    /// Events as CSV text.
    pub fn events_csv(&self) -> String {
        let mut s =
            String::from("kind,previous_step,step,time,x,y,z,parents,children,sheds_from_wall\n");
        let join = |v: &[u32]| v.iter().map(u32::to_string).collect::<Vec<_>>().join(";");
        for e in &self.events {
            let _ = writeln!(
                s,
                "{},{},{},{:e},{:e},{:e},{:e},{},{},{}",
                e.kind.name(),
                e.previous_step,
                e.step,
                e.time,
                e.location[0],
                e.location[1],
                e.location[2],
                join(&e.parents),
                join(&e.children),
                u8::from(e.sheds_from_wall)
            );
        }
        s
    }

    /// Trajectories as CSV text (one row per droplet per step).
    pub fn trajectories_csv(&self) -> String {
        let mut s = String::from(
            "track,step,time,droplet,particles,diameter,cx,cy,cz,vx,vy,vz,wall_contact\n",
        );
        for p in &self.trajectories {
            let r = &p.record;
            let _ = writeln!(
                s,
                "{},{},{:e},{},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{}",
                p.track,
                r.step,
                r.time,
                r.droplet,
                r.particles,
                r.diameter,
                r.centre[0],
                r.centre[1],
                r.centre[2],
                r.velocity[0],
                r.velocity[1],
                r.velocity[2],
                u8::from(r.wall_contact)
            );
        }
        s
    }

    /// Writes `events.csv` and `trajectories.csv` into `dir` (created if absent).
    pub fn write(&self, dir: &Path) -> Result<Vec<std::path::PathBuf>> {
        std::fs::create_dir_all(dir).map_err(|source| crate::report::ReportError::Io {
            path: dir.to_path_buf(),
            source,
        })?;
        let events = dir.join("events.csv");
        write_atomically(&events, &self.events_csv())?;
        let trajectories = dir.join("trajectories.csv");
        write_atomically(&trajectories, &self.trajectories_csv())?;
        Ok(vec![events, trajectories])
    }
}
