//! How the particle state maps onto the floating-point columns of the file schema
//! ([`sph_h5part::schema`], which owns their names, types and units): one row per column, an
//! accessor for output and a setter for restart, so the writer and the restart reader cannot
//! drift apart. Adding a field is a column in the schema and one row here.

use crate::math::Real;
use crate::particles::{Particles, PhaseTable};
use sph_h5part::schema::{column, Column};

/// A floating-point column and how it is read from and restored into the state.
pub struct RealField<const D: usize> {
    pub column: Column,
    pub get: fn(&Particles<D>, &PhaseTable, usize) -> Real,
    /// Restores the column on restart. ρ and p are recomputed by the first step, but a restart
    /// into a new directory writes the state it starts from as its Step#0.
    pub set: fn(&mut Particles<D>, usize, Real),
}

fn component(v: &[Real], d: usize) -> Real {
    v.get(d).copied().unwrap_or(0.0)
}

fn fluid_velocity<const D: usize>(p: &Particles<D>, ph: &PhaseTable, i: usize, d: usize) -> Real {
    if ph.get(p.phase[i]).is_fluid() {
        component(&p.vel[i], d)
    } else {
        0.0
    }
}

fn set_pos<const D: usize>(p: &mut Particles<D>, i: usize, d: usize, v: Real) {
    if d < D {
        p.pos[i][d] = v;
    }
}
fn set_vel<const D: usize>(p: &mut Particles<D>, i: usize, d: usize, v: Real) {
    if d < D {
        p.vel[i][d] = v;
    }
}
fn set_acc<const D: usize>(p: &mut Particles<D>, i: usize, d: usize, v: Real) {
    if d < D {
        p.acc[i][d] = v;
    }
}

/// One row per column of [`sph_h5part::schema::REAL_COLUMNS`], in its order.
pub fn real_fields<const D: usize>() -> Vec<RealField<D>> {
    vec![
        RealField {
            column: column::X,
            get: |p, _, i| component(&p.pos[i], 0),
            set: |p, i, v| set_pos(p, i, 0, v),
        },
        RealField {
            column: column::Y,
            get: |p, _, i| component(&p.pos[i], 1),
            set: |p, i, v| set_pos(p, i, 1, v),
        },
        RealField {
            column: column::Z,
            get: |p, _, i| component(&p.pos[i], 2),
            set: |p, i, v| set_pos(p, i, 2, v),
        },
        RealField {
            column: column::VX,
            get: |p, ph, i| fluid_velocity(p, ph, i, 0),
            set: |p, i, v| set_vel(p, i, 0, v),
        },
        RealField {
            column: column::VY,
            get: |p, ph, i| fluid_velocity(p, ph, i, 1),
            set: |p, i, v| set_vel(p, i, 1, v),
        },
        RealField {
            column: column::VZ,
            get: |p, ph, i| fluid_velocity(p, ph, i, 2),
            set: |p, i, v| set_vel(p, i, 2, v),
        },
        RealField {
            column: column::AX,
            get: |p, _, i| component(&p.acc[i], 0),
            set: |p, i, v| set_acc(p, i, 0, v),
        },
        RealField {
            column: column::AY,
            get: |p, _, i| component(&p.acc[i], 1),
            set: |p, i, v| set_acc(p, i, 1, v),
        },
        RealField {
            column: column::AZ,
            get: |p, _, i| component(&p.acc[i], 2),
            set: |p, i, v| set_acc(p, i, 2, v),
        },
        RealField {
            column: column::RHO,
            get: |p, _, i| p.rho[i],
            set: |p, i, v| p.rho[i] = v,
        },
        RealField {
            column: column::P,
            get: |p, _, i| p.p[i],
            set: |p, i, v| p.p[i] = v,
        },
        RealField {
            column: column::M,
            get: |p, _, i| p.mass[i],
            set: |p, i, v| p.mass[i] = v,
        },
    ]
}

#[cfg(test)]
mod tests {
    #[test]
    fn one_row_per_schema_column_in_order() {
        let columns: Vec<_> = super::real_fields::<3>().iter().map(|f| f.column).collect();
        assert_eq!(columns, sph_h5part::schema::REAL_COLUMNS);
    }
}
