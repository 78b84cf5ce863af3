use super::kernel::cbrt_select;
use super::*;
use crate::dem::contact::cbrt::cbrt;
use crate::dem::contact::thornton_yin::TangentialHistory;
use crate::dem::contact::{evaluate, hertz};
use glam::{DVec2, DVec3};

struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn sym(&mut self) -> f64 {
        2.0 * self.next() - 1.0
    }
}

fn unit<V: Vector>(r: &mut Rng) -> V {
    let mut v = V::ZERO;
    for c in 0..V::DIM {
        v.set(c, r.sym());
    }
    v * (1.0 / v.length())
}

/// A random touching contact with a random (but consistent) history:
/// every branch of the law is visited — each state, sliding and not,
/// zero force or axis, loading and unloading normal force, no friction.
fn case<V: Vector>(r: &mut Rng) -> (ContactKinematics<V>, PairConstants, ContactHistory<V>) {
    let n: V = unit(r);
    let r_star = 5e-5 * (1.0 + r.next());
    let overlap = 1e-7 * r.next() + 1e-12;
    let dt = 1e-7;
    let pick = r.next();
    let mut dd: V = unit(r);
    dd = (dd - n * dd.dot(n)) * (1e-9 * r.sym());
    if pick < 0.05 {
        dd = V::ZERO;
    }
    let friction = if r.next() < 0.05 { 0.0 } else { 0.3 };
    let pc = PairConstants {
        e_star: 4.78e9,
        g_star: 1.8e9,
        friction,
        surface_energy: 0.0,
        beta: 0.03,
    };
    let fn_now = hertz::hertz(pc.e_star, r_star, overlap).force;
    let normal_force = fn_now * (1.0 + 0.01 * r.sym());
    let limit = friction * normal_force;
    let mut ft: V = unit(r);
    ft = ft * (limit * 1.1 * r.next());
    if r.next() < 0.05 {
        ft = V::ZERO;
    }
    let axis: V = if r.next() < 0.05 { V::ZERO } else { unit(r) };
    let state = match (r.next() * 3.0) as u32 {
        0 => TangentialState::Loading,
        1 => TangentialState::Unloading,
        _ => TangentialState::Reloading,
    };
    let h = ContactHistory {
        active: true,
        peeled: false,
        normal_force,
        tangential: TangentialHistory {
            ft,
            axis,
            ft_star: limit * r.sym(),
            ft_2star: limit * r.sym(),
            state,
        },
    };
    let k = ContactKinematics {
        normal: n,
        overlap,
        d_overlap: 1e-10 * r.sym(),
        d_delta_t: dd,
        r_star,
        m_star: 1e-9 * (1.0 + r.next()),
        dt,
        inv_dt: 1.0 / dt,
    };
    (k, pc, h)
}

fn bits<V: Vector>(v: V) -> Vec<u64> {
    let mut out = vec![];
    v.bits(&mut out);
    out
}

fn same<V: Vector>(a: &ContactHistory<V>, b: &ContactHistory<V>) -> bool {
    a.active == b.active
        && a.peeled == b.peeled
        && a.normal_force.to_bits() == b.normal_force.to_bits()
        && bits(a.tangential.ft) == bits(b.tangential.ft)
        && bits(a.tangential.axis) == bits(b.tangential.axis)
        && a.tangential.ft_star.to_bits() == b.tangential.ft_star.to_bits()
        && a.tangential.ft_2star.to_bits() == b.tangential.ft_2star.to_bits()
        && a.tangential.state == b.tangential.state
}

/// Every kernel variant gives bitwise what `evaluate` gives, force and
/// history, over many random contacts (several steps each, so that the
/// histories the kernel wrote are fed back in).
fn matches_evaluate<V: Vector>() {
    let mut r = Rng(0x5eed);
    // Branches seen: [loading, unloading, reloading, sliding, no friction].
    let mut seen = [0usize; 5];
    for path in Path::available() {
        for it in 0..200 {
            // Every batch length, so that each group count runs (with
            // its padding lanes holding earlier batches' values).
            let count = 1 + it % LANES;
            let mut cases: Vec<_> = (0..count).map(|_| case::<V>(&mut r)).collect();
            for _step in 0..4 {
                let mut b = LaneBatch::default();
                for (i, (k, pc, h)) in cases.iter().enumerate() {
                    b.push(i as u32, 0.0, k, pc, h);
                }
                b.run_on::<V>(path);
                for (l, (k, pc, h)) in cases.iter_mut().enumerate() {
                    let mut want = *h;
                    let cf = evaluate(k, pc, &mut want);
                    let mut got = *h;
                    b.history(l, &mut got);
                    let (on_first, tangential) = b.forces::<V>(l);
                    assert!(same(&got, &want), "{path:?}: {got:?} != {want:?}");
                    assert_eq!(bits(on_first), bits(cf.on_first), "{path:?}");
                    assert_eq!(bits(tangential), bits(cf.tangential_on_first), "{path:?}");
                    seen[want.tangential.state as usize] += 1;
                    let limit = pc.friction * want.normal_force;
                    seen[3] += usize::from(
                        limit > 0.0 && want.tangential.ft.length() >= limit * (1.0 - 1e-12),
                    );
                    seen[4] += usize::from(pc.friction == 0.0);
                    *h = want;
                    // Next step: a new increment, the overlap changes.
                    let (k2, _, _) = case::<V>(&mut r);
                    k.d_delta_t = k2.d_delta_t - k.normal * k2.d_delta_t.dot(k.normal);
                    k.overlap *= 1.0 + 0.02 * r.sym();
                }
            }
        }
    }
    assert!(seen.iter().all(|&c| c > 100), "branches seen: {seen:?}");
}

/// Each state survives its lane value (`state_code`, then `state_of`).
#[test]
fn state_codes_round_trip() {
    for s in [
        TangentialState::Loading,
        TangentialState::Unloading,
        TangentialState::Reloading,
    ] {
        assert_eq!(state_of(state_code(s)), s);
    }
}

/// The kernel chosen (first call, then from the cache) is the widest
/// the CPU has.
#[test]
fn detected_is_the_widest_available() {
    let widest = Path::available().last().unwrap();
    assert_eq!(Path::detected(), widest);
    assert_eq!(Path::detected(), widest);
}

#[test]
fn kernels_match_evaluate_bitwise_3d() {
    matches_evaluate::<DVec3>();
}

#[test]
fn kernels_match_evaluate_bitwise_2d() {
    matches_evaluate::<DVec2>();
}

/// The branch-free cube root is `cbrt` bit for bit, and the
/// multiply-shift is hx / 3 for every high word a double can have.
#[test]
fn cube_root_select_matches() {
    let mut r = Rng(7);
    for k in 0..100_000 {
        let u = r.next();
        let x = if k % 2 == 0 {
            u
        } else {
            10f64.powf(600.0 * u - 300.0)
        };
        assert_eq!(cbrt_select(x).to_bits(), cbrt(x).to_bits(), "{x}");
    }
    for x in [0.0, -0.0, 1.0, 5e-324, 1e-310, f64::INFINITY, f64::MAX] {
        assert_eq!(cbrt_select(x).to_bits(), cbrt(x).to_bits(), "{x}");
    }
    assert!(cbrt_select(f64::NAN).is_nan());
    for hx in (0u64..0x8000_0000)
        .step_by(997)
        .chain([0x7fff_ffff, 3, 2, 1])
    {
        assert_eq!((hx * 0xaaaa_aaab) >> 33, hx / 3);
    }
}
