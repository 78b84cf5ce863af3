//! Stage 6, the move: the leapfrog update of each particle ([`Leapfrog`],
//! the one code that moves particles), run in a pass of its own
//! ([`leapfrog`]) or by the gather as soon as a particle is summed
//! ([`FusedMove`]), and what a move found for the next step's rebuild
//! decision ([`Moves`], built in one place, [`Moves::after`]).

use crate::dem::dim::{Dim, Vector};
use crate::dem::par::{ChunksMut, PARALLEL_MIN, SharedSlice, Team};
use crate::dem::world::{StepError, World};
use crate::geometry::periodic::PeriodicAxis;
use std::sync::atomic::{AtomicBool, Ordering};

/// Stage 6's update of one particle, the leapfrog
/// v(t+Δt/2) = v(t−Δt/2) + a(t)Δt, x(t+Δt) = x(t) + v(t+Δt/2)Δt and the
/// same for spin: one code for the integration's own pass and for the
/// pipeline's, so that both give the same bits.
#[derive(Debug, Clone, Copy)]
pub(super) struct Leapfrog<D: Dim> {
    dt: f64,
    gravity: D::V,
    periodic: Option<PeriodicAxis>,
}

impl<D: Dim> Leapfrog<D> {
    pub(super) fn of(w: &World<D>) -> Self {
        Leapfrog {
            dt: w.dt,
            gravity: w.gravity,
            periodic: w.periodic,
        }
    }

    /// Move one particle by force `f` and torque `tq` (with its inverse
    /// mass and inertia); true if its position or velocity is then not
    /// finite.
    #[inline(always)]
    pub(super) fn update(
        &self,
        (v, x, om): (&mut D::V, &mut D::V, &mut D::A),
        (f, tq): (D::V, D::A),
        (im, ii): (f64, f64),
    ) -> bool {
        let (dt, g) = (self.dt, self.gravity);
        *v += f * (im * dt) + g * dt;
        *x += *v * dt;
        *om += tq * (ii * dt);
        if let Some(per) = &self.periodic {
            per.wrap(x);
        }
        !(x.is_finite() && v.is_finite())
    }
}

/// A sum item's particles (its owned ones), moved as soon as each is
/// summed (see [`Stepper::forces_and_move`](super::Stepper::forces_and_move)): their moving state, their
/// constants and their places at the last rebuild.
pub(super) struct Moving<'a, D: Dim> {
    pub(super) step: &'a Leapfrog<D>,
    pub(super) vel: &'a mut [D::V],
    pub(super) pos: &'a mut [D::V],
    pub(super) omega: &'a mut [D::A],
    pub(super) inv_mass: &'a [f64],
    pub(super) inv_inertia: &'a [f64],
    pub(super) ref_pos: &'a [D::V],
}

/// What the last move found: whether a particle then lay more than half
/// the skin from where it was at the last rebuild of lists `generation`,
/// every particle tested as it was moved (in registers), so that the next
/// step need not read every position again to decide on a rebuild (at
/// 195,000 particles a pass over 9 MB that a second thread hardly
/// shortens). It holds for the step count and particle count it names.
#[derive(Debug, Clone, Copy)]
pub(super) struct Moves {
    generation: u64,
    step: u64,
    particles: usize,
    pub(super) far: bool,
}

impl Moves {
    /// Whether the record is for the world as it now is.
    pub(super) fn holds<D: Dim>(&self, w: &World<D>) -> bool {
        self.generation == w.neighbours.generation()
            && self.step == w.step
            && self.particles == w.particles.len()
    }

    /// What a move of `w`'s owned particles found, `far` (whether one
    /// passed half the skin), if each was tested as it moved (`tested`);
    /// `w` as it was before the move advanced its time.
    pub(super) fn after<D: Dim>(w: &World<D>, tested: bool, far: bool) -> Option<Self> {
        tested.then(|| Moves {
            generation: w.neighbours.generation(),
            step: w.step + 1,
            particles: w.particles.owned,
            far,
        })
    }
}

/// What the gather needs to move each particle as soon as it is summed
/// (see [`Stepper::forces_and_move`](super::Stepper::forces_and_move)):
/// the step (none when the particles are moved in a pass of their own),
/// the moving state, shared with the pair tasks that read it, the
/// particles' constants and their places at the last rebuild.
pub(super) struct FusedMove<'a, D: Dim> {
    pub(super) step: Option<Leapfrog<D>>,
    pub(super) pos: SharedSlice<'a, D::V>,
    pub(super) vel: SharedSlice<'a, D::V>,
    pub(super) omega: SharedSlice<'a, D::A>,
    pub(super) inv_mass: &'a [f64],
    pub(super) inv_inertia: &'a [f64],
    pub(super) ref_pos: &'a [D::V],
    pub(super) owned: usize,
}

impl<D: Dim> FusedMove<'_, D> {
    /// The owned ones of particles `base..base + len` (one sum item's),
    /// to move, if the step moves them.
    ///
    /// # Safety
    /// Every pair of these particles is evaluated, and no other item
    /// reads or writes their moving state while the result lives.
    #[inline(always)]
    pub(super) unsafe fn moving(&self, base: usize, len: usize) -> Option<Moving<'_, D>> {
        let run = base..(base + len).min(self.owned).max(base);
        // SAFETY: (par 4b, 4c) this item alone touches these particles
        // now (the caller's contract).
        self.step.as_ref().map(|step| unsafe {
            Moving {
                step,
                vel: self.vel.range_mut(run.clone()),
                pos: self.pos.range_mut(run.clone()),
                omega: self.omega.range_mut(run.clone()),
                inv_mass: &self.inv_mass[run.clone()],
                inv_inertia: &self.inv_inertia[run.clone()],
                ref_pos: &self.ref_pos[run.clone()],
            }
        })
    }
}

/// Stage 6 as a pass of its own: the leapfrog update of every owned
/// particle, on `team`. Returns whether a moved particle's state is then
/// not finite, and what the move found (see [`Moves`]).
pub(super) fn leapfrog<D: Dim>(team: &Team, w: &mut World<D>) -> (bool, Option<Moves>) {
    let step = Leapfrog::of(w);
    // In vacuum the fluid force is zero throughout: it is not read (one
    // stream fewer in a stage that is bound by memory traffic).
    let gas = w.gas.is_some();
    let p = &mut w.particles;
    let owned = p.owned;
    // Each particle tested against the lists as it moves (see `Moves`),
    // if they are built for these particles.
    let nl = &w.neighbours;
    let tested = nl.built && nl.ref_pos.len() == owned && owned == p.len();
    let (ref_pos, reach) = (&nl.ref_pos[..], nl.reach(&w.periodic));
    let any_far = AtomicBool::new(false);
    let (vel, pos, omega) = (
        &mut p.vel[..owned],
        &mut p.pos[..owned],
        &mut p.omega[..owned],
    );
    let (force, torque) = (&p.force[..owned], &p.torque[..owned]);
    let (inv_mass, inv_inertia) = (&p.inv_mass[..owned], &p.inv_inertia[..owned]);
    let fluid = gas.then(|| &p.fluid_force[..owned]);
    // In runs of particles with the arrays as local slices: the update
    // is then a plain loop body (a zip of eight parallel iterators cost
    // a third more instructions per particle).
    const RUN: usize = 1024;
    let any_bad = AtomicBool::new(false);
    team.for_chunks(
        (
            ChunksMut::new(vel, RUN),
            ChunksMut::new(pos, RUN),
            ChunksMut::new(omega, RUN),
        ),
        2 * PARALLEL_MIN / RUN,
        |c, (vel, pos, omega)| {
            let range = c * RUN..c * RUN + vel.len();
            let (force, torque) = (&force[range.clone()], &torque[range.clone()]);
            let (inv_mass, inv_inertia) = (&inv_mass[range.clone()], &inv_inertia[range.clone()]);
            let ref_pos = tested.then(|| &ref_pos[range.clone()]);
            let fluid = fluid.map(|ff| &ff[range]);
            let (mut bad, mut far) = (false, false);
            for k in 0..vel.len() {
                let f = match fluid {
                    Some(ff) => force[k] + ff[k],
                    None => force[k],
                };
                bad |= step.update(
                    (&mut vel[k], &mut pos[k], &mut omega[k]),
                    (f, torque[k]),
                    (inv_mass[k], inv_inertia[k]),
                );
                if let Some(r) = ref_pos {
                    far |= reach.passed(r[k], pos[k]);
                }
            }
            if bad {
                any_bad.store(true, Ordering::Relaxed);
            }
            if far {
                any_far.store(true, Ordering::Relaxed);
            }
        },
    );
    let far = any_far.into_inner();
    (any_bad.into_inner(), Moves::after(w, tested, far))
}

/// The end of stage 6: time advances; an error names the particle
/// with the lowest id (whatever the storage order) whose state is not
/// finite, looked for only when `any_bad`.
pub(super) fn moved<D: Dim>(w: &mut World<D>, any_bad: bool) -> Result<(), StepError> {
    w.time = (w.step + 1) as f64 * w.dt;
    w.step += 1;
    let p = &w.particles;
    let bad = if any_bad {
        (0..p.owned)
            .filter(|&i| !(p.pos[i].is_finite() && p.vel[i].is_finite()))
            .map(|i| p.id[i])
            .min()
    } else {
        None
    };
    if let Some(id) = bad {
        return Err(StepError::NonFinite {
            id,
            time: w.time,
            step: w.step,
        });
    }
    Ok(())
}
