//! The stepper's bits: the pair modes, the bands and the ring, the fused
//! move, the rebuild decision and the batched kernel all change none.

use super::pair::{pair_kinematics, same_body};
use super::*;
use crate::bench::BenchConfig;
use crate::case::Dimension;
use crate::dem::contact::batch::{LANES, LaneBatch, Path};
use crate::dem::contact::{ContactHistory, evaluate};
use crate::dem::dim::Dim3;
use crate::dem::pair_history::PairHistories;
use crate::geometry::periodic::separation;
use glam::DVec3;

/// The sparse and the dense pair modes give the same bits, whatever
/// the state: a flowing block whose touching share starts high and
/// falls below the switch, stepped always sparse, always dense and
/// adaptively (which then switches).
#[test]
fn sparse_and_dense_pair_modes_agree_bitwise() {
    let cfg = BenchConfig::for_particles(Dimension::Three, 1000, true);
    // One size (the sparse mode's shortcut for one reach), and sizes
    // varied by up to 1 % (each pair's own radii).
    for spread in [0.0, 0.005] {
        check_modes_agree(&cfg, spread);
    }
}

fn check_modes_agree(cfg: &BenchConfig, spread: f64) {
    let digest = |mode: Option<bool>| {
        let mut w = cfg.world::<Dim3>();
        for (k, r) in w.particles.radius.iter_mut().enumerate() {
            *r *= 1.0 + spread * (k % 3) as f64;
        }
        let mut stepper = Stepper::new();
        if let Some(sparse) = mode {
            stepper.force_mode(sparse);
        }
        let mut modes = [false; 2];
        for _ in 0..400 {
            stepper.step(&mut w).unwrap();
            modes[usize::from(stepper.sparse)] = true;
        }
        (w.state_digest(), modes)
    };
    let (adaptive, modes) = digest(None);
    assert_eq!(modes, [true, true], "the adaptive run used both modes");
    assert_eq!(digest(Some(true)).0, adaptive);
    assert_eq!(digest(Some(false)).0, adaptive);
}

/// The banded schedule with its ring of slots gives the same bits as
/// one pass over all pairs, then all particles, then the move: a
/// flowing block (rebuilt, dense then sparse) stepped in bands of 1024
/// pairs, on one, two and three threads, with the particles moved in
/// the pipeline and not, and in one band on one thread, moved after.
#[test]
fn bands_and_slot_ring_change_no_bit() {
    let cfg = BenchConfig::for_particles(Dimension::Three, 3000, true);
    let run = |band_pairs: usize, threads: usize, fused: bool| {
        let mut w = cfg.world::<Dim3>();
        let mut stepper = Stepper::new();
        stepper.set_band_pairs(band_pairs);
        let (mut banded, mut modes) = (0, [false; 2]);
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        for _ in 0..700 {
            pool.install(|| advance(&mut stepper, &mut w, fused))
                .unwrap();
            let b = &stepper.bands;
            if b.count() > 1 {
                assert!(
                    b.slots < w.neighbours.pairs.len(),
                    "a ring, not a slot per pair"
                );
                assert_eq!(stepper.pair_slots.len(), b.slots);
                banded += 1;
                modes[usize::from(stepper.sparse)] = true;
            }
        }
        (w.state_digest(), banded, modes, w.neighbours.rebuilds)
    };
    let (one, one_banded, _, _) = run(1 << 40, 1, false);
    // The band pipeline on one thread, and on two and three, where its
    // items wait for one another, with the particles moved in it
    // (`step` in vacuum) and in a pass of their own.
    for threads in [1, 2, 3] {
        for fused in [true, false] {
            let (bands, banded, modes, rebuilds) = run(TASK_PAIRS, threads, fused);
            assert_eq!(one_banded, 0);
            assert_eq!(banded, 700, "every step ran in bands");
            assert_eq!(modes, [true, true], "in both pair modes");
            assert!(rebuilds > 1, "across rebuilds: {rebuilds}");
            assert_eq!(
                bands, one,
                "{threads} threads, moved in the pipeline: {fused}"
            );
        }
    }
}

/// One step in vacuum, the particles moved in the force pipeline
/// (`fused`) or in a pass of their own.
fn advance(stepper: &mut Stepper<Dim3>, w: &mut World<Dim3>, fused: bool) -> Result<(), StepError> {
    if fused {
        stepper.forces_and_move(w)
    } else {
        stepper.compute_forces(w);
        stepper.integrate(w)
    }
}

/// The rebuild decision from what the last move found is the full
/// scan's, step after step, with the particles moved in the force
/// pipeline and in a pass of their own: a flowing block that rebuilds.
/// A stepper told to forget reads the positions again.
#[test]
fn the_last_move_decides_as_the_scan() {
    let cfg = BenchConfig::for_particles(Dimension::Three, 3000, true);
    for fused in [true, false] {
        let mut w = cfg.world::<Dim3>();
        let mut stepper = Stepper::new();
        let (mut held, mut far) = (0, 0);
        for _ in 0..700 {
            if let Some(m) = stepper.moves.filter(|m| m.holds(&w)) {
                let (nl, p) = (&w.neighbours, &w.particles);
                let scan = nl.needs_rebuild(p, &w.walls, w.time, &w.periodic);
                let stale = nl.stale(p, &w.walls, w.time);
                assert_eq!(m.far || stale, scan, "step {}, fused: {fused}", w.step);
                held += 1;
                far += usize::from(m.far);
            }
            advance(&mut stepper, &mut w, fused).unwrap();
        }
        assert!(
            held >= 699 && far >= 2,
            "held {held}, far {far}, fused: {fused}"
        );
        // Particles moved by hand, by a skin: the next step rebuilds.
        let skin = w.neighbours.skin;
        for x in &mut w.particles.pos {
            x.x += skin;
        }
        stepper.forget_moves();
        let rebuilds = w.neighbours.rebuilds;
        stepper.step(&mut w).unwrap();
        assert_eq!(w.neighbours.rebuilds, rebuilds + 1);
    }
}

/// A particle whose state is not finite after a step is named, the
/// one with the lowest id, the same whether the particles are moved
/// in the force pipeline or in a pass of their own.
#[test]
fn a_non_finite_particle_is_named() {
    let cfg = BenchConfig::for_particles(Dimension::Three, 1000, true);
    let named = |fused: bool| {
        let mut w = cfg.world::<Dim3>();
        let mut stepper = Stepper::new();
        stepper.step(&mut w).unwrap();
        // Two particles far apart in storage (their neighbours' forces
        // turn non-finite with them).
        let n = w.particles.len();
        w.particles.vel[10].x = f64::NAN;
        w.particles.vel[n - 10].y = f64::INFINITY;
        let got = advance(&mut stepper, &mut w, fused);
        let Err(StepError::NonFinite { id, step, .. }) = got else {
            panic!("fused: {fused}: {got:?}");
        };
        assert_eq!(step, 2);
        let p = &w.particles;
        let bad: Vec<u64> = (0..n)
            .filter(|&i| !(p.pos[i].is_finite() && p.vel[i].is_finite()))
            .map(|i| p.id[i])
            .collect();
        assert!(bad.len() >= 2, "{bad:?}");
        assert_eq!(Some(&id), bad.iter().min(), "fused: {fused}");
        (id, w.state_digest())
    };
    assert_eq!(named(true), named(false));
}

/// The packing of the histories changes no bit: a flowing block
/// (rebuilt, dense then sparse, in several bands) stepped as it comes,
/// and with its histories unpacked and packed again before every step
/// (which drops the records of contacts that just broke), ends in the
/// same state.
#[test]
fn packing_of_the_histories_changes_no_bit() {
    let cfg = BenchConfig::for_particles(Dimension::Three, 3000, true);
    let run = |repack: bool| {
        let mut w = cfg.world::<Dim3>();
        let mut stepper = Stepper::new();
        stepper.set_band_pairs(TASK_PAIRS);
        let (mut dropped, mut modes) = (0, [false; 2]);
        for _ in 0..500 {
            if repack {
                let h = &mut w.neighbours.pair_hist;
                let packed = PairHistories::from_aligned(&h.to_aligned());
                dropped += h.count() - packed.count();
                *h = packed;
            }
            stepper.step(&mut w).unwrap();
            modes[usize::from(stepper.sparse)] = true;
        }
        (w.state_digest(), dropped, w.neighbours.rebuilds, modes)
    };
    let (plain, _, rebuilds, modes) = run(false);
    let (repacked, dropped, _, _) = run(true);
    assert!(rebuilds > 2, "rebuilt during the run: {rebuilds}");
    assert_eq!(modes, [true, true], "in both pair modes");
    assert!(dropped > 0, "records of broken contacts were dropped");
    assert_eq!(plain, repacked);
}

/// The pair stage's new histories are, bit for bit, what `evaluate`
/// gives each listed pair from its old one, in a flowing block of two
/// materials, one adhesive: its A–A pairs are evaluated at once and
/// written between the batched A–B and B–B ones of the same region,
/// so the packed store sees interleaved writes, contacts forming and
/// breaking (and JKR contacts held apart), regions whose records grow
/// in number, across rebuilds and in both pair modes.
#[test]
fn pair_stage_histories_match_evaluate_with_an_adhesive_material() {
    let cfg = BenchConfig::for_particles(Dimension::Three, 3000, true);
    let mut case = cfg.case();
    let mut sticky = case.materials[0].clone();
    sticky.name = "sticky".into();
    sticky.surface_energy = 0.2;
    case.materials.push(sticky);
    for (k, q) in case.particles.iter_mut().enumerate() {
        // Along the lattice's first axis A–B pairs, along the others
        // A–A and B–B.
        if k % 2 == 0 {
            q.material = 1;
        }
    }
    let bench = cfg.world::<Dim3>();
    let mut w = World::<Dim3>::from_case(&case);
    (w.dt, w.neighbours.skin) = (bench.dt, bench.neighbours.skin);
    let mut stepper = Stepper::new();
    stepper.set_band_pairs(TASK_PAIRS);
    let (mut modes, mut active) = ([false; 2], [0usize; 2]);
    for step in 0..500 {
        if step % 5 == 0 {
            // The lists this step's pair stage will use.
            let (t, periodic) = (w.time, w.periodic);
            if w.neighbours
                .needs_rebuild(&w.particles, &w.walls, t, &periodic)
            {
                w.neighbours
                    .rebuild(&mut w.particles, &w.walls, t, &periodic);
            }
            // At every other check, two pairs in five start afresh (a
            // state as valid as any for this comparison): in a dense
            // bed, a region's records then grow in number during the
            // pass, and its writes overtake the reads not yet done.
            let mut want = w.neighbours.pair_hist.to_aligned();
            if step % 10 == 5 {
                for (k, h) in want.iter_mut().enumerate() {
                    if k % 5 < 2 {
                        *h = ContactHistory::default();
                    }
                }
                w.neighbours.pair_hist = PairHistories::from_aligned(&want);
            }
            let (p, nl) = (&w.particles, &w.neighbours);
            let (dt, inv_dt) = (w.dt, 1.0 / w.dt);
            for (q, h) in nl.pairs.iter().zip(want.iter_mut()) {
                let (i, j) = (q.first as usize, q.second as usize);
                let d = separation(&w.periodic, p.pos[i], p.pos[j]);
                let kin = pair_kinematics::<Dim3>(p, &Motion::of(p), i, j, d, dt, inv_dt);
                let pc = w
                    .table
                    .particle_particle(p.material[i] as usize, p.material[j] as usize);
                evaluate(&kin, pc, h);
                if h.active {
                    active[usize::from(pc.adhesive())] += 1;
                }
            }
            let rebuilds = w.neighbours.rebuilds;
            stepper.compute_forces(&mut w);
            assert_eq!(w.neighbours.rebuilds, rebuilds, "the same lists");
            let got = w.neighbours.pair_hist.to_aligned();
            for (k, (g, e)) in got.iter().zip(&want).enumerate() {
                // Debug prints every f64 exactly (and −0 as −0).
                assert_eq!(format!("{g:?}"), format!("{e:?}"), "step {step}, pair {k}");
            }
            modes[usize::from(stepper.sparse)] = true;
            stepper.couple_gas(&mut w);
            stepper.integrate(&mut w).unwrap();
        } else {
            stepper.step(&mut w).unwrap();
        }
    }
    assert!(
        w.neighbours.rebuilds > 2,
        "rebuilt: {}",
        w.neighbours.rebuilds
    );
    assert_eq!(modes, [true, true], "in both pair modes");
    assert!(
        active.iter().all(|&a| a > 1000),
        "active contacts checked, not adhesive / adhesive: {active:?}"
    );
}

/// The pair loop's batch path (kinematics formed in the kernel) gives
/// bitwise what `pair_kinematics` + `evaluate` give, for every candidate
/// pair of a flowing lattice (contacts loading, unloading, forming and
/// breaking, pairs apart), with every kernel variant the CPU has, and
/// with R* and m* formed per pair or set once for the one body size
/// (`LaneBatch::use_bodies`).
#[test]
fn batched_pairs_match_evaluate_bitwise() {
    let cfg = BenchConfig::for_particles(Dimension::Three, 1000, true);
    let mut w = cfg.world::<Dim3>();
    let mut stepper = Stepper::new();
    let body = same_body(&w.particles);
    assert!(body.is_some(), "the bench powder is of one size");
    let mut checked = [0usize; 2];
    for step in 0..60 {
        stepper.step(&mut w).unwrap();
        if step % 10 != 9 {
            continue;
        }
        let (p, nl) = (&w.particles, &w.neighbours);
        let (dt, inv_dt) = (w.dt, 1.0 / w.dt);
        for (path, body) in Path::available().flat_map(|p| [(p, None), (p, body)]) {
            let aligned = nl.pair_hist.to_aligned();
            for (pairs, hist) in nl.pairs.chunks(LANES).zip(aligned.chunks(LANES)) {
                let mut b = LaneBatch::default();
                b.use_bodies(body);
                for (k, (q, h)) in pairs.iter().zip(hist).enumerate() {
                    let (i, j) = (q.first as usize, q.second as usize);
                    let d = separation(&w.periodic, p.pos[i], p.pos[j]);
                    let pc = w.table.particle_particle(0, 0);
                    b.push_pair(
                        k as u32,
                        d,
                        [p.vel[i], p.vel[j]],
                        [p.omega[i], p.omega[j]],
                        [p.radius[i], p.radius[j]],
                        [p.mass[i], p.mass[j]],
                        pc,
                        h,
                    );
                }
                b.run_pairs_on::<DVec3>(dt, inv_dt, path);
                for l in 0..b.len {
                    let q = &pairs[l];
                    let (i, j) = (q.first as usize, q.second as usize);
                    let d = separation(&w.periodic, p.pos[i], p.pos[j]);
                    let kin = pair_kinematics::<Dim3>(p, &Motion::of(p), i, j, d, dt, inv_dt);
                    let pc = w.table.particle_particle(0, 0);
                    let mut want = hist[l];
                    let cf = evaluate(&kin, pc, &mut want);
                    assert_eq!(b.aux[l].to_bits(), (0.5 * kin.overlap).to_bits());
                    assert_eq!(b.overlap(l).to_bits(), kin.overlap.to_bits());
                    if kin.overlap > 0.0 {
                        let mut got = hist[l];
                        got.active = true;
                        b.history(l, &mut got);
                        // Debug prints every f64 exactly (and −0 as −0).
                        assert_eq!(format!("{got:?}"), format!("{want:?}"), "{path:?} {body:?}");
                        let bits = |v: DVec3| v.to_array().map(f64::to_bits);
                        let (force, _) = b.forces::<DVec3>(l);
                        assert_eq!(bits(force), bits(cf.on_first), "{path:?} {body:?}");
                        let moment = Dim3::cross_vv(kin.normal, cf.tangential_on_first);
                        assert_eq!(bits(b.moment(l)), bits(moment), "{path:?} {body:?}");
                        checked[0] += 1;
                    } else {
                        let k2 = b.kinematics::<DVec3>(l);
                        assert_eq!(k2.normal, kin.normal);
                        assert_eq!(k2.d_delta_t, kin.d_delta_t);
                        assert_eq!(k2.d_overlap.to_bits(), kin.d_overlap.to_bits());
                        assert_eq!(k2.r_star.to_bits(), kin.r_star.to_bits());
                        assert_eq!(k2.m_star.to_bits(), kin.m_star.to_bits());
                        checked[1] += 1;
                    }
                }
            }
        }
    }
    assert!(
        checked.iter().all(|&c| c > 100),
        "touching / apart: {checked:?}"
    );
}
