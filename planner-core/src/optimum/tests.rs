//! The programme against brute force over every set of sites, and against the lower bound.

use super::*;
use crate::fixtures::paper_like;
use crate::rng::SplitMix64;

/// The least ticks over every increasing set of candidates as sites, each heading followed
/// exactly (no labels dropped).
fn brute_force(p: &Programme) -> Option<u64> {
    let n = p.cands.len();
    assert!(n <= 22, "{n} candidates is too many to enumerate");
    let inner = n - 2;
    let mut best: Option<u64> = None;
    'sets: for mask in 0u32..(1 << inner) {
        let mut chain = vec![0];
        chain.extend((0..inner).filter(|b| mask & (1 << b) != 0).map(|b| b + 1));
        chain.push(n - 1);
        let (mut ticks, mut heading, mut held, mut slop) = (0, p.params.ugv.heading, false, 0.0);
        for (k, w) in chain.windows(2).enumerate() {
            let (a, b) = (&p.cands[w[0]], &p.cands[w[1]]);
            let ugv = p.ugv_ticks(a, heading, held, b);
            let segment = p.uav_ticks(a, b).max(ugv.ticks);
            let takes_off =
                p.uav_fits(a, b) && p.take_off.ugv_allows(a.point, heading, held, slop, b.point);
            if segment > p.max_ticks || !takes_off {
                continue 'sets;
            }
            let stop = if k + 2 == chain.len() {
                0
            } else {
                p.refuel_ticks
            };
            ticks += segment + stop;
            heading = ugv.heading;
            slop = p.take_off.heading_slop(a.point, held, b.point);
            held = p.uav_ticks(a, b) < ugv.on_site;
        }
        best = Some(best.map_or(ticks, |b| b.min(ticks)));
    }
    best
}

fn random_mission(rng: &mut SplitMix64) -> (MissionParams, Vec<f64>) {
    let mut u = || rng.next_u64() as f64 / u64::MAX as f64;
    let targets = (0..3)
        .map(|_| Point2::new(10.0 + 30.0 * u(), 10.0 + 30.0 * u()))
        .collect();
    let mut p = paper_like(targets);
    p.uav.fuel_capacity = 40.0 + 40.0 * u();
    p.ugv.speed = 0.4 + 1.2 * u();
    p.ugv.heading = 6.0 * u();
    let costs = (0..3).map(|_| 12.0 * u()).collect();
    (p, costs)
}

#[test]
fn the_programme_finds_what_brute_force_finds() {
    let mut rng = SplitMix64::new(17);
    let mut solved = 0;
    for _ in 0..300 {
        let (p, costs) = random_mission(&mut rng);
        let o = OptimumOptions {
            spacing_m: 30.0,
            dt: 0.1,
        };
        let path = TourPath::new(p.depot, &p.targets, &[0, 1, 2]);
        let prog = Programme::new(&p, &path, &costs, o).unwrap();
        if prog.cands.len() > 22 {
            continue;
        }
        let dp = prog.solve().map(|x| x.ticks);
        assert_eq!(dp, brute_force(&prog), "{p:?} {costs:?}");
        solved += dp.is_some() as usize;
    }
    assert!(solved >= 100, "only {solved} feasible instances");
}

#[test]
fn the_optimum_is_above_the_lower_bound_and_one_tank_needs_no_stop() {
    let p = paper_like(vec![Point2::new(30.0, 25.0), Point2::new(30.0, 30.0)]);
    let o = OptimumOptions {
        spacing_m: DEFAULT_SPACING_M,
        dt: 0.05,
    };
    // 5 + 5 + 7.07 m of flight and 6 units of work: 23.07 units, one tank.
    let x = optimum(&p, &[0, 1], &[2.0, 4.0], o).unwrap();
    assert!(x.sites.is_empty(), "{:?}", x.sites);
    let lb = lower_bound(&p, 5.0 + 5.0 + 50f64.sqrt(), &[2.0, 4.0]);
    // Landing within the rendezvous radius at home saves up to radius / speed on the bound.
    let home = p.rendezvous_radius / p.uav.speed;
    assert!(
        x.mission_time >= lb - home - 1e-9 && x.mission_time <= lb + 4.0 * o.dt,
        "{x:?} {lb}"
    );
    // Costs beyond one tank need a stop, and a refuel.
    let y = optimum(&p, &[0, 1], &[20.0, 20.0], o).unwrap();
    assert_eq!(y.sites.len(), 1, "{y:?}");
    assert!(y.mission_time >= lower_bound(&p, 17.07, &[20.0, 20.0]) - home);
}

#[test]
fn the_tour_either_way_round_gives_the_same_optimum() {
    let mut rng = SplitMix64::new(29);
    for _ in 0..40 {
        let (p, costs) = random_mission(&mut rng);
        let o = OptimumOptions {
            spacing_m: DEFAULT_SPACING_M,
            dt: 0.1,
        };
        let ahead = optimum(&p, &[2, 0, 1], &costs, o);
        let back = optimum(&p, &[1, 0, 2], &costs, o);
        assert_eq!(ahead, back, "{p:?} {costs:?}");
    }
}

#[test]
fn bad_input_is_refused() {
    let p = paper_like(vec![Point2::new(30.0, 25.0)]);
    let o = |spacing_m, dt| OptimumOptions { spacing_m, dt };
    for (costs, opt) in [
        (vec![1.0, 2.0], o(0.25, 0.1)),
        (vec![f64::NAN], o(0.25, 0.1)),
        (vec![1.0], o(0.0, 0.1)),
        (vec![1.0], o(0.25, -1.0)),
    ] {
        assert!(matches!(
            optimum(&p, &[0], &costs, opt),
            Err(OptimumError::Input(_))
        ));
    }
    // A target that costs more than a tank cannot be flown at all.
    assert_eq!(
        optimum(&p, &[0], &[60.0], o(0.25, 0.1)),
        Err(OptimumError::Infeasible)
    );
}
