mod common;
use common::*;
use uvlm_core::geometry::Vec3;

#[test]
fn explore_steady() {
    let alpha = 2f64.to_radians();
    for (nc, ns) in [(4, 16), (8, 32), (16, 64)] {
        let mesh = elliptic_wing(6.0, nc, ns);
        let area = mesh.area();
        let (_s, l) = steady(mesh, alpha, 1.0, 1000.0);
        let f = l.surfaces[0].force_g;
        let fk = l.surfaces[0].force_kj_g;
        let q = 0.5 * 1.225 * area;
        let rot = Vec3::new(-alpha.sin(), 0.0, alpha.cos());
        let _ = rot;
        println!("nc {nc} ns {ns}: a_bern = {:.4} a_kj = {:.4} drag bern {:.5} kj {:.5} CDi_theory {:.5}  suction {:?}",
            f.z / q / alpha, fk.z / q / alpha, -f.x / q, -fk.x / q, (f.z/q).powi(2)/(std::f64::consts::PI*6.0), l.surfaces[0].suction_force_g);
    }
}
