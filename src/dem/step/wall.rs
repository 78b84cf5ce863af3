//! Stage 2: particle–wall contact forces, one slot per wall candidate, in
//! parallel; the touching, non-adhesive candidates through the batched
//! kernel.

use super::batch::with_batch;
use crate::dem::contact::batch::{LANES, LaneBatch};
use crate::dem::contact::{ContactHistory, ContactKinematics, evaluate};
use crate::dem::dim::{Dim, Vector};
use crate::dem::material::PairTable;
use crate::dem::neighbour::WallPair;
use crate::dem::par::{ChunksMut, PARALLEL_MIN_WALLS, Team};
use crate::dem::particles::Particles;
use crate::geometry::wall::Wall;

/// One wall candidate's contribution, written by the wall stage and
/// summed by the gather: the force and torque on the particle (zero when
/// apart).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct WallSlot<D: Dim> {
    pub(super) force: D::V,
    pub(super) torque: D::A,
}

/// Wall candidates per item of the wall loop (a multiple of [`LANES`]).
const WALL_ITEM: usize = 8 * LANES;

/// What every item of the wall pass reads.
pub(super) struct WallStage<'a, D: Dim> {
    pub(super) p: &'a Particles<D>,
    pub(super) table: &'a PairTable,
    pub(super) walls: &'a [Wall<D::V>],
    pub(super) t: f64,
    /// The walls move at their mid-step velocity (as the particles do).
    pub(super) t_mid: f64,
    pub(super) dt: f64,
    pub(super) inv_dt: f64,
}

impl<D: Dim> WallStage<'_, D> {
    /// Up to [`LANES`] particle–wall candidates: the touching, non-adhesive
    /// ones through the batched kernel, the rest one by one; each
    /// candidate's history updated and its slot written (zero when apart).
    #[inline]
    fn lanes(
        &self,
        batch: &mut LaneBatch,
        cands: &[WallPair],
        hist: &mut [ContactHistory<D::V>],
        slots: &mut [WallSlot<D>],
    ) {
        let (p, t, dt) = (self.p, self.t, self.dt);
        for (k, ((q, h), slot)) in cands
            .iter()
            .zip(hist.iter_mut())
            .zip(slots.iter_mut())
            .enumerate()
        {
            let i = q.particle as usize;
            let wall = &self.walls[q.wall as usize];
            let r = p.radius[i];
            let prox = wall.proximity(p.pos[i], t);
            if !wall.present(t) || (!h.active && prox.distance > r) {
                // An inactive history is the default already (a contact
                // that breaks is reset), so it is written only when a wall
                // that is gone leaves an active one.
                if h.active {
                    *h = Default::default();
                }
                *slot = WallSlot::default();
                continue;
            }
            let overlap = r - prox.distance;
            let n = prox.normal;
            let lever = prox.distance;
            let vc = p.vel[i] + D::cross_av(p.omega[i], n * lever) - wall.velocity_at(self.t_mid);
            let vt = vc - n * vc.dot(n);
            let kin = ContactKinematics {
                normal: n,
                overlap,
                d_overlap: vc.dot(n) * dt,
                d_delta_t: vt * dt,
                r_star: r,
                m_star: p.mass[i],
                dt,
                inv_dt: self.inv_dt,
            };
            let pc = self
                .table
                .particle_wall(p.material[i] as usize, wall.material);
            if overlap > 0.0 && !pc.adhesive() {
                // Touching, not adhesive: to the batch (a contact that
                // forms now starts from a fresh history, as in `evaluate`).
                if !h.active {
                    *h = ContactHistory {
                        active: true,
                        ..Default::default()
                    };
                }
                batch.push(k as u32, lever, &kin, pc, h);
                continue;
            }
            let cf = evaluate(&kin, pc, h);
            *slot = WallSlot {
                force: cf.on_first,
                torque: D::cross_vv(n * lever, cf.tangential_on_first),
            };
        }
        batch.run::<D::V>();
        for l in 0..batch.len {
            let k = batch.index[l] as usize;
            batch.history(l, &mut hist[k]);
            let (force, tangential) = batch.forces::<D::V>(l);
            slots[k] = WallSlot {
                force,
                torque: D::cross_vv(batch.normal::<D::V>(l) * batch.aux[l], tangential),
            };
        }
    }

    /// The stage: every candidate of `cands` (with its history in `hist`)
    /// into its slot of `slots`, in items of [`WALL_ITEM`] candidates on
    /// `team`.
    pub(super) fn run(
        &self,
        team: &Team,
        cands: &[WallPair],
        hist: &mut [ContactHistory<D::V>],
        slots: &mut [WallSlot<D>],
    ) {
        let wall_cands = cands;
        team.for_chunks(
            (
                ChunksMut::new(hist, WALL_ITEM),
                ChunksMut::new(slots, WALL_ITEM),
            ),
            2 * PARALLEL_MIN_WALLS / WALL_ITEM,
            |c, (hist, slots)| {
                let cands = &wall_cands[c * WALL_ITEM..c * WALL_ITEM + hist.len()];
                let lanes = cands
                    .chunks(LANES)
                    .zip(hist.chunks_mut(LANES))
                    .zip(slots.chunks_mut(LANES));
                for ((cands, hist), slots) in lanes {
                    with_batch(None, None, |batch| self.lanes(batch, cands, hist, slots));
                }
            },
        );
    }
}
