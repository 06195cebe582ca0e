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
        println!(
            "nc {nc} ns {ns}: a_bern = {:.4} a_kj = {:.4} drag bern {:.5} kj {:.5} CDi_theory {:.5}  suction {:?}",
            f.z / q / alpha,
            fk.z / q / alpha,
            -f.x / q,
            -fk.x / q,
            (f.z / q).powi(2) / (std::f64::consts::PI * 6.0),
            l.surfaces[0].suction_force_g
        );
    }
}

#[test]
fn explore_rect() {
    let alpha = 2f64.to_radians();
    for (nc, ns) in [(1, 40), (4, 40)] {
        let mesh = rect_plate(40.0, 1.0, nc, ns, uvlm_core::lattice::Spacing::Uniform);
        let area = mesh.area();
        let (s, l) = steady(mesh, alpha, 1.0, 1000.0);
        let f = l.surfaces[0].force_g;
        let q = 0.5 * 1.225 * area;
        let g = s.circulations(0).unwrap();
        let mid: f64 = (0..nc).map(|i| g[i * ns + ns / 2]).last().unwrap();
        println!(
            "rect nc {nc}: a = {:.4}  gamma_te_mid/(pi c U a) = {:.4}",
            f.z / q / alpha,
            mid / (std::f64::consts::PI * alpha)
        );
        let colloc = s.surface(0).unwrap().collocation_local()[ns / 2];
        println!(
            "  colloc {colloc:?}  rings {:?}",
            &s.surface(0).unwrap().ring_nodes_local()[ns / 2]
        );
    }
}

#[test]
fn explore_ell_dist() {
    let alpha = 2f64.to_radians();
    let (nc, ns) = (4, 16);
    let mesh = elliptic_wing(6.0, nc, ns);
    println!("area {} exact {}", mesh.area(), 4.0 / 6.0);
    let (s, _l) = steady(mesh.clone(), alpha, 1.0, 1000.0);
    let g = s.circulations(0).unwrap();
    for j in 0..ns {
        let y = 0.5 * (mesh.node(0, j).y + mesh.node(0, j + 1).y);
        let gt = g[(nc - 1) * ns + j];
        println!(
            "y {y:.3} G {gt:.5} G/sqrt {:.5} chord {:.4}",
            gt / (1.0 - y * y).sqrt(),
            mesh.node(0, j).x - mesh.node(nc, j).x
        );
    }
}

#[test]
fn explore_ell_stepped() {
    use uvlm_core::lattice::{SurfaceMesh, Spacing};
    let alpha = 2f64.to_radians();
    for (nc, ns) in [(4, 16), (8, 32), (16, 64)] {
    let c0 = 8.0 / (std::f64::consts::PI * 6.0);
    let eta = Spacing::Cosine.stations(ns);
    // duplicate nodes per strip not allowed; instead evaluate chord at node stations but use tip chord = chord at 0.5*(last two)
    let mut nodes = vec![];
    for i in 0..=nc {
        for j in 0..=ns {
            let y = -1.0 + 2.0 * eta[j];
            let mut c = c0 * (1.0 - y * y).max(0.0).sqrt();
            if j == 0 || j == ns { let y2 = -1.0 + 2.0 * eta[if j==0 {1} else {ns-1}]; let ym = 0.5*(y+y2); c = c0 * (1.0 - ym*ym).sqrt() * 0.5; }
            let xi = i as f64 / nc as f64;
            nodes.push(Vec3::new(0.25 * c - xi * c, y, 0.0));
        }
    }
    let mesh = SurfaceMesh::from_nodes(nc, ns, nodes).unwrap();
    let area = mesh.area();
    let (_s, l) = common::steady(mesh, alpha, 1.0, 1000.0);
    let q = 0.5 * 1.225 * area;
    println!("blunt tip nc {nc}: a_bern {:.4} a_kj {:.4}", l.surfaces[0].force_g.z / q / alpha, l.surfaces[0].force_kj_g.z / q / alpha);
    }
}

#[test]
fn explore_rect6() {
    let alpha = 2f64.to_radians();
    for (nc, ns) in [(8, 40)] {
        for wl in [10.0, 100.0, 1000.0] {
        let mesh = rect_plate(6.0, 1.0, nc, ns, uvlm_core::lattice::Spacing::Cosine);
        let area = mesh.area();
        let (_s, l) = steady(mesh, alpha, 1.0, wl);
        let q = 0.5 * 1.225 * area;
        println!("rect6 wl {wl} a_bern {:.4} a_kj {:.4}", l.surfaces[0].force_g.z / q / alpha, l.surfaces[0].force_kj_g.z / q / alpha);
        }
    }
}
