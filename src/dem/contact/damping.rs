//! Dashpots in parallel with the contact (docs/spec/physics.md §1.4, Eq. 2.26–2.27):
//! F_d = 2 β √(m* K) Δδ/Δt, normal with K_n, tangential with K_t. The
//! damping force is applied to the bodies but never stored in the contact
//! history; the tangential dashpot is off while the contact slides.
//!
//! For K we use the current tangent stiffness of the elastic law: K_n of
//! Eq. 2.9 (Hertz) or 2.19 (JKR, clipped at zero where the JKR branch has
//! negative stiffness between pull-off and separation) and the micro-slip
//! stiffness 8 G* a θ, which is ΔF_t/Δδ_t at constant normal force.

/// Dashpot force for increment `d` over Δt, given `inv_dt` = 1/Δt.
#[inline(always)]
pub fn dashpot(beta: f64, m_star: f64, stiffness: f64, d: f64, inv_dt: f64) -> f64 {
    2.0 * beta * (m_star * stiffness).sqrt() * d * inv_dt
}
