//! The link of the polygon ribbon (`observe::polygon_link`, docs/numerics.md §8): the rod's
//! polyline with its frames, closed by rays along the clamp axis. It is exact while the
//! polyline does not pass through itself and moves by an even integer when it does, so it
//! checks topology without the O((κΔs)²) by which the twist integral and the polyline's
//! writhe differ.

use hockle_core::geometry::Centerline;
use hockle_core::observe::{polygon_link, writhe_gauss};
use hockle_core::scenario::Scene;
use hockle_core::simulation::Simulation;
use hockle_core::solver::SpaceOrder;
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

#[test]
fn the_polygon_link_of_a_straight_twisted_rod_is_its_twist() {
    let (intervals, length) = (40, 1.0);
    let ds = length / intervals as f64;
    for fourth in [false, true] {
        for r in [0.0, 0.37, -2.5] {
            let mut line = Centerline::with_nodes(intervals + 1).with_fourth_order(fourth);
            let kappa = Vector3::new(0.0, 0.0, 2.0 * PI * r / length);
            line.reconstruct(
                std::iter::repeat_n(kappa, intervals + 1),
                ds,
                &Matrix3::identity(),
                &Vector3::zeros(),
            );
            let link = polygon_link(&line, &Vector3::z());
            assert!((link - r).abs() < 1e-9, "R = {r}, fourth {fourth}: {link}");
        }
    }
}

/// The Table-1 rod at R = −3 without contact, through its pop-out at d ≈ 0.35, where it
/// passes through itself (twice from the hybrid runs' equilibrium start): the polygon link
/// stays at R to the 2e-8 its equilibrium start carries before, and is R + 2k, k ≠ 0, to the
/// same after (measured at both space orders). The twist integral plus the polyline's writhe
/// is off by up to 1.3e-4 before the crossing (order 2, measured).
#[test]
fn the_polygon_link_keeps_the_twist_until_the_rod_passes_through_itself() {
    let r = -3.0;
    for order in [SpaceOrder::Second, SpaceOrder::Fourth] {
        let mut scene = Scene::default();
        scene.loading.twist_turns = r;
        scene.loading.d_end = 0.36;
        scene.numerics.space_order = order;
        let mut sim = Simulation::new(&scene).expect("scene");
        let (mut before, mut mixed, mut after) = (0.0_f64, 0.0_f64, None);
        // The crossing watch against the link: steps whose link moved, and steps the watch
        // flagged whose link did not (two crossings of opposite sign, or a false alarm).
        let (mut last_passes, mut last_count, mut unflagged, mut unlinked) = (0.0, 0, 0, 0);
        while !sim.protocol_done() {
            sim.step().expect("the step");
            let line = sim.centerline();
            let off = polygon_link(line, &Vector3::z()) - r;
            let passes = (off / 2.0).round();
            let count = sim.self_crossings().count;
            match (passes != last_passes, count > last_count) {
                (true, false) => unflagged += 1,
                (false, true) => unlinked += 1,
                _ => {}
            }
            (last_passes, last_count) = (passes, count);
            if passes == 0.0 && after.is_none() {
                before = before.max(off.abs());
                let wr = writhe_gauss(&line.positions, &Vector3::z());
                mixed = mixed.max((sim.observables().twist + wr - r).abs());
            } else {
                let stray = after.map_or(0.0_f64, |(_, e): (f64, f64)| e);
                after = Some((passes, stray.max((off - 2.0 * passes).abs())));
            }
        }
        println!(
            "{order:?}: before the crossing |Lk − R| ≤ {before:.2e} (Tw + Wr_Gauss: {mixed:.2e}); \
             after (passes, largest distance from R + 2k): {after:?}"
        );
        assert!(
            before < 1e-7,
            "{order:?}: |Lk − R| = {before:.3e} before the crossing"
        );
        let (passes, stray) = after.expect("the rod passes through itself before d = 0.36");
        assert!(passes != 0.0);
        assert!(stray < 1e-7, "{order:?}: Lk − R − 2k = {stray:.3e}");
        let found = sim.self_crossings();
        println!(
            "{order:?}: the watch flagged {} substeps, first at {:?}; steps whose link moved \
             unflagged {unflagged}, flagged steps whose link stayed {unlinked}",
            found.count, found.first
        );
        assert!(found.count > 0);
        assert_eq!(unflagged, 0, "{order:?}: a crossing the watch did not see");
        assert_eq!(
            unlinked, 0,
            "{order:?}: the watch flagged a step whose link stayed"
        );
    }
}

#[test]
fn a_rod_with_contact_on_is_not_watched_and_one_that_does_not_cross_is_never_flagged() {
    // R = −3 with contact: it never passes through itself, and is not watched.
    let mut scene = Scene::default();
    scene.loading.twist_turns = -3.0;
    scene.loading.d_end = 0.36;
    scene.set_self_contact(true);
    let mut sim = Simulation::new(&scene).expect("scene");
    while !sim.protocol_done() {
        sim.step().expect("the step");
    }
    assert_eq!(sim.self_crossings(), Default::default());
    assert_eq!(sim.snapshot().self_crossings, Default::default());
    // R = 1 without contact, buckled to d = 0.6 past its spatial bifurcation: never near
    // itself, never flagged.
    let mut scene = Scene::default();
    scene.loading.twist_turns = 1.0;
    scene.loading.d_end = 0.6;
    let mut sim = Simulation::new(&scene).expect("scene");
    while !sim.protocol_done() {
        sim.step().expect("the step");
    }
    assert_eq!(sim.self_crossings().count, 0);
}
