//! How fast the moving clamp may travel toward its end-shortening target so that it stops
//! there smoothly (the loading protocol of paper §4.1; docs/numerics.md §9).
//!
//! The clamp is planned step by step: at the end of a step of `h` it must still be able to
//! stop within the gap that is left after the step's travel. Far from the target it brakes at
//! a constant deceleration `accel`; near it the deceleration falls to zero at a constant jerk
//! (the speed then goes as gap^(2/3)), so that neither the clamp's velocity nor its
//! acceleration jumps when it arrives. Both matter for an inextensible rod: the axial force
//! follows the clamp's acceleration at once, and a nearly straight rod turns an axial
//! acceleration into a lateral one amplified by the inverse of its slope.

/// The clamp's largest deceleration (m/s²) and rate of change of deceleration (m/s³)
/// while it brakes toward a target.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TravelLimits {
    /// Deceleration of the constant-deceleration part of the stop (m/s²).
    pub accel: f64,
    /// Jerk of the final approach, in which the deceleration falls to zero (m/s³).
    pub jerk: f64,
}

impl TravelLimits {
    /// The limits for a clamp that reaches `rate` (m/s) from rest in `ramp_s` (s): the
    /// deceleration `rate/ramp_s` and the largest jerk of the smooth start
    /// rate·(3x² − 2x³), x = t/ramp_s, which is 6·rate/ramp_s².
    pub fn for_rate(rate: f64, ramp_s: f64) -> Self {
        let accel = rate / ramp_s;
        TravelLimits {
            accel,
            jerk: 6.0 * accel / ramp_s,
        }
    }

    /// The largest speed (m/s) from which the clamp still stops within `gap_m` (m, ≥ 0):
    /// the smaller of √(2·accel·gap) (constant deceleration) and (j/2)(6·gap/j)^(2/3)
    /// (constant jerk j down to zero deceleration at the target). The two curves cross
    /// where the final approach decelerates at about 1.3·accel.
    pub fn stopping_speed(&self, gap_m: f64) -> f64 {
        if gap_m <= 0.0 {
            return 0.0;
        }
        let constant = (2.0 * self.accel * gap_m).sqrt();
        let j = self.jerk;
        let final_approach = 0.5 * j * (6.0 * gap_m / j).powf(2.0 / 3.0);
        constant.min(final_approach)
    }

    /// The largest deceleration (m/s²) that following [`TravelLimits::stopping_speed`]
    /// asks for: where its two curves cross, (6·g_c·j²)^(1/3) with g_c = 512 a³/(6⁴ j²),
    /// i.e. (512/216)^(1/3)·accel ≈ 1.33·accel.
    pub fn peak_deceleration(&self) -> f64 {
        (512.0_f64 / 216.0).cbrt() * self.accel
    }

    /// The speed toward the target (m/s) at the end of a step of `h` (s) taken at speed
    /// `u0` now (m/s, positive toward the target), from which the clamp can still stop in
    /// what is left of the gap `gap_m` (m) after the step's travel (u0 + u1)·h/2: the root
    /// u1 ≥ 0 of u1 = stopping_speed(gap − (u0 + u1)h/2). Zero when even stopping within
    /// the step would not stay short of the target.
    pub fn braking_speed(&self, gap_m: f64, u0: f64, h: f64) -> f64 {
        let left = |u1: f64| gap_m - 0.5 * (u0 + u1) * h;
        if left(0.0) <= 0.0 {
            return 0.0;
        }
        // φ(u) = u − stopping_speed(left(u)) increases with u: φ(0) < 0, and φ > 0 where
        // nothing is left of the gap.
        let (mut lo, mut hi) = (0.0, 2.0 * gap_m / h - u0);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if mid - self.stopping_speed(left(mid)) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        lo
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Follows the braking law with steps of `h` from speed `u0` toward a target `gap` ahead
    /// until it stops, as the planner does (a step that would reach the target even if it
    /// stopped lands on it at rest): returns (speeds, gaps left) after each step.
    fn follow(limits: &TravelLimits, gap: f64, u0: f64, h: f64) -> (Vec<f64>, Vec<f64>) {
        let (mut u, mut g) = (u0, gap);
        let (mut speeds, mut gaps) = (vec![u], vec![g]);
        for _ in 0..100_000 {
            let u1 = limits.braking_speed(g, u, h).min(u0);
            let travel = 0.5 * (u + u1) * h;
            if travel >= g {
                g = 0.0;
                u = 0.0;
            } else {
                g -= travel;
                u = u1;
            }
            speeds.push(u);
            gaps.push(g);
            if u == 0.0 {
                break;
            }
        }
        (speeds, gaps)
    }

    /// From the rate, the clamp brakes to a stop short of the target and within a gap of
    /// it that vanishes with the step, decelerating at most at the peak deceleration, and
    /// its deceleration falls to zero before it stops (no jump at the arrival).
    #[test]
    fn braking_stops_at_the_target_with_vanishing_deceleration() {
        let limits = TravelLimits::for_rate(0.2, 1.0);
        for h in [0.1, 1e-2, 1e-3] {
            let (speeds, gaps) = follow(&limits, 0.3, 0.2, h);
            assert!(gaps.iter().all(|&g| g >= 0.0), "h = {h}: overshoot");
            let last_gap = *gaps.last().expect("gaps");
            assert!(last_gap < 1e-6, "h = {h}: stopped {last_gap} m short");
            // The speed left when the last step lands on the target is a small fraction of
            // one step's change at the peak deceleration.
            let landing = speeds[speeds.len() - 2];
            assert!(
                landing < 0.1 * limits.peak_deceleration() * h,
                "h = {h}: lands at {landing} m/s"
            );
            let decels: Vec<f64> = speeds.windows(2).map(|w| (w[0] - w[1]) / h).collect();
            let peak = decels.iter().cloned().fold(0.0, f64::max);
            assert!(
                peak <= limits.peak_deceleration() * (1.0 + 1e-9),
                "h = {h}: deceleration {peak} above {}",
                limits.peak_deceleration()
            );
            // In the last step the deceleration has fallen well below its peak (at the
            // constant jerk, to ~ j·h).
            let before_stop = decels[decels.len() - 1];
            assert!(
                before_stop < 0.2 * limits.accel,
                "h = {h}: deceleration {before_stop} just before the stop"
            );
        }
    }

    /// Far from the target the law is the constant deceleration √(2·accel·gap); near it the
    /// constant-jerk approach, which is slower.
    #[test]
    fn stopping_speed_has_both_regimes() {
        let limits = TravelLimits::for_rate(0.2, 1.0);
        let far = 0.05;
        let near = 1e-5;
        assert!((limits.stopping_speed(far) - (2.0 * limits.accel * far).sqrt()).abs() < 1e-15);
        let j = limits.jerk;
        let expected = 0.5 * j * (6.0 * near / j).powf(2.0 / 3.0);
        assert!((limits.stopping_speed(near) - expected).abs() < 1e-15);
        assert!(limits.stopping_speed(near) < (2.0 * limits.accel * near).sqrt());
    }

    /// On the constant-deceleration curve a step keeps the speed on it, decelerating by
    /// exactly accel·h (the planner's step limit is then never the binding one).
    #[test]
    fn braking_speed_keeps_the_constant_deceleration_curve() {
        let limits = TravelLimits::for_rate(0.2, 1.0);
        let gap = 0.08;
        let u0 = limits.stopping_speed(gap);
        let h = 0.01;
        let u1 = limits.braking_speed(gap, u0, h);
        assert!((u0 - u1 - limits.accel * h).abs() < 1e-12, "{u0} -> {u1}");
    }
}
