//! One control step of the Go2 stack: the CBF-QP safety filter (target ≤ 100 µs; Clarabel
//! anchor 40 µs) and the LTV MPC at N = 20 (target ≤ 2 ms; anchor 0.56 ms), in the school site
//! next to a wall and a keep-out zone.
//!
//! Run: `cargo bench -p clarify-plan --bench tracking`.

use clarify_logic::stl::Formula;
use clarify_plan::tracking::cbf::{CbfConfig, CbfFilter};
use clarify_plan::tracking::mpc::{Mpc, MpcConfig};
use clarify_plan::tracking::obstacles::keep_out_set;
use clarify_plan::tracking::unicycle::{Input, State};
use criterion::{Criterion, criterion_group, criterion_main};

fn step(c: &mut Criterion) {
    let scene = clarify_scene::sites::school().expect("school site loads");
    let obstacles = keep_out_set(&scene, &Formula::True).expect("keep-out set");
    // Heading west along the main corridor from the start.
    let state = State {
        x: scene.start[0],
        y: scene.start[1],
        theta: std::f64::consts::PI,
    };
    let nominal = Input { v: 0.8, omega: 0.3 };
    let mut filter = CbfFilter::new(CbfConfig::default());
    c.bench_function("cbf_qp_step_school", |b| {
        b.iter(|| filter.filter(state, nominal, &obstacles))
    });
    let config = MpcConfig::default();
    let reference: Vec<[f64; 2]> = (1..=config.horizon)
        .map(|k| [state.x - 0.08 * k as f64, state.y + 0.02 * k as f64])
        .collect();
    c.bench_function("mpc_step_n20", |b| {
        b.iter(|| {
            let mut mpc = Mpc::new(config);
            mpc.control(state, nominal, &reference)
        })
    });
}

criterion_group!(benches, step);
criterion_main!(benches);
