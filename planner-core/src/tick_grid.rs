//! Seconds to whole ticks, with one rounding for every caller: the world's clock (refuelling),
//! the planner (the radio's bound, re-send periods, the UGV's time-to-go), the fault model
//! (delays, outages, the declared-bound check) and the tests.

/// s of slack below which a duration counts as a whole number of ticks: float error in
/// `seconds` (e.g. 0.25 s written as 0.1 + 0.15) must not add a tick.
const SLACK_S: f64 = 1e-9;

/// Whole ticks of `dt` seconds that cover `seconds` (0 for none or less). The slack is taken in
/// seconds, `(seconds - 1e-9) / dt`: the rounding the reference logs (`tests/tests/golden.rs`)
/// need, since the world's refuelling and the planner's radio bound count with it. Taking it in
/// ticks instead (`seconds / dt - 1e-9`) differs only for durations within 1e-9 s of a tick
/// boundary.
pub fn ticks_covering(seconds: f64, dt: f64) -> u64 {
    ((seconds - SLACK_S) / dt).ceil().max(0.0) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn whole_multiples_take_no_extra_tick() {
        assert_eq!(ticks_covering(0.0, 0.05), 0);
        assert_eq!(ticks_covering(-1.0, 0.05), 0);
        assert_eq!(ticks_covering(0.25, 0.05), 5);
        assert_eq!(ticks_covering(0.1 + 0.15, 0.05), 5);
        assert_eq!(ticks_covering(0.2500001, 0.05), 6);
        assert_eq!(ticks_covering(10.0, 0.05), 200);
        assert_eq!(ticks_covering(0.25, 0.1), 3);
    }
}
