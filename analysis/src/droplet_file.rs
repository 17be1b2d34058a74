//! Droplet records as HDF5: an H5Part file with one `Step#N` per analysed step whose "particles"
//! are the droplets (`x y z` = centre of gravity, so ParaView's H5Part reader shows them as
//! points), written through `sph-h5part` (temporary name, renamed by `finish`).

use std::path::Path;

use sph_h5part::{Writer, WriterOptions};

use crate::error::Result;
use crate::math::Real;
use crate::records::DropletRecord;

/// Streams one step of droplet records at a time into an H5Part file.
pub struct DropletFileWriter {
    writer: Writer,
}

impl DropletFileWriter {
    pub fn create(path: impl AsRef<Path>) -> Result<DropletFileWriter> {
        let mut writer = Writer::create(path, WriterOptions::default())?;
        writer.set_attr("content", "droplet records (sph-analysis)")?;
        Ok(DropletFileWriter { writer })
    }

    /// Writes the records of step `step` (all records must belong to it).
    pub fn write_step(&mut self, step: u64, time: Real, records: &[DropletRecord]) -> Result<()> {
        let mut s = self.writer.begin_step(step, time, step)?;
        let real = |f: &dyn Fn(&DropletRecord) -> Real| records.iter().map(f).collect::<Vec<_>>();
        let columns: [(&str, Vec<Real>); 16] = [
            ("x", real(&|r| r.centre[0])),
            ("y", real(&|r| r.centre[1])),
            ("z", real(&|r| r.centre[2])),
            ("mass", real(&|r| r.mass)),
            ("volume", real(&|r| r.volume)),
            ("diameter", real(&|r| r.diameter)),
            ("xmin", real(&|r| r.bbox_min[0])),
            ("ymin", real(&|r| r.bbox_min[1])),
            ("zmin", real(&|r| r.bbox_min[2])),
            ("xmax", real(&|r| r.bbox_max[0])),
            ("ymax", real(&|r| r.bbox_max[1])),
            ("zmax", real(&|r| r.bbox_max[2])),
            ("vx", real(&|r| r.velocity[0])),
            ("vy", real(&|r| r.velocity[1])),
            ("vz", real(&|r| r.velocity[2])),
            ("deformation", real(&|r| r.deformation)),
        ];
        for (name, data) in &columns {
            s.write::<Real>(name, data)?;
        }
        let droplet: Vec<u32> = records.iter().map(|r| r.droplet).collect();
        let particles: Vec<u64> = records.iter().map(|r| r.particles).collect();
        let wall: Vec<u8> = records.iter().map(|r| u8::from(r.wall_contact)).collect();
        let min_id: Vec<u64> = records.iter().map(|r| r.min_particle_id).collect();
        s.write::<u32>("droplet", &droplet)?;
        s.write::<u64>("particles", &particles)?;
        s.write::<u8>("wall_contact", &wall)?;
        s.write::<u64>("min_particle_id", &min_id)?;
        s.commit()?;
        Ok(())
    }

    pub fn finish(self) -> Result<()> {
        self.writer.finish()?;
        Ok(())
    }
}
