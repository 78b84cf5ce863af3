//! The batch kernel: every lane of a [`LaneBatch`] through the law with
//! selects instead of branches, compiled for AVX-512, for AVX2 and for the
//! baseline target (see [`super`]).

use super::{LANES, LOADING, LaneBatch, RELOADING, UNLOADING};
use crate::dem::contact::{damping, hertz};

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
pub(super) unsafe fn kernel_avx512<const K: usize>(b: &mut LaneBatch, pairs: bool) {
    kernel::<K>(b, pairs)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn kernel_avx2<const K: usize>(b: &mut LaneBatch, pairs: bool) {
    kernel::<K>(b, pairs)
}

#[inline(always)]
fn dot<const K: usize>(a: &[f64; K], b: &[f64; K]) -> f64 {
    // Left to right, as glam's dot: (a0 b0 + a1 b1) + a2 b2.
    let mut s = a[0] * b[0];
    for c in 1..K {
        s += a[c] * b[c];
    }
    s
}

#[inline(always)]
fn select(c: bool, a: f64, b: f64) -> f64 {
    if c { a } else { b }
}

/// The cube root of `cbrt.rs` without branches (the same operations; the
/// special cases become selects).
#[inline(always)]
pub(super) fn cbrt_select(x: f64) -> f64 {
    const B1: u64 = 715_094_163;
    const B2: u64 = 696_219_795;
    const P0: f64 = 1.875_951_824_271_77;
    const P1: f64 = -1.884_979_795_433_771_7;
    const P2: f64 = 1.621_429_720_105_354_5;
    const P3: f64 = -0.758_397_934_778_766;
    const P4: f64 = 0.145_996_192_886_612_45;
    let hx0 = (x.to_bits() >> 32) & 0x7fff_ffff;
    let special = hx0 >= 0x7ff0_0000;
    let small = hx0 < 0x0010_0000;
    let xs = x * f64::from_bits(0x4350_0000_0000_0000);
    let bits = if small { xs.to_bits() } else { x.to_bits() };
    let hx = (bits >> 32) & 0x7fff_ffff;
    let zero = small & (hx == 0);
    // hx / 3 for hx < 2^32 by the exact multiply-shift.
    let third = (hx * 0xaaaa_aaab) >> 33;
    let hx = third + if small { B2 } else { B1 };
    let mut t = f64::from_bits((bits & (1u64 << 63)) | (hx << 32));
    let r = (t * t) * (t / x);
    t *= (P0 + r * (P1 + r * P2)) + ((r * r) * r) * (P3 + r * P4);
    t = f64::from_bits((t.to_bits().wrapping_add(0x8000_0000)) & 0xffff_ffff_c000_0000);
    let s = t * t;
    let mut r = x / s;
    let w = t + t;
    r = (r - t) / (w + r);
    let y = t + t * r;
    select(special, x + x, select(zero, x, y))
}

/// ω × r (glam's cross product in 3-D; (−ω r_y, ω r_x) in 2-D, ω = spin z).
#[inline(always)]
fn cross_av<const K: usize>(w: &[f64; 3], r: &[f64; K]) -> [f64; K] {
    std::array::from_fn(|c| {
        if K == 3 {
            match c {
                0 => w[1] * r[2] - r[1] * w[2],
                1 => w[2] * r[0] - r[2] * w[0],
                _ => w[0] * r[1] - r[0] * w[1],
            }
        } else if c == 0 {
            -w[2] * r[1]
        } else {
            w[2] * r[0]
        }
    })
}

#[inline(always)]
pub(super) fn kernel<const K: usize>(b: &mut LaneBatch, pairs: bool) {
    // The lanes evaluated: `len` rounded up to whole vectors of 8 lanes
    // (two AVX2 or one AVX-512 vector). With the count a constant, each
    // pass is whole vectors only; a loop to `len` kept a scalar remainder
    // of one to four lanes (LLVM peels one whenever the count is unknown),
    // each costing about four vector lanes' instructions. The lanes past
    // `len` hold finite values of earlier contacts (or of the benign
    // default) and their results are never read.
    match b.len.div_ceil(8) {
        0 => {}
        1 => passes::<K, 8>(b, pairs),
        2 => passes::<K, 16>(b, pairs),
        3 => passes::<K, 24>(b, pairs),
        _ => passes::<K, LANES>(b, pairs),
    }
}

#[inline(always)]
fn passes<const K: usize, const N: usize>(b: &mut LaneBatch, pairs: bool) {
    if pairs {
        if b.same_bodies {
            pair_kinematics::<K, N, true>(b);
        } else {
            pair_kinematics::<K, N, false>(b);
        }
    }
    law::<K, N>(b, pairs);
}

/// The pair loop's kinematics (`pair_kinematics` of `dem::step::pair`)
/// for every lane; with `SAME`
/// (see [`LaneBatch::use_bodies`]) R* and m* are in the lanes already.
#[inline(always)]
fn pair_kinematics<const K: usize, const N: usize, const SAME: bool>(b: &mut LaneBatch) {
    let dt = b.dt;
    for l in 0..N {
        let d: [f64; K] = std::array::from_fn(|c| b.separation[c][l]);
        let (ri, rj) = (b.radius[0][l], b.radius[1][l]);
        let dist2 = dot(&d, &d);
        let reach = ri + rj;
        let dist = dist2.sqrt();
        let overlap = reach - dist;
        let half_overlap = 0.5 * overlap;
        let inv_dist = 1.0 / dist;
        let n: [f64; K] = std::array::from_fn(|c| d[c] * inv_dist);
        let (li, lj) = (ri - half_overlap, rj - half_overlap);
        let arm_i: [f64; K] = std::array::from_fn(|c| n[c] * li);
        let arm_j: [f64; K] = std::array::from_fn(|c| n[c] * (-lj));
        let wi: [f64; 3] = std::array::from_fn(|c| b.spin[0][c][l]);
        let wj: [f64; 3] = std::array::from_fn(|c| b.spin[1][c][l]);
        let ci = cross_av(&wi, &arm_i);
        let cj = cross_av(&wj, &arm_j);
        let vrel: [f64; K] =
            std::array::from_fn(|c| (b.vel[0][c][l] + ci[c]) - (b.vel[1][c][l] + cj[c]));
        let vn = dot(&vrel, &n);
        for c in 0..K {
            b.normal[c][l] = n[c];
            b.d_delta_t[c][l] = (vrel[c] - n[c] * vn) * dt;
        }
        b.overlap[l] = overlap;
        b.aux[l] = half_overlap;
        b.d_overlap[l] = vn * dt;
        if !SAME {
            let (mi, mj) = (b.mass[0][l], b.mass[1][l]);
            let inv = 1.0 / (reach * (mi + mj));
            b.r_star[l] = ri * rj * (mi + mj) * inv;
            b.m_star[l] = mi * mj * reach * inv;
        }
    }
}

/// The law for every lane, in five passes over the lanes. One pass for
/// the whole law would be a loop body of some 450 instructions whose
/// chain of dependent divisions and square roots (rotation, axis,
/// cube root, friction cap, dashpots) is longer than the out-of-order
/// window, so one group of lanes could not start before the previous one
/// ended; short passes let consecutive groups overlap. The intermediate
/// values pass through [`Stages`](super::Stages) (in L1), which changes no bit.
#[inline(always)]
fn law<const K: usize, const N: usize>(b: &mut LaneBatch, pairs: bool) {
    rotate_and_hertz::<K, N>(b);
    advance_to_cube_root::<K, N>(b);
    cube_roots::<N>(b);
    new_force::<K, N>(b);
    dashpots::<K, N>(b, pairs);
}

/// Pass 1. TangentialHistory::rotate_for_advance (the force) and Hertz.
#[inline(always)]
fn rotate_and_hertz<const K: usize, const N: usize>(b: &mut LaneBatch) {
    for l in 0..N {
        let n: [f64; K] = std::array::from_fn(|c| b.normal[c][l]);
        let ft: [f64; K] = std::array::from_fn(|c| b.ft[c][l]);
        let m2 = dot(&ft, &ft);
        let ftn = dot(&ft, &n);
        let p: [f64; K] = std::array::from_fn(|c| ft[c] - n[c] * ftn);
        let p2 = dot(&p, &p);
        let s = (m2 / p2).sqrt();
        for c in 0..K {
            b.ft[c][l] = select(m2 > 0.0, select(p2 > 0.0, p[c] * s, 0.0), ft[c]);
        }
        let normal = hertz::hertz(b.e_star[l], b.r_star[l], b.overlap[l]);
        b.st.f_n[l] = normal.force;
        b.st.radius[l] = normal.radius;
        b.st.stiffness[l] = normal.stiffness;
    }
}

/// Pass 2. TangentialHistory::advance up to the cube root's argument.
#[inline(always)]
fn advance_to_cube_root<const K: usize, const N: usize>(b: &mut LaneBatch) {
    for l in 0..N {
        let n: [f64; K] = std::array::from_fn(|c| b.normal[c][l]);
        let dd: [f64; K] = std::array::from_fn(|c| b.d_delta_t[c][l]);
        let ft: [f64; K] = std::array::from_fn(|c| b.ft[c][l]);
        let mut axis: [f64; K] = std::array::from_fn(|c| b.axis[c][l]);
        let state0 = b.state[l];
        let mu = b.friction[l];
        // The axis, unless advance redefines it: rotated into the
        // tangent plane (rotate_axis) when `turn`, then, in loading, the
        // force's or else the increment's direction (advance). Each is
        // v (1/√(v·v)) and at most one of them survives, so one
        // normalisation serves both.
        let ft_zero = ft.iter().fold(true, |z, &v| z & (v == 0.0));
        let axis_zero = axis.iter().fold(true, |z, &v| z & (v == 0.0));
        let turn = ((state0 != LOADING) | ft_zero) & !axis_zero;
        let an = dot(&axis, &n);
        let a: [f64; K] = std::array::from_fn(|c| axis[c] - n[c] * an);
        let a2 = dot(&a, &a);

        let f_n = b.st.f_n[l];
        let dfn = f_n - b.normal_force[l];
        let mu_fn = mu * f_n;
        let k0 = 8.0 * b.g_star[l] * b.st.radius[l];
        let mu_dfn = mu * dfn;
        let mut ft_star = b.ft_star[l] + mu_dfn;
        let mut ft_2star = b.ft_2star[l] - mu_dfn;
        let d2 = dot(&dd, &dd);
        let loading = state0 == LOADING;
        let m2 = dot(&ft, &ft);
        let from_force = m2 > 0.0;
        let fresh = loading & (from_force | (d2 > 0.0));
        let q = select(fresh, select(from_force, m2, d2), a2);
        let inv = 1.0 / q.sqrt();
        for c in 0..K {
            let v = select(fresh, select(from_force, ft[c], dd[c]), a[c]);
            let rotated = select(turn, select(a2 > 0.0, v * inv, 0.0), axis[c]);
            axis[c] = select(fresh, v * inv, rotated);
            b.axis[c][l] = axis[c];
        }
        let f = dot(&ft, &axis);
        let ds = dot(&dd, &axis);

        let to_unloading = ((state0 == LOADING) | (state0 == RELOADING)) & (ds < 0.0);
        let to_reloading = (state0 == UNLOADING) & (ds > 0.0);
        let state1 = select(
            to_unloading,
            UNLOADING,
            select(to_reloading, RELOADING, state0),
        );
        ft_star = select(to_unloading, f, ft_star);
        ft_2star = select(to_reloading, f, ft_2star);

        let no_slip = (dfn > 0.0) & (d2 * (k0 * k0) < mu_dfn * mu_dfn);
        let unloading = state1 == UNLOADING;
        let u = select(unloading, ft_star - f, f - ft_2star);
        let loading1 = state1 == LOADING;
        let num = select(loading1, f + mu_dfn, u + 2.0 * mu_dfn);
        let den = select(loading1, mu_fn, 2.0 * mu_fn);
        let t3 = 1.0 - num / den;
        b.st.t3[l] = t3.clamp(0.0, 1.0);
        b.st.no_slip[l] = select(no_slip, 1.0, 0.0);
        b.st.f[l] = f;
        b.st.ds[l] = ds;
        b.st.mu_dfn[l] = mu_dfn;
        b.st.state1[l] = state1;
        b.ft_star[l] = ft_star;
        b.ft_2star[l] = ft_2star;
    }
}

/// Pass 3. The cube root (θ = 1 without slip: its argument is then unused).
#[inline(always)]
fn cube_roots<const N: usize>(b: &mut LaneBatch) {
    for l in 0..N {
        b.st.theta[l] = select(b.st.no_slip[l] != 0.0, 1.0, cbrt_select(b.st.t3[l]));
    }
}

/// Pass 4. The new force, the friction cap and the stored history.
#[inline(always)]
fn new_force<const K: usize, const N: usize>(b: &mut LaneBatch) {
    for l in 0..N {
        let dd: [f64; K] = std::array::from_fn(|c| b.d_delta_t[c][l]);
        let ft: [f64; K] = std::array::from_fn(|c| b.ft[c][l]);
        let axis: [f64; K] = std::array::from_fn(|c| b.axis[c][l]);
        let (f, ds, theta, mu_dfn) = (b.st.f[l], b.st.ds[l], b.st.theta[l], b.st.mu_dfn[l]);
        let state1 = b.st.state1[l];
        let ft_star = b.ft_star[l];
        let ft_2star = b.ft_2star[l];
        let mu = b.friction[l];
        let f_n = b.st.f_n[l];
        let mu_fn = mu * f_n;
        let k0 = 8.0 * b.g_star[l] * b.st.radius[l];
        let limit = mu * f_n;
        let no_friction = (mu_fn <= 0.0) | (limit <= 0.0);
        let perp_old: [f64; K] = std::array::from_fn(|c| ft[c] - axis[c] * f);
        let perp_inc: [f64; K] = std::array::from_fn(|c| dd[c] - axis[c] * ds);

        let unloading = state1 == UNLOADING;
        let kt = k0 * theta;
        let sign = select(unloading, -1.0, 1.0);
        let f_new = f + kt * ds + sign * (1.0 - theta) * mu_dfn;
        let back = ((state1 == RELOADING) & (f_new >= ft_star)) | (unloading & (f_new <= -ft_star));
        let state2 = select(back, LOADING, state1);

        let mut ft_new: [f64; K] =
            std::array::from_fn(|c| axis[c] * f_new + perp_old[c] + perp_inc[c] * kt);
        let m2 = dot(&ft_new, &ft_new);
        let sliding = m2 >= limit * limit;
        let cap = limit / m2.sqrt();
        for v in &mut ft_new {
            *v = select(sliding, *v * cap, *v);
        }
        let state3 = select(sliding, LOADING, state2);

        // No normal load to carry friction: nothing is stored.
        b.st.sliding[l] = select(sliding | no_friction, 1.0, 0.0);
        b.st.kt[l] = select(no_friction, 0.0, kt);
        for c in 0..K {
            b.ft[c][l] = select(no_friction, 0.0, ft_new[c]);
            b.axis[c][l] = select(no_friction, 0.0, axis[c]);
        }
        b.ft_star[l] = select(no_friction, 0.0, ft_star);
        b.ft_2star[l] = select(no_friction, 0.0, ft_2star);
        b.state[l] = select(no_friction, LOADING, state3);
        b.normal_force[l] = f_n;
    }
}

/// Pass 5. Dashpots and the forces.
#[inline(always)]
fn dashpots<const K: usize, const N: usize>(b: &mut LaneBatch, pairs: bool) {
    for l in 0..N {
        let n: [f64; K] = std::array::from_fn(|c| b.normal[c][l]);
        let (beta, m_star, inv_dt) = (b.beta[l], b.m_star[l], b.inv_dt[l]);
        let f_nd = damping::dashpot(
            beta,
            m_star,
            b.st.stiffness[l].max(0.0),
            b.d_overlap[l],
            inv_dt,
        );
        let c_t = damping::dashpot(beta, m_star, b.st.kt[l], 1.0, inv_dt);
        let push = -(b.st.f_n[l] + f_nd);
        let sliding = b.st.sliding[l] != 0.0;
        for (c, &nc) in n.iter().enumerate() {
            let t_d = select(sliding, 0.0, b.d_delta_t[c][l] * c_t);
            let t = -(b.ft[c][l] + t_d);
            b.tangential_on_first[c][l] = t;
            b.on_first[c][l] = nc * push + t;
        }
        if pairs {
            // n × F_t, as glam's cross product (2-D: the z component).
            let t = |c: usize| b.tangential_on_first[c][l];
            if K == 3 {
                b.moment[0][l] = n[1] * t(2) - t(1) * n[2];
                b.moment[1][l] = n[2] * t(0) - t(2) * n[0];
                b.moment[2][l] = n[0] * t(1) - t(0) * n[1];
            } else {
                b.moment[2][l] = n[0] * t(1) - n[K - 1] * t(0);
            }
        }
    }
}
