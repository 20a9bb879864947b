//! Self-contact (docs/numerics.md §13): the scene keys, and a twisted rod thick enough for
//! its ply to be resolved, compressed through its pop-out into a plectoneme — with contact
//! it never passes through itself and keeps its link Tw + Wr = R; without contact the same
//! rod passes through itself and its link jumps by 2.

use hockle_core::observe::writhe_gauss;
use hockle_core::scenario::Scene;
use hockle_core::simulation::Simulation;
use nalgebra::Vector3;

#[test]
fn contact_keys_parse_and_bad_values_name_the_key() {
    let scene = Scene::from_toml_str(
        "[contact]\nself = true\ndiameter = 0.02\nstiffness = 5.0\n",
        "test.toml",
    )
    .expect("contact keys");
    assert!(scene.contact.self_contact);
    assert_eq!(scene.contact.diameter_m, Some(0.02));
    assert_eq!(scene.contact.stiffness, Some(5.0));
    let model = scene.contact.model(&scene.rod).expect("contact on");
    assert_eq!((model.diameter_m, model.stiffness), (0.02, 5.0));
    assert!(
        Scene::default()
            .contact
            .model(&Scene::default().rod)
            .is_none()
    );
    for (text, key) in [
        ("self = 1", "contact.self"),
        ("diameter = -0.01", "contact.diameter"),
        ("diameter = 2.0", "contact.diameter"),
        ("stiffness = 0.0", "contact.stiffness"),
        ("reach = 1.0", "reach"),
    ] {
        let e = Scene::from_toml_str(&format!("[contact]\n{text}\n"), "test.toml")
            .expect_err(text)
            .to_string();
        assert!(e.contains(key), "{text}: {e}");
    }
}

/// The Table-1 rod on `intervals` intervals as a tube of diameter L/50, twisted by R = 4
/// turns and compressed at 0.05 m/s to d = `d_end`.
fn thick_twisted(contact: bool, intervals: usize, d_end: f64) -> Scene {
    let mut scene = Scene::default();
    scene.rod.intervals = intervals;
    scene.rod.diameter_m = 0.02;
    scene.loading.twist_turns = 4.0;
    scene.loading.rate_m_per_s = 0.05;
    scene.loading.d_end = d_end;
    scene.contact.self_contact = contact;
    scene
}

/// Smallest distance between two centerline segments more than `apart` (m) apart in arc
/// length (brute force over all pairs).
fn min_distance(points: &[Vector3<f64>], ds: f64, apart: f64) -> f64 {
    let n = points.len() - 1;
    let skip = (apart / ds).ceil() as usize + 1;
    let mut best = f64::INFINITY;
    for a in 0..n {
        for b in (a + skip)..n {
            let c = hockle_core::contact::distance::closest_points(
                &points[a],
                &points[a + 1],
                &points[b],
                &points[b + 1],
            );
            best = best.min(c.distance_m);
        }
    }
    best
}

/// The snapshot's contact picture: with contact on a smallest gap above −1 % of D and one
/// point per active pair, each between the two touching surfaces (about D/2 from the
/// centerline); with contact off neither.
fn check_snapshot_contacts(sim: &Simulation, contacts: u32, d: f64) {
    let snap = sim.snapshot();
    if !sim.scene().contact.self_contact {
        assert!(snap.contact_min_gap_m.is_none() && snap.contact_points.is_empty());
        return;
    }
    let gap = snap.contact_min_gap_m.expect("contact on: a smallest gap");
    assert!(gap > -0.01 * d, "gap {gap}");
    assert_eq!(snap.contact_points.len(), contacts as usize);
    let line = &sim.centerline().positions;
    for p in &snap.contact_points {
        let p = Vector3::from(*p);
        let nearest = line
            .windows(2)
            .map(|w| {
                let c = hockle_core::contact::distance::closest_points(&w[0], &w[1], &p, &p);
                c.distance_m
            })
            .fold(f64::INFINITY, f64::min);
        assert!(
            (0.49 * d..1.5 * d).contains(&nearest),
            "contact point {p:?} at {nearest} m from the centerline, D = {d}"
        );
    }
}

/// What a run shows: the smallest segment distance (m) and the largest |Tw + Wr − R| with
/// the writhe of the Gauss integral, sampled every `every` steps, and whether it finished.
fn run(scene: &Scene, every: usize) -> (f64, f64, u32, bool) {
    let mut sim = Simulation::new(scene).expect("scene");
    let d = scene.rod.diameter_m;
    let ds = sim.solver().ds();
    let (mut closest, mut link_error, mut contacts) = (f64::INFINITY, 0.0_f64, 0);
    let mut step = 0;
    while !sim.protocol_done() {
        if sim.step().is_err() {
            return (closest, link_error, contacts, false);
        }
        step += 1;
        if step % every == 0 {
            let pts = &sim.centerline().positions;
            closest = closest.min(min_distance(pts, ds, 2.0 * d));
            let o = sim.observables();
            let wr = writhe_gauss(pts, &Vector3::z());
            link_error = link_error.max((o.twist + wr - scene.loading.twist_turns).abs());
            contacts = contacts.max(o.contacts);
            check_snapshot_contacts(&sim, o.contacts, d);
        }
    }
    (closest, link_error, contacts, true)
}

/// The link is checked on Δs = D/4: in the ply the curvature radius is about D, and the
/// twist integral and the polyline's writhe carry O((κΔs)²) errors — measured to d = 0.6,
/// max |Tw + Wr − R| is 1.7e-3 at N = 100 (Δs = D/2) and 4.5e-4 at N = 200.
#[test]
fn a_twisted_tube_pops_out_into_a_ply_without_passing_through_itself() {
    let d_end = 0.45;
    let with = thick_twisted(true, 200, d_end);
    let (closest, link_error, contacts, finished) = run(&with, 5);
    let d = with.rod.diameter_m;
    assert!(finished, "the run with contact reaches d = {d_end}");
    assert!(contacts > 10, "the ply is in contact ({contacts} pairs)");
    assert!(closest >= 0.99 * d, "closest {closest:.5} m, D = {d}");
    assert!(link_error <= 1e-3, "|Tw + Wr − R| up to {link_error:.2e}");
    // Without contact the same rod passes through itself within a step of its pop-out
    // (d ≈ 0.27): the link of the Gauss writhe jumps by 2 at each crossing (Fuller's
    // writhe, followed continuously, does not see it). From the equilibrium start of hybrid
    // runs it crosses twice before d = 0.45 (4.00); from the imperfect shape at rest, once.
    let (_, link_error, _, finished) = run(&thick_twisted(false, 100, d_end), 5);
    assert!(finished);
    let crossings = (link_error / 2.0).round();
    assert!(
        crossings >= 1.0 && (link_error - 2.0 * crossings).abs() < 0.05,
        "without contact: |Tw + Wr − R| up to {link_error:.3}"
    );
}
