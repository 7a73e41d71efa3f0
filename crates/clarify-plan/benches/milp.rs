//! MILP planner on stlpy's reach-avoid benchmark: a margin-feasible plan (ρ ≥ 0.1) at
//! T = 10 / 15 / 20 / 25, the problem stlpy + Gurobi solves in 0.028 / 0.096 / 0.23 / 0.25 s
//! when maximising ρ (solvers-and-gp.md §2). `bench/stlpy/run.py` times stlpy on this machine.
//!
//! Run: `cargo bench -p clarify-plan --bench milp`.

use std::time::Duration;

use clarify_logic::Spec;
use clarify_plan::milp::MilpPlanner;
use clarify_plan::milp::benchmark::stlpy_reach_avoid;
use clarify_plan::planner::{PlanOptions, Planner};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

fn reach_avoid(c: &mut Criterion) {
    let mut group = c.benchmark_group("milp_reach_avoid_feasible_rho0.1");
    group.sample_size(10);
    group.measurement_time(Duration::from_secs(10));
    for t in [10usize, 15, 20, 25] {
        let (scene, formula, config) = stlpy_reach_avoid(t);
        let planner = MilpPlanner::with_config(config);
        let spec = Spec::Stl(formula);
        let options = PlanOptions {
            margin: 0.1,
            time_limit: Duration::from_secs(60),
            ..PlanOptions::default()
        };
        group.bench_with_input(BenchmarkId::from_parameter(t), &t, |b, _| {
            b.iter(|| planner.plan(&scene, &spec, &options).expect("feasible"))
        });
    }
    group.finish();
}

criterion_group!(benches, reach_avoid);
criterion_main!(benches);
