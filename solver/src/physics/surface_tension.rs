//! Continuum surface force (CSF) with a reproducing-divergence curvature (Adami, Hu & Adams
//! 2010, JCP 229) and the static contact angle at walls (the idea of Wieth et al. 2014).
//!
//! The exact scheme, per step, after the pressures are known:
//!
//! 1. **Colour gradients** (one pair loop). The colour of particle j seen from particle i is
//!    c_j = 1 if j is a fluid of another phase than i, else 0 (walls count as i's own phase, so
//!    they create no interface). With volumes V = 1/σ (number density) and ∇_i W_ij = F r_ij:
//!    - the *force gradient* g_i = L_i⁻¹ (1/V_i) Σ_j σ_ab ½ (V_i² + V_j²) ∇_i W_ij, with
//!      σ_ab the coefficient of the phase pair (so several phase pairs are summed into one
//!      vector; exact for two phases) and the renormalization L_i = −Σ_j V_j r_ij ⊗ ∇_i W_ij
//!      over *every* neighbour j of i (same phase, other phase and wall: one extra walk of the
//!      whole fluid list, which holds the fluid–wall pairs, for the owned particles that get
//!      a force, κ_i ≠ 0 after step 6; `renormalize_force_grad`). L_i is 0.964 / 0.970 × I on
//!      the 2D / 3D lattice (see step 5) and further from I on a disordered support; the
//!      renormalization makes the gradient moment exact (an earlier session measured the
//!      discrete ∫δ of the 2D drops at R/dx = 12.5 / 25: 0.991 / 0.998 with it, 0.955 / 0.962
//!      without). Where L_i is ill-conditioned (|det L_i| ≤ [`MOMENT_CONDITION`]
//!      (tr L_i / D)^D) or tr L_i ≤ 0, g_i is not renormalized. The ½ splits the jump equally
//!      between the two sides of
//!      the interface *at any density ratio*, because the sum-form pressure term of
//!      [`crate::physics::forces`] puts the pressure jump equally on both sides: on a regular
//!      support the pressure force of a band particle is (p_l − p_g) V² Σ_{j across} ∇W on the
//!      liquid and on the gas side alike, so each side is in equilibrium at p_l − p_g = σκ only
//!      if each carries σκ V² Σ ∇W of surface force. Session 8 measured what the
//!      density-weighted split c̃_ij = ρ_i / (ρ_i + ρ_j) of Adami et al. (2010) (which belongs
//!      with their density-weighted inter-particle pressure, not with this sum form) did at
//!      density ratio 770, where it puts the whole jump on the liquid: the liquid band balances
//!      at 2σκ, the gas band not at all, and the gas is pushed off the drop until a void opens.
//!      In the oscillating drop (`oscillating-droplet-ratio770-2d` at R/dx = 12.5, t = 10–40)
//!      the nearest gas particle of a liquid band particle sat 1.69 dx away, and the band
//!      particles of both phases crowded to 0.67 / 0.72 dx along the interface (1.02, 0.96 and
//!      0.78 dx with the equal split; 1.04 and 0.96 dx at density ratio 1). The void made the
//!      surface force depend on the gap, which breathes behind the interface motion: the mode-2
//!      generalized surface force Σ_i F_i·(x_i, −y_i) of the liquid, regressed on the shape
//!      q = ½ Σ m (x² − y²) and its rate over 4-unit windows, had a rate part of damping
//!      −0.08 (negative: the force fed the mode; viscosity +0.026, theory 0.057 in all), and
//!      the mode grew. With the equal split the surface force's damping is +0.01 and the total
//!      0.05–0.09, the mode decays; the gas particles, which now carry half the force, are
//!      held by the pressure jump they also carry (max |v| 0.17–0.22 against 0.02–0.03
//!      before, all in the gas band; density error 1.3–1.5 %). The atomizer with the equal
//!      split, restarted from the coarse run at 11.38 ms, detaches its ligament at 11.44 ms
//!      instead of 11.50 ms and runs to 11.8 ms with the same speeds and density errors;
//!    - the *geometric gradient* n_i = Σ_j V_j c_j ∇_i W_ij, whose direction is the interface
//!      normal pointing out of i's phase;
//!    - the *wall gradient* w_i = Σ_{j wall} V_j ∇_i W_ij (points into the wall).
//! 2. **Filtered normals.** The direction of n_i is replaced by that of its Shepard-type
//!    average over the particles with a resolved gradient (the test of step 3),
//!    Σ_j s_ij n̂_j W_ij V_j (self included, s_ij = −1 across the interface, where n_j points the
//!    other way); |n_i| is kept. One filter pass in the spirit of Olejnik & Pozorski (2019),
//!    who smooth the normal field rather than the colour: the lattice staircase and particle
//!    disorder put noise into the normal directions that the divergence of step 4 amplifies
//!    (curvatures of 20–50 against 2.5 on a 60° cap of R/dx ≈ 20). Measured at CI size: the
//!    contact-angle drops settle at 63.7°, 92.0° and 117.3° (60°, 90°, 120° imposed) instead
//!    of creeping to 56.9° and 105.1°. The filter is on only in cases with a contact angle:
//!    it also changes the curvature of a free oscillating interface, which at R/dx = 12.5 puts
//!    the mode-2 period of the oscillating droplet 9.6 % short of Lamb's instead of 0.6 % (while it
//!    lowers the static droplet's spurious currents, Ca 2.96e-3 → 2.37e-3 in 2D and
//!    1.1e-2 → 2.5e-3 in 3D).
//! 3. **Resolved normals.** A particle's unit normal n̂_i = n_i / |n_i| is used only where
//!    |n_i| h > ε (ε = [`NORMAL_THRESHOLD`]); elsewhere the particle gets no surface force and
//!    does not enter the curvature sums, so bulk particles (n_i = 0 exactly) and particles at the
//!    rim of the interface band with noisy directions get no spurious force.
//! 4. **Wetting.** A resolved particle with wall neighbours (|w_i| h > ε) whose phase has a
//!    static contact angle θ gets its normal replaced by n̂ = n̂_w cos θ + t̂ sin θ, with the wall
//!    normal n̂_w = −w_i/|w_i| (out of the wall) and t̂ the unit projection of the uncorrected n̂
//!    on the wall plane (the direction along the wall away from the phase). The curvature of the
//!    corrected normals then bends the interface until it meets the wall at θ; surface tension
//!    does the rest, as in Wieth et al.
//! 5. **Curvature** by the tensor (renormalized) divergence over resolved neighbours
//!    (Bonet & Lok 1999, CMAME 180:97, applied to the divergence):
//!    κ_i = ∇·n̂_i = tr(M_i⁻¹ T_i), M_i = Σ_j V_j F_ij r_ij ⊗ r_ij,
//!    T_i = Σ_j V_j F_ij (n̂_i − s_ij n̂_j) ⊗ r_ij (∇_i W_ij = F_ij r_ij), summed over the
//!    resolved band pairs, with s_ij = +1 for the same phase and −1 across the interface (the
//!    other phase's normals point the other way). It is exact for linear normal fields on any
//!    support, the strip-shaped one of a band particle included. Where M_i is nearly singular
//!    (|det M_i| ≤ [`MOMENT_CONDITION`] (|tr M_i| / D)^D: a rim particle with few, nearly
//!    collinear resolved neighbours) the scalar form D tr T_i / tr M_i =
//!    D Σ_j (n̂_i − s_ij n̂_j)·∇_i W_ij V_j / Σ_j r_ij·∇_i W_ij V_j is used, and κ_i = 0 where
//!    tr M_i ≥ 0 (no resolved neighbour). Why not the scalar form everywhere (the model before
//!    this change): its denominator makes the divergence exact for linear normal fields even
//!    with the truncated support at the interface — but only where M_i is isotropic, and a
//!    band particle's support of resolved neighbours is a strip across the interface, short in
//!    the normal direction. The tangential gradient of a unit normal field (all a circle's
//!    normals have) is then divided by a too-large tr M_i / D: the curvature comes out high.
//!    Measured with the scalar form (sessions 6–10): the static droplet's jump, settled
//!    (mean over t ∈ [4, 8], 2D, R/dx = 12.5), +14.7 % (bar 5 %), 3D (R/dx = 7.5, mean over
//!    t ∈ [1.2, 2.4]) +11.3 %; on the lattice drops at t = 0 the force-implied jump
//!    Σ_i F_i·r̂_i / (2π r_i) is 1.134 / 1.121 σ/R (R/dx = 12.5 / 25) while the discrete ∫δ
//!    (the sum of |F_i| / |κ_i| per σ) is 0.955 / 0.962: the curvature alone (δ-weighted
//!    1.19 / 1.17 × 1/R) makes the excess. With the tensor form and the renormalized force
//!    gradient of step 1 (session 11, CI size, the validation's means over the second half of
//!    the runs, [`crate::validation::multiphase::static_droplet`]): 2D +0.27 % (sampled every
//!    0.05 the jump spans 0.94–1.03 × σ/R over t ∈ [4, 8]), 3D +5.98 %; square droplet
//!    0.75 %; oscillating drop against Lamb 2.91 % (ratio 1) and 1.63 % (ratio 770; against the
//!    viscous normal mode, the reference since session 12: 1.16 % at h = 1.6 dx and 0.41 %); contact
//!    angles 59.4° / 89.5° / 117.4° (means over t ∈ [6, 12]); at full resolution
//!    (`sph-solve validate`, 2026-12-20 13:51 UTC) static 2D +0.52 % (R/dx = 25), 3D
//!    +3.67 % (R/dx = 10; 10.24 % at the end of the old short run), square 0.58 %, contact
//!    angles 61.0° / 89.7° / 118.5°, ratio 770 8.40 % (9.35 % of the viscous mode), the
//!    ratio-1 oscillation 12.94 % of Lamb's (a fit of a signal the spurious currents
//!    dominate at h = 1.3 dx; at h = 1.6 dx 0.17 % of the viscous mode, see
//!    [`crate::validation::multiphase`]'s oscillation module). Each change alone is not
//!    enough: with the tensor form alone the settled 2D jump swings −21.6…+4.3 % (mean
//!    −10.8 %); the renormalization alone makes the drop stiffer still (the mode-2 restoring
//!    force of static ellipses cut from the lattice, over the exact σ (n² − 1) ε / R, is
//!    1.124 / 1.140 scalar, 1.167 / 1.183 renormalized, 0.977 / 0.988 tensor, 1.014 / 1.025
//!    both, at R/dx = 12.5 / 25). Cost (callgrind, `sph-solve bench --quick --only two-phase
//!    --dim 3`, 12 evaluations): the surface-tension pass 3.57e8 → 7.58e8 instructions, the
//!    whole run 2.65e9 → 3.08e9 (+16 %), about half of the increase the extra walk of the
//!    whole fluid list for L_i and half the 2 × D² sums of M_i and T_i per band pair; wall
//!    time at 64³ (BENCHMARKS.md) +3 %.
//! 6. **Band-averaged curvature.** κ_i is replaced by its average over the resolved particles
//!    of its support weighted by the colour-gradient magnitude,
//!    κ_i ← Σ_j s_ij κ_j a_j W_ij V_j / Σ_j a_j W_ij V_j (self included, a_j = |n_j| h),
//!    i.e. the curvature of the interface, taken where the interface is, extended across the
//!    band, as level-set and volume-of-fluid CSF codes do. Why (the defect this fixes):
//!    the divergence of step 5 differentiates normals whose direction error on a lattice or
//!    disordered band is O(1) in radians at any resolution, so its noise is O(1/h) while the
//!    signal is 1/R: the noise-to-signal ratio grows like R/h. Measured on the lattice drop of
//!    `static-droplet-2d` at t = 0 (no averaging), the per-particle spread of κ is 1.8, 3.6,
//!    4.1 × σ/R at R/dx = 10, 20, 25; the band-edge particles (one row further in or out, small
//!    |n|, the noisiest directions) even carry the wrong sign on average. That noise is a
//!    force σ δκ |∇c| of random sign: it drives spurious currents that grow with R/dx and,
//!    at R/dx = 25, disorder the interface until the drop's pressure and shape are noise
//!    (Ca = η u_max/σ 6.0e-3 at t = 1 and 3.6e-2 at t = 3; the Laplace jump read at single
//!    instants swinging between 0 and 1.2 σ/R; the mode-2 oscillation lost in the noise).
//!    The weighting by |n| lets the central rows of the band, whose normals and curvature are
//!    accurate, set the curvature of the rim rows. It only averages over ~2h along the
//!    interface, so curvature variations on the scale of the drop (mode 2 has wavelength πR)
//!    pass unchanged. Measured with `sph-solve validate` (full size, `--only`) and the drop
//!    tests (CI size), before → after, at R/dx = 12.5 / 25: 2D Laplace error 3.05 % / 10.87 %
//!    → 3.18 % / 1.75 % (the error now drops with resolution), Ca 2.96e-3 / 6.0e-3 →
//!    1.64e-3 / 1.17e-3; square droplet 1.55 % → 0.72 % at side/dx = 40; 3D Laplace error at
//!    R/dx = 7.5 0.39 % (Ca 2.3e-3); contact angles at R/dx = 12.5 62.1°, 91.6°, 118.0°.
//!    The mode-2 period of the oscillating drop (fitted, see `validation::multiphase`) was
//!    1.8 % off Lamb's at R/dx = 12.5 but 10.3 % short at R/dx = 25 at the old strain rate
//!    a = 1, where the spurious currents drown the mode; at a = 3 and against the linear
//!    viscous theory of the drop in its box (session 5, `validation::multiphase::normal_mode`)
//!    it is 3.2 % (R/dx = 12.5) and 1.1 % (R/dx = 25) off; the 770 case was 8.0 % off Lamb's at
//!    R/dx = 12.5.
//!    Tried and not kept: a tangential normalization of step 5 (denominator Σ F V (r² −
//!    (r·n̂_i)²), exact for the strip-shaped support of a band where the scalar one over-counts
//!    the normal direction; it moves the lattice drop's force-implied jump Σ_i F_i·r̂/(2πr_i)
//!    from 1.11 to 0.94 σ/R, but the measured pressure jumps came out worse: 7.8 % / 17.9 %).
//! 7. **Force** F_i = −κ_i g_i V_i (per particle; acceleration F_i / m_i), pointing towards the
//!    centre of curvature on both sides.
//!
//! Δt: the surface-tension limit of [`crate::physics::timestep`] is C_st √(ρ h³/(2πσ)) with ρ the
//! phase density; Brackbill's capillary limit uses the mean density of the pair, so
//! [`SurfaceTension::dt_coefficient`] hands it σ_eff = max_ab σ_ab ρ_min / ρ̄_ab, which makes
//! the limit of the lightest phase equal to √(ρ̄_ab h³/(2πσ_ab)) of the critical pair. The
//! equal split of step 1 leaves it so: a capillary wave's inertia is that of both phases
//! (ω² = σk³/(ρ_a + ρ_b)), and a gas band particle's half of the force is held by the pressure
//! jump it carries, a balance the acoustic limit already resolves (the ratio-770 drop at both
//! resolutions, the atomizer restart and the demo's bag ran at their acoustic Δt).

use crate::kernel::Kernel;
use crate::math::{dot, norm, Real, Vector};
use crate::pairs::{InterfacePairs, PairList};
use crate::particles::PhaseTable;

/// |∇c| h below which an interface normal is not resolved.
pub const NORMAL_THRESHOLD: Real = 0.05;

/// A moment matrix A is inverted only where |det A| > this × (|tr A| / D)^D (steps 1 and 5);
/// elsewhere (a rim particle with few, nearly collinear neighbours) the scalar forms are used.
pub const MOMENT_CONDITION: Real = 0.05;

/// A D × D matrix, row-major.
type Matrix<const D: usize> = [[Real; D]; D];

/// tr A.
#[inline]
fn trace<const D: usize>(a: &Matrix<D>) -> Real {
    (0..D).map(|k| a[k][k]).sum()
}

/// A⁻¹ for D = 2 or 3, or `None` where A is (nearly) singular in the sense of
/// [`MOMENT_CONDITION`] (and for any other D).
#[inline]
fn inverse<const D: usize>(a: &Matrix<D>) -> Option<Matrix<D>> {
    let scale = (trace(a).abs() / D as Real).powi(D as i32);
    let mut inv = [[0.0; D]; D];
    let det = match D {
        2 => {
            let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
            inv[0][0] = a[1][1];
            inv[0][1] = -a[0][1];
            inv[1][0] = -a[1][0];
            inv[1][1] = a[0][0];
            det
        }
        3 => {
            for r in 0..3 {
                for c in 0..3 {
                    // Cofactor of a[c][r] (the adjugate is the transposed cofactor matrix).
                    let (r1, r2) = ((c + 1) % 3, (c + 2) % 3);
                    let (c1, c2) = ((r + 1) % 3, (r + 2) % 3);
                    inv[r][c] = a[r1][c1] * a[r2][c2] - a[r1][c2] * a[r2][c1];
                }
            }
            a[0][0] * inv[0][0] + a[0][1] * inv[1][0] + a[0][2] * inv[2][0]
        }
        _ => return None,
    };
    if det.is_nan() || det.abs() <= MOMENT_CONDITION * scale {
        return None;
    }
    for row in inv.iter_mut() {
        for x in row.iter_mut() {
            *x /= det;
        }
    }
    Some(inv)
}

/// Surface-tension coefficients, contact angles and the per-step scratch.
#[derive(Clone, Debug, Default)]
pub struct SurfaceTension<const D: usize> {
    n_phases: usize,
    /// σ of each ordered phase-slot pair (n × n).
    coefficient: Vec<Real>,
    /// (cos θ, sin θ) of each phase slot with a contact angle.
    contact: Vec<Option<(Real, Real)>>,
    is_fluid: Vec<bool>,
    /// Step 2 of the module doc is on (exactly when some phase has a contact angle).
    filter_normals: bool,
    dt_sigma: Real,
    force_grad: Vec<Vector<D>>,
    normal: Vec<Vector<D>>,
    wall_grad: Vec<Vector<D>>,
    resolved: Vec<bool>,
    /// Scratch of the normal filter.
    filtered: Vec<Vector<D>>,
    numerator: Vec<Real>,
    denominator: Vec<Real>,
    /// M_i = Σ_j V_j F_ij r_ij ⊗ r_ij of step 5 (and L_i of step 1, before it).
    moment: Vec<Matrix<D>>,
    /// T_i = Σ_j V_j F_ij (n̂_i − s_ij n̂_j) ⊗ r_ij of step 5.
    normal_grad: Vec<Matrix<D>>,
    /// Particles whose force gradient is renormalized (step 1).
    renormalize: Vec<bool>,
    curvature: Vec<Real>,
    /// |n_i| of the resolved particles (the weight of step 6).
    magnitude: Vec<Real>,
    /// (κ, |n| h) of step 6 packed for the halo exchange.
    packed: Vec<Vector<D>>,
    /// The pairs each pair loop walks ([`InterfacePairs`]: gathered by the step, or the whole
    /// fluid list).
    interface: InterfacePairs,
}

impl<const D: usize> SurfaceTension<D> {
    /// From the σ table (n × n over phase slots) and the contact angles (radians) per slot.
    pub fn new(phases: &PhaseTable, coefficient: Vec<Real>, angles: &[Option<Real>]) -> Self {
        let n = phases.phases.len();
        assert_eq!(
            coefficient.len(),
            n * n,
            "σ table does not match the phases"
        );
        let mut dt_sigma: Real = 0.0;
        let rho_min = phases
            .fluids()
            .map(|(_, p)| p.rest_density)
            .fold(Real::INFINITY, Real::min);
        for (a, pa) in phases.fluids() {
            for (b, pb) in phases.fluids() {
                let s = coefficient[a as usize * n + b as usize];
                if s > 0.0 {
                    let mean = 0.5 * (pa.rest_density + pb.rest_density);
                    dt_sigma = dt_sigma.max(s * rho_min / mean);
                }
            }
        }
        let contact: Vec<Option<(Real, Real)>> = (0..n)
            .map(|k| angles.get(k).copied().flatten().map(|t| (t.cos(), t.sin())))
            .collect();
        SurfaceTension {
            n_phases: n,
            coefficient,
            filter_normals: contact.iter().any(Option::is_some),
            contact,
            is_fluid: phases.phases.iter().map(|p| p.is_fluid()).collect(),
            dt_sigma,
            ..Default::default()
        }
    }

    /// Does any phase pair carry surface tension?
    pub fn is_active(&self) -> bool {
        self.coefficient.iter().any(|&s| s > 0.0)
    }

    /// The σ to feed the time-step limit (see the module doc).
    pub fn dt_coefficient(&self) -> Real {
        self.dt_sigma
    }

    /// Curvature of every particle from the last [`SurfaceTension::add_forces`] (0 where the
    /// normal is not resolved).
    pub fn curvature(&self) -> &[Real] {
        &self.curvature
    }

    /// Unit interface normals of the last pass (zero where not resolved).
    pub fn normals(&self) -> &[Vector<D>] {
        &self.normal
    }

    /// The interface pairs, for the step to gather during its pair build.
    pub fn interface_mut(&mut self) -> &mut InterfacePairs {
        &mut self.interface
    }

    /// Add the surface-tension force of every owned fluid particle to `force` (a force, not yet
    /// divided by the mass). `sigma` is the number density, `rho` the density; ghosts
    /// (`n_real..`) image `ghost_source`. `exchange_normals` gets the unit normals (zero where
    /// not resolved) once the owned ones are final, and the raw colour gradients before the
    /// filter of step 2 when it is on, and must fill those of the ghosts that are their own
    /// source (the MPI halo copies) from their owners; a serial run has none.
    #[allow(clippy::too_many_arguments)]
    pub fn add_forces<K: Kernel<D>, F: FnMut(&mut [Vector<D>])>(
        &mut self,
        kernel: &K,
        pairs: &PairList,
        pos: &[Vector<D>],
        phase: &[u8],
        sigma: &[Real],
        n_real: usize,
        ghost_source: &[u32],
        gradient_scale: Real,
        force: &mut [Vector<D>],
        mut exchange_normals: F,
    ) {
        let n = pos.len();
        self.gradients(kernel, pairs, pos, phase, sigma, n);
        self.magnitude.clear();
        self.magnitude.resize(n, 0.0);
        let h = kernel.h();
        if self.filter_normals {
            // The filter reads the raw gradients of halo copies, whose own sums are partial.
            exchange_normals(&mut self.normal);
            self.smooth_normals(kernel, pairs, pos, phase, sigma, n_real, ghost_source);
        }
        for i in 0..n_real {
            let ph = phase[i] as usize;
            let m = norm(&self.normal[i]);
            self.resolved[i] = self.is_fluid[ph] && m * h > NORMAL_THRESHOLD;
            if !self.resolved[i] {
                self.normal[i] = [0.0; D];
                continue;
            }
            self.magnitude[i] = m;
            let mut nh: Vector<D> = std::array::from_fn(|d| self.normal[i][d] / m);
            let wm = norm(&self.wall_grad[i]);
            if let (Some((c, s)), true) = (self.contact[ph], wm * h > NORMAL_THRESHOLD) {
                let nw: Vector<D> = std::array::from_fn(|d| -self.wall_grad[i][d] / wm);
                let along = dot(&nh, &nw);
                let t: Vector<D> = std::array::from_fn(|d| nh[d] - along * nw[d]);
                let tm = norm(&t);
                if tm > 1e-9 {
                    nh = std::array::from_fn(|d| c * nw[d] + s * t[d] / tm);
                }
            }
            self.normal[i] = nh;
        }
        exchange_normals(&mut self.normal);
        // A resolved normal is a unit vector and an unresolved one zero, so the flag of a halo
        // copy follows from its normal.
        for (k, &src) in ghost_source.iter().enumerate() {
            let (g, s) = (n_real + k, src as usize);
            self.normal[g] = self.normal[s];
            self.resolved[g] = self.normal[g] != [0.0; D];
        }
        self.interface.gather_band(pairs, &self.resolved);
        self.divergence(kernel, pairs, pos, phase, sigma);
        for i in 0..n_real {
            let (m, t) = (&self.moment[i], &self.normal_grad[i]);
            let tr_m = trace(m);
            if !self.resolved[i] || tr_m >= 0.0 {
                self.curvature[i] = 0.0;
                continue;
            }
            self.curvature[i] = match inverse(m) {
                // tr(M⁻¹ T) = Σ_ab (M⁻¹)_ab T_ba.
                Some(inv) => (0..D)
                    .map(|a| (0..D).map(|b| inv[a][b] * t[b][a]).sum::<Real>())
                    .sum(),
                None => D as Real * trace(t) / tr_m,
            };
        }
        self.smooth_curvature(
            kernel,
            pairs,
            pos,
            phase,
            sigma,
            n_real,
            ghost_source,
            &mut exchange_normals,
        );
        self.renormalize_force_grad(kernel, pairs, pos, sigma, n_real);
        for i in 0..n_real {
            if self.curvature[i] == 0.0 {
                continue;
            }
            let kappa = self.curvature[i];
            let scale = -kappa * gradient_scale / sigma[i];
            for d in 0..D {
                force[i][d] += scale * self.force_grad[i][d];
            }
        }
    }

    /// Step 1 of the module doc.
    fn gradients<K: Kernel<D>>(
        &mut self,
        kernel: &K,
        pairs: &PairList,
        pos: &[Vector<D>],
        phase: &[u8],
        sigma: &[Real],
        n: usize,
    ) {
        for v in [&mut self.force_grad, &mut self.normal, &mut self.wall_grad] {
            v.clear();
            v.resize(n, [0.0; D]);
        }
        self.resolved.clear();
        self.resolved.resize(n, false);
        self.curvature.clear();
        self.curvature.resize(n, 0.0);
        let np = self.n_phases;
        for &[i, j] in self.interface.cross_phase(pairs) {
            let (i, j) = (i as usize, j as usize);
            let (pi, pj) = (phase[i] as usize, phase[j] as usize);
            if pi == pj {
                continue;
            }
            let r: Vector<D> = std::array::from_fn(|d| pos[i][d] - pos[j][d]);
            let f = kernel.grad_factor(norm(&r));
            let (vi, vj) = (1.0 / sigma[i], 1.0 / sigma[j]);
            match (self.is_fluid[pi], self.is_fluid[pj]) {
                (true, true) => {
                    let s = self.coefficient[pi * np + pj];
                    let v2 = 0.5 * (vi * vi + vj * vj);
                    let gi = s * v2 / vi * f;
                    let ni = vj * f;
                    for d in 0..D {
                        self.force_grad[i][d] += gi * r[d];
                        self.normal[i][d] += ni * r[d];
                    }
                    if pairs.symmetric {
                        let gj = s * v2 / vj * f;
                        let nj = vi * f;
                        for d in 0..D {
                            self.force_grad[j][d] -= gj * r[d];
                            self.normal[j][d] -= nj * r[d];
                        }
                    }
                }
                (true, false) => {
                    for d in 0..D {
                        self.wall_grad[i][d] += vj * f * r[d];
                    }
                }
                (false, true) if pairs.symmetric => {
                    for d in 0..D {
                        self.wall_grad[j][d] -= vi * f * r[d];
                    }
                }
                _ => {}
            }
        }
    }

    /// Step 2 of the module doc: the filtered directions of the geometric colour gradients
    /// (owned particles; ghosts get their sources' raw gradients first).
    fn smooth_normals<K: Kernel<D>>(
        &mut self,
        kernel: &K,
        pairs: &PairList,
        pos: &[Vector<D>],
        phase: &[u8],
        sigma: &[Real],
        n_real: usize,
        ghost_source: &[u32],
    ) {
        let h = kernel.h();
        for (k, &src) in ghost_source.iter().enumerate() {
            self.normal[n_real + k] = self.normal[src as usize];
        }
        let n = pos.len();
        let w0 = kernel.w(0.0);
        let (ok, acc) = (&mut self.resolved, &mut self.filtered);
        ok.clear();
        ok.extend((0..n).map(|i| {
            self.is_fluid[phase[i] as usize] && norm(&self.normal[i]) * h > NORMAL_THRESHOLD
        }));
        acc.clear();
        acc.extend((0..n).map(|i| {
            if ok[i] {
                let m = norm(&self.normal[i]);
                std::array::from_fn(|d| self.normal[i][d] / m * w0 / sigma[i])
            } else {
                [0.0; D]
            }
        }));
        self.interface.gather_band(pairs, ok);
        for &[i, j] in self.interface.band(pairs) {
            let (i, j) = (i as usize, j as usize);
            if !(ok[i] && ok[j]) {
                continue;
            }
            let s = if phase[i] == phase[j] { 1.0 } else { -1.0 };
            let r: Vector<D> = std::array::from_fn(|d| pos[i][d] - pos[j][d]);
            let w = kernel.w(norm(&r));
            let (mi, mj) = (norm(&self.normal[i]), norm(&self.normal[j]));
            for d in 0..D {
                acc[i][d] += s * w / sigma[j] * self.normal[j][d] / mj;
            }
            if pairs.symmetric {
                for d in 0..D {
                    acc[j][d] += s * w / sigma[i] * self.normal[i][d] / mi;
                }
            }
        }
        for i in 0..n_real {
            if ok[i] {
                let m = norm(&self.normal[i]);
                let a = norm(&acc[i]);
                if a > 0.0 {
                    self.normal[i] = std::array::from_fn(|d| acc[i][d] / a * m);
                }
            }
        }
    }

    /// Step 6 of the module doc: κ_i ← Σ_j s_ij κ_j a_j W_ij V_j / Σ_j a_j W_ij V_j over the
    /// resolved particles (self included) with a_j = |n_j| h. Ghosts get their sources' raw κ
    /// and a first; `exchange` carries (κ, a) packed in the first two components of a vector
    /// (D ≥ 2) so the MPI halo copies get them from their owners.
    #[allow(clippy::too_many_arguments)]
    fn smooth_curvature<K: Kernel<D>, F: FnMut(&mut [Vector<D>])>(
        &mut self,
        kernel: &K,
        pairs: &PairList,
        pos: &[Vector<D>],
        phase: &[u8],
        sigma: &[Real],
        n_real: usize,
        ghost_source: &[u32],
        exchange: &mut F,
    ) {
        let n = pos.len();
        let h = kernel.h();
        let packed = &mut self.packed;
        packed.clear();
        packed.extend((0..n).map(|i| {
            let mut v = [0.0; D];
            v[0] = self.curvature[i];
            v[1] = self.magnitude[i] * h;
            v
        }));
        exchange(packed);
        for (g, &src) in ghost_source.iter().enumerate() {
            packed[n_real + g] = packed[src as usize];
        }
        // κ = 0 exactly marks a particle without a curvature (unresolved, or no resolved
        // neighbours); it neither receives nor gives.
        let w0 = kernel.w(0.0);
        let (num, den) = (&mut self.numerator, &mut self.denominator);
        num.resize(n, 0.0);
        den.resize(n, 0.0);
        for i in 0..n {
            let [k, a] = [packed[i][0], packed[i][1]];
            let self_weight = if k != 0.0 { w0 / sigma[i] * a } else { 0.0 };
            num[i] = self_weight * k;
            den[i] = self_weight;
        }
        for &[i, j] in self.interface.band(pairs) {
            let (i, j) = (i as usize, j as usize);
            let ([ki, ai], [kj, aj]) = ([packed[i][0], packed[i][1]], [packed[j][0], packed[j][1]]);
            if ki == 0.0 || kj == 0.0 {
                continue;
            }
            let s = if phase[i] == phase[j] { 1.0 } else { -1.0 };
            let r: Vector<D> = std::array::from_fn(|d| pos[i][d] - pos[j][d]);
            let w = kernel.w(norm(&r));
            let wj = w / sigma[j] * aj;
            num[i] += s * wj * kj;
            den[i] += wj;
            if pairs.symmetric {
                let wi = w / sigma[i] * ai;
                num[j] += s * wi * ki;
                den[j] += wi;
            }
        }
        for i in 0..n_real {
            if self.curvature[i] != 0.0 {
                self.curvature[i] = num[i] / den[i];
            }
        }
    }

    /// Step 1 of the module doc, the correction: g_i ← L_i⁻¹ g_i with
    /// L_i = −Σ_j V_j F_ij r_ij ⊗ r_ij over every neighbour j (fluid of any phase and wall) of
    /// the owned particles with a nonzero force gradient; where L_i is ill-conditioned
    /// ([`MOMENT_CONDITION`]) or not positive in trace, g_i is left as it is.
    fn renormalize_force_grad<K: Kernel<D>>(
        &mut self,
        kernel: &K,
        pairs: &PairList,
        pos: &[Vector<D>],
        sigma: &[Real],
        n_real: usize,
    ) {
        let n = pos.len();
        let flag = &mut self.renormalize;
        flag.clear();
        // Only the particles that get a force (κ ≠ 0, which implies a resolved normal).
        flag.extend(
            (0..n)
                .map(|i| i < n_real && self.curvature[i] != 0.0 && self.force_grad[i] != [0.0; D]),
        );
        if !flag.iter().any(|&f| f) {
            return;
        }
        let l = &mut self.moment;
        l.clear();
        l.resize(n, [[0.0; D]; D]);
        // Every pair of a flagged particle: the whole fluid list (which holds the fluid–wall
        // pairs too), each pair tested on its two flags.
        for &[i, j] in &pairs.fluid {
            let (i, j) = (i as usize, j as usize);
            let (fi, fj) = (flag[i], pairs.symmetric && flag[j]);
            if !(fi || fj) {
                continue;
            }
            let r: Vector<D> = std::array::from_fn(|d| pos[i][d] - pos[j][d]);
            let f = kernel.grad_factor(norm(&r));
            // L is symmetric: the upper triangle only, mirrored below.
            if fi {
                let (c, li) = (-f / sigma[j], &mut l[i]);
                for a in 0..D {
                    for b in a..D {
                        li[a][b] += c * r[a] * r[b];
                    }
                }
            }
            if fj {
                let (c, lj) = (-f / sigma[i], &mut l[j]);
                for a in 0..D {
                    for b in a..D {
                        lj[a][b] += c * r[a] * r[b];
                    }
                }
            }
        }
        for i in 0..n_real {
            if !flag[i] || trace(&l[i]) <= 0.0 {
                continue;
            }
            for a in 1..D {
                for b in 0..a {
                    l[i][a][b] = l[i][b][a];
                }
            }
            if let Some(inv) = inverse(&l[i]) {
                let g = self.force_grad[i];
                self.force_grad[i] =
                    std::array::from_fn(|a| (0..D).map(|b| inv[a][b] * g[b]).sum());
            }
        }
    }

    /// Step 5 of the module doc: the moment M_i and the normal-difference tensor T_i of the
    /// tensor divergence.
    fn divergence<K: Kernel<D>>(
        &mut self,
        kernel: &K,
        pairs: &PairList,
        pos: &[Vector<D>],
        phase: &[u8],
        sigma: &[Real],
    ) {
        let n = pos.len();
        for v in [&mut self.moment, &mut self.normal_grad] {
            v.clear();
            v.resize(n, [[0.0; D]; D]);
        }
        for &[i, j] in self.interface.band(pairs) {
            let (i, j) = (i as usize, j as usize);
            if !(self.resolved[i] && self.resolved[j]) {
                continue;
            }
            let s = if phase[i] == phase[j] { 1.0 } else { -1.0 };
            let r: Vector<D> = std::array::from_fn(|d| pos[i][d] - pos[j][d]);
            let f = kernel.grad_factor(norm(&r));
            let (ni, nj) = (&self.normal[i], &self.normal[j]);
            let dn: Vector<D> = std::array::from_fn(|d| ni[d] - s * nj[d]);
            let (vi, vj) = (1.0 / sigma[i], 1.0 / sigma[j]);
            let ci = vj * f;
            let (m, t) = (&mut self.moment[i], &mut self.normal_grad[i]);
            for a in 0..D {
                for b in 0..D {
                    m[a][b] += ci * r[a] * r[b];
                    t[a][b] += ci * dn[a] * r[b];
                }
            }
            if pairs.symmetric {
                // (n̂_j − s n̂_i) ⊗ (−r) = s (n̂_i − s n̂_j) ⊗ r for s = ±1.
                let cj = vi * f;
                let (m, t) = (&mut self.moment[j], &mut self.normal_grad[j]);
                for a in 0..D {
                    for b in 0..D {
                        m[a][b] += cj * r[a] * r[b];
                        t[a][b] += cj * s * dn[a] * r[b];
                    }
                }
            }
        }
    }
}
