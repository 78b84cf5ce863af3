//! Tangential contact: Mindlin & Deresiewicz (1953) micro-slip in the
//! incremental form of Thornton & Yin (1991, Powder Technol. 65), docs/spec/physics.md
//! §1.2, Eq. 2.10–2.13.
//!
//! Each step the normal force F_n and contact radius a are updated first;
//! then the tangential increment is ΔF_t = 8 G* a θ Δδ_t ± μ (1 − θ) ΔF_n,
//! with θ from the loading, unloading or reloading branch and the minus
//! sign only in unloading. F_t* and F_t** (the last load reversals) follow
//! the normal force: F_t* += μ ΔF_n, F_t** −= μ ΔF_n. |F_t| ≤ μ F_n.
//!
//! The law is scalar. In 3-D (and for the planar tangent of 2-D) we apply it
//! along a *loading axis* in the tangent plane: in monotonic loading the axis
//! is the direction of the current tangential force (or of the first
//! displacement increment); at a load reversal it is frozen, so unloading
//! and reloading are measured along the line on which loading happened.
//! The scalar force is F_t = F·axis and the scalar increment Δδ_t·axis. The
//! part of the increment perpendicular to the axis is carried with the same
//! micro-slip stiffness 8 G* a θ. The stored force vector and the axis are
//! rotated into the current tangent plane every step. For collinear motion
//! this is exactly the scalar law; when unloading reaches −F_t* the contact
//! is back on the (reversed) loading curve and the axis flips.

use super::cbrt::cbrt;
use crate::dem::dim::Vector;
use serde::{Deserialize, Serialize};

/// Branch of the Mindlin–Deresiewicz hysteresis the contact is on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum TangentialState {
    /// Virgin or monotonic loading (also: after sliding).
    #[default]
    Loading = 0,
    /// After a reversal from loading (or from reloading).
    Unloading = 1,
    /// After a reversal from unloading.
    Reloading = 2,
}

/// Per-contact tangential history (MercuryDPM-style typed history).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct TangentialHistory<V: Vector> {
    /// Stored elastic tangential force (excludes damping), acting on the
    /// second body of the contact; the first body receives −ft.
    pub ft: V,
    /// Unit loading axis in the tangent plane (see module docs).
    pub axis: V,
    /// Loading→unloading reversal point F_t*.
    pub ft_star: f64,
    /// Unloading→reloading reversal point F_t**.
    pub ft_2star: f64,
    pub state: TangentialState,
}

/// What one tangential increment produced.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TangentialOutcome {
    /// Micro-slip tangent stiffness 8 G* a θ (used by the dashpot).
    pub stiffness: f64,
    /// The force sits on the sliding limit.
    pub sliding: bool,
}

/// Inputs of one increment. `normal_force` and `d_normal_force` are the
/// values entering the law (F_n, or F_n + 2F_c after JKR peeling).
#[derive(Debug, Clone, Copy)]
pub struct TangentialInput<V> {
    pub d_delta_t: V,
    pub normal_force: f64,
    pub d_normal_force: f64,
    pub contact_radius: f64,
    pub g_star: f64,
    pub friction: f64,
    /// Sliding force limit (μ F_n without adhesion).
    pub limit: f64,
}

impl<V: Vector> TangentialHistory<V> {
    /// Rotate the stored force and the axis into the tangent plane of the
    /// current normal `n` (unit), keeping the force magnitude.
    #[inline]
    pub fn rotate(&mut self, n: V) {
        self.rotate_force(n);
        self.rotate_axis(n);
    }

    /// [`rotate`](Self::rotate) for a contact whose next call is
    /// [`advance`](Self::advance): the axis is left alone when `advance`
    /// will redefine it before reading it (loading with a non-zero force,
    /// where the axis becomes the force direction). Bitwise the same
    /// result as `rotate` followed by `advance`, one projection cheaper.
    #[inline]
    pub fn rotate_for_advance(&mut self, n: V) {
        self.rotate_force(n);
        if self.state != TangentialState::Loading || self.ft == V::ZERO {
            self.rotate_axis(n);
        }
    }

    #[inline]
    fn rotate_force(&mut self, n: V) {
        let m2 = self.ft.length_squared();
        if m2 > 0.0 {
            let p = self.ft - n * self.ft.dot(n);
            let p2 = p.length_squared();
            self.ft = if p2 > 0.0 {
                p * (m2 / p2).sqrt()
            } else {
                V::ZERO
            };
        }
    }

    #[inline]
    fn rotate_axis(&mut self, n: V) {
        if self.axis == V::ZERO {
            return;
        }
        let a = self.axis - n * self.axis.dot(n);
        let a2 = a.length_squared();
        self.axis = if a2 > 0.0 {
            a * (1.0 / a2.sqrt())
        } else {
            V::ZERO
        };
    }

    /// Advance by one tangential displacement increment.
    ///
    /// Square roots are taken only where a length is needed as a length:
    /// the no-slip test |Δδ_t| < μΔF_n/k₀ and the sliding test |F_t| ≥ limit
    /// compare squares (both sides are non-negative).
    #[inline]
    pub fn advance(&mut self, inp: TangentialInput<V>) -> TangentialOutcome {
        let mu = inp.friction;
        let mu_fn = mu * inp.normal_force;
        let k0 = 8.0 * inp.g_star * inp.contact_radius;
        if mu_fn <= 0.0 || inp.limit <= 0.0 {
            // No normal load to carry friction: nothing can be stored.
            *self = Self::default();
            return TangentialOutcome {
                stiffness: 0.0,
                sliding: true,
            };
        }
        let dfn = inp.d_normal_force;
        let mu_dfn = mu * dfn;
        self.ft_star += mu_dfn;
        self.ft_2star -= mu_dfn;

        let d2 = inp.d_delta_t.length_squared();
        if self.state == TangentialState::Loading {
            let m2 = self.ft.length_squared();
            if m2 > 0.0 {
                self.axis = self.ft * (1.0 / m2.sqrt());
            } else if d2 > 0.0 {
                self.axis = inp.d_delta_t * (1.0 / d2.sqrt());
            }
        }
        let f = self.ft.dot(self.axis);
        let ds = inp.d_delta_t.dot(self.axis);
        let perp_old = self.ft - self.axis * f;
        let perp_inc = inp.d_delta_t - self.axis * ds;

        match self.state {
            TangentialState::Loading if ds < 0.0 => {
                self.state = TangentialState::Unloading;
                self.ft_star = f;
            }
            TangentialState::Unloading if ds > 0.0 => {
                self.state = TangentialState::Reloading;
                self.ft_2star = f;
            }
            TangentialState::Reloading if ds < 0.0 => {
                self.state = TangentialState::Unloading;
                self.ft_star = f;
            }
            _ => {}
        }

        // |Δδ_t| < μΔF_n/k₀, squared (ΔF_n > 0, k₀ ≥ 0).
        let theta = if dfn > 0.0 && d2 * (k0 * k0) < mu_dfn * mu_dfn {
            1.0
        } else {
            let t3 = match self.state {
                TangentialState::Loading => 1.0 - (f + mu_dfn) / mu_fn,
                TangentialState::Unloading => {
                    1.0 - (self.ft_star - f + 2.0 * mu_dfn) / (2.0 * mu_fn)
                }
                TangentialState::Reloading => {
                    1.0 - (f - self.ft_2star + 2.0 * mu_dfn) / (2.0 * mu_fn)
                }
            };
            cbrt(t3.clamp(0.0, 1.0))
        };
        let kt = k0 * theta;
        let sign = if self.state == TangentialState::Unloading {
            -1.0
        } else {
            1.0
        };
        let f_new = f + kt * ds + sign * (1.0 - theta) * mu_dfn;

        match self.state {
            TangentialState::Reloading if f_new >= self.ft_star => {
                self.state = TangentialState::Loading;
            }
            TangentialState::Unloading if f_new <= -self.ft_star => {
                self.state = TangentialState::Loading;
            }
            _ => {}
        }

        let mut ft = self.axis * f_new + perp_old + perp_inc * kt;
        let m2 = ft.length_squared();
        let sliding = m2 >= inp.limit * inp.limit;
        if sliding {
            ft = ft * (inp.limit / m2.sqrt());
            self.state = TangentialState::Loading;
        }
        self.ft = ft;
        TangentialOutcome {
            stiffness: kt,
            sliding,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn input(dd: f64, fn_: f64, dfn: f64, a: f64) -> TangentialInput<DVec3> {
        TangentialInput {
            d_delta_t: DVec3::new(dd, 0.0, 0.0),
            normal_force: fn_,
            d_normal_force: dfn,
            contact_radius: a,
            g_star: 1.0e9,
            friction: 0.3,
            limit: 0.3 * fn_,
        }
    }

    /// Under constant F_n, monotonic loading follows Mindlin–Deresiewicz:
    /// F_t = μF_n [1 − (1 − δ_t/δ_slip)^{3/2}], δ_slip = 3μF_n/(16 G* a)
    /// (Mindlin & Deresiewicz 1953; Thornton & Yin 1991 Eq. 6). 1 % tolerance.
    #[test]
    fn monotonic_loading_follows_mindlin_deresiewicz() {
        let (fn_, a, g) = (1.0e-3, 1.0e-6, 1.0e9);
        let mu = 0.3;
        let slip = 3.0 * mu * fn_ / (16.0 * g * a);
        let n = 20_000;
        let dd = slip / n as f64;
        let mut h = TangentialHistory::<DVec3>::default();
        for k in 1..=n {
            h.advance(input(dd, fn_, 0.0, a));
            let d = k as f64 * dd;
            let exact = mu * fn_ * (1.0 - (1.0 - d / slip).max(0.0).powf(1.5));
            assert!((h.ft.x - exact).abs() <= 0.01 * exact.max(1e-3 * mu * fn_));
        }
        assert!((h.ft.x - mu * fn_).abs() < 1e-3 * mu * fn_);
    }
}
