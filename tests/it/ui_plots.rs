//! The live P–d plot's markers: the current state, and one asterisk per jump (a fast change
//! of writhe), none for a quasi-static drift.

use hockle::observe::Observables;
use hockle::snapshot::SweepDirection;
use hockle::ui::plots::{JUMP_WINDOW_S, JUMP_WRITHE_TURNS, PlotHistory};

fn state(t: f64, d: f64, p: f64, writhe: f64) -> Observables {
    Observables {
        t,
        d,
        end_tension: p,
        writhe,
        ..Observables::default()
    }
}

#[test]
fn a_fast_writhe_change_is_one_jump_and_a_slow_drift_none() {
    let mut h = PlotHistory::new();
    let dt = 0.1;
    // 60 s of slow drift: 0.5 turns in all, far below the jump rate.
    for k in 0..600 {
        let t = k as f64 * dt;
        h.push(
            &state(t, 0.001 * k as f64, -1.0, 0.5 * t / 60.0),
            SweepDirection::Up,
        );
    }
    assert!(h.jumps.is_empty(), "{:?}", h.jumps);
    assert_eq!(h.current(), Some([0.599, -1.0]));
    // Then the writhe snaps by one turn within half a second, and holds.
    let mut w = 0.5;
    for k in 600..700 {
        let t = k as f64 * dt;
        if (600..605).contains(&k) {
            w += 0.2;
        }
        h.push(&state(t, 0.001 * k as f64, -2.0, w), SweepDirection::Up);
    }
    assert_eq!(h.jumps.len(), 1, "{:?}", h.jumps);
    let [d, _] = h.jumps[0];
    assert!(
        (0.6..0.606).contains(&d),
        "the jump is marked where it began: {d}"
    );
    const { assert!(1.0 > JUMP_WRITHE_TURNS && 0.5 < JUMP_WINDOW_S) };
}
