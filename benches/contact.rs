//! Micro-benchmarks of the contact loop's parts: the contact law (the
//! scalar `evaluate` against each compiled variant of the batch kernel, on
//! the same touching contacts) and the neighbour rebuild of the sc_settle
//! block. `cargo bench --bench contact`.

use criterion::{Criterion, criterion_group, criterion_main};
use diefill::bench::BenchConfig;
use diefill::case::Dimension;
use diefill::dem::contact::batch::{LANES, LaneBatch, Path};
use diefill::dem::contact::thornton_yin::{TangentialHistory, TangentialState};
use diefill::dem::contact::{ContactHistory, ContactKinematics, evaluate};
use diefill::dem::dim::Dim3;
use diefill::dem::material::PairConstants;
use glam::DVec3;
use std::hint::black_box;

/// `LANES` touching sphere contacts with histories in every state, about
/// as a settled bed has them.
fn contacts() -> Vec<(
    ContactKinematics<DVec3>,
    PairConstants,
    ContactHistory<DVec3>,
)> {
    let mut s = 0x5eedu64;
    let mut rnd = move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let pc = PairConstants {
        e_star: 4.78e9,
        g_star: 1.8e9,
        friction: 0.3,
        surface_energy: 0.0,
        beta: 0.03,
    };
    (0..LANES)
        .map(|k| {
            let n = DVec3::new(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5).normalize();
            let t = n.any_orthonormal_vector();
            let overlap = 1e-8 * (1.0 + rnd());
            let r_star = 5e-5;
            let fn_ = 4.0 / 3.0 * pc.e_star * (r_star * overlap).sqrt() * overlap;
            let state = match k % 3 {
                0 => TangentialState::Loading,
                1 => TangentialState::Unloading,
                _ => TangentialState::Reloading,
            };
            let kin = ContactKinematics {
                normal: n,
                overlap,
                d_overlap: 1e-11 * (rnd() - 0.5),
                d_delta_t: t * (1e-10 * (rnd() - 0.5)),
                r_star,
                m_star: 2e-9,
                dt: 1e-7,
                inv_dt: 1e7,
            };
            let h = ContactHistory {
                active: true,
                peeled: false,
                normal_force: fn_ * (1.0 + 0.01 * (rnd() - 0.5)),
                tangential: TangentialHistory {
                    ft: t * (0.2 * pc.friction * fn_ * (rnd() - 0.5)),
                    axis: t,
                    ft_star: 0.1 * pc.friction * fn_,
                    ft_2star: -0.1 * pc.friction * fn_,
                    state,
                },
            };
            (kin, pc, h)
        })
        .collect()
}

fn contact_law(c: &mut Criterion) {
    let cases = contacts();
    let mut g = c.benchmark_group(format!("contact_law_{LANES}"));
    g.bench_function("evaluate_scalar", |b| {
        let mut hist: Vec<_> = cases.iter().map(|c| c.2).collect();
        b.iter(|| {
            let mut sum = DVec3::ZERO;
            for ((k, pc, h0), h) in cases.iter().zip(&mut hist) {
                *h = *h0;
                sum += evaluate(k, pc, h).on_first;
            }
            black_box(sum)
        })
    });
    for path in Path::available() {
        g.bench_function(format!("batch_{path:?}"), |b| {
            let mut batch = LaneBatch::default();
            b.iter(|| {
                batch.len = 0;
                for (i, (k, pc, h)) in cases.iter().enumerate() {
                    batch.push(i as u32, 0.0, k, pc, h);
                }
                batch.run_on::<DVec3>(path);
                black_box(batch.forces::<DVec3>(LANES - 1))
            })
        });
        // The law alone: the kernel has no branches, so its cost does not
        // depend on the histories it keeps advancing.
        g.bench_function(format!("kernel_only_{path:?}"), |b| {
            let mut batch = LaneBatch::default();
            for (i, (k, pc, h)) in cases.iter().enumerate() {
                batch.push(i as u32, 0.0, k, pc, h);
            }
            b.iter(|| {
                batch.run_on::<DVec3>(path);
                black_box(batch.forces::<DVec3>(LANES - 1))
            })
        });
    }
    g.finish();
}

fn neighbour_rebuild(c: &mut Criterion) {
    let cfg = BenchConfig::for_particles(Dimension::Three, 10_648, false);
    let mut w = cfg.world::<Dim3>();
    w.neighbours
        .rebuild(&mut w.particles, &w.walls, w.time, &w.periodic);
    c.bench_function("neighbour_rebuild_sc_settle_10648", |b| {
        b.iter(|| {
            w.neighbours
                .rebuild(&mut w.particles, &w.walls, w.time, &w.periodic);
            black_box(w.neighbours.pairs.len())
        })
    });
}

criterion_group!(benches, contact_law, neighbour_rebuild);
criterion_main!(benches);
