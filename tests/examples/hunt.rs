use launch::engine::run_mission;
use planner_core::{AbandonRule, MissionParams, Point2, SplitMix64, UavParams, UgvParams};
use world_sim::{Area, NullSink, ProcessingModel, Scenario, SimParams};
fn u(r: &mut SplitMix64) -> f64 {
    (r.next_u64() >> 11) as f64 / (1u64 << 53) as f64
}
static TICKS: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
fn main() {
    let only: Option<u64> = std::env::args().nth(1).map(|a| a.parse().unwrap());
    let mut r = SplitMix64::new(99);
    for case in 0..3000 {
        let n = 1 + r.below(100);
        let side = 20.0 + 100.0 * u(&mut r);
        let capacity = 50.0 + 450.0 * u(&mut r);
        let speed = 1.0 + 4.0 * u(&mut r);
        let ratio = 0.2 + 0.8 * u(&mut r);
        let turn = 0.3 + 1.2 * u(&mut r);
        let share = 0.7 * u(&mut r);
        let resume = r.below(2) == 1;
        let dt = [0.05, 0.1, 0.25][r.below(3)];
        let targets: Vec<_> = (0..n)
            .map(|_| Point2::new(u(&mut r) * side, u(&mut r) * side))
            .collect();
        let values: Vec<f64> = (0..n)
            .map(|_| {
                let c = u(&mut r);
                c * c * share * capacity * 1.3
            })
            .collect();
        let s = Scenario {
            name: "hunt".into(),
            seed: case,
            area: Area {
                width: side,
                height: side,
            },
            params: MissionParams {
                depot: Point2::new(side / 2.0, side / 2.0),
                targets,
                uav: UavParams {
                    speed,
                    fuel_capacity: capacity,
                    fuel_per_metre: 1.0,
                    refuel_time: 5.0,
                    reserve: 0.0,
                },
                ugv: UgvParams {
                    speed: ratio * speed,
                    turn_rate: turn,
                    heading: 0.0,
                },
                rendezvous_radius: 0.5,
                on_abandon: if resume {
                    AbandonRule::Resume
                } else {
                    AbandonRule::Restart
                },
            },
            processing: ProcessingModel::Fixed { values },
            sim: SimParams {
                dt,
                max_time: 3.0e4,
            },
        };
        if let Some(o) = only {
            if o != case {
                continue;
            }
            let f = std::fs::File::create("/tmp/hunt.jsonl").unwrap();
            let mut sink = launch::events_out::JsonlSink::new(f);
            let sum = run_mission(&s, &mut sink).unwrap();
            sink.finish().unwrap();
            println!("{sum:?}");
            return;
        }
        match run_mission(&s, &mut NullSink) {
            Ok(sum) => {
                TICKS.fetch_add(sum.ticks, std::sync::atomic::Ordering::Relaxed);
                if sum.ticks > 200_000 {
                    println!(
                        "long case {case}: {} ticks n={n} share={share:.2} resume={resume}",
                        sum.ticks
                    );
                }
                if sum.status == world_sim::MissionStatus::Failed || sum.fuel_depletions > 0 {
                    println!(
                        "case {case}: n={n} side={side:.1} cap={capacity:.1} v={speed:.2} ratio={ratio:.2} turn={turn:.2} share={share:.2} resume={resume} dt={dt}: {} | {} ticks, {} rdv, {} abandoned",
                        sum.reason, sum.ticks, sum.rendezvous, sum.abandoned
                    );
                }
            }
            Err(_) => {}
        }
    }
    println!(
        "total ticks {}",
        TICKS.load(std::sync::atomic::Ordering::Relaxed)
    );
}
