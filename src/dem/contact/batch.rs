//! The non-adhesive contact law (Hertz + Thornton–Yin + dashpots) over a
//! batch of touching contacts in struct-of-arrays form, branch-free so that
//! the compiler vectorises it.
//!
//! [`super::evaluate`] is the law as written, one contact at a time; its
//! branches (loading, unloading, reloading, the friction cap, the no-slip
//! test, the axis update) depend on each contact's history and are hard to
//! predict, and nearly every contact needs a cube root. Here the caller
//! collects contacts into a [`LaneBatch`] and the kernel evaluates every branch
//! for all lanes and picks the result with selects: [`LaneBatch::push`] +
//! [`LaneBatch::run`] take touching contacts whose kinematics the caller formed
//! (the wall loop); [`LaneBatch::push_pair`] + [`LaneBatch::run_pairs`] take
//! particle pairs that may touch and form their kinematics in the kernel
//! too (the pair loop), leaving the lanes that turn out apart to
//! `evaluate`. Each lane performs exactly the
//! floating-point operations `evaluate` performs for that contact, in the
//! same order (IEEE add, multiply, divide and square root are correctly
//! rounded, and Rust never fuses a multiply and an add on its own), so the
//! forces and histories are bitwise those of `evaluate`, whatever the
//! vector width. Adhesive (JKR) contacts and contacts that do not touch
//! (they break, or never formed) are left to `evaluate`; a contact that
//! forms enters with the fresh history `evaluate` would give it.
//!
//! The kernel is compiled three times — for AVX-512, for AVX2 and for the
//! baseline target — and the widest the CPU supports is chosen at run time
//! (`is_x86_feature_detected!`), so the binary stays portable. The
//! dispatch is a few lines of `#[target_feature]`; the `multiversion` crate
//! would generate the same.

use super::thornton_yin::TangentialState;
use super::{ContactHistory, ContactKinematics, damping, hertz};
use crate::dem::dim::Vector;
use crate::dem::material::PairConstants;
use std::sync::atomic::{AtomicU8, Ordering};

/// Lanes per batch. With 32, the batch (some 20 kB) stays in the level-1
/// data cache next to the particle and history data streaming through the
/// pair loop; with 64 it did not (half the simulated L1 misses of the
/// sc_settle benchmark at 32).
pub const LANES: usize = 32;

// `kernel` evaluates whole groups of 8 lanes, up to four of them.
const _: () = assert!(LANES == 32);

const LOADING: f64 = 0.0;
const UNLOADING: f64 = 1.0;
const RELOADING: f64 = 2.0;

/// Touching contacts of one batch, struct-of-arrays; vectors by component
/// (only the first `V::DIM` are used).
#[derive(Debug, Clone)]
pub struct LaneBatch {
    pub len: usize,
    /// Caller's index of each lane's contact.
    pub index: [u32; LANES],
    /// Caller's per-lane value (half the overlap, or a wall lever).
    pub aux: [f64; LANES],
    normal: [[f64; LANES]; 3],
    overlap: [f64; LANES],
    d_overlap: [f64; LANES],
    d_delta_t: [[f64; LANES]; 3],
    r_star: [f64; LANES],
    m_star: [f64; LANES],
    e_star: [f64; LANES],
    g_star: [f64; LANES],
    friction: [f64; LANES],
    beta: [f64; LANES],
    inv_dt: [f64; LANES],
    // History, read and written back.
    ft: [[f64; LANES]; 3],
    axis: [[f64; LANES]; 3],
    ft_star: [f64; LANES],
    ft_2star: [f64; LANES],
    normal_force: [f64; LANES],
    state: [f64; LANES],
    // Results.
    on_first: [[f64; LANES]; 3],
    tangential_on_first: [[f64; LANES]; 3],
    /// n × F_t on the first body (2-D: the z component, at index 2).
    moment: [[f64; LANES]; 3],
    // Raw inputs of particle pairs (see `push_pair`).
    separation: [[f64; LANES]; 3],
    vel: [[[f64; LANES]; 3]; 2],
    spin: [[[f64; LANES]; 3]; 2],
    radius: [[f64; LANES]; 2],
    mass: [[f64; LANES]; 2],
    st: Stages,
    dt: f64,
    /// Every pair has the constants already in the lanes (see
    /// [`LaneBatch::use_constants`]); `push_pair` does not store them.
    uniform: bool,
    /// Every body of the pairs is the same [`Body`]: its radius and mass,
    /// and R* and m*, are already in the lanes (see
    /// [`LaneBatch::use_bodies`]); `push_pair` does not store them, nor the
    /// kernel form R* and m*.
    same_bodies: bool,
}

/// The radius and mass that every body of a set of pairs shares (a
/// powder of one size and one density).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    pub radius: f64,
    pub mass: f64,
}

/// Values one pass of the law hands to a later one (see [`law`]).
#[derive(Debug, Clone)]
struct Stages {
    f_n: [f64; LANES],
    radius: [f64; LANES],
    stiffness: [f64; LANES],
    t3: [f64; LANES],
    /// 1 or 0 (a flag as a lane value, which vectorises).
    no_slip: [f64; LANES],
    theta: [f64; LANES],
    f: [f64; LANES],
    ds: [f64; LANES],
    mu_dfn: [f64; LANES],
    state1: [f64; LANES],
    kt: [f64; LANES],
    /// 1 or 0.
    sliding: [f64; LANES],
}

impl Default for LaneBatch {
    /// Every lane a benign touching contact (unit spheres overlapping by
    /// 0.2, unit constants), so that the padding lanes of the first
    /// batches compute finite values (see `kernel`).
    fn default() -> Self {
        let z = [0.0; LANES];
        let one = [1.0; LANES];
        let x = [one, z, z];
        LaneBatch {
            len: 0,
            index: [0; LANES],
            aux: z,
            normal: x,
            overlap: [0.2; LANES],
            d_overlap: z,
            d_delta_t: [z; 3],
            r_star: one,
            m_star: one,
            e_star: one,
            g_star: one,
            friction: one,
            beta: one,
            inv_dt: one,
            ft: [z; 3],
            axis: [z; 3],
            ft_star: z,
            ft_2star: z,
            normal_force: z,
            state: z,
            on_first: [z; 3],
            tangential_on_first: [z; 3],
            moment: [z; 3],
            separation: [[1.8; LANES], z, z],
            vel: [[z; 3]; 2],
            spin: [[z; 3]; 2],
            radius: [one; 2],
            mass: [one; 2],
            st: Stages {
                f_n: z,
                radius: z,
                stiffness: z,
                t3: z,
                no_slip: z,
                theta: z,
                f: z,
                ds: z,
                mu_dfn: z,
                state1: z,
                kt: z,
                sliding: z,
            },
            dt: 0.0,
            uniform: false,
            same_bodies: false,
        }
    }
}

/// The state as a lane value 0, 1, 2 (its discriminant; no branch, the
/// states of neighbouring contacts are unrelated).
#[inline(always)]
fn state_code(s: TangentialState) -> f64 {
    s as u8 as f64
}

/// The state of a lane value 0.0, 1.0 or 2.0 from its bits: the biased
/// exponents are 0, 1023 and 1024, whose lowest bit and tenth bit give
/// 0, 1 and 2 (an `as usize` conversion costs a saturating float-to-int
/// sequence per contact).
#[inline(always)]
fn state_of(code: f64) -> TangentialState {
    const STATES: [TangentialState; 4] = [
        TangentialState::Loading,
        TangentialState::Unloading,
        TangentialState::Reloading,
        TangentialState::Reloading,
    ];
    let e = code.to_bits() >> 52;
    STATES[((e & 1) | ((e >> 9) & 2)) as usize]
}

#[inline(always)]
fn vec_of<V: Vector>(a: &[[f64; LANES]; 3], l: usize) -> V {
    V::from_array3([a[0][l], a[1][l], a[2][l]])
}

/// Store `v` in lane `l` of `a` (all three rows; 2-D writes a zero z).
#[inline(always)]
fn put<V: Vector>(a: &mut [[f64; LANES]; 3], l: usize, v: V) {
    for (row, x) in a.iter_mut().zip(v.to_array3()) {
        row[l] = x;
    }
}

impl LaneBatch {
    /// Empty the batch and set it for pairs that all have the
    /// (non-adhesive) constants `pc`, as when every particle is of one
    /// material: the constants are stored in every lane once, not once per
    /// pair, and [`push_pair`](Self::push_pair) must then be given the same
    /// `pc`. With `None`, each pair brings its own constants. A batch kept
    /// from task to task is set so rather than built anew (a new one is
    /// built and then moved, two passes over its 17 KiB).
    pub fn use_constants(&mut self, pc: Option<&PairConstants>) {
        match pc {
            Some(pc) => {
                debug_assert!(!pc.adhesive());
                for l in 0..LANES {
                    self.set_constants(l, pc);
                }
                self.uniform = true;
            }
            None => self.uniform = false,
        }
        self.len = 0;
    }

    /// Set the batch for pairs whose bodies are all `body` (with `None`,
    /// each pair brings its own): the radii and masses are stored in every
    /// lane once, and R* and m* with them, formed as the kernel forms
    /// them for two bodies (so bitwise the same); [`push_pair`](Self::push_pair)
    /// must then be given `body`'s radius and mass. Set it afresh for
    /// every task, as [`use_constants`](Self::use_constants): the wall
    /// lanes of [`push`](Self::push) overwrite R* and m*.
    pub fn use_bodies(&mut self, body: Option<Body>) {
        match body {
            Some(Body { radius, mass }) => {
                let reach = radius + radius;
                let inv = 1.0 / (reach * (mass + mass));
                let r_star = radius * radius * (mass + mass) * inv;
                let m_star = mass * mass * reach * inv;
                for side in 0..2 {
                    self.radius[side] = [radius; LANES];
                    self.mass[side] = [mass; LANES];
                }
                self.r_star = [r_star; LANES];
                self.m_star = [m_star; LANES];
                self.same_bodies = true;
            }
            None => self.same_bodies = false,
        }
    }

    #[inline(always)]
    fn set_constants(&mut self, l: usize, pc: &PairConstants) {
        self.e_star[l] = pc.e_star;
        self.g_star[l] = pc.g_star;
        self.friction[l] = pc.friction;
        self.beta[l] = pc.beta;
    }

    pub fn is_full(&self) -> bool {
        self.len == LANES
    }

    /// Add a touching, non-adhesive contact (`k.overlap > 0`, `h.active`).
    #[inline]
    pub fn push<V: Vector>(
        &mut self,
        index: u32,
        aux: f64,
        k: &ContactKinematics<V>,
        pc: &PairConstants,
        h: &ContactHistory<V>,
    ) {
        debug_assert!(
            h.active && k.overlap > 0.0 && !pc.adhesive() && !self.uniform && !self.same_bodies
        );
        let l = self.len;
        self.index[l] = index;
        self.aux[l] = aux;
        put(&mut self.normal, l, k.normal);
        put(&mut self.d_delta_t, l, k.d_delta_t);
        self.overlap[l] = k.overlap;
        self.d_overlap[l] = k.d_overlap;
        self.r_star[l] = k.r_star;
        self.m_star[l] = k.m_star;
        self.inv_dt[l] = k.inv_dt;
        self.set_constants(l, pc);
        self.load_history(l, h);
        self.len += 1;
    }

    /// Add a particle pair that may touch: `separation` = x_j − x_i, the
    /// half-step velocities and spins (as 3-vectors; 2-D spin in z), radii
    /// and masses. The kinematics are formed in the kernel, as the pair
    /// loop forms them for [`super::evaluate`]; a contact that is not yet
    /// active enters with a fresh history. After [`run_pairs`](Self::run_pairs)
    /// a lane with `overlap(l) > 0` holds the contact's result; any other
    /// lane (the contact breaks or does not form) is for `evaluate` with
    /// [`kinematics`](Self::kinematics).
    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub fn push_pair<V: Vector>(
        &mut self,
        index: u32,
        separation: V,
        vel: [V; 2],
        spin: [glam::DVec3; 2],
        radius: [f64; 2],
        mass: [f64; 2],
        pc: &PairConstants,
        h: &ContactHistory<V>,
    ) {
        debug_assert!(!pc.adhesive());
        let l = self.len;
        self.index[l] = index;
        put(&mut self.separation, l, separation);
        put(&mut self.vel[0], l, vel[0]);
        put(&mut self.vel[1], l, vel[1]);
        put(&mut self.spin[0], l, spin[0]);
        put(&mut self.spin[1], l, spin[1]);
        if self.same_bodies {
            debug_assert!(radius == [self.radius[0][l]; 2] && mass == [self.mass[0][l]; 2]);
        } else {
            self.radius[0][l] = radius[0];
            self.radius[1][l] = radius[1];
            self.mass[0][l] = mass[0];
            self.mass[1][l] = mass[1];
        }
        if self.uniform {
            debug_assert_eq!(*pc, self.constants(l));
        } else {
            self.set_constants(l, pc);
        }
        if h.active {
            self.load_history(l, h);
        } else {
            // A contact that forms now (rare, so the branch is well
            // predicted; a select between `h` and a fresh default cost a
            // default history built on the stack for every pair).
            self.load_history(l, &ContactHistory::<V>::default());
        }
        self.len += 1;
    }

    /// Lane `l`'s history inputs from `h`.
    #[inline(always)]
    fn load_history<V: Vector>(&mut self, l: usize, h: &ContactHistory<V>) {
        put(&mut self.ft, l, h.tangential.ft);
        put(&mut self.axis, l, h.tangential.axis);
        self.ft_star[l] = h.tangential.ft_star;
        self.ft_2star[l] = h.tangential.ft_2star;
        self.normal_force[l] = h.normal_force;
        self.state[l] = state_code(h.tangential.state);
    }

    /// Lane `l`'s overlap δ_n.
    #[inline]
    pub fn overlap(&self, l: usize) -> f64 {
        self.overlap[l]
    }

    /// Lane `l`'s contact kinematics (as formed by the kernel).
    #[inline]
    pub fn kinematics<V: Vector>(&self, l: usize) -> ContactKinematics<V> {
        ContactKinematics {
            normal: vec_of(&self.normal, l),
            overlap: self.overlap[l],
            d_overlap: self.d_overlap[l],
            d_delta_t: vec_of(&self.d_delta_t, l),
            r_star: self.r_star[l],
            m_star: self.m_star[l],
            dt: self.dt,
            inv_dt: self.inv_dt[l],
        }
    }

    /// Lane `l`'s pair constants.
    #[inline]
    pub fn constants(&self, l: usize) -> PairConstants {
        PairConstants {
            e_star: self.e_star[l],
            g_star: self.g_star[l],
            friction: self.friction[l],
            surface_energy: 0.0,
            beta: self.beta[l],
        }
    }

    /// Lane `l`'s n × F_t (as a 3-vector; 2-D in z).
    #[inline]
    pub fn moment(&self, l: usize) -> glam::DVec3 {
        glam::DVec3::new(self.moment[0][l], self.moment[1][l], self.moment[2][l])
    }

    /// Form the kinematics of the pairs pushed with
    /// [`push_pair`](Self::push_pair) and evaluate them, with time step
    /// `dt` (and `inv_dt` = 1/Δt).
    pub fn run_pairs<V: Vector>(&mut self, dt: f64, inv_dt: f64) {
        self.run_pairs_on::<V>(dt, inv_dt, Path::detected());
    }

    /// [`run_pairs`](Self::run_pairs) with the given kernel (which the CPU
    /// must support: see [`Path::available`]).
    pub fn run_pairs_on<V: Vector>(&mut self, dt: f64, inv_dt: f64, path: Path) {
        self.dt = dt;
        self.inv_dt = [inv_dt; LANES];
        match V::DIM {
            2 => self.dispatch::<2>(path, true),
            _ => self.dispatch::<3>(path, true),
        }
    }

    /// Lane `l`'s history after [`run`](Self::run), written into `h`.
    #[inline]
    pub fn history<V: Vector>(&self, l: usize, h: &mut ContactHistory<V>) {
        h.normal_force = self.normal_force[l];
        h.tangential.ft = vec_of(&self.ft, l);
        h.tangential.axis = vec_of(&self.axis, l);
        h.tangential.ft_star = self.ft_star[l];
        h.tangential.ft_2star = self.ft_2star[l];
        h.tangential.state = state_of(self.state[l]);
    }

    /// Lane `l`'s unit normal.
    #[inline]
    pub fn normal<V: Vector>(&self, l: usize) -> V {
        vec_of(&self.normal, l)
    }

    /// Lane `l`'s total force on the first body and its tangential part.
    #[inline]
    pub fn forces<V: Vector>(&self, l: usize) -> (V, V) {
        (
            vec_of(&self.on_first, l),
            vec_of(&self.tangential_on_first, l),
        )
    }

    /// Evaluate every lane with the widest kernel the CPU supports.
    pub fn run<V: Vector>(&mut self) {
        self.run_on::<V>(Path::detected());
    }

    /// Evaluate every lane with the given kernel (which the CPU must
    /// support: see [`Path::available`]).
    pub fn run_on<V: Vector>(&mut self, path: Path) {
        match V::DIM {
            2 => self.dispatch::<2>(path, false),
            _ => self.dispatch::<3>(path, false),
        }
    }

    fn dispatch<const K: usize>(&mut self, path: Path, pairs: bool) {
        match path {
            #[cfg(target_arch = "x86_64")]
            Path::Avx512 => {
                assert!(Path::Avx512.supported());
                // SAFETY: the CPU has the features (checked above).
                unsafe { kernel_avx512::<K>(self, pairs) }
            }
            #[cfg(target_arch = "x86_64")]
            Path::Avx2 => {
                assert!(Path::Avx2.supported());
                // SAFETY: the CPU has the features (checked above).
                unsafe { kernel_avx2::<K>(self, pairs) }
            }
            _ => kernel::<K>(self, pairs),
        }
    }
}

/// A compiled variant of the batch kernel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Path {
    /// The baseline target's instructions.
    Baseline,
    /// AVX2 + FMA (FMA is enabled but never used for contraction).
    Avx2,
    /// AVX-512 F/DQ/VL.
    Avx512,
}

static DETECTED: AtomicU8 = AtomicU8::new(u8::MAX);

impl Path {
    /// Whether this CPU can run the variant.
    pub fn supported(self) -> bool {
        match self {
            Path::Baseline => true,
            #[cfg(target_arch = "x86_64")]
            Path::Avx2 => is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma"),
            #[cfg(target_arch = "x86_64")]
            Path::Avx512 => {
                is_x86_feature_detected!("avx512f")
                    && is_x86_feature_detected!("avx512dq")
                    && is_x86_feature_detected!("avx512vl")
                    && Path::Avx2.supported()
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The variants this CPU can run, narrowest first.
    pub fn available() -> impl Iterator<Item = Path> {
        [Path::Baseline, Path::Avx2, Path::Avx512]
            .into_iter()
            .filter(|p| p.supported())
    }

    /// The widest supported variant (detected once).
    pub fn detected() -> Path {
        let code = DETECTED.load(Ordering::Relaxed);
        let from = |c: u8| match c {
            c if c == Path::Avx512 as u8 => Path::Avx512,
            c if c == Path::Avx2 as u8 => Path::Avx2,
            _ => Path::Baseline,
        };
        if code != u8::MAX {
            return from(code);
        }
        let best = Path::available().last().unwrap_or(Path::Baseline);
        DETECTED.store(best as u8, Ordering::Relaxed);
        best
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,avx512vl,avx2,fma")]
unsafe fn kernel_avx512<const K: usize>(b: &mut LaneBatch, pairs: bool) {
    kernel::<K>(b, pairs)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn kernel_avx2<const K: usize>(b: &mut LaneBatch, pairs: bool) {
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
fn cbrt_select(x: f64) -> f64 {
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
fn kernel<const K: usize>(b: &mut LaneBatch, pairs: bool) {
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

/// The pair loop's kinematics (world.rs) for every lane; with `SAME`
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
/// values pass through [`Stages`] (in L1), which changes no bit.
#[inline(always)]
fn law<const K: usize, const N: usize>(b: &mut LaneBatch, pairs: bool) {
    // 1. TangentialHistory::rotate_for_advance (the force) and Hertz.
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

    // 2. TangentialHistory::advance up to the cube root's argument.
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

    // 3. The cube root (θ = 1 without slip: its argument is then unused).
    for l in 0..N {
        b.st.theta[l] = select(b.st.no_slip[l] != 0.0, 1.0, cbrt_select(b.st.t3[l]));
    }

    // 4. The new force, the friction cap and the stored history.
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

    // 5. Dashpots and the forces.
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::contact::cbrt::cbrt;
    use crate::dem::contact::evaluate;
    use crate::dem::contact::thornton_yin::TangentialHistory;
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
}
