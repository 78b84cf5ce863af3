//! Contact laws (docs/spec/physics.md §1.1–1.4) as composable pieces.
//!
//! A contact's force is the composition of a normal elastic law (Hertz, or
//! JKR when the pair has surface energy), the Thornton–Yin tangential law
//! (with Thornton's peeling and sliding for adhesive pairs) and dashpots in
//! parallel. [`evaluate`] is called once per contact with a
//! [`ContactKinematics`] computed by the caller (as LAMMPS'
//! `GranularModel::calculate_forces`), and updates the contact's typed
//! [`ContactHistory`]. The dashpot forces act on the bodies but are never
//! stored in the history.

pub mod batch;
pub mod cbrt;
pub mod damping;
pub mod hertz;
pub mod jkr_thornton1991;
pub mod thornton_yin;

use crate::dem::dim::Vector;
use crate::dem::material::PairConstants;
use serde::{Deserialize, Serialize};
pub use thornton_yin::{TangentialHistory, TangentialInput, TangentialState};

/// Everything the laws need to know about one contact this step.
#[derive(Debug, Clone, Copy)]
pub struct ContactKinematics<V> {
    /// Unit normal from the first body towards the second.
    pub normal: V,
    /// Overlap δ_n (positive when the surfaces interpenetrate).
    pub overlap: f64,
    /// Normal approach over the last step, Δδ_n = (v_rel · n) Δt with the
    /// half-step velocities (the same increment the positions made). It
    /// drives the normal dashpot; taking it from the velocities rather
    /// than from the stored overlap means a contact that already overlaps
    /// when it is first seen (a bed built at equilibrium, a restart) gets
    /// no spurious damping kick.
    pub d_overlap: f64,
    /// Relative tangential surface displacement of the first body with
    /// respect to the second over the last step, Δδ_t = v_t Δt.
    pub d_delta_t: V,
    pub r_star: f64,
    pub m_star: f64,
    pub dt: f64,
    /// 1/Δt, so that the dashpots multiply rather than divide.
    pub inv_dt: f64,
}

/// Typed per-contact history, kept for the life of the contact and carried
/// across neighbour-list rebuilds by the pair's global-id key.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct ContactHistory<V: Vector> {
    /// The contact exists (surfaces touch, or an adhesive neck holds).
    pub active: bool,
    /// JKR contact has completed tangential peeling (Thornton 1991).
    pub peeled: bool,
    /// Elastic normal force at the previous step.
    pub normal_force: f64,
    pub tangential: TangentialHistory<V>,
}

/// Result of one contact evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ContactForce<V> {
    /// Total force on the first body (elastic + damping, normal + tangential).
    pub on_first: V,
    /// Tangential part of `on_first` (for the torque).
    pub tangential_on_first: V,
    /// Elastic normal force (positive repulsive) — for force networks.
    pub normal_elastic: f64,
}

/// Evaluate the contact law for one contact and advance its history.
#[inline(always)]
pub fn evaluate<V: Vector>(
    k: &ContactKinematics<V>,
    pc: &PairConstants,
    h: &mut ContactHistory<V>,
) -> ContactForce<V> {
    let adhesive = pc.adhesive();
    let separation = if adhesive {
        jkr_thornton1991::separation_overlap(pc.e_star, k.r_star, pc.surface_energy)
    } else {
        0.0
    };
    if !h.active {
        // Non-adhesive contacts form on overlap; adhesive ones on touching.
        let forms = if adhesive {
            k.overlap >= 0.0
        } else {
            k.overlap > 0.0
        };
        if !forms {
            return ContactForce::default();
        }
        *h = ContactHistory {
            active: true,
            ..Default::default()
        };
    } else if (!adhesive && k.overlap <= 0.0) || (adhesive && k.overlap < separation) {
        *h = ContactHistory::default();
        return ContactForce::default();
    }

    if adhesive {
        h.tangential.rotate(k.normal);
    } else {
        h.tangential.rotate_for_advance(k.normal);
    }

    let (normal, f_c, f_h) = if adhesive {
        let f_c = jkr_thornton1991::pull_off_force(pc.surface_energy, k.r_star);
        let (s, f_h) = jkr_thornton1991::jkr(pc.e_star, k.r_star, pc.surface_energy, k.overlap);
        (s, f_c, f_h)
    } else {
        let s = hertz::hertz(pc.e_star, k.r_star, k.overlap);
        (s, 0.0, s.force)
    };
    let f_n = normal.force;
    let d_fn = f_n - h.normal_force;

    let tangential = if adhesive {
        tangential_adhesive(k, pc, h, f_n, d_fn, f_c, f_h)
    } else {
        h.tangential.advance(TangentialInput {
            d_delta_t: k.d_delta_t,
            normal_force: f_n,
            d_normal_force: d_fn,
            contact_radius: normal.radius,
            g_star: pc.g_star,
            friction: pc.friction,
            limit: pc.friction * f_n,
        })
    };

    h.normal_force = f_n;

    let f_nd = damping::dashpot(
        pc.beta,
        k.m_star,
        normal.stiffness.max(0.0),
        k.d_overlap,
        k.inv_dt,
    );
    let t_d = if tangential.sliding {
        V::ZERO
    } else {
        k.d_delta_t * (damping::dashpot(pc.beta, k.m_star, tangential.stiffness, 1.0, k.inv_dt))
    };
    let t_on_first = -(h.tangential.ft + t_d);
    ContactForce {
        on_first: k.normal * (-(f_n + f_nd)) + t_on_first,
        tangential_on_first: t_on_first,
        normal_elastic: f_n,
    }
}

/// Tangential law of an adhesive contact: no-slip peeling with the reduced
/// contact radius of Eq. 2.20 until F_t reaches F_peel (Eq. 2.22); then
/// either an immediate drop to the sliding force (if F_peel exceeds it) or
/// Thornton–Yin micro-slip with F_n + 2F_c in place of F_n, capped at the
/// sliding force of Eq. 2.24–2.25.
fn tangential_adhesive<V: Vector>(
    k: &ContactKinematics<V>,
    pc: &PairConstants,
    h: &mut ContactHistory<V>,
    f_n: f64,
    d_fn: f64,
    f_c: f64,
    f_h: f64,
) -> thornton_yin::TangentialOutcome {
    use jkr_thornton1991 as j;
    let slide = j::sliding_force(pc.friction, f_n, f_c, f_h);
    if !h.peeled {
        let ft_mag = h.tangential.ft.length();
        let a = j::peeling_radius(pc.e_star, pc.g_star, k.r_star, f_n, f_c, ft_mag);
        let kt = 8.0 * pc.g_star * a;
        let ft = h.tangential.ft + k.d_delta_t * kt;
        let f_peel = j::peeling_force(pc.e_star, pc.g_star, f_n, f_c);
        let m = ft.length();
        if m < f_peel {
            h.tangential.ft = ft;
            return thornton_yin::TangentialOutcome {
                stiffness: kt,
                sliding: false,
            };
        }
        h.peeled = true;
        h.tangential.state = TangentialState::Loading;
        if f_peel >= slide {
            h.tangential.ft = if m > 0.0 { ft * (slide / m) } else { ft };
            return thornton_yin::TangentialOutcome {
                stiffness: 0.0,
                sliding: true,
            };
        }
        h.tangential.ft = ft * (f_peel / m);
        return thornton_yin::TangentialOutcome {
            stiffness: kt,
            sliding: false,
        };
    }
    let f_eff = f_n + 2.0 * f_c;
    h.tangential.advance(TangentialInput {
        d_delta_t: k.d_delta_t,
        normal_force: f_eff,
        d_normal_force: d_fn,
        contact_radius: j::peeled_radius(pc.e_star, k.r_star, f_n, f_c),
        g_star: pc.g_star,
        friction: pc.friction,
        limit: slide,
    })
}
