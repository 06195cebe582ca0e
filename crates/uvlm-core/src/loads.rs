//! Aerodynamic loads of a lifting surface from a solved lattice, two independent ways:
//! * unsteady Bernoulli on each panel (Katz & Plotkin 2001 eq. 13.147, with the spanwise term centred and the
//!   ∂Γ/∂t term), plus the in-plane leading-edge suction that pressure integration on a thin plate misses;
//! * the unsteady Kutta–Joukowski theorem on every bound segment, ρ Γ Q × l, plus the added-mass term of each ring.
//!
//! Frames and units: G components; forces N, moments N·m about a caller-given point in G, pressure jumps Pa.
//!
//! Pressure jump: with [φ] = φ(+n) − φ(−n) = −Γ across a ring right-handed about n (see `lattice`), Bernoulli in a
//! frame moving with the panel gives Δp = p(−n) − p(+n) = −ρ (∂Γ/∂t + Q·∇Γ), Q the velocity of the air relative to
//! the panel (free stream + induced − kinematic). The panel force is Δp A n.
//!
//! Leading-edge suction (thin-aerofoil theory; e.g. Katz & Plotkin §5.3, Garrick 1937 NACA Rep. 567): near the
//! leading edge the sheet strength is γ ≈ C/√x, and the edge carries the force π ρ C²/4 per unit length, in the plane
//! of the plate, toward the leading edge. C is fitted per strip to the cumulative circulation of the first two
//! panels, Γ(x) = 2C√x + (2/3)D x^{3/2} (the first two terms of the flat-plate expansion), which removes the
//! O(Δx/c) bias of a one-term fit.
//!
//! LEV (Polhamus 1966, NASA TN D-3767, leading-edge suction analogy; as used for insect wings in the extended UVLM of
//! Nguyen, Han & Han 2016, J. Aircraft 53(6)): with the leading edge separated, the suction force is not lost but
//! rotated to act normal to the plate, on the side of the strip's pressure force.

use crate::geometry::Vec3;

/// Leading-edge vortex correction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum LevModel {
    /// Attached potential flow: the leading-edge suction acts in the plane of the plate (the plain UVLM).
    #[default]
    Off,
    /// Polhamus's leading-edge suction analogy: the suction magnitude acts normal to the plate.
    PolhamusSuctionAnalogy,
}

/// Force and moment of one surface for one step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SurfaceLoads {
    /// Force (N, G) from the panel pressures plus the leading-edge suction (or, with the LEV model, the Polhamus
    /// vortex force).
    pub force_g: Vec3,
    /// Moment (N·m, G) of `force_g` about the caller's point.
    pub moment_g: Vec3,
    /// Force (N, G) by the unsteady Kutta–Joukowski theorem on the bound segments (attached flow; independent check
    /// of `force_g` when the LEV model is off).
    pub force_kj_g: Vec3,
    /// Moment (N·m, G) of the Kutta–Joukowski forces about the caller's point.
    pub moment_kj_g: Vec3,
    /// The leading-edge suction part of `force_g` (N, G); with the LEV model this is the rotated (normal) force.
    pub suction_force_g: Vec3,
}

/// Loads of all surfaces at one time.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct StepLoads {
    /// Time t_n at which the loads hold (s): the time of the motions passed to the step.
    pub time: f64,
    /// Index n of the step (0 for the first after construction or `reset`).
    pub step: usize,
    /// One entry per surface, in the order of construction.
    pub surfaces: Vec<SurfaceLoads>,
}

/// Leading-edge singularity coefficient C from the cumulative circulations `g1 = Γ(x1)`, `g2 = Γ(x2)` at distances
/// x1 < x2 from the edge (two-term fit), or from `g1` alone when `g2` is `None`.
pub(crate) fn edge_singularity(g1: f64, x1: f64, second: Option<(f64, f64)>) -> f64 {
    match second {
        Some((g2, x2)) if x2 > x1 && x1 > 0.0 => {
            // [2√x1, (2/3)x1^1.5; 2√x2, (2/3)x2^1.5] [C; D] = [g1; g2]
            let a11 = 2.0 * x1.sqrt();
            let a12 = 2.0 / 3.0 * x1.powf(1.5);
            let a21 = 2.0 * x2.sqrt();
            let a22 = 2.0 / 3.0 * x2.powf(1.5);
            (g1 * a22 - g2 * a12) / (a11 * a22 - a12 * a21)
        }
        _ if x1 > 0.0 => g1 / (2.0 * x1.sqrt()),
        _ => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edge_fit_recovers_flat_plate_expansion() {
        // γ = 2 sqrt((1−x)/x) (U α = 1, c = 1): C = 2.
        let g = |x: f64| {
            let n = 20000;
            let h = x / n as f64;
            // ∫ 2 sqrt((1−s)/s) ds with s = u², ds = 2u du: ∫ 4 sqrt(1−u²) du over u in [0, √x]
            let ux = x.sqrt();
            (0..n)
                .map(|k| {
                    let u = (k as f64 + 0.5) * ux / n as f64;
                    4.0 * (1.0 - u * u).sqrt() * ux / n as f64
                })
                .sum::<f64>()
                + 0.0 * h
        };
        let c1 = edge_singularity(g(0.125), 0.125, None);
        let c2 = edge_singularity(g(0.125), 0.125, Some((g(0.25), 0.25)));
        assert!((c2 - 2.0).abs() < 0.01 * 2.0, "{c2}");
        assert!((c1 - 2.0).abs() > (c2 - 2.0).abs());
    }
}
