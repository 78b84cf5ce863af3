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
use super::{ContactHistory, ContactKinematics};
use crate::dem::dim::Vector;
use crate::dem::material::PairConstants;
use std::sync::atomic::{AtomicU8, Ordering};

mod kernel;
#[cfg(test)]
mod tests;

use kernel::kernel;
#[cfg(target_arch = "x86_64")]
use kernel::{kernel_avx2, kernel_avx512};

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
