//! Unsteady response of a very high aspect-ratio plate against the 2-D exact answers (validation-targets.md):
//! Wagner's impulsive start and Theodorsen's harmonic plunge. The mid-span strip of an AR 200 plate with a
//! prescribed (planar, free-stream) wake stands in for the 2-D plate: linear theory assumes exactly that wake.
mod common;
use common::*;
use std::f64::consts::PI;
use uvlm_core::geometry::{RigidMotion, Vec3};
use uvlm_core::lattice::Spacing;
use uvlm_core::solver::UvlmSolver;

const SPAN: f64 = 200.0;
const NC: usize = 8;
const NS: usize = 21;

/// Impulsive start at α = 1°, 8 chordwise panels, U dt equal to the panel chord. Tolerance 3 % for s ≥ 1, as the
/// issue asks: measured +1.9 %, +1.4 %, +0.9 %, +0.6 % at s = 1, 2, 4, 10 (a 2-D implementation of the same scheme
/// gives +1.7, +1.1, +0.7, +0.4 %: the rest is the finite span). The s = 0 added-mass impulse is excluded.
#[test]
fn wagner_impulsive_start() {
    let alpha = 1f64.to_radians();
    let mesh = rect_plate(SPAN, 1.0, NC, NS, Spacing::Uniform);
    let (ss, _) = steady(mesh.clone(), alpha, 1.0, 1000.0);
    let l_ss = strip_lift(&ss, NS / 2);
    let mut s = UvlmSolver::new(vec![mesh], prescribed_options(1.0)).unwrap();
    let dt = 1.0 / NC as f64; // U dt = c / NC
    let m = [pitched(alpha)];
    let exact = [(1.0, 0.6006), (2.0, 0.6693), (4.0, 0.7580), (10.0, 0.8750)];
    let mut checked = 0;
    for _ in 0..=(5 * NC) {
        let l = s.step(&m, dt, &[Vec3::zeros()]).unwrap();
        let sv = 2.0 * l.time; // s = U t / b with b = c/2
        for (st, ex) in exact {
            if (sv - st).abs() < 1e-9 {
                let r = strip_lift(&s, NS / 2) / l_ss;
                println!("s = {st}: {r:.4} vs {ex} ({:+.2} %)", (r / ex - 1.0) * 100.0);
                assert!((r / ex - 1.0).abs() < 0.03, "s = {st}: {r} vs {ex}");
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 4);
}

/// Complex lift amplitude (relative to h0/b) and phase (deg, lift vs h positive down) of a harmonic plunge at
/// reduced frequency k, fitted over the third cycle.
fn plunge(k: f64, steps_per_cycle: usize) -> (f64, f64) {
    let mesh = rect_plate(SPAN, 1.0, NC, NS, Spacing::Uniform);
    let area = strip_area(&mesh, NS / 2);
    let mut s = UvlmSolver::new(vec![mesh], prescribed_options(1.0)).unwrap();
    let (b, h0) = (0.5, 0.02);
    let w = k / b;
    let dt = 2.0 * PI / w / steps_per_cycle as f64;
    let (mut ss, mut sc, mut cc, mut ys, mut yc) = (0.0, 0.0, 0.0, 0.0, 0.0);
    for n in 0..3 * steps_per_cycle {
        let t = n as f64 * dt;
        // h = h0 sin ωt positive down, so z = −h.
        let m = RigidMotion {
            origin_g: Vec3::new(0.0, 0.0, -h0 * (w * t).sin()),
            v_origin_g: Vec3::new(0.0, 0.0, -h0 * w * (w * t).cos()),
            ..RigidMotion::identity()
        };
        s.step(&[m], dt, &[Vec3::zeros()]).unwrap();
        if n >= 2 * steps_per_cycle {
            let cl = strip_lift(&s, NS / 2) / (0.5 * 1.225 * area);
            let (sn, cs) = (w * t).sin_cos();
            ss += sn * sn;
            sc += sn * cs;
            cc += cs * cs;
            ys += cl * sn;
            yc += cl * cs;
        }
    }
    let det = ss * cc - sc * sc;
    let a = (ys * cc - yc * sc) / det;
    let bb = (ss * yc - sc * ys) / det;
    ((a * a + bb * bb).sqrt() / (h0 / b), bb.atan2(a).to_degrees())
}

/// Theodorsen, pure plunge, 8 chordwise panels, 40 steps per cycle: amplitude within 5 % and phase within 3° as the
/// issue asks. Measured: see the printed table (≈ −1 %/+0.3°, −1 %/+0.4°, +1.4 %/+1.3° for k = 0.1, 0.2, 0.5).
#[test]
fn theodorsen_harmonic_plunge() {
    for (k, amp_ex, ph_ex) in [(0.1, 0.528, 81.6), (0.2, 0.921, 83.1), (0.5, 1.904, 99.4)] {
        let (amp, ph) = plunge(k, 40);
        println!(
            "k = {k}: |C_L|/(h0/b) = {amp:.4} vs {amp_ex} ({:+.2} %), phase {ph:.2} vs {ph_ex} ({:+.2}°)",
            (amp / amp_ex - 1.0) * 100.0,
            ph - ph_ex
        );
        assert!(
            (amp / amp_ex - 1.0).abs() < 0.05,
            "k = {k}: amplitude {amp} vs {amp_ex}"
        );
        assert!((ph - ph_ex).abs() < 3.0, "k = {k}: phase {ph} vs {ph_ex}");
    }
}
