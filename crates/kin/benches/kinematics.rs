//! FK, Jacobian, closed-form IK and DLS IK on the UR5 (release build: `cargo bench -p ferrobot-kin`).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use ferrobot_kin::{Chain, DlsSolver, IkTarget, UrKinematics};

fn ur5() -> Chain {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/ur5_kinematic.urdf");
    Chain::from_urdf_file(path, Some("ee_link")).expect("the UR5 fixture loads")
}

fn kinematics(c: &mut Criterion) {
    let chain = ur5();
    let model = UrKinematics::from_chain(&chain).expect("the UR5 is UR-style");
    let q = [0.3, -1.2, 1.5, -0.4, 1.1, 0.2];
    let pose = chain.fk(&q).expect("six joints");
    c.bench_function("ur5_fk", |b| b.iter(|| chain.fk(black_box(&q))));
    c.bench_function("ur5_jacobian", |b| b.iter(|| chain.jacobian(black_box(&q))));
    c.bench_function("ur5_closed_form_all_solutions", |b| b.iter(|| model.solve(black_box(&pose))));
    let solver = DlsSolver::default();
    let target = IkTarget::Pose(pose);
    c.bench_function("ur5_dls_from_zero", |b| b.iter(|| solver.solve(&chain, black_box(&target), &[0.0; 6])));
}

criterion_group!(benches, kinematics);
criterion_main!(benches);
